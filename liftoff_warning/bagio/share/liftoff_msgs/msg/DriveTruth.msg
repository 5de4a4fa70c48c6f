# Ground truth recorded by the drive simulator (tractor-semitrailer), one sample per step.
# Units SI; signs REP 103 (x forward, y left, z up; a left turn has positive yaw rate,
# positive curvature and positive lateral acceleration; roll is positive right side down).

# header.stamp: simulation time of this sample; header.frame_id: vehicle base frame.
std_msgs/Header header
# Forward speed over ground (m/s).
float64 speed
# Yaw rate about z (rad/s), + = left turn.
float64 yaw_rate
# Path curvature (1/m), + = turning left.
float64 curvature
# Lateral acceleration (m/s^2), + = towards the left.
float64 lateral_accel
# Cargo-box roll angle about the anterior-posterior (x) axis (rad), REP 103 sign (+ = right side down).
float64 roll
# Roll rate about x (rad/s), REP 103 sign.
float64 roll_rate
# Vertical load on the trailer's inner (inside-of-turn) wheels (N); <= 0 means they are lifted.
float64 inner_wheel_load
# True while the trailer's inner wheels are off the ground.
bool lifted
# Steady-state roll for the current speed and radius (rad), REP 103 sign.
float64 steady_roll

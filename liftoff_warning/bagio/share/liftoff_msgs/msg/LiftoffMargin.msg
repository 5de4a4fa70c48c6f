# Full liftoff-margin estimate for a tractor-semitrailer (after Li, 2001), published each cycle.
# Units SI; signs REP 103 (x forward, y left, z up; a left turn has positive yaw rate,
# positive curvature and positive lateral acceleration; roll is positive right side down).
# "Outward" roll is the roll towards the outside of the turn, i.e. the roll that lifts the
# trailer's inner wheels; outward quantities are positive when leaning out of the turn.

# Turn direction (values of `turn_direction`).
# TURN_RIGHT: clockwise seen from above (negative yaw rate / curvature).
int8 TURN_RIGHT=-1
# TURN_STRAIGHT: |curvature| below the straight-driving threshold.
int8 TURN_STRAIGHT=0
# TURN_LEFT: counter-clockwise seen from above (positive yaw rate / curvature).
int8 TURN_LEFT=1

# header.stamp: time of the inputs used; header.frame_id: vehicle base frame.
std_msgs/Header header
# True when all inputs were present, fresh and plausible; when false the numeric fields are not meaningful.
bool valid
# Forward speed over ground (m/s).
float64 speed
# Yaw rate about z (rad/s), + = left turn.
float64 yaw_rate
# Path curvature (1/m), + = turning left.
float64 curvature
# Signed path radius 1/curvature (m), + = left; inf when straight.
float64 path_radius
# Speed at which the trailer's inner wheels lift off at this radius (m/s); inf when straight.
float64 liftoff_speed
# liftoff_speed - speed (m/s); > 0 means below liftoff speed; inf when straight.
float64 speed_margin
# speed / liftoff_speed (dimensionless); 0 when straight, >= 1 means at or past liftoff speed.
float64 speed_ratio
# Lateral acceleration (m/s^2), signed, + = towards the left.
float64 lateral_accel
# Lateral acceleration magnitude at which liftoff occurs for this turn (m/s^2, >= 0).
float64 liftoff_lateral_accel
# |lateral_accel| / liftoff_lateral_accel (dimensionless); >= 1 means at or past liftoff.
float64 lateral_accel_ratio
# Measured cargo-box roll angle about the x axis (rad), REP 103 sign (+ = right side down).
float64 roll
# Roll angle at which liftoff occurs (rad), with the sign of this turn's outward roll.
float64 liftoff_roll
# Measured outward roll / liftoff roll (dimensionless); >= 1 means at or past the liftoff roll.
float64 roll_ratio
# Model's steady-state roll at this speed and radius (rad), REP 103 sign.
float64 expected_roll
# Measured outward roll minus expected outward roll (rad); > 0 means leaning out more than the model predicts.
float64 roll_excess
# Time until liftoff extrapolated from current speed and curvature trends (s); inf when not approaching liftoff.
float64 time_to_liftoff
# Road roll the roll figures were corrected for (rad, REP 103: + = right side down): 0 with
# bank_source zero or on a fallback (reason_code of the warning says which); the turn's
# superelevation (+ = the road falls toward its centre) is -turn_direction * road_bank.
float64 road_bank
# Turn direction, one of the TURN_* constants above.
int8 turn_direction
# Warning level, same values as LiftoffWarning.LEVEL_* (0 OK, 1 ADVISORY, 2 WARNING, 3 CRITICAL, 255 UNAVAILABLE). Defaults to 255 (UNAVAILABLE, fail safe).
uint8 level 255

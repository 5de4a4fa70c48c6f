# Online calibration of the trailer from its own roll response (liftoff_warning_node,
# parameter `calibration`). Units SI; signs REP 103 (y left). Published on liftoff/calibration
# whenever a quasi-steady segment was added or the learning was reset, and latched.

# States (values of `state`).
# STATE_LEARNING: too few curves, or a liftoff-speed interval wider than 5 % of the speed.
uint8 STATE_LEARNING=0
# STATE_CONFIDENT: every interval half-width <= 5 %; the configured trailer agrees.
uint8 STATE_CONFIDENT=1
# STATE_MISMATCH: confident, and the configured trailer's liftoff speed lies outside an interval (by > 5 %).
uint8 STATE_MISMATCH=2

# Modes (values of `mode`, the node parameter `calibration`).
uint8 MODE_OFF=0
# MODE_ADVISE: publish and flag a mismatch (diagnostics, warning reason); the configured table stays.
uint8 MODE_ADVISE=1
# MODE_APPLY: the estimated trailer's table is used (lower liftoff speeds once confident, higher only at <= 2.5 %).
uint8 MODE_APPLY=2

# header.stamp: stamp of the evaluation that finished the last segment; header.frame_id: vehicle base frame.
std_msgs/Header header
# Trailer id the estimate is stored under (node parameter trailer_id).
string trailer_id
# One of the MODE_* constants.
uint8 mode
# One of the STATE_* constants.
uint8 state
# True when the estimated trailer's table is the one in use (MODE_APPLY only).
bool applied
# Curve segments used in the fit (-).
uint32 curves_used
# All segments used: curves, straight road, standstill (-).
uint32 segments_used
# Segments rejected as off the fit (banked road, transient) (-).
uint32 segments_rejected
# Estimated cargo-box CG height over the fifth wheel, thesis h (m).
float64 cg_height_m
# Its standard deviation (m).
float64 cg_height_sigma_m
# Estimated lateral position of the cargo-box CG, positive left, thesis t (m).
float64 cg_lat_m
# Its standard deviation (m).
float64 cg_lat_sigma_m
# Cargo-box weight used, thesis W_C (N).
float64 box_weight_n
# True: a measured weight (axle load); false: the configured weight (only W_C x h is learned).
bool weight_measured
# RMS roll residual of the fit (rad).
float64 roll_rms_rad
# The liftoff figures, four parallel arrays of one entry per (radius, direction): R = 100 m and 300 m, left and right.
# Path radius (m).
float64[] radius_m
# Turn direction: +1 left, -1 right.
int8[] direction
# Liftoff speed of the estimated trailer (m/s).
float64[] liftoff_speed_mps
# Lower end of its 95 % interval (m/s).
float64[] liftoff_speed_low_mps
# Upper end of its 95 % interval (m/s).
float64[] liftoff_speed_high_mps
# Liftoff speed of the configured trailer (m/s).
float64[] configured_liftoff_speed_mps
# Human-readable summary and notes (reset reason, weight source).
string summary

# Trailer inner-wheel liftoff warning: the alarm output of liftoff_warning_node.
# Units SI; signs REP 103 (x forward, y left, z up; a left turn has positive yaw rate).

# Warning levels (values of `level`, also used by LiftoffMargin.level).
# LEVEL_OK: all margins comfortable.
uint8 LEVEL_OK=0
# LEVEL_ADVISORY: a margin is shrinking; inform the driver.
uint8 LEVEL_ADVISORY=1
# LEVEL_WARNING: a margin is small; slow down.
uint8 LEVEL_WARNING=2
# LEVEL_CRITICAL: liftoff is imminent or under way.
uint8 LEVEL_CRITICAL=3
# LEVEL_UNAVAILABLE: no valid estimate (missing, stale or implausible input).
uint8 LEVEL_UNAVAILABLE=255

# header.stamp: time of the inputs this warning was computed from; header.frame_id: vehicle base frame.
std_msgs/Header header
# Warning level, one of the LEVEL_* constants above (uint8, not byte). Defaults to LEVEL_UNAVAILABLE (fail safe).
uint8 level 255
# Human-readable reason: which margin triggered the level, or which input is missing/stale for LEVEL_UNAVAILABLE.
string reason
# speed / liftoff_speed at the current path radius (dimensionless; 0 when straight, >= 1 means at or past liftoff speed).
float64 speed_ratio
# Measured outward roll / liftoff roll (dimensionless; >= 1 means at or past the liftoff roll angle).
float64 roll_ratio
# Time until liftoff extrapolated from current speed and curvature trends (s); inf when not approaching liftoff.
float64 time_to_liftoff
# Why, as a code: bits of liftoff_warning.reasons.Reason (0 = margins comfortable; 1 speed ratio,
# 2 roll ratio, 4 time to liftoff, 8 roll above the model, 16 holding a level, 256 waiting for
# input, 512 input refused, 1024 input stale, 2048 warming up, 4096 outside the model,
# 8192 shutting down). `reason` is the same in words.
uint32 reason_code

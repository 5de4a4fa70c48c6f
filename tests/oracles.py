"""Test oracles shared by the layers: written down independently of the code they check."""

#: LiftoffMargin.msg float64 field -> Evaluation attribute (msg_schemas/msg/LiftoffMargin.msg).
MARGIN_FIELDS = {
    "speed": "speed_mps",
    "yaw_rate": "yaw_rate_rps",
    "curvature": "curvature_per_m",
    "path_radius": "path_radius_m",
    "liftoff_speed": "liftoff_speed_mps",
    "speed_margin": "speed_margin_mps",
    "speed_ratio": "speed_ratio",
    "lateral_accel": "lateral_accel_mps2",
    "liftoff_lateral_accel": "liftoff_lateral_accel_mps2",
    "lateral_accel_ratio": "lateral_accel_ratio",
    "roll": "roll_rad",
    "liftoff_roll": "liftoff_roll_rad",
    "roll_ratio": "roll_ratio",
    "expected_roll": "expected_roll_rad",
    "roll_excess": "roll_excess_rad",
    "time_to_liftoff": "time_to_liftoff_s",
    "road_bank": "road_bank_rad",
}

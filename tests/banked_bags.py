"""A banked drive as a rosbag2 MCAP: speed, IMU (with lateral specific force) and road bank.

Shared by tests/replay/test_bank_replay.py and tests/ros/test_node_bank.py.  The drive is
:func:`liftoff_sim.banked.quasi_static_drive` on a +6 % ramp; the road bank topic
(``geometry_msgs/msg/QuaternionStamped``, REP 103 road roll) carries the truth at 10 Hz, with
optional faults (a NaN, a zero stamp, a silence longer than the bank timeout).
"""

from __future__ import annotations

import math
from pathlib import Path

from liftoff_model import load_trailer
from liftoff_sim.banked import BankedDrive, quasi_static_drive, ramp_profile
from liftoff_warning.bagio import BagWriter

NS = 1_000_000_000
SPEED, IMU, BANK = "/vehicle/speed", "/trailer/imu", "/road/bank"
SIX = math.atan(0.06)


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // NS, "nanosec": ns % NS}


def _q(roll: float) -> dict[str, float]:
    return {"x": math.sin(roll / 2), "y": 0.0, "z": 0.0, "w": math.cos(roll / 2)}


def ramp_drive(speed_mps: float = 14.5, side: int = 1, seconds: float = 20.0) -> BankedDrive:
    """7 s straight, 6 s clothoid with the run-off to +6 %, then the banked 100 m arc."""
    kf, bf = ramp_profile(entry_s=7.0, transition_s=6.0, radius_m=100.0, bank_rad=SIX, side=side)
    return quasi_static_drive(
        load_trailer("thesis-loaded"),
        duration_s=seconds,
        speed_mps=lambda t: speed_mps + 0.0 * t,
        curvature_per_m=kf,
        superelevation_rad=bf,
        rate_hz=100.0,
    )


def write_banked_bag(path: Path, drive: BankedDrive, *, faults: bool = False) -> dict[str, int]:
    """Write the drive; returns how many bank messages got each fault."""
    tally: dict[str, int] = {}
    with BagWriter(path) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped")
        w.add_topic(IMU, "sensor_msgs/msg/Imu")
        w.add_topic(BANK, "geometry_msgs/msg/QuaternionStamped")
        for i in range(drive.time_s.size):
            tn = int(drive.stamp_ns[i])
            t = float(drive.time_s[i])
            head = {"stamp": _stamp(tn), "frame_id": "base_link"}
            if i % 2 == 0:
                w.write(
                    SPEED,
                    {"header": head, "twist": {"linear": {"x": float(drive.speed_mps[i])}}},
                    tn,
                )
            imu = {
                "header": {"stamp": _stamp(tn + 1_000_000), "frame_id": "trailer_imu"},
                "orientation": _q(float(drive.imu_roll_rad[i])),
                "angular_velocity": {"z": float(drive.yaw_rate_rps[i])},
                "linear_acceleration": {
                    "y": float(drive.lateral_specific_force_mps2[i]),
                    "z": 9.80665,
                },
            }
            w.write(IMU, imu, tn + 1_000_000)
            if i % 10 == 5:
                bn = tn + 2_000_000
                roll = float(drive.road_roll_rad[i])
                bhead = {"stamp": _stamp(bn), "frame_id": "map"}
                if faults and 14.0 <= t < 15.5:
                    tally["silence"] = tally.get("silence", 0) + 1
                    continue  # longer than the 0.5 s bank timeout
                if faults and i % 170 == 25:
                    roll = math.nan
                    tally["nan"] = tally.get("nan", 0) + 1
                elif faults and i % 230 == 35:
                    bhead = {"stamp": _stamp(0), "frame_id": "map"}
                    tally["zero stamp"] = tally.get("zero stamp", 0) + 1
                if math.isnan(roll):
                    q = {"x": math.nan, "y": 0.0, "z": 0.0, "w": math.nan}
                else:
                    q = _q(roll)
                w.write(BANK, {"header": bhead, "quaternion": q}, bn)
    return tally

"""Node vs offline replay on mutated inputs: identical levels at every stamp (issue 8).

One drive (a ramp into a 120 m curve through the liftoff speed) is written with the input
mutations a new user's bags contain: REP 145 "not provided" covariance flags, NaN and inf
fields, zero stamps, stamps going backwards and duplicated, odd frame ids (empty, long,
non-ASCII), out-of-range values and an all-zero quaternion.  It is played live through a
node process and replayed offline; the levels after the last evaluation at each stamp must
be identical (no tolerance), and so must the per-fault rejection counts.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from liftoff_model import build_table, load_trailer
from liftoff_warning import conversions as conv
from liftoff_warning.bagio import BagWriter
from liftoff_warning.replay import TopicMap, replay_offline

pytestmark = pytest.mark.ros

NS = 1_000_000_000
T0_NS = 1000 * NS
DT_NS = 10_000_000
SPEED, IMU = "/vehicle/speed", "/trailer/imu"


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // NS, "nanosec": ns % NS}


def mutated_drive(path: Path, seconds: float = 16.0) -> dict[str, int]:
    """Write the drive; returns how many messages got each mutation."""
    table = build_table(load_trailer("thesis-loaded"))
    k_arc = 1 / 120.0
    v_lift = table.lookup(k_arc).speed_mps
    tally: dict[str, int] = {}

    def mark(what: str) -> None:
        tally[what] = tally.get(what, 0) + 1

    with BagWriter(path) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped")
        w.add_topic(IMU, "sensor_msgs/msg/Imu")
        for i in range(round(seconds * 100)):
            t = i * 0.01
            tn = T0_NS + i * DT_NS
            k = k_arc * min(1.0, max(0.0, (t - 2.0) / 4.0))
            v = v_lift * (0.6 + 0.45 * min(1.0, t / seconds))
            roll = 0.033 * v * v * k
            stamp_ns = tn
            frame = "base_link"
            if i % 97 == 5:
                stamp_ns = 0
                mark("zero stamp")
            elif i % 89 == 7:
                stamp_ns = tn - 300_000_000
                mark("backwards stamp")
            elif i % 83 == 9:
                stamp_ns = tn - DT_NS  # the previous message's stamp: a duplicate
                mark("duplicated stamp")
            if i % 61 == 3:
                frame = ["", "ß" * 200, "trailer/imu with spaces"][i % 3]
                mark("odd frame id")
            head = {"stamp": _stamp(stamp_ns), "frame_id": frame}
            if i % 2 == 0:
                vs = v
                if i % 146 == 10:
                    vs = math.inf
                    mark("speed inf")
                elif i % 134 == 12:
                    vs = 500.0
                    mark("speed out of range")
                elif i % 122 == 14:
                    vs = math.nan
                    mark("speed nan")
                w.write(SPEED, {"header": head, "twist": {"linear": {"x": vs}}}, tn)
            x, y, z, qw = conv.roll_to_quaternion(roll)
            ocov = [0.0] * 9
            wcov = [0.0] * 9
            wz = v * k
            if 400 <= i < 430:
                ocov[0] = -1.0  # REP 145: no orientation estimate
                mark("orientation not provided")
            if 700 <= i < 720:
                wcov[0] = -1.0
                mark("angular velocity not provided")
            if i % 113 == 11:
                wz = math.nan
                mark("yaw rate nan")
            elif i % 127 == 13:
                wz = 50.0
                mark("yaw rate out of range")
            if i % 139 == 17:
                x = y = z = qw = 0.0
                mark("zero quaternion")
            imu = {
                "header": head,
                "orientation": {"x": x, "y": y, "z": z, "w": qw},
                "orientation_covariance": ocov,
                "angular_velocity": {"z": wz},
                "angular_velocity_covariance": wcov,
                "linear_acceleration_covariance": [-1.0] + [0.0] * 8,
            }
            w.write(IMU, imu, tn)
    return tally


def test_node_and_offline_replay_agree_on_mutated_inputs(tmp_path, monkeypatch) -> None:
    from node_helpers import assert_same_at_every_stamp, replay_through_node

    bag = tmp_path / "mutated.mcap"
    tally = mutated_drive(bag)
    assert len(tally) >= 12 and min(tally.values()) >= 1, tally
    table = build_table(load_trailer("thesis-loaded"))
    offline = replay_offline(bag, table)
    args = ["-p", "trailer:=thesis-loaded", *TopicMap(SPEED, IMU, IMU).node_remaps()]
    live = replay_through_node(bag, args, monkeypatch)
    assert_same_at_every_stamp(offline, live)
    # every kind of refusal was exercised (the node counts the same in /diagnostics)
    rej = offline.rejected or {}
    kinds = {k for r in rej.values() for k in r}
    assert kinds >= {
        "zero stamp",
        "stamp went back",
        "duplicated stamp",
        "not provided",
        "value is not finite",
        "implausible value",
    }, rej
    assert {"not provided", "value is not finite"} <= set(rej["roll"])
    assert {"not provided", "implausible value", "value is not finite"} <= set(rej["yaw_rate"])
    assert {"implausible value", "value is not finite", "zero stamp"} <= set(rej["speed"])

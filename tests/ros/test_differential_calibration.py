"""Node vs offline replay with online calibration applied (issue 11): identical at every stamp.

A trailer 0.5 m higher and 20 % lighter than configured drives five alternating curves at
0.55 of its liftoff speed (the IMU roll is the true trailer's steady roll); its rear axle
load (the static balance of ``liftoff_model.statics``, 3 % noise) is on an ``axle_load``
topic at 10 Hz, the calibration's weight input.  The node runs with
``calibration:=apply`` on a fresh store; the offline replay runs the same
:class:`~liftoff_warning.service.CalibrationService` (``liftoff-replay --param
calibration=apply``).  The calibration swaps the monitor's table in the middle of the drive,
so equality of the liftoff speed at every stamp proves the swap happens after the same
evaluation in both, and equal levels prove the rest.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liftoff_model import build_table, liftoff, load_trailer
from liftoff_model.statics import axle_load_n
from liftoff_warning import conversions as conv
from liftoff_warning.bagio import BagWriter
from liftoff_warning.calibration import trailer_with
from liftoff_warning.replay import TopicMap, replay_offline
from liftoff_warning.replay.cli import calibration_service

pytestmark = pytest.mark.ros

NS = 1_000_000_000
T0_NS = 2000 * NS
DT_NS = 20_000_000  # 50 Hz speed and IMU
SPEED, IMU, AXLE = "/vehicle/speed", "/trailer/imu", "/trailer/axle_load"
TRAILER = "thesis-loaded"
RADIUS_M = 200.0


def calibration_drive(path: Path) -> None:
    """Five 7 s curves (alternating sides) with 3 s straights; the true trailer is higher."""
    base = load_trailer(TRAILER)
    true = trailer_with(base, base.cg_height_m + 0.5, 0.0, 0.8 * base.box_weight_n)
    tab = build_table(true)
    load_n = axle_load_n(true)
    rng = np.random.default_rng(5)
    i = 0
    with BagWriter(path) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped")
        w.add_topic(IMU, "sensor_msgs/msg/Imu")
        w.add_topic(AXLE, "geometry_msgs/msg/WrenchStamped")
        for c in range(5):
            side = 1 if c % 2 == 0 else -1
            v = 0.55 * liftoff(true, RADIUS_M, "left" if side > 0 else "right").speed_mps
            k = side / RADIUS_M
            roll_turn = tab.expected_roll_rad(k, v * v / RADIUS_M)
            for seconds, kappa, roll in ((7.0, k, roll_turn), (3.0, 0.0, 0.0)):
                for _ in range(round(seconds * NS / DT_NS)):
                    tn = T0_NS + i * DT_NS
                    head = {"stamp": {"sec": tn // NS, "nanosec": tn % NS}, "frame_id": "base"}
                    w.write(SPEED, {"header": head, "twist": {"linear": {"x": v}}}, tn)
                    x, y, z, qw = conv.roll_to_quaternion(roll)
                    imu = {
                        "header": head,
                        "orientation": {"x": x, "y": y, "z": z, "w": qw},
                        "angular_velocity": {"z": v * kappa},
                        "linear_acceleration_covariance": [-1.0] + [0.0] * 8,
                    }
                    w.write(IMU, imu, tn + 1000)
                    if i % 5 == 0:
                        force = load_n * (1 + 0.03 * rng.standard_normal())
                        wrench = {"header": head, "wrench": {"force": {"z": force}}}
                        w.write(AXLE, wrench, tn + 2000)
                    i += 1


def test_node_and_offline_replay_agree_with_calibration_applied(tmp_path, monkeypatch) -> None:
    from node_helpers import assert_same_at_every_stamp, replay_through_node

    bag = tmp_path / "calibration.mcap"
    calibration_drive(bag)
    base = load_trailer(TRAILER)
    calib = calibration_service(base, {"calibration": "apply", "trailer_id": "truck-7"}, None)
    assert calib is not None
    offline = replay_offline(bag, build_table(base), calibration=calib)
    assert calib.applied is not None, "the drive must make the calibration apply"
    est = calib.estimate
    assert est is not None and est.weight_measured  # the axle_load topic was found and fed
    assert est.box_weight_n == pytest.approx(0.8 * base.box_weight_n, rel=0.02)
    assert calib.axle_load_samples > 100 and calib.axle_load_rejected == 0
    tmap = TopicMap(SPEED, IMU, IMU, axle_load=AXLE)
    args = [
        *("-p", f"trailer:={TRAILER}", "-p", "calibration:=apply", "-p", "trailer_id:=truck-7"),
        *("-p", f"calibration_store:={tmp_path / 'store.json'}"),
        *tmap.node_remaps(),
    ]
    live = replay_through_node(bag, args, monkeypatch, topic_map=tmap)
    assert_same_at_every_stamp(offline, live, "liftoff_speed_mps")
    off = offline.series
    # the table really changed mid-drive: the liftoff speed late in the first curve (the
    # configured trailer) is well above that late in the fifth (same side and radius,
    # calibrated): not a comparison of two runs that never swapped a table
    t = off.stamp_s - off.stamp_s[0]

    def late_in_curve(c: int) -> float:
        sel = (t > 10.0 * c + 5.0) & (t < 10.0 * c + 6.9)
        return float(np.median(off.liftoff_speed_mps[sel]))

    assert late_in_curve(0) > 1.05 * late_in_curve(4)

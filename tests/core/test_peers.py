"""The peer algorithms (pure): thresholds, indices, and the shared input path."""

from __future__ import annotations

import math

import pytest

from liftoff_model import load_trailer
from liftoff_model.table import build_table
from liftoff_warning import samples
from liftoff_warning.bagio import FAST_LAYOUTS
from liftoff_warning.monitor import Level, LiftoffMonitor
from liftoff_warning.peers import (
    ADVISORY_OVER_WARNING,
    CRITICAL_OVER_WARNING,
    LtrPeer,
    StaticThresholdPeer,
    TtrPeer,
    combined_cg_height_m,
    static_rollover_threshold_mps2,
)

T0 = 1_700_000_000.0


@pytest.fixture(scope="module")
def table():  # type: ignore[no-untyped-def]
    return build_table(load_trailer("thesis-loaded"))


def _steady(mon: LiftoffMonitor, v: float, radius: float, roll: float, ay: float, n: int = 300):  # type: ignore[no-untyped-def]
    ev = None
    for i in range(n):
        t = T0 + 0.01 * i
        mon.on_speed(t, v)
        ev = mon.on_imu(t + 0.002, v / radius, roll, 0, 0, ay, 0)
    return ev


def test_level_ratios_are_ours() -> None:
    assert pytest.approx(0.49 / 0.64) == ADVISORY_OVER_WARNING
    assert pytest.approx(0.75 / 0.64) == CRITICAL_OVER_WARNING


def test_combined_cg_and_static_threshold() -> None:
    tr = load_trailer("thesis-loaded")
    inch = 0.0254
    # box at q + d + h = 71 in, undercarriage at q - p = 19.5 in; weights 57500 / 3000 lbf
    h = (57500 * 71 + 3000 * 19.5) / 60500 * inch
    assert combined_cg_height_m(tr) == pytest.approx(h, rel=1e-9)
    srt = static_rollover_threshold_mps2(tr)
    assert srt == pytest.approx(tr.gravity_mps2 * 72 * inch / (2 * h), rel=1e-9)
    hung = load_trailer("thesis-hung-cargo")
    assert combined_cg_height_m(hung) > combined_cg_height_m(load_trailer("thesis-unloaded"))


def test_static_threshold_levels_follow_the_measured_accel(table) -> None:  # type: ignore[no-untyped-def]
    srt = static_rollover_threshold_mps2(table.trailer)
    for frac, want in (
        (0.40, Level.OK),
        (0.55, Level.ADVISORY),
        (0.66, Level.WARNING),
        (0.8, Level.CRITICAL),
    ):
        peer = StaticThresholdPeer(table, 0.64)
        # yaw rate says almost nothing; the IMU's lateral specific force decides
        ev = _steady(peer, 20.0, 2000.0, 0.0, frac * srt)
        assert ev is not None and ev.level == want, frac


def test_static_threshold_falls_back_to_v_omega(table) -> None:  # type: ignore[no-untyped-def]
    srt = static_rollover_threshold_mps2(table.trailer)
    v = 20.0
    radius = v * v / (0.7 * srt)
    peer = StaticThresholdPeer(table, 0.64)
    ev = None
    for i in range(300):
        t = T0 + 0.01 * i
        peer.on_speed(t, v)
        ev = peer.on_imu(t + 0.002, v / radius, 0.0)  # no lateral acceleration given
    assert ev is not None and ev.level == Level.WARNING


def test_ltr_is_one_at_the_liftoff_roll(table) -> None:  # type: ignore[no-untyped-def]
    radius = 100.0
    v_lift, _a, roll_lift, _side, _, _ = table.limits(1.0 / radius)
    for frac, want in ((0.3, Level.OK), (0.7, Level.WARNING), (1.0, Level.CRITICAL)):
        peer = LtrPeer(table, 0.64)
        ev = _steady(peer, 0.5 * v_lift, radius, frac * roll_lift, 0.0)
        assert ev is not None and ev.level == want, frac


def test_ttr_from_roll_rate(table) -> None:  # type: ignore[no-untyped-def]
    radius = 100.0
    _v_lift, _a, roll_lift, _side, _, _ = table.limits(1.0 / radius)
    peer = TtrPeer(table, 1 / 3.5)
    quiet = TtrPeer(table, 1 / 3.5)
    rate = abs(roll_lift) / 8.0  # reaches the liftoff roll 8 s after the start
    levels = []
    for i in range(700):
        t = T0 + 0.01 * i
        roll = math.copysign(rate * 0.01 * i, roll_lift)
        peer.on_speed(t, 15.0)
        levels.append((0.01 * i, peer.on_imu(t + 0.002, 15.0 / radius, roll).level))
        quiet.on_speed(t, 15.0)
        q_ev = quiet.on_imu(t + 0.002, 15.0 / radius, 0.5 * roll_lift)
    first_warn = next(t for t, lv in levels if lv >= Level.WARNING)
    # TTR <= 3.5 s from about 4.5 s (the rate estimate lags a little)
    assert 4.0 < first_warn < 5.2
    assert q_ev.level == Level.OK  # steady roll: no rate, no TTR


def test_feed_passes_lateral_accel_and_honours_rep145(table) -> None:  # type: ignore[no-untyped-def]
    fields = FAST_LAYOUTS["sensor_msgs/msg/Imu"].fields
    srt = static_rollover_threshold_mps2(table.trailer)

    def imu(ay: float, cov: float) -> list[float]:
        v = [0.0] * len(fields)
        v[fields.index("orientation.w")] = 1.0
        v[fields.index("angular_velocity.z")] = 20.0 / 2000.0
        v[fields.index("linear_acceleration.y")] = ay
        v[fields.index("linear_acceleration_covariance[0]")] = cov
        return v

    for cov, want in ((0.0, Level.CRITICAL), (-1.0, Level.OK)):
        peer = StaticThresholdPeer(table, 0.64)
        ev = None
        for i in range(300):
            ns = int((T0 + 0.01 * i) * 1e9)
            samples.feed(peer, samples.SPEED, ns, [20.0])
            ev = samples.feed(peer, samples.IMU, ns + 2_000_000, imu(0.9 * srt, cov))
        assert ev is not None and ev.level == want
        assert (peer.accel_faults > 0) == (cov == -1.0)


def test_bad_threshold_refused(table) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError):
        LtrPeer(table, 0.0)

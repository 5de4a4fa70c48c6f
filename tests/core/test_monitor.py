"""The pure monitor core (no ROS): levels, margins, fail-safe input handling, properties."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from liftoff_model import build_table, liftoff, load_trailer
from liftoff_warning.monitor import Evaluation, Level, LiftoffMonitor, MonitorParams


@pytest.fixture(scope="module")
def table():
    return build_table(load_trailer("thesis-loaded"))


def steady(
    table, radius, frac, side=1, seconds=5.0, roll="expected", dt=0.01, params=None
) -> tuple[LiftoffMonitor, Evaluation]:
    """Drive a steady turn at ``frac`` of the liftoff speed; roll = model's steady roll."""
    mon = LiftoffMonitor(table, params)
    v = frac * table.lookup(side / radius).speed_mps
    w = side * v / radius
    phi = table.expected_roll_rad(side / radius, v * v / radius) if roll == "expected" else roll
    t, ev = 0.0, None
    for _ in range(int(seconds / dt)):
        t += dt
        mon.on_speed(t, v)
        ev = mon.on_imu(t + 0.002, w, phi)
    assert ev is not None
    return mon, ev


@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize(
    ("frac", "level"),
    [
        (0.0, Level.OK),
        (0.5, Level.OK),
        (0.65, Level.OK),
        (0.75, Level.ADVISORY),
        (0.83, Level.WARNING),
        (0.9, Level.CRITICAL),
        (1.05, Level.CRITICAL),
    ],
)
def test_steady_turn_levels(table, side, frac, level):
    _, ev = steady(table, 120.0, frac, side)
    assert ev.valid and ev.level == level, ev.reason
    if frac > 0:
        assert_allclose(ev.speed_ratio, frac, rtol=1e-6)
        assert ev.turn_direction == side
        assert math.copysign(1, ev.curvature_per_m) == side
        assert math.copysign(1, ev.path_radius_m) == side


def test_margins_match_direct_solve(table):
    radius, frac = 250.0, 0.6
    _, ev = steady(table, radius, frac, side=-1)
    exact = liftoff(table.trailer, radius, "right")
    assert_allclose(ev.liftoff_speed_mps, exact.speed_mps, rtol=1e-6)
    assert_allclose(abs(ev.path_radius_m), radius, rtol=1e-9)
    assert_allclose(ev.liftoff_roll_rad, -exact.roll_rad, rtol=1e-6)  # outward roll is < 0
    assert_allclose(ev.speed_margin_mps, exact.speed_mps * (1 - frac), rtol=1e-6)
    assert_allclose(ev.lateral_accel_ratio, frac**2, rtol=1e-6)
    assert_allclose(ev.roll_excess_rad, 0.0, atol=1e-7)
    assert ev.time_to_liftoff_s == math.inf


def test_straight_road_ok_with_infinite_margins(table):
    mon = LiftoffMonitor(table)
    t = 0.0
    for _ in range(300):
        t += 0.01
        mon.on_speed(t, 25.0)
        ev = mon.on_imu(t, 0.0, 0.0)
    assert ev.valid and ev.level == Level.OK
    assert ev.liftoff_speed_mps == math.inf and ev.speed_margin_mps == math.inf
    assert ev.path_radius_m == math.inf and ev.turn_direction == 0 and ev.speed_ratio == 0
    assert ev.time_to_liftoff_s == math.inf


def test_standstill_and_creeping(table):
    mon = LiftoffMonitor(table)
    t = 0.0
    for v in [0.0] * 50 + [0.3] * 50:
        t += 0.01
        mon.on_speed(t, v)
        ev = mon.on_imu(t, 0.2, 0.0)  # yaw rate while (nearly) stopped
    assert ev.valid and ev.level == Level.OK and math.isfinite(ev.curvature_per_m)


def test_waiting_for_inputs_then_valid(table):
    mon = LiftoffMonitor(table)
    ev = mon.on_speed(0.0, 10.0)
    assert ev.level == Level.UNAVAILABLE and "waiting for input: yaw_rate, roll" in ev.reason
    assert not ev.valid


BAD = [
    ("speed", math.nan, "speed: value is nan"),
    ("speed", math.inf, "speed: value is inf"),
    ("speed", 300.0, "speed: implausible value"),
    ("speed", -20.0, "speed: implausible value"),
    ("yaw_rate", math.nan, "yaw_rate: value is nan"),
    ("yaw_rate", 9.0, "yaw_rate: implausible"),
    ("roll", math.radians(80), "roll: implausible"),
    ("roll", -math.inf, "roll: value is -inf"),
]


@pytest.mark.parametrize(("which", "value", "reason"), BAD)
def test_bad_input_unavailable_then_recovers(table, which, value, reason):
    mon, ev = steady(table, 100.0, 0.5, seconds=1.0)
    t = ev.stamp_s + 0.01
    feed = {
        "speed": lambda t, x: mon.on_speed(t, x),
        "yaw_rate": lambda t, x: mon.on_yaw_rate(t, x),
        "roll": lambda t, x: mon.on_roll(t, x),
    }
    bad = feed[which](t, value)
    assert bad.level == Level.UNAVAILABLE and not bad.valid and reason in bad.reason
    good = {"speed": ev.speed_mps, "yaw_rate": ev.yaw_rate_rps, "roll": ev.roll_rad}
    seen = []
    for i in range(1, 6):
        seen.append(feed[which](t + 0.01 * i, good[which]))
    # recovery after `recovery_samples` good samples (3), never an OK in between
    assert [e.level == Level.UNAVAILABLE for e in seen] == [True, True, False, False, False]
    assert seen[-1].valid and seen[-1].level == Level.OK


def test_out_of_order_and_duplicate_stamps(table):
    mon, ev = steady(table, 100.0, 0.5, seconds=1.0)
    t = ev.stamp_s
    back = mon.on_speed(t - 0.5, 10.0)
    assert back.level == Level.UNAVAILABLE and "speed: stamp went back 0.49" in back.reason
    for i in range(1, 4):
        mon.on_speed(t + 0.01 * i, ev.speed_mps)
    dup = mon.on_speed(t + 0.03, ev.speed_mps)
    assert dup.level == Level.UNAVAILABLE and "duplicated stamp" in dup.reason


def test_stale_input_named(table):
    mon, ev = steady(table, 100.0, 0.5, seconds=1.0)
    t = ev.stamp_s
    for i in range(1, 80):  # speed keeps coming, IMU went silent
        e = mon.on_speed(t + 0.01 * i, ev.speed_mps)
    assert (
        e.level == Level.UNAVAILABLE and "yaw_rate stale" in e.reason and "roll stale" in e.reason
    )
    silent = mon.check(t + 10.0)
    assert silent.level == Level.UNAVAILABLE and "speed stale" in silent.reason


def test_clock_reset_restarts_cleanly(table):
    mon, ev = steady(table, 100.0, 0.5, seconds=8.0)
    t = 0.0
    levels = []
    for i in range(200):  # the stamps restart at zero (replay looped)
        t = 0.01 * (i + 1)
        mon.on_speed(t, ev.speed_mps)
        levels.append(mon.on_imu(t, ev.yaw_rate_rps, ev.roll_rad).level)
    assert mon.stats.clock_resets >= 1 and levels[-1] == Level.OK


def test_hysteresis_no_flicker_at_threshold(table):
    params = MonitorParams()
    mon = LiftoffMonitor(table, params)
    radius = 150.0
    vl = table.lookup(1 / radius).speed_mps
    t, changes = 0.0, 0
    for i in range(2000):  # speed dithering +-1 % around the WARNING threshold
        t += 0.01
        v = vl * (params.warning_speed_ratio + 0.01 * (-1) ** i)
        mon.on_speed(t, v)
        ev = mon.on_imu(t, v / radius, 0.0)
        changes += ev.level_changed
    assert changes <= 2  # UNAVAILABLE -> level once, maybe one step; no flicker


def test_step_down_waits_for_hold_time(table):
    mon, ev = steady(table, 100.0, 0.9, seconds=2.0)
    assert ev.level == Level.CRITICAL
    t, v = ev.stamp_s, 0.3 * ev.speed_mps
    down_at = None
    for i in range(1, 300):
        mon.on_speed(t + 0.01 * i, v)
        e = mon.on_imu(t + 0.01 * i, v / 100.0, 0.0)
        if e.level < Level.CRITICAL and down_at is None:
            down_at = e.stamp_s - t
    assert down_at is not None and 1.0 <= down_at < 1.6


def test_ttl_predicts_a_tightening_turn(table):
    """Curvature growing at constant speed: time to liftoff ~ when v^2 kappa hits the limit."""
    mon = LiftoffMonitor(table)
    v = 15.0
    a_lift = table.lookup(1 / 60.0).lateral_accel_mps2
    kappa_lift = a_lift / v**2
    kdot = kappa_lift / 10.0  # reaches liftoff curvature at t = 10 s
    t, ev = 0.0, None
    while t < 7.0:
        t += 0.01
        mon.on_speed(t, v)
        ev = mon.on_imu(t, v * kdot * t, 0.0)
    assert ev is not None
    # filters lag the curvature by ~tau; the prediction must be within ~0.5 s of the truth
    assert_allclose(ev.time_to_liftoff_s, 10.0 - t, atol=0.6)
    assert ev.level >= Level.WARNING and "liftoff predicted" in ev.reason


def _radius_of_liftoff(table, v: float) -> float:
    """Radius at which ``v`` is the liftoff speed (left turn)."""
    lo, hi = 20.0, 2000.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if v * v / mid >= table.lookup(1.0 / mid).lateral_accel_mps2:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _along(table, curvature, until_s: float, params=None, v=20.0, start_s: float = 0.0):
    """(time, evaluation) every 10 ms from ``start_s`` along a curvature history at speed
    ``v`` (m/s, or a function of time), the roll at 0 (the roll levels out of play)."""
    speed = v if callable(v) else (lambda _t: v)
    mon = LiftoffMonitor(table, params)
    t = start_s
    while t < until_s - 1e-9:
        t += 0.01
        mon.on_speed(t, speed(t))
        yield t, mon.on_imu(t, speed(t) * curvature(t), 0.0)


def _ttl_at(table, curvature, until_s: float, params=None) -> float:
    """Time to liftoff of the last evaluation along ``_along`` up to ``until_s``."""
    evs = list(_along(table, curvature, until_s, params))
    assert evs
    return evs[-1][1].time_to_liftoff_s


def _ttl_along(table, weight: float, curvature, until_s: float, **params) -> float:
    """Time to liftoff at ``until_s`` with the curvature's acceleration weighted ``weight``
    (throughout: the long-rise weight off unless ``params`` set it)."""
    p = MonitorParams(curvature_accel_weight=weight, curvature_accel_long_rise_s=0.0)
    return _ttl_at(table, curvature, until_s, replace(p, **params))


def test_ttl_of_a_decreasing_radius_spiral_uses_the_curvature_acceleration(table):
    """R falling linearly in time (kappa'' > 0): the linear extrapolation predicts liftoff
    late by R / R_lift; the curvature's acceleration brings the prediction closer to the
    truth, still not earlier than it."""
    v, big_r, t_lift = 20.0, 500.0, 12.0
    r_lift = _radius_of_liftoff(table, v)
    rate = (big_r - r_lift) / t_lift

    def kappa(t: float) -> float:
        return 1.0 / (big_r - rate * t)

    truth = 3.0
    linear = _ttl_along(table, 0.0, kappa, t_lift - truth)
    half = _ttl_along(table, 0.5, kappa, t_lift - truth)
    assert linear > truth + 3.0  # the bias being corrected
    assert truth < half < linear - 1.0


def _spiral(table, big_r: float, t_lift: float, v: float = 20.0):
    """Curvature of a radius falling linearly in time from ``big_r`` to the liftoff radius at
    ``t_lift`` (a decreasing-radius spiral at constant speed ``v``)."""
    rate = (big_r - _radius_of_liftoff(table, v)) / t_lift
    return lambda t: 1.0 / (big_r - rate * t)


def test_a_long_rise_counts_the_curvature_acceleration_in_full(table):
    """Once the curvature has kept rising for curvature_accel_long_rise_s (4 s; a lane change
    rises for under 1.5 s) its acceleration counts with the long weight (here pinned at 1):
    on a spiral 3 s before liftoff (9 s of rise) the prediction comes closer to the truth than
    the half weight's (measured 4.43 against 5.12 s; linear 6.52 s), still not earlier than
    the truth."""
    kappa = _spiral(table, 500.0, 12.0)
    truth = 3.0
    half = _ttl_along(table, 0.5, kappa, 12.0 - truth)
    assert MonitorParams().curvature_accel_long_rise_s == 4.0
    full = _ttl_along(
        table,
        0.5,
        kappa,
        12.0 - truth,
        curvature_accel_long_rise_s=4.0,
        curvature_accel_long_weight=1.0,
    )
    assert truth < full < half - 0.5
    assert_allclose(full, _ttl_along(table, 1.0, kappa, 12.0 - truth), atol=1e-9)


W1 = MonitorParams(curvature_accel_long_weight=1.0)


@pytest.mark.parametrize("left_s", [4.0, 3.0, 2.0, 1.0])
def test_a_spirals_shape_raises_the_weight_after_the_long_rise(table, left_s):
    """Defaults (long weight 2 where kappa'' kappa / kappa'^2 >= 1.8): on the spiral the
    shape, from the curvature and its rate lagged as kappa'' is, reads 2 (the spiral's own,
    exactly 1/(R0 - c t)); the prediction is shorter than weight 1's and still not earlier
    than the truth (9 s in: 3.66 s against weight 1.5's 3.99 s and weight 1's 4.43 s, truth
    3 s; the liftoff radius, 108 m, is far above the 30 m where the acceleration's part
    ends).  With the three values of three different instants the shape read 1.49 there
    and the weight fell back to 1."""
    kappa = _spiral(table, 500.0, 12.0)
    until = 12.0 - left_s
    default = _ttl_at(table, kappa, until)
    w1 = _ttl_at(table, kappa, until, W1)
    assert left_s < default < w1 - 0.05 * left_s
    mon = LiftoffMonitor(table)
    for t, _ev in _along(table, kappa, until):
        mon.on_speed(t, 20.0)
        mon.on_imu(t, 20.0 * kappa(t), 0.0)
    shape = mon._curv_rate.rate * mon._curv_lagged.value / mon._curv_rate_lagged.value**2
    assert_allclose(shape, 2.0, atol=0.1)


def test_a_curve_not_shaped_like_a_spiral_keeps_weight_1(table):
    """A curvature growing as a + b t + c t^2 (shape 0.3 at 8 s: kappa'' from noise or a
    gentle tightening, not a spiral) keeps weight 1 after the long rise, to the bit; with the
    shape test off (curvature_accel_long_min_shape 0) weight 1.5 would shorten the prediction
    (3.48 against 3.59 s)."""
    k_lift = 1.0 / _radius_of_liftoff(table, 20.0)

    def kappa(t: float) -> float:
        return k_lift * (0.05 + 0.06 * t + 0.002 * t * t)

    default = _ttl_at(table, kappa, 8.0)
    assert math.isfinite(default)
    assert default == _ttl_at(table, kappa, 8.0, W1)
    ungated = _ttl_at(table, kappa, 8.0, MonitorParams(curvature_accel_long_min_shape=0.0))
    assert ungated < default - 0.1


@pytest.mark.parametrize("left_s", [3.0, 2.0])
def test_the_curvature_acceleration_ends_at_curvature_accel_min_radius(table, left_s):
    """The acceleration's part raises the extrapolated curvature no further than 1 /
    curvature_accel_min_radius_m, then the linear extrapolation alone: on the spiral (liftoff
    radius 108 m) a minimum radius below the liftoff radius changes nothing, to the bit (the
    default 30 m among them), and one above it leaves exactly the linear prediction (9 s in:
    6.52 s against 3.66 s), since the curvature then reaches the liftoff curvature on the
    line.  0 = up to the table's smallest radius."""
    kappa = _spiral(table, 500.0, 12.0)
    until = 12.0 - left_s
    r_lift = _radius_of_liftoff(table, 20.0)
    assert MonitorParams().curvature_accel_min_radius_m == 30.0 < r_lift
    default = _ttl_at(table, kappa, until)
    for radius in (0.0, 0.5 * r_lift, 0.99 * r_lift):
        p = MonitorParams(curvature_accel_min_radius_m=radius)
        assert _ttl_at(table, kappa, until, p) == default
    linear = _ttl_along(table, 0.0, kappa, until)
    assert linear > default + 1.0
    for radius in (1.01 * r_lift, 1.5 * r_lift):
        p = MonitorParams(curvature_accel_min_radius_m=radius)
        assert_allclose(_ttl_at(table, kappa, until, p), linear, atol=2e-3)


def _paused(kappa, at_s: float, pause_s: float, depth: float, hold: bool):
    """``kappa`` with a pause in its rise at ``at_s``: for ``pause_s`` the curvature is
    ``depth`` lower, then either rises on where it was (``hold`` False: a dip, noise on a
    rise) or goes on from where it paused, ``pause_s`` later (``hold`` True: an arc between
    two spirals)."""

    def paused(t: float) -> float:
        if t < at_s:
            return kappa(t)
        if t < at_s + pause_s:
            return (1.0 - depth) * kappa(at_s if hold else t)
        return kappa(t - pause_s if hold else t)

    return paused


TOLERANT = MonitorParams(curvature_accel_long_tolerance_s=0.5)


def test_a_dip_in_a_spirals_rise_is_forgiven_within_the_tolerance(table):
    """The spiral dips 10 % for 0.3 s 6 s in (noise: the curvature's trend turns down): with
    no tolerance (curvature_accel_long_tolerance_s 0, the monitor before stop 25) the long rise
    starts again after the dip, and 3 s before liftoff, 2.7 s into the new rise, the
    prediction is the half weight's (measured 5.18 s); with 0.5 s the dip is forgiven once
    the curvature has gained 3 % over its value where the dip began, and the prediction is
    the undipped spiral's within 0.1 s (3.74 against 3.66 s; truth 3 s)."""
    kappa = _spiral(table, 500.0, 12.0)
    dipped = _paused(kappa, 6.0, 0.3, 0.10, hold=False)
    strict = MonitorParams(curvature_accel_long_tolerance_s=0.0)
    undipped = _ttl_at(table, kappa, 9.0, strict)
    assert _ttl_at(table, kappa, 9.0, TOLERANT) == undipped
    forgiven = _ttl_at(table, dipped, 9.0, TOLERANT)
    assert_allclose(forgiven, undipped, atol=0.1)
    restarted = _ttl_at(table, dipped, 9.0, strict)
    assert restarted > forgiven + 1.0
    assert_allclose(restarted, _ttl_along(table, 0.5, dipped, 9.0), atol=1e-9)


@pytest.mark.parametrize("hold_s", [0.6, 1.0])
def test_an_arc_between_two_spirals_ends_the_long_rise(table, hold_s):
    """The curvature dips 10 % and is held (an arc) for longer than the tolerance: it never
    gains the 3 %, the long rise ends, and the prediction 3 s after the arc is the one with
    no tolerance, to the bit."""
    arc = _paused(_spiral(table, 500.0, 12.0), 6.0, hold_s, 0.10, hold=True)
    until = 9.0 + hold_s
    strict = MonitorParams(curvature_accel_long_tolerance_s=0.0)
    assert math.isfinite(_ttl_at(table, arc, until, strict))
    assert _ttl_at(table, arc, until, TOLERANT) == _ttl_at(table, arc, until, strict)


@pytest.mark.parametrize("until_s", [2.0, 3.0, 3.9])
def test_a_rise_shorter_than_the_long_rise_keeps_the_half_weight(table, until_s):
    """A steep spiral (liftoff 6 s into it, 300 m down): before 4 s of rise the time to
    liftoff is the half weight's, to the bit; after it the full weight's is shorter."""
    kappa = _spiral(table, 300.0, 6.0)
    default = _ttl_at(table, kappa, until_s)
    assert math.isfinite(default)
    assert default == _ttl_along(table, 0.5, kappa, until_s)
    later = _ttl_at(table, kappa, 4.1)
    assert later < _ttl_along(table, 0.5, kappa, 4.1) - 0.2


def test_ttl_of_a_clothoid_is_the_linear_extrapolation(table):
    """Curvature linear in time (kappa'' = 0): the acceleration term adds nothing."""
    v = 20.0
    k_lift = 1.0 / _radius_of_liftoff(table, v)

    def kappa(t: float) -> float:
        return k_lift * t / 10.0

    linear = _ttl_along(table, 0.0, kappa, 7.0)
    half = _ttl_along(table, 0.5, kappa, 7.0)
    assert_allclose(half, linear, atol=0.05)
    assert_allclose(linear, 3.0, atol=0.6)


def _braking_run_in_ttl(table, braking_horizon_s: float, at_s: tuple[float, ...]) -> list[float]:
    """Time to liftoff at ``at_s`` on a clothoid run-in braked at 3 m/s^2 from 22 to 16 m/s
    (t = 0-2 s), then held at 16 m/s; the curvature rises linearly from t = 0 to 16 m/s's
    liftoff curvature at t = 4 s, the truth's liftoff."""
    k16 = 1.0 / _radius_of_liftoff(table, 16.0)

    def v_of(t: float) -> float:
        return 22.0 - 3.0 * min(max(t, 0.0), 2.0)

    evs = _along(
        table,
        lambda t: k16 * max(t, 0.0) / 4.0,
        max(at_s) + 0.005,
        MonitorParams(braking_horizon_s=braking_horizon_s),
        v=v_of,
        start_s=-2.0,
    )
    return [ev.time_to_liftoff_s for t, ev in evs if any(abs(t - a) < 0.005 for a in at_s)]


def test_a_falling_speed_is_extrapolated_for_braking_horizon_s(table):
    """A driver brakes to a curve's speed, not to a stop: extrapolated over the whole horizon
    the braking of a run-in braked for 2 s hides its liftoff (no prediction at all 0.5 and
    1 s in, 3.5 and 3 s before it); held after braking_horizon_s (default 1 s) the
    prediction is finite and early, not late (measured 2.37 and 2.32 s: the braking here
    lasts 1.5 and 1 s more), and the shorter, the shorter the braking held (2 s: 2.87,
    3.34 s; 3 s: 3.51, 4.95 s)."""
    assert MonitorParams().braking_horizon_s == 1.0
    at = (0.5, 1.0)
    assert _braking_run_in_ttl(table, 0.0, at) == [math.inf, math.inf]
    by_horizon = [_braking_run_in_ttl(table, h, at) for h in (1.0, 2.0, 3.0)]
    for i, truth in enumerate((3.5, 3.0)):
        ttl = [row[i] for row in by_horizon]
        assert ttl[0] < ttl[1] < ttl[2] < math.inf
        assert truth - 1.5 < ttl[0] < truth


#: the filters of the monitor before stop 20 (issue 9), 0.25 / 0.6 s
_SLOW_FILTERS = MonitorParams(curvature_filter_tau_s=0.25, trend_filter_tau_s=0.6)
#: next to no filtering (the curvature as measured, the trends over 20 ms)
_RAW = MonitorParams(curvature_filter_tau_s=0.0, trend_filter_tau_s=0.02)


def _warning_lead(table, ramp_s: float, params: MonitorParams) -> float:
    """WARNING lead (s) on a clothoid run-in at 20 m/s: curvature rising linearly from t = 1
    s to the liftoff curvature at t = 1 + ramp_s (the liftoff)."""
    k_lift = 1.0 / _radius_of_liftoff(table, 20.0)
    t_lift = 1.0 + ramp_s

    def kappa(t: float) -> float:
        return k_lift * min(max(t - 1.0, 0.0), ramp_s) / ramp_s

    hit = _first_warning(table, kappa, t_lift, params)
    assert hit is not None
    return t_lift - hit[0]


@pytest.mark.parametrize("ramp_s", [3.0, 5.0])
def test_the_filters_cost_a_clothoid_little_warning_lead(table, ramp_s):
    """The filters' lag delays every warning of a curve's run-in: with the defaults the
    WARNING lead is within 0.15 s of the unfiltered curvature's (the filters of before stop
    20 lost 0.17-0.25 s here, 0.1-0.15 s more than the defaults; measured by this test)."""
    raw = _warning_lead(table, ramp_s, _RAW)
    ours = _warning_lead(table, ramp_s, MonitorParams())
    slow = _warning_lead(table, ramp_s, _SLOW_FILTERS)
    assert raw - 0.15 <= ours <= raw + 0.02
    assert slow < ours - 0.05


@pytest.mark.parametrize("radius_m", [60.0, 150.0, 400.0])
def test_gyro_noise_on_a_steady_arc_raises_no_warning(table, radius_m):
    """A steady arc at 0.72 of the liftoff speed (ADVISORY by the speed ratio) with the
    yaw-rate noise of the bundled drives' IMU (0.003 rad/s at 100 Hz, liftoff_sim.sensors)
    and 0.05 m/s on the speed: the trends' noise must not predict a liftoff within the
    WARNING time, over 40 s, for any of three seeds (filters of 0.05 / 0.2 s do, at 150 and
    400 m: the bound from the other side)."""
    v = 0.72 * math.sqrt(table.lookup(1.0 / radius_m).lateral_accel_mps2 * radius_m)
    for seed in range(3):
        rng = np.random.default_rng(seed)
        mon = LiftoffMonitor(table)
        levels = set()
        for i in range(1, 4001):
            t = 0.01 * i
            mon.on_speed(t, v + 0.05 * rng.standard_normal())
            ev = mon.on_imu(t, v / radius_m + 0.003 * rng.standard_normal(), 0.0)
            if t > 3.0:
                levels.add(ev.level)
        assert levels == {Level.ADVISORY}


def _first_warning(table, curvature, until_s, params=None):
    """(time, speed ratio, evaluation) of the first WARNING-or-higher along ``_along``, or
    None."""
    for t, ev in _along(table, curvature, until_s, params):
        if Level.WARNING <= ev.level <= Level.CRITICAL:
            return t, ev.speed_ratio, ev
    return None


def test_ttl_counts_earlier_once_the_curvature_keeps_rising(table):
    """A clothoid run-in (curvature rising from t = 1 s, liftoff at t = 6 s): once it has
    risen for ttl_rise_s the time to liftoff counts from a speed ratio of 0.45, so WARNING
    comes before the speed ratio reaches 0.6 -- with the lower gate off, not by then."""
    k_lift = 1.0 / _radius_of_liftoff(table, 20.0)

    def kappa(t: float) -> float:
        return k_lift * max(t - 1.0, 0.0) / 5.0

    until = 1.0 + 0.36 * 5.0  # the speed ratio is 0.6 at a lateral-acceleration ratio 0.36
    hit = _first_warning(table, kappa, until)
    assert hit is not None
    t, speed_ratio, ev = hit
    p = MonitorParams()
    assert t - 1.0 >= p.ttl_rise_s  # not before the rise has lasted
    assert p.ttl_rise_min_speed_ratio <= speed_ratio < p.ttl_min_speed_ratio
    assert "liftoff predicted" in ev.reason
    assert _first_warning(table, kappa, until, MonitorParams(ttl_rise_min_speed_ratio=0.6)) is None


@pytest.mark.parametrize("period_s", [2.0, 3.0, 4.0])
def test_a_lane_change_swing_does_not_lower_the_ttl_gate(table, period_s):
    """A sinusoidal lane change peaking at a speed ratio of 0.58: its curvature rises for a
    quarter period (0.5-1 s), shorter than ttl_rise_s, so its extrapolated liftoff stays
    below the 0.6 gate; the same swing with the gate at 0.45 throughout would warn."""
    amp = 0.34 / _radius_of_liftoff(table, 20.0)

    def kappa(t: float) -> float:
        if not 1.0 <= t <= 1.0 + period_s:
            return 0.0
        return amp * math.sin(2 * math.pi * (t - 1.0) / period_s)

    until = 1.5 + period_s
    assert _first_warning(table, kappa, until) is None
    low = MonitorParams(ttl_min_speed_ratio=0.45, ttl_rise_min_speed_ratio=0.45)
    assert _first_warning(table, kappa, until, low) is not None


def test_ttl_rise_gate_may_not_exceed_the_gate_it_lowers():
    with pytest.raises(ValueError, match=r"ttl_rise_min_speed_ratio = 0\.7 must not exceed"):
        MonitorParams(ttl_rise_min_speed_ratio=0.7).validate()


def test_roll_well_above_model_raises_level(table):
    radius, frac = 200.0, 0.5
    _, ok = steady(table, radius, frac)
    assert ok.level == Level.OK
    heavy = 3.0 * ok.expected_roll_rad
    _, ev = steady(table, radius, frac, roll=heavy, seconds=3.0)
    assert ev.level >= Level.ADVISORY
    assert "heavier or higher than configured" in ev.reason
    assert_allclose(ev.roll_excess_rad, 2.0 * ok.expected_roll_rad, rtol=1e-3)
    # The same in a right turn (outward roll is negative there).
    _, ev_r = steady(table, radius, frac, side=-1, roll=-heavy, seconds=3.0)
    assert ev_r.level >= Level.ADVISORY and "heavier" in ev_r.reason


def test_roll_excess_needs_to_persist(table):
    mon, ev = steady(table, 200.0, 0.5, seconds=2.0)
    t = ev.stamp_s
    for i in range(1, 30):  # 0.3 s of a roll spike: a transient, not a mis-configuration
        mon.on_speed(t + 0.01 * i, ev.speed_mps)
        e = mon.on_imu(t + 0.01 * i, ev.yaw_rate_rps, 1.8 * ev.expected_roll_rad)
    assert e.level == Level.OK and "heavier" not in e.reason


@pytest.fixture(scope="module")
def offset_table():
    """``thesis-loaded`` with the box's CG 0.15 m right of centre: it leans right at rest."""
    return build_table(replace(load_trailer("thesis-loaded"), cg_lat_m=-0.15))


def test_offset_load_lean_is_not_roll_toward_liftoff(offset_table):
    """A load offset's static lean (the model's roll at rest) is where the roll levels
    start: at rest, and on a straight with it, the roll ratio is 0 and the level OK; in a
    steady turn at the model's roll the roll ratio equals the lateral-acceleration ratio
    (the roll travel from the lean is linear in it), on both sides."""
    lean = offset_table.expected_roll_rad(0.0, 0.0)
    assert lean > math.radians(0.5)  # right side down (REP 103 roll > 0)
    mon = LiftoffMonitor(offset_table)
    t, ev = 0.0, None
    for _ in range(300):
        t += 0.01
        mon.on_speed(t, 25.0)
        ev = mon.on_imu(t + 0.002, 0.0, lean)
    assert ev is not None and ev.level == Level.OK, ev.reason
    assert_allclose(ev.roll_ratio, 0.0, atol=1e-9)
    assert_allclose(ev.expected_roll_rad, lean, rtol=1e-12)
    for side in (1, -1):  # toward the offset (left turn: outward is right) and away
        for frac in (0.4, 0.6):
            _, ev = steady(offset_table, 150.0, frac, side)
            assert_allclose(ev.roll_ratio, ev.lateral_accel_ratio, rtol=0.03, atol=0.01)


_OFFSET_TABLES: dict[float, object] = {}


@settings(max_examples=25, deadline=None)
@given(
    offset_cm=st.integers(-20, 20),
    radius=st.floats(60.0, 600.0),
    frac=st.floats(0.2, 0.8),
    side=st.sampled_from([1, -1]),
)
def test_roll_ratio_tracks_the_accel_ratio_for_any_offset(offset_cm, radius, frac, side):
    """Property: at the model's steady roll the roll ratio equals the lateral-acceleration
    ratio (the steady roll beyond the lean is near-linear in it), whatever the offset and
    side; and it is 0 at the lean itself."""
    if offset_cm not in _OFFSET_TABLES:
        tr = replace(load_trailer("thesis-loaded"), cg_lat_m=offset_cm / 100.0)
        _OFFSET_TABLES[offset_cm] = build_table(tr)
    tab = _OFFSET_TABLES[offset_cm]
    _, ev = steady(tab, radius, frac, side, seconds=3.0)
    assert ev.valid
    assert_allclose(ev.roll_ratio, ev.lateral_accel_ratio, rtol=0.05, atol=0.01)
    _, at_rest = steady(tab, radius, frac, side, seconds=3.0, roll=tab.expected_roll_rad(0, 0))
    assert_allclose(at_rest.roll_ratio, 0.0, atol=1e-9)


def test_roll_levels_wait_for_a_curve(table):
    """On a straight (no outward side, no lateral acceleration) a roll as large as the
    liftoff roll is the road's or a lean: no roll level; the same roll in a curve at low
    speed is one."""
    roll_lift = abs(table.lookup(1.0 / 150.0).roll_rad)
    mon = LiftoffMonitor(table)
    t, ev = 0.0, None
    for _ in range(300):
        t += 0.01
        mon.on_speed(t, 20.0)
        ev = mon.on_imu(t + 0.002, 0.0, 0.9 * roll_lift)
    assert ev is not None and ev.level == Level.OK, ev.reason
    assert ev.roll_ratio > 0.85  # published as measured
    _, ev = steady(table, 150.0, 0.5, roll=0.9 * roll_lift)
    assert ev.level == Level.CRITICAL and "liftoff roll" in ev.reason, ev.reason


def test_parameter_validation_names_field():
    with pytest.raises(ValueError, match=r"stale_timeout_s = -1.*allowed range"):
        MonitorParams(stale_timeout_s=-1).validate()
    with pytest.raises(ValueError, match="advisory_speed_ratio < warning_speed_ratio"):
        MonitorParams(warning_speed_ratio=0.6).validate()
    with pytest.raises(ValueError, match="advisory_ttl_s > warning_ttl_s"):
        MonitorParams(warning_ttl_s=9.0).validate()


def test_trailer_swap_at_run_time(table):
    mon, ev = steady(table, 100.0, 0.5, seconds=1.0)
    light = build_table(load_trailer("thesis-unloaded"))
    mon.set_table(light)
    e = mon.on_speed(ev.stamp_s + 0.01, ev.speed_mps)
    assert_allclose(e.liftoff_speed_mps, light.lookup(1 / 100.0).speed_mps, rtol=1e-4)


# -- properties (issue 5) -----------------------------------------------------------------
_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-80, 80),
    st.sampled_from([0.0, 1e-12, -1e-12, 1e-300, 5e-4, -5e-4]),
)
_sample = st.tuples(
    st.sampled_from(["speed", "yaw_rate", "roll", "imu", "check"]),
    st.one_of(
        st.floats(0.0, 0.05), st.floats(-2.0, 0.0), st.floats(0.5, 30.0), st.just(0.0)
    ),  # stamp step: normal, backwards, long gaps, duplicates
    _values,
    _values,
)


@given(st.lists(_sample, min_size=1, max_size=120))
def test_arbitrary_input_sequences_never_lie(seq):
    mon = LiftoffMonitor(build_table_cached())
    t = 100.0
    last_good = {"speed": -math.inf, "yaw_rate": -math.inf, "roll": -math.inf}
    bad: dict[str, bool] = {"speed": True, "yaw_rate": True, "roll": True}
    for kind, step, x, y in seq:
        t += step
        if kind == "speed":
            ev = mon.on_speed(t, x)
        elif kind == "yaw_rate":
            ev = mon.on_yaw_rate(t, x)
        elif kind == "roll":
            ev = mon.on_roll(t, x)
        elif kind == "imu":
            ev = mon.on_imu(t, x, y)
        else:
            ev = mon.check(t)
        status = mon.input_status()
        for name in bad:
            bad[name] = bool(status[name].fault) or status[name].received == 0
            last_good[name] = status[name].last_stamp_s
        now = ev.stamp_s
        stale = any(now - last_good[n] > mon.params.stale_timeout_s for n in bad)
        if ev.valid:
            margins = (
                ev.speed_ratio,
                ev.roll_ratio,
                ev.speed_margin_mps,
                ev.lateral_accel_ratio,
                ev.expected_roll_rad,
                ev.roll_excess_rad,
                ev.time_to_liftoff_s,
                ev.liftoff_speed_mps,
                ev.speed_mps,
                ev.curvature_per_m,
            )
            assert not any(math.isnan(m) for m in margins)
            assert ev.level != Level.UNAVAILABLE
        if any(bad.values()) or stale:
            assert ev.level == Level.UNAVAILABLE and not ev.valid, ev
        if ev.level == Level.OK:
            assert ev.valid


_TABLE = {}


def build_table_cached():
    if "t" not in _TABLE:
        _TABLE["t"] = build_table(load_trailer("thesis-loaded"))
    return _TABLE["t"]


@given(
    frac=st.floats(0.0, 1.2),
    radius=st.floats(12.0, 800.0),  # keeps 1.3 x liftoff speed below the 70 m/s limit
    side=st.sampled_from([1, -1]),
)
def test_steady_levels_are_monotone_in_speed(frac, radius, side):
    table = build_table_cached()
    _, low = steady(table, radius, frac, side, seconds=2.0)
    _, high = steady(table, radius, min(frac + 0.1, 1.3), side, seconds=2.0)
    assert low.valid and high.valid
    assert high.level >= low.level


def test_params_replace_validates(table):
    mon = LiftoffMonitor(table)
    with pytest.raises(ValueError):
        mon.with_params(hold_time_s=-3.0)
    p = mon.with_params(hold_time_s=0.0)
    mon.set_params(p)
    assert mon.params == replace(MonitorParams(), hold_time_s=0.0)


def test_clock_reset_reports_the_drop_to_unavailable(table):
    params = MonitorParams(recovery_samples=1)
    mon, ev = steady(table, 100.0, 0.5, seconds=8.0, params=params)
    assert ev.level == Level.OK
    e = mon.on_speed(0.01, ev.speed_mps)  # stamps restart from zero: a clock reset
    assert mon.stats.clock_resets == 1
    assert e.level == Level.UNAVAILABLE and e.level_changed


def test_recovery_samples_must_be_an_integer():
    for bad in (2.5, True):
        with pytest.raises(ValueError, match="recovery_samples"):
            MonitorParams(recovery_samples=bad).validate()  # type: ignore[arg-type]


def test_rest_lean_is_the_models_on_every_kind_of_table():
    """The lean the roll levels start from is the model's rest roll on the level road,
    whichever table the monitor has: flat, banked (its bank-0 table), or one banked road."""
    from liftoff_model.solve import static_roll_rad
    from liftoff_warning.monitor import _rest_rolls

    tr = replace(load_trailer("thesis-loaded"), cg_lat_m=-0.15)
    exact = static_roll_rad(tr)
    for tab in (
        build_table(tr),
        build_table(tr, banks_rad=(-0.02, 0.0, 0.04)),
        build_table(tr, road_bank_rad=0.04),
    ):
        lean, far = _rest_rolls(tab)
        # the tables interpolate the model's steady roll at a = 0 (within 0.1 % of the
        # direct solve, 0.003 deg here)
        assert_allclose(lean, exact, rtol=2e-3)
        assert far[1] > lean > far[-1]  # each side's liftoff roll lies beyond the lean

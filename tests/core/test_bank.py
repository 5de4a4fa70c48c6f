"""Road bank in the monitor (issue 10): bank_source zero | parameter | topic | estimate.

Synthetic banked drives come from :func:`liftoff_sim.banked.quasi_static_drive`: the box in the
extended model's steady state on the road's bank, so the IMU roll is road roll + box roll and
the lateral specific force is ``a_c cos(phi) + g sin(phi)`` of that roll.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest

from liftoff_model import build_table, load_trailer
from liftoff_model.banked import BankedTable
from liftoff_sim import simulate
from liftoff_sim.banked import BankedDrive, quasi_static_drive, ramp_profile
from liftoff_warning import samples
from liftoff_warning.monitor import (
    BANK_SOURCES,
    Evaluation,
    Level,
    LiftoffMonitor,
    MonitorParams,
)
from liftoff_warning.reasons import InputFault, Reason
from liftoff_warning.service import SERVICE_BANKS_RAD, banks_for, load_liftoff_table

TRAILER = "thesis-loaded"
SIX = math.atan(0.06)  # +6 % superelevation (rad)
RADIUS = 100.0


@pytest.fixture(scope="module")
def trailer():
    return load_trailer(TRAILER)


@pytest.fixture(scope="module")
def flat(trailer):
    return build_table(trailer)


@pytest.fixture(scope="module")
def banked(trailer) -> BankedTable:
    return build_table(trailer, banks_rad=SERVICE_BANKS_RAD)


@functools.cache
def _ramp(speed: float, side: int, bank: float, entry_s: float) -> BankedDrive:
    return ramp(load_trailer(TRAILER), speed, side, bank, entry_s, cached=False)


def ramp(
    trailer,
    speed: float,
    side: int = 1,
    bank: float = SIX,
    entry_s: float = 7.0,
    cached: bool = True,
) -> BankedDrive:
    """Straight and flat for ``entry_s`` (the estimate learns its tilt offset), a 6 s
    clothoid with its superelevation run-off, then a banked 100 m arc."""
    if cached and trailer.name == TRAILER:
        return _ramp(speed, side, bank, entry_s)
    kf, bf = ramp_profile(
        entry_s=entry_s, transition_s=6.0, radius_m=RADIUS, bank_rad=bank, side=side
    )
    return quasi_static_drive(
        trailer,
        duration_s=entry_s + 14.0,
        speed_mps=lambda t: speed + 0.0 * t,
        curvature_per_m=kf,
        superelevation_rad=bf,
        rate_hz=100.0,
    )


def run(
    table, drive: BankedDrive, params: MonitorParams, bank_topic: bool = False
) -> list[Evaluation]:
    """Feed the drive (speed, IMU with the lateral specific force, optionally the road bank
    topic with the true road roll) and collect every evaluation."""
    mon = LiftoffMonitor(table, params)
    out = []
    for i in range(drive.time_s.size):
        t = float(drive.stamp_ns[i]) * 1e-9
        out.append(mon.on_speed(t, float(drive.speed_mps[i])))
        out.append(
            mon.on_imu(
                t + 1e-4,
                float(drive.yaw_rate_rps[i]),
                float(drive.imu_roll_rad[i]),
                0,
                0,
                float(drive.lateral_specific_force_mps2[i]),
                0,
            )
        )
        if bank_topic:
            out.append(mon.on_road_bank(t + 2e-4, float(drive.road_roll_rad[i])))
    return out


def top(evs: list[Evaluation]) -> Level:
    return max((e.level for e in evs if e.valid), default=Level.UNAVAILABLE)


# -- parameters -------------------------------------------------------------------------------
def test_defaults_are_the_released_monitor(flat) -> None:
    p = MonitorParams()
    assert p.bank_source == "zero" and p.road_bank_rad == 0.0
    mon = LiftoffMonitor(flat)
    ev = None
    for i in range(300):
        t = 1.0 + i * 0.01
        mon.on_speed(t, 15.0)
        ev = mon.on_imu(t + 1e-3, 15.0 / RADIUS, 0.05, 0, 0, 2.5, 0)
    assert ev is not None and ev.valid
    assert ev.road_bank_rad == 0.0
    assert not ev.reason_code & (Reason.BANK_UNKNOWN | Reason.BANK_OUTSIDE_TABLE)
    assert ev.roll_rad == pytest.approx(0.05, abs=1e-12)  # no correction at all


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"bank_source": "banked"}, ["bank_source", "zero, parameter, topic, estimate"]),
        ({"bank_source": 1}, ["bank_source", "allowed values"]),
        ({"road_bank_rad": 0.6}, ["road_bank_rad", "allowed range"]),
        ({"road_bank_rad": math.nan}, ["road_bank_rad"]),
        ({"bank_filter_tau_s": -1.0}, ["bank_filter_tau_s"]),
        ({"bank_timeout_s": 0.0}, ["bank_timeout_s"]),
        ({"bank_bias_tau_s": 1e4}, ["bank_bias_tau_s"]),
    ],
)
def test_bad_bank_parameters_name_the_field_and_range(change, words) -> None:
    with pytest.raises(ValueError) as exc:
        replace(MonitorParams(), **change).validate()
    for w in words:
        assert w in str(exc.value)


def test_service_loads_a_banked_table_only_with_a_bank_source() -> None:
    assert banks_for("zero") is None
    for src in BANK_SOURCES[1:]:
        assert banks_for(src) == SERVICE_BANKS_RAD
    assert 0.0 in SERVICE_BANKS_RAD  # the flat road is a node: exact there
    lt = load_liftoff_table(TRAILER, (), SERVICE_BANKS_RAD)
    assert isinstance(lt.table, BankedTable)
    assert lt.table.bank_rad.tolist() == pytest.approx(list(SERVICE_BANKS_RAD))


# -- sign conventions and the roll correction -------------------------------------------------
@pytest.mark.parametrize("side", [1, -1])
def test_parameter_source_corrects_the_roll_and_uses_the_banked_limits(
    trailer, banked, side
) -> None:
    """On the banked arc: roll_rad = box roll relative to the road; the limits are the
    table's at the superelevation (REP 103 road roll -> + toward the centre)."""
    d = ramp(trailer, 15.0, side=side, entry_s=0.01)
    road_roll = float(d.road_roll_rad[-1])
    assert road_roll == pytest.approx(-side * SIX, abs=1e-4)  # left turn: left side down
    evs = run(banked, d, MonitorParams(bank_source="parameter", road_bank_rad=road_roll))
    ev = evs[-1]
    assert ev.valid and ev.road_bank_rad == road_roll
    assert ev.roll_rad == pytest.approx(d.box_roll_road_rad[-1], abs=2e-4)
    lim = banked.limits(side / RADIUS, -side * road_roll)
    assert ev.liftoff_speed_mps == pytest.approx(lim.speed_mps, rel=1e-3)
    # the expected (model) roll relative to the road is the truth's: no roll excess
    assert abs(ev.roll_excess_rad) < 1e-3
    # on the superelevated arc the liftoff speed is higher than on the flat road
    assert ev.liftoff_speed_mps > 1.07 * banked.limits(side / RADIUS, 0.0).speed_mps


def test_flat_table_with_a_bank_corrects_the_roll_and_says_so(trailer, flat) -> None:
    d = ramp(trailer, 15.0, entry_s=0.01)
    road_roll = float(d.road_roll_rad[-1])
    ev = run(flat, d, MonitorParams(bank_source="parameter", road_bank_rad=road_roll))[-1]
    assert ev.valid and ev.reason_code & Reason.BANK_OUTSIDE_TABLE
    assert "beyond the table" in ev.reason
    assert ev.roll_rad == pytest.approx(d.box_roll_road_rad[-1], abs=2e-4)
    assert ev.liftoff_speed_mps == pytest.approx(flat.limits(1 / RADIUS).speed_mps, rel=1e-6)


def test_bank_beyond_the_table_uses_the_nearest_bank(trailer, banked) -> None:
    d = ramp(trailer, 15.0, bank=math.atan(0.14), entry_s=0.01)
    road_roll = float(d.road_roll_rad[-1])
    ev = run(banked, d, MonitorParams(bank_source="parameter", road_bank_rad=road_roll))[-1]
    assert ev.valid and ev.reason_code & Reason.BANK_OUTSIDE_TABLE
    top_bank = max(SERVICE_BANKS_RAD)
    assert ev.liftoff_speed_mps == pytest.approx(
        banked.limits(1 / RADIUS, top_bank).speed_mps, rel=1e-3
    )


# -- the +6 % ramp: no false warning with the bank known ---------------------------------------
@pytest.mark.parametrize("side", [1, -1])
def test_six_percent_ramp_zero_warns_bank_sources_do_not(trailer, banked, side) -> None:
    """At 14.5 m/s on a 100 m arc: 0.754 of the flat-road liftoff speed (ADVISORY with
    zero) but 0.694 of the +6 % one (OK); the box roll relative to the road reappears."""
    d = ramp(trailer, 14.5, side=side)
    zero = run(banked, d, MonitorParams())
    assert top(zero) == Level.ADVISORY
    assert zero[-1].speed_ratio == pytest.approx(0.754, abs=0.005)
    # zero compares the IMU roll (bank + box roll) with the flat road's limits: on the
    # superelevated arc it reads less than the box roll (the bank tilts it inward)
    assert side * zero[-1].roll_rad < side * d.box_roll_road_rad[-1] - 0.05
    topic = run(banked, d, MonitorParams(bank_source="topic"), bank_topic=True)
    estimate = run(banked, d, MonitorParams(bank_source="estimate"))
    deadband = MonitorParams().bank_roll_deadband_rad
    for evs, less in ((topic, 0.0), (estimate, deadband)):
        assert top(evs) == Level.OK, [e.reason for e in evs if e.level != Level.OK][:3]
        last = evs[-1]
        assert last.speed_ratio == pytest.approx(0.694, abs=0.005)
        # box roll relative to the road (the estimate's correction less its deadband)
        assert last.roll_rad == pytest.approx(d.box_roll_road_rad[-1] - side * less, abs=1e-3)
        assert last.road_bank_rad == pytest.approx(d.road_roll_rad[-1], abs=1e-3)
        assert not last.reason_code & Reason.BANK_UNKNOWN


def test_six_percent_ramp_at_16_mps_one_level_lower(trailer, banked) -> None:
    d = ramp(trailer, 16.0)
    assert top(run(banked, d, MonitorParams())) == Level.WARNING
    assert top(run(banked, d, MonitorParams(bank_source="estimate"))) == Level.ADVISORY


def test_estimate_tracks_the_bank_through_the_run_off(trailer, banked) -> None:
    d = ramp(trailer, 14.5)
    evs = run(banked, d, MonitorParams(bank_source="estimate"))[1::2]  # the IMU samples
    got = np.array([e.road_bank_rad for e in evs])
    truth = np.asarray(d.road_roll_rad)
    late = d.time_s > 8.0  # after the straight that learns the tilt offset
    # lag of the 1 s filter on a 0.57 deg/s run-off: ~0.6 deg; settled within 0.05 deg
    assert np.max(np.abs(got[late] - truth[late])) < math.radians(0.8)
    assert abs(got[-1] - truth[-1]) < math.radians(0.05)


# -- the flat road: estimate == zero within tolerance -----------------------------------------
@pytest.mark.parametrize(
    ("scenario", "preset"),
    [("ramp-too-fast", "thesis-loaded"), ("roundabout", "thesis-unloaded")],
)
def test_flat_road_estimate_equals_zero(scenario, preset) -> None:
    """The dynamic synthesiser (flat road, roll transients, default sensor noise and
    biases): the estimated road roll stays small and the warning is the same or earlier."""
    tr = load_trailer(preset)
    drive = simulate(scenario, tr)
    flat, bt = build_table(tr), build_table(tr, banks_rad=SERVICE_BANKS_RAD)
    mz, me = LiftoffMonitor(flat), LiftoffMonitor(bt, MonitorParams(bank_source="estimate"))
    imu, sp = drive.imu, drive.speed
    events = sorted(
        [(int(s), 0, i) for i, s in enumerate(sp.stamp_ns)]
        + [(int(s), 1, i) for i, s in enumerate(imu.stamp_ns)]
    )
    pairs = []
    for st, kind, i in events:
        if kind == 0:
            cols = (float(sp.linear_x_mps[i]),)
            role = samples.SPEED
        else:
            q, w = imu.orientation_xyzw[i], imu.angular_velocity_rps[i]
            f = imu.linear_acceleration_mps2[i]
            cols = (*map(float, q), 0.0, *map(float, w), 0.0, *map(float, f), 0.0)
            role = samples.IMU
        pairs.append((samples.feed(mz, role, st, cols), samples.feed(me, role, st, cols)))
    t_lift = drive.start_time_ns * 1e-9 + (drive.liftoff_time_s or math.inf)
    banks = np.array([e.road_bank_rad for _, e in pairs if e.stamp_s < t_lift])
    # up to the liftoff (roll transients of a too-fast ramp entry, sensor biases): < 1 deg
    assert np.max(np.abs(banks)) < math.radians(1.0), math.degrees(np.max(np.abs(banks)))
    ok = [(z, e) for z, e in pairs if z.valid and e.valid and z.turn_direction]
    dsr = max(abs(z.speed_ratio - e.speed_ratio) for z, e in ok)
    assert dsr < 0.04  # a bank of 1 deg moves the liftoff speed by ~1.5 %

    def first(evs: list[Evaluation], lvl: Level) -> float:
        return next((e.stamp_s for e in evs if e.valid and e.level >= lvl), math.inf)

    zs, es = [z for z, _ in pairs], [e for _, e in pairs]
    same = np.mean([z.level == e.level for z, e in pairs])
    assert same > 0.95
    # Never later, but for a time to liftoff hovering at a threshold: on the ramp its 0.3 s
    # curvature trend swings it by +-0.5 s around WARNING's 3.5 s for a second, and the
    # estimate's -0.3 deg (flat road, sensor biases) adds 0.07 s to it, which moves the first
    # crossing 0.62 s (0 with 0.6 s trends; ADVISORY, CRITICAL: <= 0).
    for lvl in (Level.ADVISORY, Level.WARNING, Level.CRITICAL):
        assert first(es, lvl) <= first(zs, lvl) + 0.7, lvl


# -- the topic: stale, NaN, refused -> 0 and flagged, never a crash ---------------------------
def _steady_topic_monitor(banked) -> tuple[LiftoffMonitor, float]:
    mon = LiftoffMonitor(banked, MonitorParams(bank_source="topic", bank_timeout_s=0.5))
    return mon, 10.0


def _step(mon: LiftoffMonitor, t: float) -> Evaluation:
    mon.on_speed(t, 14.0)
    return mon.on_imu(t + 1e-4, 14.0 / RADIUS, 0.02, 0, 0, 2.2, 0)


def test_topic_fallbacks(banked) -> None:
    mon, t = _steady_topic_monitor(banked)
    ev = None
    for _ in range(200):  # no road bank message yet
        t += 0.01
        ev = _step(mon, t)
    assert ev is not None and ev.valid and ev.road_bank_rad == 0.0
    assert ev.reason_code & Reason.BANK_UNKNOWN and "no message yet" in ev.reason
    # good samples: used
    for _ in range(20):
        t += 0.01
        mon.on_road_bank(t, -SIX)
        ev = _step(mon, t)
    assert ev.road_bank_rad == -SIX and not ev.reason_code & Reason.BANK_UNKNOWN
    # silence beyond the timeout: back to 0, flagged "stale"
    for _ in range(60):
        t += 0.01
        ev = _step(mon, t)
    assert ev.road_bank_rad == 0.0 and ev.reason_code & Reason.BANK_UNKNOWN
    assert "stale" in ev.reason and ev.valid
    # NaN, inf, implausible, zero stamp, backwards, a "not provided" fault: 0 and flagged
    faults0 = mon.bank_faults
    for bad in (
        (t + 0.001, math.nan, 0),
        (t + 0.002, math.inf, 0),
        (t + 0.003, 1.0, 0),
        (0.0, 0.01, int(InputFault.ZERO_STAMP)),
        (t - 5.0, 0.01, 0),
        (t + 0.004, 0.01, int(InputFault.NOT_PROVIDED)),
        (t + 0.005, "x", 0),
    ):
        e = mon.on_road_bank(*bad)  # type: ignore[arg-type]
        assert e.level != Level.UNAVAILABLE or not e.valid
        ev = _step(mon, t + 0.006)
        t += 0.01
        assert ev.valid and ev.road_bank_rad == 0.0 and ev.reason_code & Reason.BANK_UNKNOWN
    assert mon.bank_faults == faults0 + 7
    # and it recovers with the next good sample
    t += 0.01
    mon.on_road_bank(t, -SIX)
    ev = _step(mon, t)
    assert ev.road_bank_rad == -SIX and not ev.reason_code & Reason.BANK_UNKNOWN


def test_estimate_without_lateral_acceleration_falls_back(banked) -> None:
    mon = LiftoffMonitor(banked, MonitorParams(bank_source="estimate"))
    ev = None
    for i in range(300):
        t = 5.0 + i * 0.01
        mon.on_speed(t, 14.0)
        ev = mon.on_imu(t + 1e-4, 14.0 / RADIUS, 0.02)  # no linear_acceleration
    assert ev is not None and ev.valid and ev.road_bank_rad == 0.0
    assert ev.reason_code & Reason.BANK_UNKNOWN and "lateral acceleration" in ev.reason


def test_feed_road_bank_role_reads_the_quaternion_roll(banked) -> None:
    mon = LiftoffMonitor(banked, MonitorParams(bank_source="topic"))
    phi = -0.05
    q = (math.sin(phi / 2), 0.0, 0.0, math.cos(phi / 2))
    samples.feed(mon, samples.ROAD_BANK, 10 * 10**9, q)
    assert mon._bank_topic == pytest.approx(phi, abs=1e-12)
    faults = mon.bank_faults
    samples.feed(mon, samples.ROAD_BANK, 0, q)  # zero stamp: refused
    assert mon.bank_faults == faults + 1
    samples.feed(mon, samples.ROAD_BANK, 11 * 10**9, (0.0, 0.0, 0.0, 0.0))  # no orientation
    assert mon.bank_faults == faults + 2
    assert samples.ROLE_TYPES[samples.ROAD_BANK] == "geometry_msgs/msg/QuaternionStamped"

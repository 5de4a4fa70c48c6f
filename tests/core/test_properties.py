"""Properties the existing ones leave out: stamps and values no sensor should send, any
monitor parameters, trailer overrides in combination.

tests/test_monitor.py::test_arbitrary_input_sequences_never_lie and
tests/test_config.py::test_arbitrary_values_accepted_and_solvable_or_rejected_with_field
cover NaN/inf/huge values, small backward steps, duplicates and gaps, and single overrides.
Here, in addition:

* stamps at the real epoch (1.7e9 s, where float64 resolves 0.24 us), backward jumps beyond
  ``max_clock_jump_s`` (clock resets), forward jumps up to 1e9 s, NaN/inf stamps;
* an independent oracle of "an input is invalid or stale" (not the monitor's own status):
  never a valid evaluation, never LEVEL_OK then; ``valid`` exactly when the level is not
  UNAVAILABLE; every margin of a valid evaluation finite, except the infinities the message
  definition documents (straight road, not approaching liftoff);
* a seeded random fuzz of the same kind that must also reach every level (not vacuous);
* arbitrary :class:`MonitorParams`: accepted and the monitor then warns on a steady turn,
  or rejected by ``ValueError`` naming a field;
* several trailer overrides at once, NaN/inf/huge texts: accepted and a table builds and
  answers, or rejected by ``ConfigError`` naming a field.
"""

from __future__ import annotations

import math
import random
import re
from dataclasses import dataclass, field, fields, replace
from typing import Any

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from liftoff_model import ConfigError, build_table, load_trailer
from liftoff_model.config import TRAILER_FIELDS
from liftoff_model.table import LiftoffTable
from liftoff_warning.monitor import (
    PARAM_CHOICES,
    PARAM_RANGES,
    Evaluation,
    Level,
    LiftoffMonitor,
    MonitorParams,
)

EPOCH = 1.7e9
_TABLES: dict[str, LiftoffTable] = {}


def table(preset: str = "thesis-loaded") -> LiftoffTable:
    if preset not in _TABLES:
        _TABLES[preset] = build_table(load_trailer(preset))
    return _TABLES[preset]


# -- an independent oracle of input health ---------------------------------------------------
@dataclass
class _In:
    seen: bool = False
    last: float = -math.inf  # newest stamp that passed the stamp check
    fault: bool = False  # rejected, and fewer than recovery_samples good ones since
    good_run: int = 0
    back_run: int = 0


@dataclass
class Oracle:
    """What the monitor must consider invalid or stale, from its documented rules.

    An input is invalid from a rejected sample (non-finite stamp, stamp not after the
    previous one, non-finite or implausible value) until ``recovery_samples`` good ones
    followed; stale when its newest stamp is older than ``stale_timeout_s``; a backward
    jump beyond ``max_clock_jump_s``, ``recovery_samples`` times in a row, is a clock reset.
    """

    p: MonitorParams
    ins: dict[str, _In] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.ins = {n: _In() for n in LiftoffMonitor.INPUTS}

    def limits(self, name: str) -> tuple[float, float]:
        p = self.p
        if name == "speed":
            return p.min_speed_mps, p.max_speed_mps
        if name == "yaw_rate":
            return -p.max_yaw_rate_rps, p.max_yaw_rate_rps
        return -p.max_roll_rad, p.max_roll_rad

    def sample(self, name: str, t: float, x: float) -> None:
        i = self.ins[name]
        i.seen = True
        if not math.isfinite(t):
            i.fault, i.good_run = True, 0
            return
        if t <= i.last:
            i.back_run += 1
            if i.last - t > self.p.max_clock_jump_s and i.back_run >= self.p.recovery_samples:
                self.reset()  # a clock reset: everything starts anew with this sample
                self.sample(name, t, x)
                return
            i.fault, i.good_run = True, 0
            return
        i.back_run = 0
        i.last = t
        lo, hi = self.limits(name)
        if not (math.isfinite(x) and lo <= x <= hi):
            i.fault, i.good_run = True, 0
            return
        if i.fault:
            i.good_run += 1
            i.fault = i.good_run < self.p.recovery_samples

    def unhealthy(self, at: float) -> list[str]:
        """Inputs missing, invalid or stale at ``at``."""
        out = []
        for n, i in self.ins.items():
            if not i.seen or i.fault:
                out.append(f"{n} missing or invalid")
            elif at - i.last > self.p.stale_timeout_s:
                out.append(f"{n} stale")
        return out


def check_evaluation(ev: Evaluation, unhealthy: list[str]) -> None:
    """The invariants every evaluation keeps (infinities only where LiftoffMargin.msg
    documents them: straight road, not approaching liftoff)."""
    assert ev.valid == (ev.level != Level.UNAVAILABLE), ev
    if unhealthy:
        assert not ev.valid and ev.level == Level.UNAVAILABLE, (unhealthy, ev)
    if not ev.valid:
        return
    straight = ev.turn_direction == 0
    must_be_finite = (
        ev.speed_mps,
        ev.yaw_rate_rps,
        ev.curvature_per_m,
        ev.speed_ratio,
        ev.lateral_accel_mps2,
        ev.liftoff_lateral_accel_mps2,
        ev.lateral_accel_ratio,
        ev.roll_rad,
        ev.liftoff_roll_rad,
        ev.roll_ratio,
        ev.expected_roll_rad,
        ev.roll_excess_rad,
    )
    assert all(math.isfinite(x) for x in must_be_finite), ev
    for x in (ev.liftoff_speed_mps, ev.speed_margin_mps, ev.path_radius_m):
        assert math.isfinite(x) or (straight and math.isinf(x)), ev  # inf only when straight
    assert ev.time_to_liftoff_s >= 0.0 and not math.isnan(ev.time_to_liftoff_s), ev
    assert math.isfinite(ev.time_to_liftoff_s) or ev.time_to_liftoff_s == math.inf, ev
    assert ev.speed_mps >= 0.0 and ev.speed_ratio >= 0.0 and ev.lateral_accel_ratio >= 0.0, ev
    assert ev.level in (Level.OK, Level.ADVISORY, Level.WARNING, Level.CRITICAL)


def run_sequence(
    mon: LiftoffMonitor, seq: list[tuple[str, float, float, float]], t0: float
) -> list[Evaluation]:
    """Feed ``(kind, stamp step or absolute, x, y)`` samples; check every evaluation."""
    orc = Oracle(mon.params)
    t = t0
    out = []
    for kind, step, x, y in seq:
        if math.isfinite(step):
            t = t + step if math.isfinite(t) else t0 + step
            stamp = t
        else:
            stamp = step  # a NaN/inf stamp (the running time is kept)
        if kind == "speed":
            ev = mon.on_speed(stamp, x)
            orc.sample("speed", stamp, x)
        elif kind == "yaw_rate":
            ev = mon.on_yaw_rate(stamp, x)
            orc.sample("yaw_rate", stamp, x)
        elif kind == "roll":
            ev = mon.on_roll(stamp, x)
            orc.sample("roll", stamp, x)
        elif kind == "imu":
            ev = mon.on_imu(stamp, x, y)
            orc.sample("yaw_rate", stamp, x)
            orc.sample("roll", stamp, y)
        else:
            ev = mon.check(stamp)
        check_evaluation(ev, orc.unhealthy(ev.stamp_s))
        out.append(ev)
    return out


# -- strategies -------------------------------------------------------------------------------
_bad_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 1e-300]),
    # finite but implausible (just beyond the default limits: 70 m/s, -0.5 m/s, 2 rad/s,
    # 45 deg), and a speed sign error
    st.sampled_from([70.001, 150.0, -0.51, -25.0, 2.001, -3.0, 0.786, -1.2]),
)
_speed = st.one_of(st.floats(-1.0, 45.0), st.sampled_from([0.0, 1e-9, 2.0, 25.0]))
_yaw = st.one_of(
    st.floats(-0.6, 0.6), st.sampled_from([0.0, 1e-12, -1e-12, 1e-300, 5e-4, -5e-4, 2.0])
)
_roll = st.floats(-0.3, 0.3)
_steps = st.one_of(
    st.floats(0.0, 0.02),  # nominal 50-100 Hz
    st.just(0.0),  # duplicated stamp
    st.floats(-0.5, 0.0),  # small backward step
    st.floats(-1e4, -5.01),  # backward beyond max_clock_jump_s: clock reset after 3
    st.floats(0.3, 30.0),  # gap (stale)
    st.floats(1e3, 1e9),  # forward jump (clock jumped ahead)
    st.sampled_from([math.nan, math.inf, -math.inf]),  # a non-finite stamp
)


@st.composite
def samples(draw: Any) -> tuple[str, float, float, float]:
    kind = draw(st.sampled_from(["speed", "imu", "imu", "yaw_rate", "roll", "check"]))
    step = draw(st.one_of(st.floats(0.0, 0.02), st.floats(0.0, 0.02), _steps))
    bad = draw(st.integers(0, 9)) == 0
    if kind == "speed":
        x = draw(_bad_values if bad else _speed)
    elif kind == "roll":
        x = draw(_bad_values if bad else _roll)
    else:
        x = draw(_bad_values if bad else _yaw)
    y = draw(_bad_values if draw(st.integers(0, 9)) == 0 else _roll)
    return kind, step, x, y


def warm_start(
    v: float, w: float, roll: float, n: int = 30
) -> list[tuple[str, float, float, float]]:
    """A short plausible drive first, so that the faults hit a valid, warning monitor."""
    return [s for _ in range(n) for s in (("speed", 0.01, v, 0.0), ("imu", 0.0, w, roll))]


@given(
    seq=st.lists(samples(), min_size=1, max_size=150),
    t0=st.sampled_from([0.0, 100.0, EPOCH]),
    turn=st.sampled_from([(20.0, 0.2, 0.05), (25.0, -0.45, -0.08), (30.0, 0.0, 0.0)]),
    recovery=st.integers(1, 5),
)
def test_faulty_stamps_and_values_never_lie(
    seq: list[tuple[str, float, float, float]],
    t0: float,
    turn: tuple[float, float, float],
    recovery: int,
) -> None:
    mon = LiftoffMonitor(table(), MonitorParams(recovery_samples=recovery))
    run_sequence(mon, warm_start(*turn) + seq, t0)


def _random_value(rng: random.Random, kind: str) -> float:
    if rng.random() < 0.06:
        return rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 1e-300, -0.0])
    if rng.random() < 0.05:  # finite, just beyond a plausibility limit
        return rng.choice([70.001, 150.0, -0.51, -25.0, 2.001, -3.0, 0.786, -1.2])
    if kind == "speed":
        return rng.uniform(-1.0, 45.0)
    if kind == "roll":
        return rng.gauss(0.0, 0.08)
    return rng.choice([rng.uniform(-0.6, 0.6), 0.0, 1e-12, 5e-4])


def _random_step(rng: random.Random) -> float:
    r = rng.random()
    if r < 0.9:
        return rng.uniform(0.0, 0.02)
    big_back, gap, jump = -rng.uniform(5.01, 1e4), rng.uniform(0.3, 30.0), rng.uniform(1e3, 1e9)
    return rng.choice([0.0, -rng.uniform(0, 0.5), big_back, gap, jump, math.nan, math.inf])


def test_seeded_random_drives_never_lie_and_reach_every_level() -> None:
    """A deterministic fuzz of long drives: the invariants hold and the property is not
    vacuous (every level, valid and invalid evaluations, clock resets all occur)."""
    rng = random.Random(20240517)
    seen: dict[Level, int] = dict.fromkeys(Level, 0)
    resets = 0
    evaluations = 0
    for i in range(40):
        mon = LiftoffMonitor(table(), MonitorParams(recovery_samples=1 + i % 4))
        radius = rng.uniform(25.0, 400.0) * rng.choice([1, -1])
        v_lift = table().lookup(1.0 / radius).speed_mps
        seq: list[tuple[str, float, float, float]] = []
        frac = rng.uniform(0.3, 0.7)
        for _ in range(1500):
            frac = min(max(frac + rng.gauss(0.0, 0.01), 0.0), 1.2)
            v = frac * v_lift
            w = v / radius
            roll = table().expected_roll_rad(1.0 / radius, v * abs(w))
            kind = rng.choice(["speed", "imu", "imu", "yaw_rate", "roll", "check"])
            x = {"speed": v, "imu": w, "yaw_rate": w, "roll": roll, "check": 0.0}[kind]
            if rng.random() < 0.02:
                x = _random_value(rng, kind)
            y = roll if rng.random() > 0.02 else _random_value(rng, "roll")
            step = rng.uniform(0.0, 0.01) if rng.random() < 0.97 else _random_step(rng)
            seq.append((kind, step, x, y))
        for ev in run_sequence(mon, seq, rng.choice([100.0, EPOCH])):
            seen[ev.level] += 1
        resets += mon.stats.clock_resets
        evaluations += mon.stats.evaluations
    assert all(seen[lv] > 0 for lv in Level), seen
    assert seen[Level.UNAVAILABLE] < 0.7 * sum(seen.values()), seen
    assert resets > 0 and evaluations >= 40 * 1500


# -- monitor parameters -------------------------------------------------------------------------
_FIELDS = [f.name for f in fields(MonitorParams)]


@st.composite
def param_changes(draw: Any) -> dict[str, Any]:
    names = draw(st.lists(st.sampled_from(_FIELDS), min_size=1, max_size=4, unique=True))
    out: dict[str, Any] = {}
    for n in names:
        if n in PARAM_CHOICES:  # a word: one of the choices, or junk
            allowed = PARAM_CHOICES[n][0]
            junk = st.sampled_from(["", "Zero", "bank", 0, 1.5, None])
            out[n] = draw(junk if draw(st.integers(0, 3)) == 0 else st.sampled_from(allowed))
            continue
        lo, hi, _ = PARAM_RANGES[n]
        wild = st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.sampled_from([lo, hi, lo - 1e-9, hi * (1 + 1e-9), 0.0, -1.0, math.nan]),
            st.integers(-5, 2000),
        )
        out[n] = draw(wild if draw(st.integers(0, 3)) == 0 else st.floats(lo, hi))
    return out


def _names_a_field(msg: str, names: list[str]) -> bool:
    return any(re.search(rf"\b{re.escape(n)}\b", msg) for n in names)


@settings(max_examples=200)
@given(changes=param_changes())
def test_arbitrary_monitor_params_accepted_and_warning_or_rejected_naming_field(
    changes: dict[str, Any],
) -> None:
    params = replace(MonitorParams(), **changes)
    try:
        mon = LiftoffMonitor(table(), params)
    except ValueError as exc:
        event("monitor params rejected")
        assert _names_a_field(str(exc), list(changes)), (changes, str(exc))
        return
    event("monitor params accepted")
    # Accepted: the monitor works with it on a plausible steady turn at 200 Hz, within the
    # smallest limits any accepted parameter set allows (speed <= 1 m/s, |yaw| <= 0.1 rad/s,
    # |roll| <= 0.01 rad, stale timeout >= 0.01 s).
    t, ev = 10.0, None
    for _ in range(400):
        t += 0.005
        check_evaluation(mon.on_speed(t, 0.9), [])
        ev = mon.on_imu(t + 0.0001, 0.09, 0.005)
    assert ev is not None and ev.valid, (changes, ev)
    check_evaluation(ev, [])
    # ... and gives UNAVAILABLE once an input falls silent.
    late = mon.check(t + params.stale_timeout_s + 1.0)
    assert late.level == Level.UNAVAILABLE and "stale" in late.reason


# -- trailer overrides in combination -----------------------------------------------------------
_SPEC_NAMES = [s.symbol for s in TRAILER_FIELDS] + [s.name for s in TRAILER_FIELDS]
_ALL_FIELD_WORDS = _SPEC_NAMES


@st.composite
def overrides(draw: Any) -> list[str]:
    specs = draw(st.lists(st.sampled_from(TRAILER_FIELDS), min_size=1, max_size=3, unique=True))
    out = []
    for s in specs:
        key = draw(st.sampled_from([s.symbol, s.name]))
        span = s.high - s.low
        if draw(st.integers(0, 3)):  # mostly in range, in the SI unit
            value, unit = f"{draw(st.floats(s.low, s.high))!r}", s.unit
        else:
            value = draw(
                st.one_of(
                    st.floats(s.low - 0.1 * span, s.high + 0.1 * span).map(lambda x: f"{x!r}"),
                    st.sampled_from(["nan", "inf", "-inf", "1e400", "-0", "1e-300", "", "abc"]),
                )
            )
            unit = draw(st.sampled_from([s.unit, "", "kg", "in", "lbf"]))
        out.append(f"{key}={value} {unit}".strip())
    return out


@settings(max_examples=120)
@given(items=overrides())
def test_trailer_overrides_combined_accepted_and_solvable_or_rejected_naming_field(
    items: list[str],
) -> None:
    """The node's path: load_trailer + build_table (``trailer_overrides``)."""
    try:
        tab = build_table(load_trailer("thesis-loaded", items))
    except ConfigError as exc:
        event("trailer rejected")
        assert _names_a_field(str(exc), _ALL_FIELD_WORDS), (items, str(exc))
        return
    event("trailer accepted")
    for kappa in (0.0, 1 / 2000, 1 / 300, -1 / 300, 1 / 60, -1 / 60, 1 / 12):
        lk = tab.lookup(kappa)
        if lk.valid:
            assert lk.speed_mps > 0 and lk.lateral_accel_mps2 > 0, (items, lk)
            assert math.isfinite(lk.roll_rad), (items, lk)
        else:
            assert math.isnan(lk.speed_mps) or lk.speed_mps == math.inf, (items, lk)
    mon = LiftoffMonitor(tab)
    t = 0.0
    for _ in range(200):  # a 60 m turn at 5 m/s: margins valid, or "outside the model"
        t += 0.01
        mon.on_speed(t, 5.0)
        ev = mon.on_imu(t, 5.0 / 60.0, 0.01)
        check_evaluation(ev, [])
    assert ev.valid or "outside the model" in ev.reason, (items, ev)


@pytest.mark.parametrize(
    "item",
    ["T=nan m", "T=inf m", "h=1e400 m", "W_C=nan lbf", "k0=-inf N*m/rad", "L=25 m", "g=0 m/s^2"],
)
def test_non_finite_and_edge_overrides_are_refused_naming_the_field(item: str) -> None:
    key = item.split("=", 1)[0]
    with pytest.raises(ConfigError) as info:
        build_table(load_trailer("thesis-loaded", [item]))
    spec = next(s for s in TRAILER_FIELDS if key in (s.symbol, s.name))
    assert _names_a_field(str(info.value), [spec.name, spec.symbol]), str(info.value)

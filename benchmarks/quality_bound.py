"""Issue 9's targets against causality: benign drives that no timely monitor can spare.

Run: ``.venv/bin/python -m benchmarks.quality_bound [--set heldout] [--cache DIR]`` (the
population from the cache, plus one plant run per twin: ~4 min held-out, ~11 min dev)

A benign drive ``j`` whose road runs in to its first arc by a growing curvature (a clothoid
ramp entry; a decreasing-radius spiral; the clothoid into an S-curve's first arc, a
roundabout's arc or a highway curve's arc) has a **twin**: the drive the population's own
family rules make with everything equal (trailer, hand, speed profile, seed) but a tighter
arc, reached by continuing the same run-in (the clothoid's curvature rate, the spiral's
radius rate) for longer.  Up to the time ``t_d`` at which ``j``'s run-in ends the two
drives have the same road and speed, so (the plant being causal) the same motion, and sensor
signals that differ only in their noise's realisation.  The twin is simulated on the plant;
if it lifts off and its deadline for a timely WARNING (liftoff - ``min(2.5 s, available -
1.5 s)``, issue 9's definition) is at or before ``t_d``, then any monitor that is timely on
the twin had a WARNING open on ``j``'s history: ``j`` is a false warning of every causal
monitor that is timely on every lifting drive.  Their share of the benign drives bounds the
false-warning rate that "every lifting drive timely" allows from below.

The twin is kept inside the family's ranges (ramp: arc radius 40-150 m, clothoid 40-140 m;
spiral: end radius 40-100 m, length 120-260 m; S-curve: first radius >= 60 m, clothoids
<= 80 m; roundabout: radius >= 20 m, clothoid <= 25 m; highway: radius >= 300 m, clothoid
<= 150 m; the speed <= 30 m/s (roundabout 16 m/s) and 0.97-1.15 of the twin arc's rigid
liftoff speed, the population's lifting stratum (an S-curve's: of 0.95 of the liftoff speed
on its tighter arc; a highway curve's speed does not depend on the load, its twin needs
>= 0.97)), so it is a drive the population could contain; benign drives without such a
twin (lane changes, obstacle avoidance, straights; twins out of range) are not counted, so
the count is a lower bound.

Each twin's bank is scaled so that the bank at each curvature is ``j``'s (the population's
superelevation follows ``|kappa| / kappa_max``), kept within -2 % to +8 %; a braking ramp's
twin enters at the same speed and brakes at the same rate to its own (lower) arc speed, so
its speed parts from ``j``'s where ``j``'s braking ends; the twin with the highest speed ratio
in the stratum is taken (it lifts on the clothoid, earliest).

Measured 2026-12-18 (stop 22, the run-ins of S-curves, roundabouts and highway curves added):
held-out (330 drives, 227 s) 12 of the 199 benign drives have a twin in the ranges, 7 lift
(the 5 new twins, 2 roundabouts and 3 S-curves at 0.98-1.00 of the rigid liftoff speed, are
near misses with 7-16 % of the static load left), and for 3 (2 spirals, 1 ramp: 1.5 %) the
twin's deadline is before the divergence; dev (700 drives, 668 s) 35 of the 390 benign
drives have a twin, 24 lift, 13 are forced (10 spirals, 2 S-curves, 1 ramp): 3.3 %.  Pooled,
16 of 589 benign drives (2.7 %) are false warnings of every causal monitor timely on every
lifting drive of the families: on the development set the 2 % target is out of reach of any
causal monitor, on the held-out sample only just within it (1.5 %, a lower bound), while the
~55 % of benign drives the monitor warns today are mostly not forced by this argument.
(Stop 21, ramps and spirals only: held-out 3 of 199, dev 11 of 390, 2.8 %; stop 18, with dev
at 160 drives: 4 of 82, 4.9 %.)
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from liftoff_sim import quality as q
from liftoff_sim.population import (
    BENIGN,
    LIFTING,
    SUPERELEVATION_RANGE,
    DriveRecord,
    DriveSpec,
    _liftoff_speed,
    road_and_speed,
    run_population,
    sample_population,
    simulate_spec,
)

#: The population's lifting stratum: speed over the arc's rigid liftoff speed.
RATIO_RANGE = (0.97, 1.15)
#: The parameter that names the arc the twin tightens (ramps and spirals).
TWIN_RADIUS_KEY = {"ramp": "radius_m", "spiral": "end_radius_m"}


def _bank_for(spec: DriveSpec, scale: float) -> float | None:
    """The twin's bank: the same bank at each curvature (``bank * R / R_twin``), in range."""
    bank = spec.bank_rad * scale  # the profile is bank * |kappa| / kappa_max (rad)
    lo, hi = SUPERELEVATION_RANGE
    return bank if bank == 0.0 or lo <= math.tan(bank) <= hi else None


def _ratio(spec: DriveSpec, v: float, radius_m: float, bank_rad: float) -> float:
    return v / _liftoff_speed(spec.trailer(), radius_m, spec.hand, bank_rad)


def _time_at(dist_m: float, v0: float, va: float, b: float) -> float:
    """Time to cover ``dist_m`` from speed ``v0`` braking at ``b`` down to ``va`` (s)."""
    if b <= 0.0:
        return dist_m / v0
    t_brake = (v0 - va) / b
    d_brake = 0.5 * (v0 + va) * t_brake
    if dist_m >= d_brake:
        return t_brake + (dist_m - d_brake) / va
    return (v0 - math.sqrt(v0 * v0 - 2.0 * b * dist_m)) / b


def run_in_end_m(spec: DriveSpec) -> float:
    """Path distance at which the first curve's run-in ends (the clothoid into the arc, m)."""
    p = dict(spec.params)
    if spec.family == "ramp":
        return p["entry_speed_mps"] * p["approach_s"] + p["clothoid_m"]
    if spec.family == "spiral":
        return p["speed_mps"] * p["approach_s"] + 30.0 + p["spiral_m"]
    v0 = p["entry_speed_mps"] if spec.family == "roundabout" else p["speed_mps"]
    return v0 * p["approach_s"] + p["clothoid_m"]


def _ramp_twin(spec: DriveSpec) -> tuple[DriveSpec, float] | None:
    p = dict(spec.params)
    v0, va, b = p["entry_speed_mps"], p["arc_speed_mps"], p["brake_mps2"]
    radius, clo, t_b = p["radius_m"], p["clothoid_m"], p["approach_s"]
    if v0 >= 31.0:  # the entry speed was capped: the twin's would not follow from its arc
        return None
    # The road parts where j's clothoid ends; the speed where j's braking does (the twin,
    # entering at the same speed, brakes at the same rate to a lower arc speed).
    t_e = t_b + ((v0 - va) / b if b > 0 else math.inf)
    t_d = min(_time_at(clo, v0, va, b) + t_b, t_e)
    best: tuple[float, DriveSpec] | None = None
    for r_t in np.linspace(radius * 0.98, 40.0, 120):
        clo_t = clo * radius / r_t  # the same curvature rate 1/(R clo)
        bank_t = _bank_for(spec, radius / r_t)
        v2 = v0 * v0 - 2.0 * b * 0.8 * clo_t  # the family's entry speed rule, inverted
        if clo_t > 140.0 or bank_t is None or v2 <= 0.0:
            break
        va_t = math.sqrt(v2)
        ratio = _ratio(spec, va_t, r_t, bank_t)
        ok = va_t <= 30.0 and RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]
        if ok and (best is None or ratio > best[0]):
            p.update(radius_m=float(r_t), clothoid_m=float(clo_t), arc_speed_mps=va_t)
            best = (ratio, replace(spec, params=tuple(p.items()), bank_rad=bank_t))
    return None if best is None else (best[1], t_d)


def _spiral_twin(spec: DriveSpec) -> tuple[DriveSpec, float] | None:
    p = dict(spec.params)
    v, r1, r2, ls = p["speed_mps"], p["start_radius_m"], p["end_radius_m"], p["spiral_m"]
    t_d = run_in_end_m(spec) / v  # constant speed
    best: tuple[float, DriveSpec] | None = None
    for r_t in np.linspace(r2 * 0.98, 40.0, 120):
        ls_t = ls * (r1 - r_t) / (r1 - r2)  # the same radius rate
        bank_t = _bank_for(spec, r2 / r_t)
        if ls_t > 260.0 or bank_t is None:
            break
        ratio = _ratio(spec, v, r_t, bank_t)
        ok = ls_t >= 120.0 and RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]
        if ok and (best is None or ratio > best[0]):
            p.update(end_radius_m=float(r_t), spiral_m=float(ls_t))
            best = (ratio, replace(spec, params=tuple(p.items()), bank_rad=bank_t))
    return None if best is None else (best[1], t_d)


#: Families whose first curve is a clothoid from a straight into an arc at a constant speed
#: (after any entry braking): (radius key, the family's tightest radius, longest clothoid).
#: The twin continues that clothoid at the same curvature rate to a tighter first arc.
CLOTHOID_ARC = {
    "s-curve": ("radius1_m", 60.0, 80.0),
    "roundabout": ("radius_m", 20.0, 25.0),
    "highway": ("radius_m", 300.0, 150.0),
}


def _time_to_cover(spec: DriveSpec, dist_m: float) -> float:
    """When the drive's speed profile has covered ``dist_m`` (s)."""
    _, speed, dur = road_and_speed(spec)
    t = np.linspace(0.0, dur, 40001)
    v = speed(t)
    s = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))
    return float(np.interp(dist_m, s, t))


def _family_ratio(spec: DriveSpec, radius_m: float, bank_rad: float) -> float | None:
    """The twin's speed over its rigid liftoff speed, or None outside the family's rule.

    The family rules of ``liftoff_sim.population``: an S-curve's speed is a ratio times 0.95
    of the liftoff speed on its tighter arc (capped at 30 m/s), a roundabout's a ratio times
    that on its arc (capped at 16 m/s); a highway curve's speed does not depend on the load.
    """
    p = dict(spec.params)
    v = p["speed_mps"]
    if spec.family == "s-curve":
        r_min = min(radius_m, p["radius2_m"])
        ratio = v / (0.95 * _liftoff_speed(spec.trailer(), r_min, spec.hand, bank_rad))
        return ratio if v < 30.0 and RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1] else None
    ratio = v / _liftoff_speed(spec.trailer(), radius_m, spec.hand, bank_rad)
    if spec.family == "highway":
        return ratio if ratio >= RATIO_RANGE[0] else None
    return ratio if v < 16.0 and RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1] else None


def _clothoid_arc_twin(spec: DriveSpec) -> tuple[DriveSpec, float] | None:
    key, r_lo, clo_hi = CLOTHOID_ARC[spec.family]
    p = dict(spec.params)
    radius, clo = p[key], p["clothoid_m"]
    # The bank follows |kappa| / kappa_max: kappa_max is the tightest arc's.
    r_other = p.get("radius2_m", math.inf)
    best: tuple[float, DriveSpec] | None = None
    for r_t in np.linspace(radius * 0.98, r_lo, 120):
        clo_t = clo * radius / r_t  # the same curvature rate 1/(R clo)
        bank_t = _bank_for(spec, min(radius, r_other) / min(r_t, r_other))
        if clo_t > clo_hi or bank_t is None:
            break
        ratio = _family_ratio(spec, float(r_t), bank_t)
        if ratio is not None and (best is None or ratio > best[0]):
            p.update({key: float(r_t), "clothoid_m": float(clo_t)})
            best = (ratio, replace(spec, params=tuple(p.items()), bank_rad=bank_t))
    if best is None:
        return None
    return best[1], _time_to_cover(spec, run_in_end_m(spec))


def twin_of(spec: DriveSpec) -> tuple[DriveSpec, float] | None:
    """The twin spec and ``j``'s divergence time ``t_d`` (s), or None (see the docstring)."""
    if spec.family == "ramp":
        return _ramp_twin(spec)
    if spec.family == "spiral":
        return _spiral_twin(spec)
    if spec.family in CLOTHOID_ARC:
        return _clothoid_arc_twin(spec)
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="quality_bound", description=__doc__.split("\n")[0])
    ap.add_argument("--set", default="heldout", choices=("dev", "heldout"))
    ap.add_argument("-n", type=int, default=None, help="drives (default: the set's size)")
    ap.add_argument("--cache", default="out/quality-cache")
    ap.add_argument("--processes", type=int, default=2)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    recs = run_population(sample_population(args.set, args.n), args.cache, args.processes)
    benign = [r for r in recs if r.label == BENIGN]
    bound: list[tuple[DriveRecord, DriveRecord, float, float]] = []
    tried = lifted = 0
    with tempfile.TemporaryDirectory() as tmp:
        for rec in benign:
            found = twin_of(rec.spec)
            if found is None:
                continue
            tried += 1
            spec, t_d = found
            twin = simulate_spec(spec, Path(tmp) / "twin.mcap")
            if twin.label != LIFTING or twin.liftoff_time_s is None:
                continue
            lifted += 1
            avail = q.available_lead_s(twin.liftoff_time_s, twin.curvature_onsets_s)
            deadline = twin.liftoff_time_s - q.needed_lead_s(avail)
            if deadline <= t_d:
                bound.append((rec, twin, t_d, deadline))
    print(
        f"{args.set}: {len(benign)} benign drives; {tried} with a twin in the "
        f"family's ranges, simulated on the plant; {lifted} of the twins lift off."
    )
    for rec, twin, t_d, deadline in bound:
        p, pt = dict(rec.spec.params), dict(twin.spec.params)
        key = TWIN_RADIUS_KEY.get(rec.spec.family) or CLOTHOID_ARC[rec.spec.family][0]
        print(
            f"  {rec.spec.name:<24} bank {100 * math.tan(rec.spec.bank_rad):+4.1f} % R "
            f"{p[key]:6.1f} m -> twin {pt[key]:5.1f} m: twin lifts at "
            f"{twin.liftoff_time_s:5.2f} s, timely deadline {deadline:5.2f} s <= divergence "
            f"{t_d:5.2f} s"
        )
    share = 100.0 * len(bound) / max(1, len(benign))
    print(
        f"{len(bound)} of {len(benign)} benign drives ({share:.1f} %) share their inputs up to the "
        "deadline with a lifting twin:\nany causal monitor timely on every lifting drive warns "
        f"them, so its false-warning rate is >= {share:.1f} % (issue 9 asks <= 2 %). "
        f"({time.perf_counter() - t0:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

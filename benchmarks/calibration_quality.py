"""Issue 11's quality figure: does ``calibration=apply`` recover the timely-warning rate of a
correctly configured trailer when the configuration is wrong?

Run: ``.venv/bin/python -m benchmarks.calibration_quality [--drives 12] [--axle-load]
[--param NAME=VALUE ...]`` (``--param``: the ramps' monitors' parameters, as ``liftoff-replay``
takes them; the warm-up's service keeps the node's defaults)

For each load case of :mod:`benchmarks.calibration` (a trailer the configuration,
``thesis-loaded``, does not know: CG 0.3/0.8 m higher, 60 %/120 % of the box weight, a 0.1 m
lateral offset), on the MuJoCo plant with realistic tyres:

1. the ~5-minute ordinary mixed drive of :func:`benchmarks.calibration.mixed_drive` through
   the monitor and a :class:`~liftoff_warning.service.CalibrationService` in ``apply`` mode
   (as the node runs it; ``--axle-load``: with the axle-load input at 10 Hz) - the table the
   service has applied at its end is what a restarted node restores from its store;
2. ``--drives`` clothoid-ramp entries (the population's ``ramp`` family, entry speed 0.98-1.15
   of the rigid model's liftoff speed of the *true* trailer, so that they lift; left and right
   turns alternating) that lift off on the plant, each through three monitors with the node's
   defaults: configured with the true load (rigid tyres: as the quality benchmark
   configures every algorithm), with ``thesis-loaded`` (mis-configured), and with
   ``thesis-loaded`` plus the applied calibration.

Printed per case: the timely rate (WARNING lead >= min(2.5 s, available lead - 1.5 s), the
definitions of ``liftoff_sim.quality``) and the median lead of the three; target: ``apply``
within 5 points of the correct configuration.  Two processes, ~70 s on this machine.

Measured 2026-12-18, stop 19 (the monitor with its roll levels from the load's lean and the
time to liftoff counted from a speed ratio of 0.45 after 1.2 s of rising curvature; 12 ramps
per case, 11-12 of them lifting; timely % correct / mis-configured / apply)::

    case          without the axle load            with it (--axle-load)
    cg+0.3m       83.3 / 75.0 / 100.0              83.3 / 75.0 / 100.0
    cg+0.8m       83.3 / 75.0 / 91.7               83.3 / 75.0 / 91.7
    weight60%     72.7 / 81.8 / 81.8 (not applied) 72.7 / 81.8 / 72.7
    weight120%    91.7 / 91.7 / 91.7               91.7 / 91.7 / 91.7
    offset+0.1m   81.8 / 90.9 / 90.9 (not applied) 81.8 / 90.9 / 90.9

(stop 18's: the same but offset+0.1m 72.7 / 90.9 / 90.9 and, with the axle load, 72.7 / 90.9 /
81.8.)

``apply`` is never below the correct configuration (worst gap +0.0 points): the calibration
learns the plant's real roll response, tyre compliance included, which the correct rigid
configuration does not know (its liftoff speed is 1-8 % above the plant's).  The mis-
configured trailer is not always worse: the monitor's roll channel (measured roll against
the model's) warns early when the true load rolls more than the configured one.

That channel is the only real-time guard against a load higher than configured; ``--param``
measures what loosening it costs (mis-configured timely, cg+0.8m / cg+0.3m; default 75.0 /
75.0): roll levels out of reach (``advisory/warning/critical_roll_ratio`` 1.0/1.1/1.16) 16.7 /
50.0; roll thresholds x1.3 (0.65/0.83/0.975) 33.3 / 50.0, x1.15 58.3 / 66.7; roll levels only
from a lateral-acceleration ratio of 0.35 (``roll_ratio_min_accel_ratio``) 25.0 / 75.0; the
compliance derate alone (``max_compliance_derate=0.3``) 66.7 / 75.0.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import statistics
import sys
import time
from typing import Any

import numpy as np

import liftoff_model as lm
from benchmarks import calibration as cal
from benchmarks.calibration import CASES, CONFIGURED, LoadCase
from liftoff_sim import quality as q
from liftoff_sim.population import (
    START_TIME_NS,
    DriveSpec,
    _family_params,
    curvature_onsets,
    road_and_speed,
)
from liftoff_warning.monitor import LiftoffMonitor, MonitorParams
from liftoff_warning.replay.cli import ReplayError, parse_monitor_params
from liftoff_warning.service import CalibrationMode

CONFIGS = ("correct", "mis-configured", "apply")


def warm_up(case: LoadCase, axle_load: bool, seed: int = 0) -> tuple[Any, dict[str, Any]]:
    """The calibration drive in apply mode: (the table applied at its end or None, facts)."""
    out = cal.run_case(case, 10, seed, axle_load=axle_load, mode=CalibrationMode.APPLY)
    history = out["history"]
    assert isinstance(history, list)
    est = history[-1][1] if history else None
    facts = {
        "drive_s": out["drive_s"],
        "state": est.state.name if est is not None else "none",
        "curves": est.curves_used if est is not None else 0,
    }
    return out["applied"], facts


def ramp_specs(case: LoadCase, n: int, seed: int) -> list[DriveSpec]:
    """``n`` clothoid-ramp entries above the true trailer's rigid liftoff speed."""
    true = case.trailer(lm.load_trailer(CONFIGURED))
    rng = np.random.default_rng(seed)
    specs = []
    for i in range(n):
        hand = "left" if i % 2 == 0 else "right"
        params = _family_params("ramp", rng, true, hand)
        v_lift = float(lm.liftoff(true, params["radius_m"], hand).speed_mps)
        v_arc = min(float(rng.uniform(0.98, 1.15)) * v_lift, 30.0)
        # the family's entry speed for this arc speed (its braking over the clothoid)
        entry = math.sqrt(v_arc**2 + 2 * params["brake_mps2"] * 0.8 * params["clothoid_m"])
        params.update(arc_speed_mps=v_arc, entry_speed_mps=min(entry, 31.0))
        specs.append(
            DriveSpec(
                name=f"{case.name}-ramp-{i}",
                family="ramp",
                preset=CONFIGURED,
                overrides=(),
                hand=hand,
                seed=seed + i,
                params=tuple(sorted(params.items())),
            )
        )
    return specs


def run_case(job: tuple[LoadCase, int, bool, int, MonitorParams]) -> dict[str, Any]:
    """Warm-up, then the lifting ramps through the three configurations."""
    from liftoff_sim.plant import DriveInput

    case, n, axle_load, seed, params = job
    t0 = time.perf_counter()
    base = lm.load_trailer(CONFIGURED)
    true = case.trailer(base)
    applied, facts = warm_up(case, axle_load, seed)
    tables = {
        "correct": lm.build_table(true),
        "mis-configured": lm.build_table(base),
        "apply": applied if applied is not None else lm.build_table(base),
    }
    rows = []
    for spec in ramp_specs(case, n, seed + 1000):
        road, speed, dur = road_and_speed(spec)
        drive = cal.plant_drive(
            true, DriveInput(road.curvature, speed, dur, settle_s=1.0), spec.seed
        )
        res = drive.result
        if res.liftoff_time_s is None:
            continue  # a ramp that did not lift (rare at >= 0.98 of the rigid liftoff speed)
        t_lift = float(res.liftoff_time_s)
        avail = q.available_lead_s(t_lift, curvature_onsets(res.t_s, res.curvature_per_m))
        row: dict[str, Any] = {"name": spec.name, "available_s": avail}
        for cfg, table in tables.items():
            ts: list[float] = []
            lv: list[int] = []
            for ev in cal.feed(LiftoffMonitor(table, params), drive):
                if not lv or int(ev.level) != lv[-1]:
                    ts.append(ev.stamp_s - START_TIME_NS * 1e-9)  # the plant's time
                    lv.append(int(ev.level))
            lead = q.lead_s(ts, lv, t_lift)
            row[cfg] = {"lead": lead, "timely": q.timely(lead, avail)}
        rows.append(row)
    return {
        "case": case.name,
        "rows": rows,
        "applied": applied is not None,
        "wall_s": time.perf_counter() - t0,
        **facts,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drives", type=int, default=12, help="ramp entries per load case")
    ap.add_argument("--axle-load", action="store_true", help="calibrate with the axle load")
    ap.add_argument("--case", action="append", default=[])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--param", action="append", default=[], help="the ramps' monitors: NAME=VALUE")
    args = ap.parse_args(argv)
    try:  # parsed and validated as liftoff-replay --param does
        params = parse_monitor_params(args.param)
    except ReplayError as exc:
        print(f"calibration_quality: {exc}", file=sys.stderr)
        return 2
    cases = [c for c in CASES if not args.case or c.name in args.case]
    jobs = [(c, args.drives, args.axle_load, 7 + i, params) for i, c in enumerate(cases)]
    t0 = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.processes) as pool:
        out = pool.map(run_case, jobs, chunksize=1)
    print(
        f"calibration=apply on mis-configured trailers (configured {CONFIGURED}; "
        f"{'with' if args.axle_load else 'without'} the axle-load input); "
        f"{time.perf_counter() - t0:.0f} s"
    )
    print(
        f"{'case':<13} {'warm-up':>36} {'lifting':>7} "
        + " ".join(f"{c + ' timely':>22}" for c in CONFIGS)
        + f" {'apply - correct':>16}"
    )
    worst = 0.0
    for r in out:
        rows = r["rows"]
        n = len(rows)
        rate = {c: q.percent(sum(x[c]["timely"] for x in rows), n) for c in CONFIGS}

        def med(c: str, rows: list[dict[str, Any]] = rows) -> str:
            leads = [x[c]["lead"] for x in rows if x[c]["lead"] is not None]
            return f"{statistics.median(leads):4.2f} s" if leads else "  none"

        gap = rate["apply"] - rate["correct"]
        worst = min(worst, gap)
        warm = f"{r['drive_s']:.0f} s {r['state'].lower()} {r['curves']} curves" + (
            "" if r["applied"] else " (not applied)"
        )
        print(
            f"{r['case']:<13} {warm:>36} {n:7d} "
            + " ".join(f"{rate[c]:6.1f} % (median {med(c)})" for c in CONFIGS)
            + f" {gap:+13.1f} pt"
        )
    print(f"worst apply - correct: {worst:+.1f} points (target >= -5)")
    return 0 if worst >= -5.0 else 1


if __name__ == "__main__":
    raise SystemExit(main())

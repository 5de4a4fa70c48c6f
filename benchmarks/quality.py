"""``make quality``: warning quality on the MuJoCo plant's population, against the peers.

Runs a population of :mod:`liftoff_sim.population` (the held-out set by default; ``--set dev``
for the development set, the only one to tune on) through every algorithm: the liftoff
monitor (ours) and the peers of :mod:`liftoff_warning.peers`, each configured with the
drive's true load in the thesis idealisation (the plant's compliant tyres are unknown to
them).  Every bag input goes through :func:`liftoff_warning.samples.feed`, the offline
core's conversion, into a fresh monitor per algorithm and threshold.  Definitions:
:mod:`liftoff_sim.quality`.

Prints per algorithm (at its nominal thresholds): lifting drives with WARNING >= 2.5 s
before liftoff, timely warnings, missed liftoffs, the median and 10th-percentile WARNING
lead, benign drives with a WARNING, near misses with at least an ADVISORY; the sweep
(timely rate against false-warning rate) and the comparison target; each algorithm's benign
drives with a WARNING by their minimum inner load (how close they came); ours' warned benign
drives by the first WARNING's source (reason bits: time to liftoff, roll ratio, speed ratio,
roll excess) and family; per lifting drive the available lead and each algorithm's lead.
``summary.json`` keeps every point's metrics and, at the nominal point, when and why each
false warning began.  Plots in ``out/quality/``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from liftoff_model.table import build_table
from liftoff_sim import quality as q
from liftoff_sim.population import (
    BENIGN,
    LIFTING,
    NEAR_MISS,
    NEAR_MISS_FRACTION,
    START_TIME_NS,
    DriveRecord,
    counts,
    run_population,
    sample_population,
)
from liftoff_warning import samples
from liftoff_warning.monitor import Level, LiftoffMonitor, MonitorParams
from liftoff_warning.operating_point import NOMINAL_WARNING_ACCEL_RATIO, at_operating_point
from liftoff_warning.peers import PEERS
from liftoff_warning.reasons import Reason
from liftoff_warning.replay.cli import ReplayError, parse_monitor_params
from liftoff_warning.service import banks_for

OURS = "ours"
#: Swept WARNING thresholds: ours as the WARNING lateral-acceleration ratio (0.64 nominal;
#: every threshold of ours scales with it), the peers on their own index.  Ours runs to 2.4
#: so that it has points at <= 10 % false warnings, where issue 9 compares it with the
#: peers (at 1.7 the held-out set's false warnings were still 11.6 %, dev's 8.2 %).
SWEEPS: dict[str, tuple[float, ...]] = {
    OURS: (0.40, 0.48, 0.56, 0.64, 0.72, 0.80, 0.90, 1.0, 1.1, 1.25, 1.45, 1.7, 2.0, 2.4),
    "static-threshold": (0.35, 0.42, 0.50, 0.57, 0.64, 0.72, 0.80, 0.90, 1.0),
    "ltr": (0.35, 0.42, 0.50, 0.57, 0.64, 0.72, 0.80, 0.90, 1.0),
    "ttr": (1 / 10, 1 / 7, 1 / 5, 1 / 3.5, 1 / 2.5, 1 / 1.8, 1 / 1.2, 1 / 0.8, 1 / 0.5),
}
#: Nominal points (as a user would set them: the same ratios as ours).
NOMINAL = {
    OURS: NOMINAL_WARNING_ACCEL_RATIO,
    "static-threshold": 0.64,
    "ltr": 0.64,
    "ttr": 1 / 3.5,
}
ALGORITHMS = (OURS, "static-threshold", "ltr", "ttr")


def read_inputs(path: str) -> list[tuple[int, int, list[float]]]:
    """Every input message of a bag as ``(role code, stamp ns, columns)``, in log order."""
    from liftoff_warning.bagio import iter_inputs
    from liftoff_warning.replay.topics import topic_map_for

    _infos, tmap = topic_map_for(path, None)
    roles = tmap.reader_roles()
    out = []
    for batch in iter_inputs(path, roles):
        codes = [samples.ROLE_CODES[r] for r in batch.roles]
        for ri, st, v in zip(
            batch.role_index.tolist(), batch.stamp_ns.tolist(), batch.values.tolist(), strict=True
        ):
            out.append((codes[ri], st, v))
    return out


class LevelTrace(NamedTuple):
    """One algorithm's levels over a drive: the level changes and where WARNING began."""

    #: times of the level changes, from the drive's start (s)
    times_s: list[float]
    #: the level from each of those times on (:class:`~liftoff_warning.monitor.Level` codes)
    levels: list[int]
    #: the first evaluation at WARNING or CRITICAL (s from the drive's start; None: never)
    first_warning_s: float | None
    #: its :class:`~liftoff_warning.reasons.Reason` bits (0 when there was none)
    first_warning_reason: int


def run_levels(monitor: LiftoffMonitor, msgs: Sequence[tuple[int, int, list[float]]]) -> LevelTrace:
    """Feed the messages; the level changes and the first WARNING's time and reason."""
    feed = samples.feed
    ts: list[float] = []
    lv: list[int] = []
    last = -1
    t0 = START_TIME_NS * 1e-9
    first_s: float | None = None
    first_code = 0
    warning, critical = int(Level.WARNING), int(Level.CRITICAL)
    for role, st, v in msgs:
        ev = feed(monitor, role, st, v)
        level = int(ev.level)
        if level != last:
            ts.append(ev.stamp_s - t0)
            lv.append(level)
            last = level
            if first_s is None and warning <= level <= critical:
                first_s, first_code = ev.stamp_s - t0, int(ev.reason_code)
    return LevelTrace(ts, lv, first_s, first_code)


#: The reason bits a first WARNING is attributed to (the rest are qualifiers: holding, bank).
SOURCE_BITS = (Reason.SPEED_RATIO, Reason.ROLL_RATIO, Reason.TIME_TO_LIFTOFF, Reason.ROLL_EXCESS)


def warning_source(code: int) -> str:
    """A first WARNING's source, from its reason bits: e.g. ``TIME_TO_LIFTOFF`` or
    ``SPEED_RATIO+ROLL_RATIO``; ``index`` for a peer (its one index sets no bit)."""
    names = [b.name for b in SOURCE_BITS if code & b and b.name]
    return "+".join(names) if names else "index"


def make_monitor(
    algorithm: str, threshold: float, table: Any, base: MonitorParams | None
) -> LiftoffMonitor:
    """A fresh monitor of ``algorithm`` at WARNING threshold ``threshold``."""
    if algorithm == OURS:
        return LiftoffMonitor(table, at_operating_point(threshold, base))
    return PEERS[algorithm](table, threshold)


#: ``--tyres``: the trailer every algorithm is configured with.  ``thesis``: the drive's true
#: load in the thesis idealisation (rigid tyres); ``typical``: the same plus the documented
#: typical tyre stiffnesses of the spec (the extended model a user gets by writing "real
#: tyres" without measuring them; the plant's own tyres stay unknown).
TYRES = ("thesis", "typical")
TYPICAL_TYRE_FIELDS = ("tyre_vertical_stiffness", "tyre_lateral_stiffness")


def configured_trailer(rec: DriveRecord, tyres: str = "thesis") -> Any:
    """The trailer the algorithms are configured with for ``rec`` (see :data:`TYRES`)."""
    from liftoff_model.config import with_typical

    tr = rec.spec.trailer()
    return with_typical(tr, *TYPICAL_TYRE_FIELDS) if tyres == "typical" else tr


def drive_row(trace: LevelTrace, t_lift: float | None) -> dict[str, Any]:
    """One algorithm's result on one drive at one threshold, from its levels: ADVISORY and
    WARNING ever, the first WARNING's time and source, and on a lifting drive (``t_lift``)
    the lead, CRITICAL open at liftoff (missed) and the CRITICAL lead."""
    ts, lv, first_s, first_code = trace
    row: dict[str, Any] = {
        "advisory": q.ever_at_least(lv, q.ADVISORY),
        "warning": q.ever_at_least(lv, q.WARNING),
        "first_warning_s": first_s,
        "first_warning_source": None if first_s is None else warning_source(first_code),
    }
    if t_lift is not None:
        row["lead"] = q.lead_s(ts, lv, t_lift)
        row["missed"] = q.missed(ts, lv, t_lift)
        row["critical_lead"] = q.lead_s(ts, lv, t_lift, q.CRITICAL)
    return row


def evaluate_drive(
    job: tuple[dict[str, Any], dict[str, Any] | None, tuple[str, ...], str],
) -> dict[str, Any]:
    """Algorithms at every swept threshold on one drive: leads, CRITICAL at liftoff, alarms."""
    meta, base_kw, algorithms, tyres = job
    base = MonitorParams(**base_kw) if base_kw else None
    from liftoff_sim.population import _record_from_meta

    rec = _record_from_meta(meta)
    trailer = configured_trailer(rec, tyres)
    table = build_table(trailer)
    # ours with a bank_source (--param bank_source=estimate) gets the service's banked table
    banks = banks_for(base.bank_source) if base is not None else None
    ours_table = table if banks is None else build_table(trailer, banks_rad=banks)
    msgs = read_inputs(rec.bag)
    t_lift = rec.liftoff_time_s
    res: dict[str, Any] = {"name": rec.spec.name, "results": {}}
    t0 = time.perf_counter()
    for alg in algorithms:
        rows = []
        for thr in SWEEPS[alg]:
            tab = ours_table if alg == OURS else table
            rows.append(drive_row(run_levels(make_monitor(alg, thr, tab, base), msgs), t_lift))
        res["results"][alg] = rows
    res["wall_s"] = time.perf_counter() - t0
    res["messages"] = len(msgs)
    return res


def evaluate_all(
    fn: Callable[[Any], dict[str, Any]], jobs: Sequence[Any], processes: int
) -> dict[str, Any]:
    """``fn`` on every job (a drive each), in ``processes`` spawned workers (1: in this
    process): ``{drive name: fn's result}``."""
    evals: dict[str, Any] = {}
    if processes > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(processes) as pool:
            for res in pool.imap_unordered(fn, jobs, chunksize=4):
                evals[res["name"]] = res
    else:
        for job in jobs:
            res = fn(job)
            evals[res["name"]] = res
    return evals


# ======================================================================================
# Aggregation
# ======================================================================================
def _pct(xs: Sequence[bool]) -> float:
    return q.percent(sum(bool(x) for x in xs), len(xs))


def point_metrics(
    recs: Sequence[DriveRecord], evals: dict[str, Any], alg: str, i: int
) -> dict[str, Any]:
    """Metrics of one algorithm at its ``i``-th swept threshold."""

    def row(r: DriveRecord) -> dict[str, Any]:
        out: dict[str, Any] = evals[r.spec.name]["results"][alg][i]
        return out

    return metrics_of_rows(recs, row, SWEEPS[alg][i])


def metrics_of_rows(
    recs: Sequence[DriveRecord], row: Callable[[DriveRecord], dict[str, Any]], threshold: float
) -> dict[str, Any]:
    """The metrics of one algorithm at one threshold, from each drive's :func:`drive_row`."""
    lift = [r for r in recs if r.label == LIFTING]
    benign = [r for r in recs if r.label == BENIGN]
    near = [r for r in recs if r.label == NEAR_MISS]

    leads = [row(r)["lead"] for r in lift]
    avail = [q.available_lead_s(r.liftoff_time_s or 0.0, r.curvature_onsets_s) for r in lift]
    timely = [q.timely(ld, a) for ld, a in zip(leads, avail, strict=True)]
    long_ = [(ld, a) for ld, a in zip(leads, avail, strict=True) if a >= 4.0]
    lv = np.array([-math.inf if ld is None else ld for ld in leads])
    return {
        "threshold": threshold,
        "lead_ge_2_5": _pct([ld is not None and ld >= 2.5 for ld in leads]),
        "timely": _pct(timely),
        "lead_ge_2_5_avail_ge_4": _pct([ld is not None and ld >= 2.5 for ld, _ in long_]),
        "missed": _pct([row(r)["missed"] for r in lift]),
        "median_lead": float(np.median(lv)) if lv.size else math.nan,
        "p10_lead": float(np.percentile(lv, 10, method="lower")) if lv.size else math.nan,
        "false_warning": _pct([row(r)["warning"] for r in benign]),
        "near_miss_advisory": _pct([row(r)["advisory"] for r in near]),
        "untimely": [r.spec.name for r, t in zip(lift, timely, strict=True) if not t],
        "false_warnings": [r.spec.name for r in benign if row(r)["warning"]],
        "false_warning_by_min_load": [
            (lo, hi, len(b), sum(bool(row(r)["warning"]) for r in b))
            for lo, hi in MIN_LOAD_BANDS
            for b in [[r for r in benign if lo <= r.min_load_fraction < hi]]
        ],
        "false_warning_sources": false_warning_sources(
            [
                (r.spec.family, row(r).get("first_warning_source"))
                for r in benign
                if row(r)["warning"]
            ]
        ),
        "missed_drives": [r.spec.name for r in lift if row(r)["missed"]],
    }


#: Bands of a benign drive's minimum inner-wheel load (fraction of static; benign starts at
#: :data:`~liftoff_sim.population.NEAR_MISS_FRACTION`): how close it came, against how often
#: each algorithm warned on it.
MIN_LOAD_BANDS = ((NEAR_MISS_FRACTION, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, math.inf))


def false_warning_sources(
    warned: Sequence[tuple[str, str | None]],
) -> dict[str, dict[str, int]]:
    """Warned benign drives counted by their first WARNING's source, then by family, each
    most frequent first: ``{source: {family: drives}}`` from ``(family, source)`` pairs."""
    by: dict[str, dict[str, int]] = {}
    for family, source in warned:
        fam = by.setdefault(source or "unknown", {})
        fam[family] = fam.get(family, 0) + 1
    ordered = sorted(by.items(), key=lambda kv: (-sum(kv[1].values()), kv[0]))
    return {src: dict(sorted(fam.items(), key=lambda kv: (-kv[1], kv[0]))) for src, fam in ordered}


def _fmt_lead(x: float) -> str:
    return "none" if not math.isfinite(x) else f"{x:.2f}"


def report(
    recs: Sequence[DriveRecord],
    evals: dict[str, Any],
    out_dir: Path,
    plots: bool,
    echo: Callable[[str], None] = print,
    algorithms: Sequence[str] = ALGORITHMS,
) -> dict[str, Any]:
    """Print the tables, compare the sweeps, write the plots; returns the metrics."""
    ALGORITHMS = tuple(algorithms)
    metrics = {
        alg: [point_metrics(recs, evals, alg, i) for i in range(len(SWEEPS[alg]))]
        for alg in ALGORITHMS
    }
    nominal = {alg: metrics[alg][SWEEPS[alg].index(NOMINAL[alg])] for alg in ALGORITHMS}
    for alg in ALGORITHMS:  # summary.json: when and why each false warning began (nominal)
        i = SWEEPS[alg].index(NOMINAL[alg])
        nominal[alg] = dict(nominal[alg])
        nominal[alg]["false_warning_first"] = {
            name: [row["first_warning_s"], row["first_warning_source"]]
            for name in nominal[alg]["false_warnings"]
            for row in [evals[name]["results"][alg][i]]
        }
    echo("")
    echo(
        "algorithm          WARN>=2.5s  timely  WARN>=2.5s|avail>=4  missed  median lead"
        "  p10 lead  benign WARN  near-miss ADV"
    )
    for alg in ALGORITHMS:
        m = nominal[alg]
        echo(
            f"{alg:<18} {m['lead_ge_2_5']:9.1f}% {m['timely']:6.1f}%"
            f" {m['lead_ge_2_5_avail_ge_4']:18.1f}%"
            f" {m['missed']:6.1f}% {_fmt_lead(m['median_lead']):>12} {_fmt_lead(m['p10_lead']):>9}"
            f" {m['false_warning']:10.1f}% {m['near_miss_advisory']:12.1f}%"
        )
    echo("")
    echo("sweep (WARNING threshold: timely % / false-warning %):")
    for alg in ALGORITHMS:
        pts = ", ".join(
            f"{m['threshold']:.3g}: {m['timely']:.1f}/{m['false_warning']:.1f}"
            for m in metrics[alg]
        )
        echo(f"  {alg:<18} {pts}")
    echo("")
    echo("benign drives with a WARNING (nominal), by their minimum inner load (% of static):")
    bands = nominal[ALGORITHMS[0]]["false_warning_by_min_load"]
    echo(
        f"  {'algorithm':<18} "
        + " ".join(
            f"{f'{100 * lo:.0f}-{100 * hi:.0f} %' if hi < math.inf else f'>= {100 * lo:.0f} %':>10}"
            f" ({n:3d})"
            for lo, hi, n, _w in bands
        )
    )
    for alg in ALGORITHMS:
        cells = " ".join(
            f"{q.percent(w, n):15.1f}%"
            for _lo, _hi, n, w in nominal[alg]["false_warning_by_min_load"]
        )
        echo(f"  {alg:<18} {cells}")
    # Target: at each of ours' points with FW <= 10 %, a higher timely rate than every peer
    # at the same or lower false-warning rate.
    beats_all = False
    if OURS in ALGORITHMS:
        echo("")
        echo("ours vs peers at the same or lower false-warning rate (every point of ours):")
        qualifying = [m for m in metrics[OURS] if m["false_warning"] <= 10.0]
        beats_all = bool(qualifying)
        for m in metrics[OURS]:
            best = {}
            for alg in (a for a in ALGORITHMS if a != OURS):
                fw = m["false_warning"]
                cand = [p["timely"] for p in metrics[alg] if p["false_warning"] <= fw]
                best[alg] = max(cand) if cand else -math.inf
            ok = all(m["timely"] > b for b in best.values())
            if m["false_warning"] <= 10.0:
                beats_all &= ok
            txt = ", ".join(
                f"{a} {b:.1f}" if math.isfinite(b) else f"{a} -" for a, b in best.items()
            )
            verdict = "higher" if ok else "NOT higher"
            echo(
                f"  ours @ {m['threshold']:.3g}: timely {m['timely']:.1f} % at FW "
                f"{m['false_warning']:.1f} %; best peers: {txt} -> {verdict}"
            )
        if not qualifying:
            echo("  target (every point with FW <= 10 %): NOT MET, no point of ours is that low")
        else:
            echo(f"  target met at every point with FW <= 10 %: {beats_all}")
        echo("")
        m = nominal[OURS]
        echo("ours (nominal) untimely: " + (", ".join(m["untimely"]) or "none"))
        echo("ours (nominal) missed: " + (", ".join(m["missed_drives"]) or "none"))
        echo("ours (nominal) false warnings: " + (", ".join(m["false_warnings"]) or "none"))
        echo("ours (nominal) false warnings by the first WARNING's source (drives, by family):")
        for src, fams in m["false_warning_sources"].items():
            detail = ", ".join(f"{f} {n}" for f, n in fams.items())
            echo(f"  {src}: {sum(fams.values())} ({detail})")
    echo("")
    echo(
        "per lifting drive: road bank (rise/run, % toward the curve centre: superelevation; "
        "lane changes and straights: cross-slope, + left edge down), available lead and WARNING "
        "lead per algorithm (nominal), s"
    )
    echo(
        f"  {'drive':<28} {'trailer':<16} {'bank':>5} {'avail':>6} "
        + " ".join(f"{a:>16}" for a in ALGORITHMS)
    )
    for r in recs:
        if r.label != LIFTING:
            continue
        t_l = r.liftoff_time_s or 0.0
        av = q.available_lead_s(t_l, r.curvature_onsets_s)
        leads = []
        for alg in ALGORITHMS:
            ld = evals[r.spec.name]["results"][alg][SWEEPS[alg].index(NOMINAL[alg])]["lead"]
            leads.append("none" if ld is None else f"{ld:.2f}")
        tr = r.spec.preset.removeprefix("thesis-") + ("*" if r.spec.overrides else "")
        bank = f"{100 * math.tan(r.spec.bank_rad):+.1f}"
        echo(
            f"  {r.spec.name:<28} {tr:<16} {bank:>5} {av:6.2f} "
            + " ".join(f"{x:>16}" for x in leads)
        )
    if plots:
        _plots(recs, evals, metrics, out_dir)
        echo(f"\nplots: {out_dir / 'lead_cdf.png'}, {out_dir / 'timely_vs_false.png'}")
    return {"metrics": metrics, "nominal": nominal, "target_beats_peers": beats_all}


def _plots(
    recs: Sequence[DriveRecord], evals: dict[str, Any], metrics: dict[str, Any], out: Path
) -> None:
    ALGORITHMS = tuple(metrics)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    lift = [r for r in recs if r.label == LIFTING]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for alg in ALGORITHMS:
        i = SWEEPS[alg].index(NOMINAL[alg])
        leads = [evals[r.spec.name]["results"][alg][i]["lead"] for r in lift]
        x = np.sort([-1.0 if ld is None else ld for ld in leads])
        y = np.arange(1, x.size + 1) / max(x.size, 1)
        ax.step(x, y, where="post", label=alg)
    ax.axvline(2.5, color="k", ls=":", lw=1)
    ax.set_xlabel("WARNING lead before the plant's liftoff (s); -1 = no warning open")
    ax.set_ylabel("fraction of lifting drives")
    ax.set_title(f"Lead-time CDF, nominal thresholds ({len(lift)} lifting drives)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "lead_cdf.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for alg in ALGORITHMS:
        fw = [m["false_warning"] for m in metrics[alg]]
        tm = [m["timely"] for m in metrics[alg]]
        ax.plot(fw, tm, "o-", label=alg)
        i = SWEEPS[alg].index(NOMINAL[alg])
        ax.plot([fw[i]], [tm[i]], "k*", ms=10)
    ax.set_xlabel("benign drives with a WARNING (%)")
    ax.set_ylabel("lifting drives warned in time (%)")
    ax.set_title("Timely-warning vs false-warning rate as thresholds sweep (* nominal)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "timely_vs_false.png", dpi=110)
    plt.close(fig)


# ======================================================================================
# Main
# ======================================================================================
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m benchmarks.quality [--set heldout|dev]``."""
    ap = argparse.ArgumentParser(prog="quality", description=__doc__.splitlines()[0])
    ap.add_argument("--set", default="heldout", choices=("heldout", "dev"))
    ap.add_argument("-n", type=int, default=None, help="drives (default: the set's size)")
    ap.add_argument("--cache", default="out/quality-cache")
    ap.add_argument("--out", default="out/quality")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--param", action="append", default=[], help="ours: NAME=VALUE")
    ap.add_argument(
        "--algorithms", default=",".join(ALGORITHMS), help="comma-separated subset to run"
    )
    ap.add_argument(
        "--tyres",
        default="thesis",
        choices=TYRES,
        help="configured trailer: thesis idealisation, or + the spec's typical tyres",
    )
    args = ap.parse_args(argv)
    try:  # parsed and validated as liftoff-replay --param does (words included)
        parsed = parse_monitor_params(args.param)
    except ReplayError as exc:
        print(f"quality: {exc}", file=sys.stderr)
        return 2
    base_kw: dict[str, Any] = {
        n: getattr(parsed, n) for n in (kv.partition("=")[0].strip() for kv in args.param)
    }
    for ratio in SWEEPS[OURS]:  # the sweep moves every threshold: each point must be valid
        try:
            at_operating_point(ratio, MonitorParams(**base_kw))
        except ValueError as exc:
            print(
                f"quality: --param with the sweep's WARNING ratio {ratio}: {exc}", file=sys.stderr
            )
            return 2
    t0 = time.perf_counter()
    specs = sample_population(args.set, args.n)

    def progress(done: int, total: int, rec: DriveRecord) -> None:
        if done % 20 == 0 or done == total:
            print(f"  simulated {done}/{total} ({time.perf_counter() - t0:.0f} s)", flush=True)

    recs = run_population(specs, args.cache, args.processes, progress)
    t_sim = time.perf_counter() - t0
    c = counts(recs)
    lifting = [r for r in recs if r.label == LIFTING]
    long_ = sum(
        q.available_lead_s(r.liftoff_time_s or 0.0, r.curvature_onsets_s) >= 4.0 for r in lifting
    )
    diverged = sum(r.status == "diverged" for r in recs)
    print(
        f"{args.set} set: {len(recs)} drives: {c[LIFTING]} lifting ({long_} with an available "
        f"lead >= 4 s), {c[NEAR_MISS]} near misses, {c[BENIGN]} benign; {diverged} diverged; "
        f"simulation/cache {t_sim:.0f} s"
    )
    algs = tuple(a for a in args.algorithms.split(",") if a)
    unknown = [a for a in algs if a not in SWEEPS]
    if unknown:
        ap.error(f"unknown algorithms {unknown}; known: {', '.join(ALGORITHMS)}")
    jobs = [(meta_of(r), base_kw or None, algs, args.tyres) for r in recs]
    t1 = time.perf_counter()
    evals = evaluate_all(evaluate_drive, jobs, args.processes)
    t_eval = time.perf_counter() - t1
    out = Path(args.out) / (args.set if args.tyres == "thesis" else f"{args.set}-{args.tyres}")
    summary = report(recs, evals, out, not args.no_plots, algorithms=algs)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(
        json.dumps(
            {
                "set": args.set,
                "tyres": args.tyres,
                "counts": c,
                "lifting_available_ge_4": int(long_),
                "simulation_s": t_sim,
                "evaluation_s": t_eval,
                **summary,
            },
            indent=1,
            default=str,
        )
    )
    print(
        f"\nruntime: simulation/cache {t_sim:.0f} s, replays {t_eval:.0f} s, "
        f"total {time.perf_counter() - t0:.0f} s"
    )
    return 0


def meta_of(r: DriveRecord) -> dict[str, Any]:
    """A drive's record as the plain dict a spawned worker is sent (rebuilt there by
    ``liftoff_sim.population``)."""
    from dataclasses import asdict

    return asdict(r)


if __name__ == "__main__":
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.exit(main())

"""Monitor parameter sets side by side at ours' nominal point: the quick tuning loop.

``make quality`` replays every drive at each of ours' 14 swept thresholds; tuning one
parameter on the development set mostly needs the nominal point first, and a full sweep only
for the candidates.  This replays the same drives through the same offline core
(:func:`benchmarks.quality.run_levels`, the same configured trailer and table) at the nominal
WARNING ratio only, once per parameter set, so that a handful of sets costs about what one
sweep point does.

Run: ``.venv/bin/python -m benchmarks.quality_variants [--set dev] [--cache DIR] [-n N]
--variant LABEL:NAME=VALUE[,NAME=VALUE...] ...`` (values as ``liftoff-replay --param``
takes them).  The defaults are always the first row, ``defaults``.  Printed per set: timely,
>= 2.5 s with >= 4 s available, missed, benign drives with a WARNING (and by minimum-load
band), near misses with an ADVISORY, the untimely drives; then, against the defaults, the
benign drives newly warned and spared and the lifting drives newly untimely and timely.
``--json PATH`` writes the same, per set.  Tune on the development set only (issue 9); the
trade-off over the whole sweep is ``make quality QUALITY_ARGS="--set dev --param ..."``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from benchmarks.quality import (
    NOMINAL,
    OURS,
    TYRES,
    configured_trailer,
    drive_row,
    evaluate_all,
    make_monitor,
    meta_of,
    metrics_of_rows,
    read_inputs,
    run_levels,
)
from liftoff_model.table import build_table
from liftoff_sim.population import run_population, sample_population
from liftoff_warning.monitor import MonitorParams
from liftoff_warning.replay.cli import ReplayError, parse_monitor_params
from liftoff_warning.service import banks_for

DEFAULTS = "defaults"

Variant = tuple[str, dict[str, Any]]


def parse_variant(text: str) -> Variant:
    """``LABEL:NAME=VALUE[,NAME=VALUE...]`` -> (label, parsed parameters); validated as
    ``liftoff-replay --param`` validates (name, range, the parameters' relations)."""
    label, sep, rest = text.partition(":")
    label = label.strip()
    words = [w.strip() for w in rest.split(",") if w.strip()]
    if not sep or not label or not words:
        raise ReplayError(f"--variant {text!r}: expected LABEL:NAME=VALUE[,NAME=VALUE...]")
    if label == DEFAULTS:
        raise ReplayError(f"--variant {text!r}: the label {DEFAULTS!r} is the defaults' row")
    parsed = parse_monitor_params(words)
    names = [w.partition("=")[0].strip() for w in words]
    return label, {n: getattr(parsed, n) for n in names}


def evaluate_variants(job: tuple[dict[str, Any], list[Variant], str]) -> dict[str, Any]:
    """Every parameter set on one drive at the nominal point: ``make quality``'s row each."""
    meta, variants, tyres = job
    from liftoff_sim.population import _record_from_meta

    rec = _record_from_meta(meta)
    trailer = configured_trailer(rec, tyres)
    table = build_table(trailer)
    msgs = read_inputs(rec.bag)
    tables: dict[tuple[float, ...] | None, Any] = {None: table}  # by bank axis, built once
    results: dict[str, Any] = {}
    for label, kw in variants:
        base = MonitorParams(**kw) if kw else None
        banks = banks_for(base.bank_source) if base is not None else None
        if banks not in tables:
            tables[banks] = build_table(trailer, banks_rad=banks)
        monitor = make_monitor(OURS, NOMINAL[OURS], tables[banks], base)
        results[label] = drive_row(run_levels(monitor, msgs), rec.liftoff_time_s)
    return {"name": rec.spec.name, "results": results}


def metrics_of(recs: Sequence[Any], evals: dict[str, Any], label: str) -> dict[str, Any]:
    """``make quality``'s nominal-point metrics of one parameter set."""

    def row(r: Any) -> dict[str, Any]:
        out: dict[str, Any] = evals[r.spec.name]["results"][label]
        return out

    return metrics_of_rows(recs, row, NOMINAL[OURS])


def report(recs: Sequence[Any], evals: dict[str, Any], labels: Sequence[str]) -> dict[str, Any]:
    """Print the table and the differences against the defaults; returns both, per set."""
    out: dict[str, Any] = {}
    print(
        "\nset              timely  >=2.5s|avail>=4  missed  benign WARN  by min load "
        "(20-40/40-60/60-80/>=80 %)  near-miss ADV  untimely"
    )
    for label in labels:
        m = metrics_of(recs, evals, label)
        bands = "/".join(f"{w}" for _lo, _hi, _n, w in m["false_warning_by_min_load"])
        print(
            f"{label:16s} {m['timely']:5.1f}%  {m['lead_ge_2_5_avail_ge_4']:14.1f}%  "
            f"{m['missed']:5.1f}%  {m['false_warning']:9.1f}% ({len(m['false_warnings'])})"
            f"  {bands:>36s}  {m['near_miss_advisory']:12.1f}%  {', '.join(m['untimely'])}"
        )
        out[label] = {"metrics": m}
    base = out[DEFAULTS]["metrics"]
    for label in labels[1:]:
        m = out[label]["metrics"]
        diff = {
            "benign_newly_warned": sorted(set(m["false_warnings"]) - set(base["false_warnings"])),
            "benign_spared": sorted(set(base["false_warnings"]) - set(m["false_warnings"])),
            "newly_untimely": sorted(set(m["untimely"]) - set(base["untimely"])),
            "newly_timely": sorted(set(base["untimely"]) - set(m["untimely"])),
        }
        out[label]["against_defaults"] = diff
        print(f"\n{label} against {DEFAULTS}:")
        for key, names in diff.items():
            print(f"  {key.replace('_', ' ')} ({len(names)}): {', '.join(names) or '-'}")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m benchmarks.quality_variants --variant LABEL:NAME=VALUE``."""
    ap = argparse.ArgumentParser(prog="quality_variants", description=__doc__.splitlines()[0])
    ap.add_argument("--set", default="dev", choices=("heldout", "dev"))
    ap.add_argument("-n", type=int, default=None, help="drives (default: the set's size)")
    ap.add_argument("--cache", default="out/quality-cache")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument(
        "--variant",
        action="append",
        default=[],
        help="LABEL:NAME=VALUE[,NAME=VALUE...] (repeatable; the defaults always come first)",
    )
    ap.add_argument("--tyres", default="thesis", choices=TYRES)
    ap.add_argument("--json", default=None, help="write the metrics per set to this file")
    args = ap.parse_args(argv)
    try:  # every set checked before anything is simulated
        variants: list[Variant] = [(DEFAULTS, {})] + [parse_variant(v) for v in args.variant]
    except ReplayError as exc:
        print(f"quality_variants: {exc}", file=sys.stderr)
        return 2
    labels = [label for label, _ in variants]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        print(f"quality_variants: --variant labels repeated: {', '.join(dup)}", file=sys.stderr)
        return 2
    recs = run_population(sample_population(args.set, args.n), args.cache, args.processes, None)
    print(f"{args.set} set: {len(recs)} drives; {len(variants)} parameter sets at ours' nominal")
    jobs = [(meta_of(r), variants, args.tyres) for r in recs]
    evals = evaluate_all(evaluate_variants, jobs, args.processes)
    out = report(recs, evals, labels)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"set": args.set, "sets": dict(variants), **out}, f, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``liftoff-fleet``: replay many drives on Dask and write a fleet report.

::

    liftoff-fleet bags/ -o out/fleet                       # a directory: its *.mcap
    liftoff-fleet 'drives/**/*.mcap' --trailer-map trailers.csv -o out/fleet --workers 8
    liftoff-fleet s3://bucket/drives/ -o out/fleet --scheduler tcp://host:8786

Exit codes: 0 every drive replayed, 1 the run finished but some drives have an error (their
rows say which), 2 a user error (no files, bad CSV, bad --param ...), 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from liftoff_warning.cliargs import add_param_argument

PROG = "liftoff-fleet"


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (``liftoff-fleet: error: ...``), exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {message} (see {PROG} --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Replay every drive (rosbag2 MCAP) through the offline liftoff monitor "
        "as Dask tasks; write drives.parquet, events.parquet and report.html.",
        epilog="Inputs: files, directories (their *.mcap), globs (expanded here; ** recurses) "
        "or fsspec URLs. A rerun skips drives already done with the same file, trailer, "
        "parameters and model version. Exit codes: 0 ok, 1 some drives failed (see their "
        "rows), 2 user error, 130 interrupted.",
    )
    p.add_argument("inputs", nargs="+", metavar="PATH_OR_GLOB")
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--trailer", metavar="PRESET|FILE.toml|TABLE.json", help="one trailer for every drive"
    )
    g.add_argument(
        "--trailer-map",
        metavar="FILE.csv",
        help="CSV with columns glob,trailer: first glob matching the path or file name wins",
    )
    add_param_argument(p, "monitor parameter (as liftoff-replay --param)")
    p.add_argument("--topic-map", metavar="ROLE=TOPIC,...", help="as liftoff-replay --topic-map")
    p.add_argument("--heartbeat", type=float, default=1.0, metavar="S", help="as liftoff-replay")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="connect to this Dask scheduler (tcp://host:8786)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the CPU count); ignored with --scheduler",
    )
    p.add_argument("--force", action="store_true", help="recompute drives already done")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    return p


def _fail(msg: str) -> int:
    print(f"{PROG}: error: {' '.join(str(msg).split())}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # usage errors (2) and --help (0) as a return code
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return _run(args)
    except KeyboardInterrupt:
        print(
            f"{PROG}: interrupted (finished drives are in the part files; rerun resumes)",
            file=sys.stderr,
        )
        return 130


def _run(args: argparse.Namespace) -> int:
    from liftoff_warning.fleet.adapter import DEFAULT_PRESET, FleetUserError

    try:
        plan = prepare(
            args.inputs,
            trailer=args.trailer,
            trailer_map=args.trailer_map,
            params=args.params,
            topic_map=args.topic_map,
            heartbeat_period_s=args.heartbeat,
            default_trailer=DEFAULT_PRESET,
        )
        if args.workers is not None and args.workers < 1:
            raise FleetUserError(f"--workers {args.workers}: must be at least 1")
        out = Path(args.output)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FleetUserError(f"-o {out}: {exc.strerror or exc}") from None
    except FleetUserError as exc:
        return _fail(str(exc))
    workers = args.workers or max(1, os.cpu_count() or 1)
    try:
        result = run_fleet(
            plan,
            out,
            workers=workers,
            scheduler=args.scheduler,
            force=args.force,
            progress=None if args.quiet else "auto",
        )
    except FleetUserError as exc:
        return _fail(str(exc))
    stats = result["stats"]
    if not args.quiet:
        print(
            f"{PROG}: {stats.total} drives ({stats.computed} replayed, {stats.cached} already "
            f"done), {stats.errors} with errors, in {stats.wall_s:.1f} s; "
            f"{out / 'report.html'}"
        )
    return 1 if result["errors"] else 0


class Plan:
    """The drives of a run and what they share (everything checked before any task)."""

    def __init__(self, specs: list[Any], trailers: dict[str, Any], opts: Any, settings: dict):
        self.specs = specs
        self.trailers = trailers
        self.opts = opts
        self.settings = settings


def prepare(
    inputs: Sequence[str],
    *,
    trailer: str | None = None,
    trailer_map: str | None = None,
    params: Sequence[str] = (),
    topic_map: str | None = None,
    heartbeat_period_s: float = 1.0,
    default_trailer: str | None = None,
) -> Plan:
    """Expand inputs, parse parameters, load trailers, compute cache keys.

    Raises
    ------
    FleetUserError
        One line naming the argument, CSV line or parameter at fault.
    """
    from dataclasses import replace

    from liftoff_warning.fleet import adapter, store
    from liftoff_warning.fleet import inputs as inp
    from liftoff_warning.fleet.tasks import DriveSpec, RunOptions
    from liftoff_warning.monitor import MonitorParams
    from liftoff_warning.service import banks_for

    if not heartbeat_period_s > 0:
        raise adapter.FleetUserError("--heartbeat must be positive")
    mparams = adapter.parse_params(params)
    adapter.check_topic_map(topic_map)
    rows = inp.read_trailer_map(trailer_map) if trailer_map else None
    found = inp.expand_inputs(inputs)
    one = trailer or default_trailer or adapter.DEFAULT_PRESET
    pdict = adapter.params_dict(mparams)
    specs: list[DriveSpec] = []
    trailers: dict[str, adapter.LoadedTrailer] = {}
    for f in found:
        t = inp.match_trailer(f, rows) if rows is not None else one
        err = ""
        if t is None:
            err = f"no row of --trailer-map {trailer_map} matches {f.path}"
            t = ""
        elif t not in trailers:
            trailers[t] = adapter.load_trailer_table(t, banks_for(mparams.bank_source))
        key = store.cache_key(
            f.path,
            f.size,
            f.mtime,
            t,
            pdict,
            topic_map=topic_map,
            heartbeat_period_s=heartbeat_period_s,
        )
        specs.append(DriveSpec(f.path, f.name, f.size, f.mtime, t, key, err))
    opts = RunOptions(mparams, topic_map, heartbeat_period_s)
    settings = {
        "params": pdict,
        "defaults": adapter.params_dict(replace(MonitorParams())),
        "heartbeat_period_s": heartbeat_period_s,
        "topic_map": topic_map,
        "model_version": adapter.MODEL_VERSION,
        "trailers": {k: v.label for k, v in trailers.items()},
    }
    return Plan(specs, trailers, opts, settings)


def run_fleet(
    plan: Plan,
    outdir: str | os.PathLike[str],
    *,
    workers: int = 2,
    scheduler: str | None = None,
    client: Any = None,
    force: bool = False,
    progress: str | None = "auto",
    window: int | None = None,
    batch: int | None = None,
    rss_every: int = 0,
    report: bool = True,
) -> dict[str, Any]:
    """Run a prepared plan: tasks, part files, then the combined outputs and the report.

    ``client``: an existing :class:`distributed.Client` (tests, benchmarks); otherwise one is
    made (a loopback LocalCluster, or ``scheduler``) and closed at the end.
    """
    from liftoff_warning.fleet import aggregate
    from liftoff_warning.fleet import report as rep
    from liftoff_warning.fleet.adapter import FleetUserError
    from liftoff_warning.fleet.runner import Progress, make_client, run_drives
    from liftoff_warning.fleet.store import PartStore

    out = Path(outdir)
    store = PartStore(out)
    if force:
        for s in plan.specs:
            store.path(s.key).unlink(missing_ok=True)
    own = client is None
    cluster = None
    if own:
        try:
            client, cluster = make_client(scheduler, workers)
        except OSError as exc:
            raise FleetUserError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    bar = None
    if progress == "auto":
        bar = Progress(len(plan.specs))
    try:
        stats = run_drives(
            client,
            plan.specs,
            plan.trailers,
            plan.opts,
            store,
            window=window,
            batch=batch,
            progress=bar,
            rss_every=rss_every,
        )
    finally:
        if bar is not None:
            bar.close()
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    t0 = time.perf_counter()
    summary = aggregate.combine(store.iter_loaded([s.key for s in plan.specs]), out)
    summary.settings = plan.settings
    stats_doc = {
        "total": stats.total,
        "computed": stats.computed,
        "cached": stats.cached,
        "errors": stats.errors,
        "lost": stats.lost,
        "workers": stats.workers,
        "wall_s": stats.wall_s,
        "rclpy_on_workers": stats.rclpy_on_workers,
    }
    aggregate.write_summary(summary, stats_doc, out)
    if report:
        (out / "report.html").write_text(rep.render(summary), encoding="utf-8")
    return {
        "stats": stats,
        "summary": summary,
        "errors": summary.errors,
        "combine_s": time.perf_counter() - t0,
    }


if __name__ == "__main__":
    sys.exit(main())

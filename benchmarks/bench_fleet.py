"""Benchmark ``liftoff-fleet``: Dask scaling, overhead against a plain loop, 10k-drive memory.

In one run, on copies (hard links) of the bundled bags in a temporary directory:

* the single-process loop of ``replay_offline`` over ``--drives`` drives (as
  ``liftoff-replay --json`` runs each: no series) - the baseline;
* the fleet run (``run_fleet``: tasks, part files; cluster start-up with a warm-up replay
  on each worker, and the final Parquet/report step, timed separately) with a loopback
  LocalCluster of 1 and of 2 workers;
  targets: 2-worker / 1-worker throughput >= 1.7x, 1 worker / loop >= 0.9x;
* ``--big`` drives (default 10,000: hard links of one short excerpt of a bundled drive, so
  that the run takes minutes, not hours) on 2 workers, sampling the RSS of this process
  (client + the LocalCluster's scheduler, which runs in it) every 500 drives: it must not
  grow with the number of drives (bounded submission window); ``--noop N`` measures the
  same loop with no-op tasks, i.e. what distributed itself grows by.

Each timing is the best of ``--repeat`` runs, the three kinds interleaved.  Run:
``python -m benchmarks.bench_fleet [--drives 40] [--big 10000] [--repeat 2]``.  Starts no DDS;
listens on 127.0.0.1 only.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from liftoff_warning.bagio import BagWriter, iter_raw, list_topics
from liftoff_warning.fleet.cli import prepare, run_fleet
from liftoff_warning.fleet.runner import make_client
from liftoff_warning.monitor import MonitorParams
from liftoff_warning.replay import replay_offline
from liftoff_warning.service import load_liftoff_table

BAGS = Path(__file__).resolve().parents[1] / "bags"
MiB = 1024 * 1024


def link_drives(n: int, dest: Path, sources: list[Path]) -> list[Path]:
    """``n`` drives in ``dest``: hard links (copies if links fail) cycling over ``sources``."""
    dest.mkdir(parents=True, exist_ok=True)
    out = []
    for i in range(n):
        src = sources[i % len(sources)]
        p = dest / f"{i:05d}-{src.name}"
        try:
            os.link(src, p)
        except OSError:
            shutil.copy2(src, p)
        out.append(p)
    return out


def excerpt(src: Path, dest: Path, start_s: float, dur_s: float) -> Path:
    """A valid rosbag2 MCAP with ``dur_s`` seconds of ``src`` from ``start_s`` (all topics)."""
    infos = list_topics(src)
    msgs = list(iter_raw(src, [t.topic for t in infos]))
    t0 = msgs[0].log_time_ns + int(start_s * 1e9)
    t1 = t0 + int(dur_s * 1e9)
    with BagWriter(dest) as w:
        for t in infos:
            w.add_topic(t.topic, t.type_name, t.qos or "sensor")
        for m in msgs:
            if t0 <= m.log_time_ns < t1:
                w.write_raw(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
    return dest


LOOP_CPU: list[float] = []


def loop_baseline(paths: list[Path], tables: dict[str, object]) -> float:
    t0 = time.perf_counter()
    c0 = time.process_time()
    for p in paths:
        lt = tables["thesis-unloaded" if "unloaded" in p.name else "thesis-loaded"]
        replay_offline(p, lt.table, MonitorParams(), keep_series=False)  # type: ignore[attr-defined]
    LOOP_CPU.append(time.process_time() - c0)
    return time.perf_counter() - t0


def _cpu() -> float:
    import psutil

    t = psutil.Process().cpu_times()
    return float(t.user + t.system)


def fleet_once(drives: Path, tmap: Path, out: Path, workers: int, **kw: object) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    client, cluster = make_client(None, workers)
    client.run(_warm, str(WARM_BAG))  # imports and first-replay caches, on every worker
    t_start = time.perf_counter() - t0
    try:
        plan = prepare([str(drives)], trailer_map=str(tmap))
        w0 = client.run(_cpu)
        c0 = _cpu()
        res = run_fleet(plan, out, client=client, progress=None, **kw)  # type: ignore[arg-type]
        res["client_cpu_s"] = _cpu() - c0
        w1 = client.run(_cpu)
        res["worker_cpu_s"] = sum(w1[k] - w0[k] for k in w1)
        res["worker_rss"] = client.run(lambda: __import__("psutil").Process().memory_info().rss)
    finally:
        client.close()
        cluster.close()
    res["startup_s"] = t_start
    return res


WARM_BAG = BAGS / "double-lane-change-loaded-left.mcap"


def _warm(path: str) -> None:
    from liftoff_warning.fleet import tasks  # noqa: F401 - the worker's imports

    replay_offline(path, load_liftoff_table("thesis-loaded").table, keep_series=False)


def _noop(i: int) -> dict[str, object]:
    return {"i": i, "pad": "x" * 2000}


def noop_rss(n: int, window: int = 8) -> list[tuple[int, int]]:
    """RSS of this process over ``n`` no-op tasks, same bounded as_completed loop: what the
    distributed client + scheduler alone grow by (the baseline for the 10k-drive figure)."""
    from distributed import as_completed

    client, cluster = make_client(None, 2)
    out = []
    try:
        it = iter(range(n))
        first = [client.submit(_noop, i, key=f"noop-{i}", pure=False) for i in range(window)]
        for _ in range(window):
            next(it)
        ac = as_completed(first)
        for done, f in enumerate(ac, start=1):
            f.result()
            f.release()
            k = next(it, None)
            if k is not None:
                ac.add(client.submit(_noop, k, key=f"noop-{k}", pure=False))
            if done % 1000 == 0:
                out.append((done, rss()))
    finally:
        client.close()
        cluster.close()
    return out


def rss() -> int:
    import psutil

    return int(psutil.Process().memory_info().rss)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--drives", type=int, default=40)
    ap.add_argument("--big", type=int, default=10_000, help="drives of the memory run (0: skip)")
    ap.add_argument("--excerpt-s", type=float, default=3.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--noop", type=int, default=0, help="also: RSS over N no-op tasks")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-fleet-"))
    try:
        tmap = tmp / "trailers.csv"
        tmap.write_text("glob,trailer\n*unloaded*,thesis-unloaded\n*,thesis-loaded\n")
        sources = sorted(BAGS.glob("*.mcap"))
        paths = link_drives(args.drives, tmp / "drives", sources)
        tables = {t: load_liftoff_table(t) for t in ("thesis-loaded", "thesis-unloaded")}
        msgs = sum(sum(t.message_count for t in list_topics(p)) for p in paths)
        print(
            f"{len(paths)} drives (hard links of the {len(sources)} bundled bags), "
            f"{msgs} messages, {os.cpu_count()} CPUs"
        )
        loop_baseline(paths[:3], tables)  # warm-up (imports, caches)
        LOOP_CPU.clear()
        # Interleaved (loop, 1 worker, 2 workers; repeated): on a shared machine the load
        # drifts over minutes, and each figure is the best of its runs in the same conditions.
        loops: list[float] = []
        runs: dict[int, dict] = {}
        for _ in range(args.repeat):
            loops.append(loop_baseline(paths, tables))
            for w in (1, 2):
                r = fleet_once(tmp / "drives", tmap, tmp / f"out{w}", w)
                if w not in runs or r["stats"].wall_s < runs[w]["stats"].wall_s:
                    runs[w] = r
        base = min(loops)
        print(
            f"  single-process loop of replay_offline: {base:6.2f} s  "
            f"({len(paths) / base:5.2f} drives/s; runs {', '.join(f'{x:.2f}' for x in loops)})"
        )
        for w in (1, 2):
            best = runs[w]
            st = best["stats"]
            print(
                f"  liftoff-fleet, {w} worker{'s' if w > 1 else ' '}:         "
                f"{st.wall_s:6.2f} s  ({len(paths) / st.wall_s:5.2f} drives/s; cluster "
                f"start {best['startup_s']:.1f} s, Parquet + report {best['combine_s']:.2f} s;"
                f" {st.errors} errors)"
            )
        t1, t2 = runs[1]["stats"].wall_s, runs[2]["stats"].wall_s
        n = len(paths)
        print(
            f"  CPU per drive: loop {min(LOOP_CPU) / n * 1000:.0f} ms; fleet, 1 worker: task "
            f"{runs[1]['worker_cpu_s'] / n * 1000:.0f} ms + client/scheduler "
            f"{runs[1]['client_cpu_s'] / n * 1000:.0f} ms; 2 workers: tasks "
            f"{runs[2]['worker_cpu_s'] / n * 1000:.0f} ms + client/scheduler "
            f"{runs[2]['client_cpu_s'] / n * 1000:.0f} ms (includes the final step)"
        )
        print(f"  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs (shared machine)")
        print(f"  2 workers / 1 worker throughput: {t1 / t2:.2f}x (target >= 1.7x)")
        print(f"  1 worker / single-process loop:  {base / t1:.2f}x (target >= 0.9x)")
        with_startup = base / (t1 + runs[1]["startup_s"] + runs[1]["combine_s"])
        print(f"  (1 worker incl. cluster start-up and the final step: {with_startup:.2f}x)")
        if args.big:
            short = excerpt(
                BAGS / "ramp-too-fast-loaded-left.mcap", tmp / "excerpt.mcap", 8.0, args.excerpt_s
            )
            big = tmp / "big"
            link_drives(args.big, big, [short])
            print(
                f"\n{args.big} drives: hard links of a {args.excerpt_s:g} s excerpt "
                f"({short.stat().st_size // 1024} KiB) of ramp-too-fast-loaded-left, 2 workers"
            )
            rss0 = rss()
            r = fleet_once(big, tmap, tmp / "outbig", 2, rss_every=500)
            st = r["stats"]
            samples = st.rss_samples
            print(
                f"  run {st.wall_s:.1f} s ({args.big / st.wall_s:.1f} drives/s), {st.errors} "
                f"errors; Parquet + report {r['combine_s']:.1f} s"
            )
            print(
                f"  client+scheduler RSS before the cluster {rss0 / MiB:.0f} MiB; during the "
                "run (drives done: MiB):"
            )
            print("   " + ", ".join(f"{n}: {b / MiB:.0f}" for n, b in samples))
            if len(samples) >= 4:
                a = samples[1]
                b = samples[-1]
                slope = (b[1] - a[1]) / max(b[0] - a[0], 1) * 1000 / 1024
                print(
                    f"  growth from {a[0]} to {b[0]} drives: {(b[1] - a[1]) / MiB:+.1f} MiB "
                    f"({slope:+.1f} KiB per 1,000 drives)"
                )
            print(
                f"  after the final step: {rss() / MiB:.0f} MiB (rows of all drives in memory);"
                f" workers {', '.join(f'{v / MiB:.0f}' for v in r['worker_rss'].values())} MiB"
            )
            parts = sum(f.stat().st_size for f in (tmp / "outbig" / "parts").iterdir())
            print(
                f"  part files: {parts / MiB:.0f} MiB; report.html "
                f"{(tmp / 'outbig' / 'report.html').stat().st_size / MiB:.1f} MiB"
            )
        if args.noop:
            samples = noop_rss(args.noop)
            a, b = samples[0], samples[-1]
            print(
                f"\n{args.noop} no-op tasks, same windowed loop (bare distributed): RSS "
                f"{a[1] / MiB:.0f} MiB at {a[0]} -> {b[1] / MiB:.0f} MiB at {b[0]} "
                f"({(b[1] - a[1]) / max(b[0] - a[0], 1) * 1000 / 1024:+.1f} KiB per 1,000)"
            )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

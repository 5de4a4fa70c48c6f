"""Run drives as Dask tasks: a local cluster or a real scheduler, bounded submission.

* Default: a :class:`distributed.LocalCluster` on 127.0.0.1 only, ``processes=True``,
  ``n_workers`` worker processes with one thread each, no dashboard (the scheduler's and
  workers' small HTTP servers for health checks also listen on 127.0.0.1, on free ports).
* ``scheduler="tcp://host:8786"``: a :class:`distributed.Client` to that scheduler (its
  workers need this package installed and read access to the drives' paths or URLs).
* A task replays a *batch* of up to ``batch`` drives (default: :func:`batch_size`, 1-4, so
  that every worker still has several tasks ahead of it); fewer tasks mean fewer scheduler
  round trips per drive.  At most ``window`` tasks are in flight (``as_completed`` refilled
  as results arrive), so the scheduler's and the client's memory do not grow with the
  number of drives; each drive's result is written to its part file and dropped as soon as
  its task returns.  A task that fails as a whole (a lost worker) gives an error row for
  each drive of its batch.
* Trailer tables are built once on the client and scattered (one copy per worker).
* The local cluster's workers run without Dask's statistical profiler (it costs ~10 % of
  the replay's CPU) and with 32 MiB glibc trim and mmap thresholds (distributed's 64 KiB
  trim threshold makes every replay chunk page-fault anew); a real cluster's workers keep
  their own configuration (set ``distributed.worker.profile.enabled: false`` and
  ``distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_`` /
  ``MALLOC_MMAP_THRESHOLD_`` there for the same).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, TextIO

from liftoff_warning.fleet.adapter import LoadedTrailer
from liftoff_warning.fleet.store import PartStore
from liftoff_warning.fleet.tasks import DriveSpec, RunOptions, error_result, run_batch


@dataclass
class RunStats:
    """What a run did: drives submitted (computed), read back from parts, failed."""

    total: int = 0
    computed: int = 0
    cached: int = 0
    errors: int = 0
    lost: int = 0  # tasks whose worker died or which could not be run (error rows)
    rclpy_on_workers: bool = False
    wall_s: float = 0.0
    workers: int = 0
    rss_samples: list[tuple[int, int]] = field(default_factory=list)


class Progress:
    """One-line progress bar on a TTY (stderr); silent otherwise."""

    def __init__(self, total: int, stream: TextIO | None = None, enabled: bool | None = None):
        self.stream = stream or sys.stderr
        self.total = total
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.last = 0.0
        self.t0 = time.monotonic()
        self.shown = False

    def __call__(self, done: int, errors: int) -> None:
        if not self.enabled or self.total <= 0:
            return
        now = time.monotonic()
        if now - self.last < 0.2 and done < self.total:
            return
        self.last = now
        frac = done / self.total
        rate = done / max(now - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else 0.0
        bar = "#" * int(frac * 30)
        self.stream.write(
            f"\rliftoff-fleet [{bar:<30}] {done}/{self.total} drives, {errors} errors, "
            f"{rate:.1f}/s, ETA {eta:.0f} s "
        )
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


#: glibc's trim and mmap thresholds in the local cluster's workers (see :func:`make_client`).
WORKER_TRIM_BYTES = 32 << 20


def make_client(scheduler: str | None, workers: int) -> tuple[Any, Any]:
    """(client, cluster or None): a loopback LocalCluster, or a client to ``scheduler``."""
    import dask
    from distributed import Client

    if scheduler:
        return Client(scheduler, timeout="20s"), None
    # The workers' statistical profiler samples every thread's stack every 10 ms: ~10 % of a
    # replay's CPU (benchmarks/bench_fleet.py), and nobody reads it without a dashboard. distributed
    # starts workers with MALLOC_TRIM_THRESHOLD_=64 KiB (freed memory goes back to the OS at once);
    # a replay frees and re-allocates its chunk arrays for every chunk, so each chunk page-faults
    # again: 3x the minor faults, and 30 bundled drives as 30 tasks on one worker took 8.2-8.7 s
    # against 7.4-7.5 s in one process; with 32 MiB, 7.7 s. A finished drive's memory above 32 MiB
    # still goes back.  Setting a trim threshold also freezes glibc's mmap threshold at 128 KiB (its
    # dynamic raise is off once any threshold is set), so every array >= 128 KiB is mmapped and
    # page-faults anew: the mmap threshold is set to 32 MiB too (replay of the 15 bundled drives,
    # one process, best of 3: trim only 3.83 s and 13,099 minor faults per pass; both 3.70 s and 0;
    # neither 3.76 s). The event-loop health tick (20 ms) and the system monitor (0.5 s; it feeds a
    # dashboard there is none of) cost an idle worker 2.6 % of a core; at 200 ms and 2 s, 1.0 % (a
    # blocked loop is still reported after 3 s).  The nannies hand this config to the worker
    # processes they start.
    with dask.config.set(
        {
            "distributed.worker.profile.enabled": False,
            "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": WORKER_TRIM_BYTES,
            "distributed.nanny.pre-spawn-environ.MALLOC_MMAP_THRESHOLD_": WORKER_TRIM_BYTES,
            "distributed.admin.tick.interval": "200ms",
            "distributed.admin.system-monitor.interval": "2s",
        }
    ):
        return _local_client(workers)


def _local_client(workers: int) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_port=0,
        worker_dashboard_address=None,
        # the scheduler's HTTP server (health/metrics; no dashboard) on a free loopback port
        scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
        silence_logs=40,
    )
    return Client(cluster), cluster


def _rss() -> int:
    try:
        import psutil

        return int(psutil.Process(os.getpid()).memory_info().rss)
    except Exception:  # psutil missing: no memory samples
        return 0


#: Largest number of drives per task (see :func:`batch_size`).
MAX_BATCH = 4


def batch_size(drives: int, workers: int) -> int:
    """Drives per task: as many as keep >= 8 tasks per worker, between 1 and MAX_BATCH."""
    return max(1, min(MAX_BATCH, drives // (8 * max(1, workers))))


def run_drives(
    client: Any,
    specs: list[DriveSpec],
    trailers: Mapping[str, LoadedTrailer],
    opts: RunOptions,
    store: PartStore,
    *,
    window: int | None = None,
    batch: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    rss_every: int = 0,
) -> RunStats:
    """Replay every spec not already in ``store``; write each result as it arrives.

    ``specs`` with ``error`` set (no trailer match, unreadable) are stored as error rows
    without a task.  Returns the run's counts; the results are in the part files.
    """
    from distributed import as_completed

    t0 = time.perf_counter()
    stats = RunStats(total=len(specs))
    nworkers = max(1, sum(client.nthreads().values()))
    stats.workers = nworkers
    window = window or max(8, 4 * nworkers)
    todo: list[DriveSpec] = []
    done = 0
    for spec in specs:
        if spec.error:
            res = error_result(spec, spec.error, transient=True)  # not cached: cheap to redo
            store.save(res)
            stats.errors += 1
            done += 1
            if on_result:
                on_result(res)
        elif store.has(spec.key):
            stats.cached += 1
            done += 1
        else:
            todo.append(spec)
    if progress:
        progress(done, stats.errors)
    needed = sorted({s.trailer for s in todo})
    scattered = {
        name: client.scatter(trailers[name], broadcast=len(todo) > nworkers, hash=False)
        for name in needed
    }
    opts_f = client.scatter(opts, broadcast=len(todo) > nworkers, hash=False)
    batch = batch or batch_size(len(todo), nworkers)
    batches = iter([todo[i : i + batch] for i in range(0, len(todo), batch)])
    by_key: dict[str, list[DriveSpec]] = {}

    def submit_next() -> Any | None:
        group = next(batches, None)
        if group is None:
            return None
        fut = client.submit(
            run_batch,
            group,
            {name: scattered[name] for name in {s.trailer for s in group}},
            opts_f,
            key=f"drives-{group[0].key}-{len(group)}",
            pure=False,
            retries=0,
        )
        by_key[fut.key] = group
        return fut

    first = [f for f in (submit_next() for _ in range(window)) if f is not None]
    ac = as_completed(first)
    for fut in _iter(ac):
        group = by_key.pop(fut.key)
        try:
            results = fut.result()
        except Exception as exc:  # KilledWorker, cancelled, lost connection: error rows
            msg = f"task failed: {type(exc).__name__}: {exc}"
            results = [error_result(spec, msg, transient=True) for spec in group]
            stats.lost += len(group)
        fut.release()
        for res in results:
            store.save(res)
            stats.computed += 1
            stats.rclpy_on_workers |= bool(res.get("rclpy_loaded"))
            if res["row"].get("error"):
                stats.errors += 1
            done += 1
            if on_result:
                on_result(res)
            if rss_every and done % rss_every == 0:
                stats.rss_samples.append((done, _rss()))
        del results
        nxt = submit_next()
        if nxt is not None:
            ac.add(nxt)
        if progress:
            progress(done, stats.errors)
    stats.wall_s = time.perf_counter() - t0
    return stats


def _iter(ac: Iterable[Any]) -> Iterator[Any]:
    yield from ac

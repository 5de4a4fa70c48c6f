"""Benchmark ``liftoff_warning.replay.replay_offline`` against a raw ``mcap`` read.

Writes a synthetic drive (``--minutes``; TwistStamped speed 50 Hz + Imu 100 Hz, curves and
straights so that the monitor runs all its branches), then times in the same process:

* raw ``mcap`` ``make_reader(f).iter_messages()`` (no decoding) - the baseline;
* ``bagio.iter_inputs`` (the fast path the replay reads with), for reference;
* the monitor alone on pre-decoded inputs (the floor: the core's own cost);
* ``replay_offline`` without and with ``-o`` output.

and prints msg/s and ratios to the baseline (target: replay >= 1.0x).  ``--memory`` writes
an hour-long drive and measures the peak RSS of ``replay_offline`` in a child process
(``resource.getrusage``; target < 300 MB).

Run: ``python -m benchmarks.bench_replay [--minutes 10] [--memory]``.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

# Benchmarks start no DDS, but they import rclpy: keep any traffic on this machine.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 150))

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.bench_bagio import imu_cdr, raw_mcap, twist_cdr
from liftoff_model import build_table, load_trailer
from liftoff_model.table import LiftoffTable
from liftoff_warning import samples
from liftoff_warning.bagio import BagWriter, iter_inputs, read_inputs
from liftoff_warning.monitor import LiftoffMonitor
from liftoff_warning.replay import replay_offline

SPEED, IMU = "/vehicle/speed", "/trailer/imu"
T0 = 1_700_000_000_000_000_000
IMU_PERIOD = 10_000_000  # 100 Hz; speed every second IMU sample (50 Hz)


def drive(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed (m/s) and curvature (1/m): 90 s cycles of straights, bends and a tight curve."""
    ph = 2 * math.pi * t
    kappa = (1 / 220.0) * np.sin(ph / 90.0) ** 3 + (1 / 60.0) * np.maximum(
        0.0, np.sin(ph / 45.0 + 1.0)
    ) ** 8
    speed = 17.0 + 5.0 * np.sin(ph / 70.0) + 0.05 * np.sin(ph * 1.3)
    return speed, kappa


def make_drive(path: Path, seconds: float) -> int:
    """Write ``seconds`` of drive (IMU 100 Hz, speed 50 Hz); return the message count."""
    n = int(seconds * 100)
    t = np.arange(n) * (IMU_PERIOD * 1e-9)
    v, k = drive(t)
    roll = 0.03 * v * v * k  # about the loaded trailer's roll per lateral acceleration
    qx, qw = np.sin(roll / 2), np.cos(roll / 2)
    yaw = v * k
    count = 0
    with BagWriter(path) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped", "sensor")
        w.add_topic(IMU, "sensor_msgs/msg/Imu", "sensor")
        for i, (vi, x, ww, wz) in enumerate(
            zip(v.tolist(), qx.tolist(), qw.tolist(), yaw.tolist(), strict=True)
        ):
            ts = T0 + i * IMU_PERIOD
            if i % 2 == 0:
                w.write_raw(SPEED, twist_cdr(ts, vi), ts)
                count += 1
            w.write_raw(IMU, imu_cdr(ts, (x, 0.0, 0.0, ww), (0.0, 0.0, wz)), ts + 1000)
            count += 1
    return count


def monitor_only(path: Path) -> int:
    """The core's own cost: inputs decoded beforehand, then fed in log-time order."""
    data = read_inputs(path, {"speed": SPEED, "imu": IMU})
    sp, im = data["speed"], data["imu"]
    role, row = data.merged_order()
    cols = [sp.values.tolist(), im.values.tolist()]
    stamps = [sp.stamp_ns.tolist(), im.stamp_ns.tolist()]
    codes = (samples.SPEED, samples.IMU)
    table = _table()
    m = LiftoffMonitor(table)
    feed = samples.feed
    t0 = time.perf_counter()
    for r, j in zip(role.tolist(), row.tolist(), strict=True):
        feed(m, codes[r], stamps[r][j], cols[r][j])
    _MONITOR_ONLY_S[0] = time.perf_counter() - t0
    return len(role)


_MONITOR_ONLY_S = [0.0]
_TABLE: list[LiftoffTable] = []


def _table() -> LiftoffTable:
    if not _TABLE:
        _TABLE.append(build_table(load_trailer("thesis-loaded")))
    return _TABLE[0]


def _timed(fn: Callable[[], int]) -> tuple[float, int]:
    t0 = time.perf_counter()
    n = fn()
    return time.perf_counter() - t0, n


def _child_peak(path: Path, output: Path | None) -> tuple[int, float, float, float]:
    """(inputs, RSS after imports MB, peak RSS MB, seconds) of replay_offline in a child."""
    code = (
        "import resource, sys, time\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parents[1])!r})\n"
        "from liftoff_model import build_table, load_trailer\n"
        "from liftoff_warning.replay import replay_offline\n"
        "table = build_table(load_trailer('thesis-loaded'))\n"
        "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "t0 = time.perf_counter()\n"
        f"r = replay_offline({str(path)!r}, table, output={str(output) if output else None!r})\n"
        "dt = time.perf_counter() - t0\n"
        "peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "assert r.error is None, r.error\n"
        "print(r.inputs_total, base / 1024, peak / 1024, dt)\n"
    )
    env = dict(os.environ)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
    ).stdout.split()
    return int(out[0]), float(out[1]), float(out[2]), float(out[3])


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; exit code 1 if a target is missed."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="drive length for throughput")
    ap.add_argument("--repeat", type=int, default=2, help="best of N runs per reader")
    ap.add_argument("--memory", action="store_true", help="peak RSS over a one-hour drive")
    args = ap.parse_args(argv)
    ok = True
    table = _table()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "drive_0.mcap"
        t0 = time.perf_counter()
        n_msgs = make_drive(path, args.minutes * 60.0)
        print(
            f"wrote {args.minutes:g} min drive: {n_msgs:,} messages "
            f"({path.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.1f} s"
        )

        def best(fn: Callable[[], int]) -> tuple[float, int]:
            return min(_timed(fn) for _ in range(args.repeat))

        base_t, base_n = best(lambda: raw_mcap(path))
        base = base_n / base_t

        def row(label: str, t: float, n: int) -> float:
            ratio = (n / t) / base
            print(f"{label:<34} {n:>9,} msgs {t:7.2f} s {n / t:>10,.0f} msg/s   ratio {ratio:.3f}x")
            return ratio

        print(
            f"{'raw mcap iter_messages (baseline)':<34} {base_n:>9,} msgs {base_t:7.2f} s "
            f"{base:>10,.0f} msg/s"
        )
        t, n = best(lambda: sum(len(b) for b in iter_inputs(path, {"speed": SPEED, "imu": IMU})))
        row("bagio iter_inputs (read only)", t, n)
        best(lambda: monitor_only(path))
        row("monitor alone (pre-decoded)", _MONITOR_ONLY_S[0], base_n)
        t, n = best(lambda: replay_offline(path, table, keep_series=False).inputs_total)
        ratio = row("replay_offline, no output", t, n)
        t_full, n = best(lambda: replay_offline(path, table).inputs_total)
        row("replay_offline + series", t_full, n)
        out = Path(tmp) / "out_0.mcap"
        t, n = best(lambda: replay_offline(path, table, output=out).inputs_total)
        row("replay_offline + series + -o OUT", t, n)
        print(
            f"RATIO replay/raw mcap: {ratio:.3f}x (target >= 1.0x); "
            f"replay/monitor-alone: {_MONITOR_ONLY_S[0] / t_full:.2f}x"
        )
        ok &= ratio >= 1.0

        if args.memory:
            hour = Path(tmp) / "hour_0.mcap"
            t0 = time.perf_counter()
            n_hour = make_drive(hour, 3600.0)
            print(
                f"one-hour drive: {n_hour:,} messages ({hour.stat().st_size / 1e6:.1f} MB) "
                f"in {time.perf_counter() - t0:.1f} s"
            )
            for label, o in (("no output", None), ("-o OUT.mcap", Path(tmp) / "hour_out.mcap")):
                n, base_mb, peak, dt = _child_peak(hour, o)
                print(
                    f"  replay_offline {label:<12} {n:,} inputs in {dt:.1f} s; RSS after "
                    f"imports {base_mb:.0f} MB, PEAK RSS {peak:.0f} MB (target < 300 MB)"
                )
                ok &= peak < 300
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"(this process peak RSS {own:.0f} MB)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark liftoff_warning.bagio readers against raw ``mcap`` iteration.

Writes a bag with ``--messages`` messages on three topics (TwistStamped speed at 100 Hz and
two Imu at 100 Hz, like an hour-long drive at 100 Hz), then times, in the same process:

* raw ``mcap`` ``make_reader(f).iter_messages()`` (records only, no decoding) - the baseline;
* ``read_inputs`` (numpy arrays per role), ``iter_inputs`` (column batches),
  ``iter_input_records`` (one tuple per message);
* optionally ``iter_decoded`` (mcap_ros2) on a slice, for reference.

Prints msg/s and the ratio to the baseline. ``--memory`` also measures peak RSS of
streaming and of ``read_inputs`` over a one-hour bag in child processes.

Run: ``python -m benchmarks.bench_bagio`` or ``python benchmarks/bench_bagio.py --help``.
"""

from __future__ import annotations

import argparse
import os
import resource
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from liftoff_warning.bagio import BagWriter, iter_input_records, iter_inputs, read_inputs

TOPICS = {"speed": "/vehicle/twist", "imu": "/imu/tractor", "imu_trailer": "/imu/trailer"}
T0 = 1_700_000_000_000_000_000
PERIOD = 10_000_000  # 100 Hz


def _header(t_ns: int, frame: bytes) -> bytes:
    s = frame + b"\x00"
    head = struct.pack("<iII", t_ns // 1_000_000_000, t_ns % 1_000_000_000, len(s)) + s
    return head + b"\x00" * (-len(head) % 8)


def twist_cdr(t_ns: int, vx: float) -> bytes:
    """TwistStamped CDR (little endian), frame ``base_link``."""
    return b"\x00\x01\x00\x00" + _header(t_ns, b"base_link") + struct.pack("<6d", vx, 0, 0, 0, 0, 0)


def imu_cdr(
    t_ns: int, q: tuple[float, float, float, float], w: tuple[float, float, float]
) -> bytes:
    """Imu CDR (little endian), frame ``imu_link``."""
    cov = (0.0,) * 9
    body = struct.pack("<4d9d3d9d3d9d", *q, *cov, *w, *cov, 0.0, 0.0, 9.81, *cov)
    return b"\x00\x01\x00\x00" + _header(t_ns, b"imu_link") + body


def make_bag(path: Path, n_messages: int, compression: str = "zstd") -> None:
    """Write ``n_messages`` round-robin over the three topics, 100 Hz each."""
    with BagWriter(path, compression=compression) as w:  # type: ignore[arg-type]
        w.add_topic(TOPICS["speed"], "geometry_msgs/msg/TwistStamped", "sensor")
        w.add_topic(TOPICS["imu"], "sensor_msgs/msg/Imu", "sensor")
        w.add_topic(TOPICS["imu_trailer"], "sensor_msgs/msg/Imu", "sensor")
        for i in range(n_messages):
            k, j = divmod(i, 3)
            t = T0 + k * PERIOD + j * 1000
            if j == 0:
                w.write_raw(TOPICS["speed"], twist_cdr(t, 20.0 + 0.001 * k), t)
            else:
                a = 0.0001 * k
                w.write_raw(
                    TOPICS["imu" if j == 1 else "imu_trailer"],
                    imu_cdr(t, (0.0, 0.0, a, 1.0), (0.0, 0.01 * j, a)),
                    t,
                )


def _timed(fn) -> tuple[float, int]:
    t0 = time.perf_counter()
    n = fn()
    return time.perf_counter() - t0, n


def raw_mcap(path: Path) -> int:
    """Baseline: iterate records with the mcap library (no decoding)."""
    from mcap.reader import make_reader

    n = 0
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages():
            n += 1
    return n


def fast_arrays(path: Path) -> int:
    d = read_inputs(path, TOPICS)
    return sum(len(s) for s in d.series.values())


def fast_batches(path: Path) -> int:
    return sum(len(b) for b in iter_inputs(path, TOPICS))


def fast_records(path: Path) -> int:
    n = 0
    for _ in iter_input_records(path, TOPICS):
        n += 1
    return n


def raw_cdr(path: Path) -> int:
    from liftoff_warning.bagio import iter_raw

    n = 0
    for _ in iter_raw(path):
        n += 1
    return n


def decoded_slice(path: Path, limit: int) -> int:
    from liftoff_warning.bagio import iter_decoded

    n = 0
    for _ in iter_decoded(path):
        n += 1
        if n >= limit:
            break
    return n


def _child_peak(mode: str, path: Path) -> float:
    """Peak RSS (MB) of a fresh interpreter reading ``path`` in ``mode``."""
    code = (
        "import resource, sys\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parents[1])!r})\n"
        "from benchmarks.bench_bagio import TOPICS\n"
        "from liftoff_warning.bagio import iter_inputs, read_inputs\n"
        "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        f"p = {str(path)!r}\n"
        f"if {mode!r} == 'stream':\n"
        "    n = sum(len(b) for b in iter_inputs(p, TOPICS))\n"
        "else:\n"
        "    d = read_inputs(p, TOPICS); n = sum(len(s) for s in d.series.values())\n"
        "peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "print(n, base / 1024, peak / 1024)\n"
    )
    env = dict(os.environ)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
    ).stdout.split()
    print(
        f"  {mode:<6}: {int(out[0]):,} msgs, RSS after imports {float(out[1]):.0f} MB, "
        f"peak {float(out[2]):.0f} MB"
    )
    return float(out[2])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--messages", type=int, default=500_000)
    ap.add_argument("--compression", default="zstd", choices=["zstd", "lz4", "none"])
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs per reader")
    ap.add_argument("--decoded", type=int, default=20_000, help="mcap_ros2 slice (0: skip)")
    ap.add_argument("--memory", action="store_true", help="peak RSS over a 1 h, 100 Hz bag")
    ap.add_argument("--keep", type=Path, help="write the bag here instead of a temp dir")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        path = args.keep or Path(tmp) / "bench_0.mcap"
        t0 = time.perf_counter()
        make_bag(path, args.messages, args.compression)
        print(
            f"wrote {args.messages:,} messages ({path.stat().st_size / 1e6:.1f} MB, "
            f"{args.compression}) in {time.perf_counter() - t0:.1f} s"
        )

        def best(fn) -> tuple[float, int]:
            runs = [_timed(lambda: fn(path)) for _ in range(args.repeat)]
            return min(runs)

        base_t, base_n = best(raw_mcap)
        base_rate = base_n / base_t
        print(
            f"{'raw mcap iter_messages':<28} {base_n:>9,} msgs {base_t:7.3f} s "
            f"{base_rate:>10,.0f} msg/s   (baseline)"
        )
        ratios = {}
        for label, fn in [
            ("read_inputs (arrays)", fast_arrays),
            ("iter_inputs (batches)", fast_batches),
            ("iter_input_records (tuples)", fast_records),
        ]:
            t, n = best(fn)
            assert n == base_n, (label, n, base_n)
            ratios[label] = (n / t) / base_rate
            print(
                f"{label:<28} {n:>9,} msgs {t:7.3f} s {n / t:>10,.0f} msg/s   "
                f"ratio {ratios[label]:.2f}x"
            )
        t, n = best(raw_cdr)
        print(
            f"{'iter_raw (CDR bytes, ref.)':<28} {n:>9,} msgs {t:7.3f} s {n / t:>10,.0f} msg/s   "
            f"ratio {(n / t) / base_rate:.2f}x"
        )
        if args.decoded:
            t, n = _timed(lambda: decoded_slice(path, args.decoded))
            print(
                f"{'iter_decoded (mcap_ros2)':<28} {n:>9,} msgs {t:7.3f} s "
                f"{n / t:>10,.0f} msg/s   ratio {(n / t) / base_rate:.2f}x"
            )
        worst = min(ratios.values())
        print(f"RATIO fast/raw (worst of the fast paths): {worst:.2f}x (target >= 0.5x)")

        if args.memory:
            hour = 3 * 100 * 3600
            mpath = Path(tmp) / "hour_0.mcap"
            make_bag(mpath, hour, args.compression)
            print(
                f"one hour at 100 Hz x 3 topics: {hour:,} messages, "
                f"{mpath.stat().st_size / 1e6:.1f} MB"
            )
            peaks = {m: _child_peak(m, mpath) for m in ("stream", "arrays")}
            print(
                f"PEAK RSS stream {peaks['stream']:.0f} MB, arrays {peaks['arrays']:.0f} MB "
                "(target < 300 MB)"
            )
        own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"(this process peak RSS {own:.0f} MB)")
    return 0 if worst >= 0.5 else 1


if __name__ == "__main__":
    raise SystemExit(main())

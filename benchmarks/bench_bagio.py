"""Benchmark liftoff_warning.bagio's hand-written readers against the ``mcap`` library.

The fair baseline for each reader is the ``mcap`` library doing the same job with the same
output (see ``lib_*`` below): ``make_reader(f, validate_crcs=True).iter_messages(topics=...)``
plus the SAME struct decode of the same fields (``_fast.FAST_LAYOUTS``: TwistStamped stamp +
``twist.linear.x``; Imu stamp + orientation, the three covariance[0] flags, angular velocity,
linear acceleration) into the same numpy columns. Both run in the same process, over

* the bundled bags in ``bags/`` (all of them, one after the other), and
* a long synthetic drive (``--minutes``, default 60: TwistStamped 50 Hz + Imu 100 Hz),

and the result is reported as ratios ``library time / hand-written time`` per component:

* ``inputs``: ``iter_inputs`` (what the replay and ``read_inputs`` use);
* ``raw``: ``iter_raw`` (CDR bytes; the replay's ``-o`` copy of the inputs);
* ``topics``: ``list_topics`` (summary only);
* ``decoded``: ``iter_decoded`` vs ``iter_decoded_messages`` with mcap_ros2's factory.

Outputs are checked equal before anything is timed. ``--memory`` also measures peak RSS of
streaming and of ``read_inputs`` over a one-hour bag in child processes.

Run: ``python -m benchmarks.bench_bagio`` (``--minutes 60 --repeat 3``).

The same ``lib_*`` readers drive the fuzz comparison: with ``LIFTOFF_BAGIO_LIBRARY_PATH=1``,
``pytest -p benchmarks.bench_bagio tests/test_fuzz_replay.py`` makes the replay read through
them (see ``pytest_configure``).
"""

from __future__ import annotations

import argparse
import array
import os
import resource
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from liftoff_warning.bagio import (
    FAST_LAYOUTS,
    BagError,
    BagWriter,
    InputBatch,
    RawMessage,
    TopicInfo,
    iter_decoded,
    iter_inputs,
    iter_raw,
    list_topics,
)
from liftoff_warning.bagio._fast import FastLayout, SchemaMismatch, check_schema
from liftoff_warning.bagio._yaml import qos_preset_of

REPO = Path(__file__).resolve().parents[1]
TOPICS = {"speed": "/vehicle/twist", "imu": "/imu/tractor", "imu_trailer": "/imu/trailer"}
BUNDLED_TOPICS = {"speed": "/vehicle/speed", "imu": "/trailer/imu"}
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


def make_drive(path: Path, minutes: float, compression: str = "zstd") -> int:
    """A long drive on the bundled bags' topics: speed 50 Hz, trailer IMU 100 Hz."""
    n = int(minutes * 60 * 100)
    count = 0
    with BagWriter(path, compression=compression) as w:  # type: ignore[arg-type]
        w.add_topic(BUNDLED_TOPICS["speed"], "geometry_msgs/msg/TwistStamped", "sensor")
        w.add_topic(BUNDLED_TOPICS["imu"], "sensor_msgs/msg/Imu", "sensor")
        for i in range(n):
            t = T0 + i * PERIOD
            a = 0.02 * np.sin(i * 1e-3)
            if i % 2 == 0:
                w.write_raw(BUNDLED_TOPICS["speed"], twist_cdr(t, 17.0 + a), t)
                count += 1
            w.write_raw(BUNDLED_TOPICS["imu"], imu_cdr(t, (a, 0.0, 0.0, 1.0), (0.0, 0.0, a)), t + 1)
            count += 1
    return count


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


# ------------------------------------------------------------------ the library baseline
# The same outputs as bagio's hand-written readers, built on the ``mcap`` library's reader
# (``make_reader(f, validate_crcs=True).iter_messages(topics=...)``) plus the SAME struct
# decode of the same fields (``_fast.FAST_LAYOUTS``) into the same numpy columns. Library
# exceptions become BagError after everything yielded before them, so the fuzz suite can run
# the replay on this path (``pytest -p benchmarks.bench_bagio tests/test_fuzz_replay.py``
# with LIFTOFF_BAGIO_LIBRARY_PATH=1) and show what the library alone does with damaged bags.
_HEAD = struct.Struct("<iII")
_HEAD_BE = struct.Struct(">iII")
_LIB_BATCH = 8192


def _lib_error(path: Any, exc: BaseException) -> BagError:
    if isinstance(exc, BagError):
        return exc
    return BagError(f"{type(exc).__name__}: {exc}", path=str(path))


def _lib_infos(summary: Any) -> list[TopicInfo]:
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    by_topic: dict[str, TopicInfo] = {}
    for cid, ch in summary.channels.items():
        sc = summary.schemas.get(ch.schema_id)
        qos = ch.metadata.get("offered_qos_profiles", "")
        n = counts.get(cid, 0) + (by_topic[ch.topic].message_count if ch.topic in by_topic else 0)
        by_topic[ch.topic] = TopicInfo(
            ch.topic,
            sc.name if sc else "",
            n,
            ch.message_encoding,
            sc.encoding if sc else "",
            ch.metadata.get("topic_type_hash", ""),
            qos,
            qos_preset_of(qos),
            sc.data.decode("utf-8", "replace") if sc else "",
        )
    return [by_topic[k] for k in sorted(by_topic)]


def lib_list_topics(
    path: Any, *, scan: bool = False, validate_crcs: bool = True
) -> list[TopicInfo]:
    """``list_topics`` on the library: ``get_summary()`` (statistics counts)."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh, validate_crcs=validate_crcs).get_summary()
            if summary is None:
                raise BagError("no summary section", path=str(path))
            return _lib_infos(summary)
    except Exception as exc:
        raise _lib_error(path, exc) from None


def lib_iter_raw(
    path: Any, topics: Iterable[str] | None = None, *, validate_crcs: bool = True
) -> Iterator[RawMessage]:
    """``iter_raw`` on the library's ``iter_messages``."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh, validate_crcs=validate_crcs)
            want = None if topics is None else list(topics)
            for sc, ch, m in reader.iter_messages(topics=want):
                name = sc.name if sc else ""
                yield RawMessage(ch.topic, name, m.log_time, m.publish_time, m.data)
    except BagError:
        raise
    except Exception as exc:
        raise _lib_error(path, exc) from None


def lib_iter_decoded(path: Any, topics: Iterable[str] | None = None) -> Iterator[Any]:
    """``iter_decoded`` on the library: ``iter_decoded_messages`` with mcap_ros2's factory."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        want = None if topics is None else list(topics)
        yield from reader.iter_decoded_messages(topics=want)


def _lib_layout(sc: Any, ch: Any, role: str) -> FastLayout:
    if ch.message_encoding != "cdr":
        raise BagError(f"topic {ch.topic!r} (role {role!r}) is not cdr", topic=ch.topic)
    if sc is None or sc.encoding != "ros2msg":
        raise BagError(f"topic {ch.topic!r} (role {role!r}) has no ros2msg schema", topic=ch.topic)
    layout = FAST_LAYOUTS.get(sc.name)
    if layout is None:
        raise BagError(f"topic {ch.topic!r} has type {sc.name!r}", topic=ch.topic)
    try:
        check_schema(layout, sc.name, sc.data.decode("utf-8"))
    except (SchemaMismatch, UnicodeDecodeError) as exc:
        raise BagError(f"topic {ch.topic!r}: schema {sc.name!r}: {exc}", topic=ch.topic) from None
    return layout


def lib_iter_inputs(
    path: Any, topics: Mapping[str, str], *, validate_crcs: bool = True
) -> Iterator[InputBatch]:
    """``iter_inputs`` on the library: ``iter_messages(topics=...)`` + the same struct decode."""
    from mcap.reader import make_reader

    roles = tuple(topics)
    topic_role = {t: i for i, t in enumerate(topics.values())}
    layouts: list[FastLayout | None] = [None] * len(roles)
    width = max(len(lay.fields) for lay in FAST_LAYOUTS.values())
    chan: dict[int, tuple[int, Any, Any, int]] = {}

    def columns(logs: Any, rs: Any, stamps: Any, vals: list[Any]) -> InputBatch:
        t = np.frombuffer(logs, dtype=np.int64)
        r = np.frombuffer(rs, dtype=np.int8)
        v = np.full((len(t), width), np.nan)
        for i, arr in enumerate(vals):
            lay = layouts[i]
            if len(arr) and lay is not None:
                v[r == i, : len(lay.fields)] = np.frombuffer(arr, np.float64).reshape(
                    -1, len(lay.fields)
                )
        fields = tuple(lay.fields if lay else () for lay in layouts)
        types = tuple(lay.type_name if lay else "" for lay in layouts)
        return InputBatch(roles, fields, types, t, r, np.frombuffer(stamps, np.int64), v)

    new = array.array
    logs, rs, stamps = new("q"), new("b"), new("q")
    vals = [new("d") for _ in roles]
    err: BagError | None = None
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh, validate_crcs=validate_crcs)
            summary = reader.get_summary()
            if summary is not None:
                present = {c.topic for c in summary.channels.values()}
                for role, topic in topics.items():
                    if topic not in present:
                        raise BagError(f"topic {topic!r} (role {role!r}) not in bag", topic=topic)
                for ch in summary.channels.values():
                    if ch.topic in topic_role:
                        i = topic_role[ch.topic]
                        layouts[i] = _lib_layout(summary.schemas.get(ch.schema_id), ch, roles[i])
            for sc, ch, m in reader.iter_messages(topics=list(topics.values())):
                spec = chan.get(ch.id)
                if spec is None:
                    i = topic_role[ch.topic]
                    lay = layouts[i] or _lib_layout(sc, ch, roles[i])
                    layouts[i] = lay
                    spec = chan[ch.id] = (i, lay.le.unpack_from, lay.be.unpack_from, lay.need)
                i, le, be, need = spec
                data = m.data
                if data[1] == 1:
                    sec, nsec, flen = _HEAD.unpack_from(data, 4)
                    unpack = le
                else:
                    sec, nsec, flen = _HEAD_BE.unpack_from(data, 4)
                    unpack = be
                voff = 4 + ((flen + 19) & -8)
                if voff + need > len(data):
                    raise BagError(f"Message on {ch.topic!r} too short", topic=ch.topic)
                logs.append(m.log_time)
                rs.append(i)
                stamps.append(sec * 1_000_000_000 + nsec)
                vals[i].extend(unpack(data, voff))
                if len(logs) >= _LIB_BATCH:
                    yield columns(logs, rs, stamps, vals)
                    logs, rs, stamps = new("q"), new("b"), new("q")
                    vals = [new("d") for _ in roles]
    except Exception as exc:  # deliver what was decoded before the fault, then raise
        err = _lib_error(path, exc)
    if len(logs):
        yield columns(logs, rs, stamps, vals)
    if err is not None:
        raise err


def install_library_path(on: bool = True) -> None:
    """Make the replay read through the library baseline (``on=False``: through bagio)."""
    import liftoff_warning.replay as replay

    replay.iter_inputs = lib_iter_inputs if on else iter_inputs  # type: ignore[assignment]
    replay.iter_raw = lib_iter_raw if on else iter_raw  # type: ignore[assignment]
    replay.list_topics = lib_list_topics if on else list_topics  # type: ignore[assignment]


def decoded_truncations() -> dict[str, dict[str, int]]:
    """``iter_decoded`` vs the library's ``iter_decoded_messages`` on truncated copies.

    Cuts at every chunk boundary and mid-chunk of the small bundled bag: counts the
    messages delivered before the fault (all messages of the complete chunks is right).
    """
    import importlib.util

    spec = importlib.util.spec_from_file_location("liftoff_fuzz_cases", FUZZ_CASES)
    assert spec is not None and spec.loader is not None
    fz = sys.modules.get(spec.name) or importlib.util.module_from_spec(spec)
    if spec.name not in sys.modules:
        sys.modules[spec.name] = fz
        spec.loader.exec_module(fz)
    data = (fz.BAGS / fz.SMALL).read_bytes()
    lay = fz.layout(data)
    tally: dict[str, dict[str, int]] = {"hand-written": {}, "library": {}}
    readers = {"hand-written": iter_decoded, "library": lib_iter_decoded}
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "cut.mcap"
        for cut in fz.truncation_points(lay, len(data), dense=False):
            p.write_bytes(data[:cut])
            for side, reader in readers.items():
                n, raised = 0, False
                try:
                    for _ in reader(p):
                        n += 1
                except Exception:
                    raised = True
                t = tally[side]
                t["cuts"] = t.get("cuts", 0) + 1
                t["messages delivered"] = t.get("messages delivered", 0) + n
                t["fault raised"] = t.get("fault raised", 0) + raised
    return tally


FUZZ_CASES = REPO / "tests" / "test_fuzz_replay.py"


def fuzz_compare() -> dict[str, dict[str, int]]:
    """Run the fuzz suite's truncation and bit-flip cases through the replay on both paths.

    A case is handled when it ends as tests/test_fuzz_replay.py requires: truncation keeps
    exactly the inputs of the complete chunks (or refuses an unreadable file); a flip is
    reported without crash or hang, and one after the data keeps every input. Also counted:
    outcomes whose fault message names a byte offset.
    """
    import importlib.util
    import re
    import zlib

    spec = importlib.util.spec_from_file_location("liftoff_fuzz_cases", FUZZ_CASES)
    assert spec is not None and spec.loader is not None
    fz = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = fz
    spec.loader.exec_module(fz)
    from liftoff_model import build_table, load_trailer

    table = build_table(load_trailer("thesis-loaded"))
    tally: dict[str, dict[str, int]] = {"hand-written": {}, "library": {}}

    def count(side: str, key: str) -> None:
        tally[side][key] = tally[side].get(key, 0) + 1

    with tempfile.TemporaryDirectory() as tmp:
        mutant, out = Path(tmp) / "m.mcap", Path(tmp) / "o.mcap"
        for name in (fz.SMALL, fz.LIFTOFF):
            data = (fz.BAGS / name).read_bytes()
            lay = fz.layout(data)
            base = fz.replay_offline(fz.BAGS / name, table)
            last_chunk_end = max(c.end for c in lay.chunks)
            cases: list[tuple[str, bytes, int | None, bool]] = []
            for cut in fz.truncation_points(lay, len(data), dense=True):
                cases.append(("truncation", data[:cut], lay.inputs_before(cut), False))
            seed = zlib.crc32(name.encode())
            for off, bit in fz.flip_offsets(lay, len(data), seed, structure=name == fz.SMALL):
                m = bytearray(data)
                m[off] ^= 1 << bit
                cases.append(("bit flip", bytes(m), None, off >= last_chunk_end))
            for side in tally:
                install_library_path(side == "library")
                for kind, blob, expected, after_data in cases:
                    mutant.write_bytes(blob)
                    count(side, f"{kind}: cases")
                    try:
                        o = fz.run_case(table, mutant, out)
                    except fz.CaseHang:
                        count(side, f"{kind}: HANG")
                        continue
                    except Exception:
                        count(side, f"{kind}: crashed (not BagError)")
                        continue
                    text = o.replay_error if o.result is None else o.result.error
                    if text and re.search(r"byte \d+", text):
                        count(side, f"{kind}: fault message names a byte offset")
                    r = o.result
                    if kind == "truncation":
                        ok = (r is None and expected == 0) or (
                            r is not None and r.error is not None and r.inputs_total == expected
                        )
                        if not ok and r is None:
                            count(side, "truncation: inputs before the fault lost (refused)")
                        elif not ok:
                            count(side, "truncation: wrong number of inputs kept")
                    elif r is None:
                        ok = True
                    elif r.error is None:
                        ok = False
                        count(side, "bit flip: not detected")
                    else:
                        ok = not after_data or r.inputs_total >= base.inputs_total
                        if not ok:
                            count(side, "bit flip: after the data, inputs lost")
                    count(
                        side, f"{kind}: handled as the suite requires" if ok else f"{kind}: FAILED"
                    )
        install_library_path(False)
    return tally


def pytest_configure(config: Any) -> None:
    """``pytest -p benchmarks.bench_bagio``: with LIFTOFF_BAGIO_LIBRARY_PATH=1, patch replay."""
    if os.environ.get("LIFTOFF_BAGIO_LIBRARY_PATH") == "1":
        install_library_path()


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


# ---------------------------------------------------------------------- the comparison
def _inputs(reader: Callable[..., Iterator[InputBatch]], path: Path, topics: Any) -> int:
    return sum(len(b) for b in reader(path, topics))


def _count(it: Iterable[Any]) -> int:
    n = 0
    for _ in it:
        n += 1
    return n


def _concat(batches: Iterable[InputBatch]) -> tuple[np.ndarray, ...]:
    bs = list(batches)
    return tuple(
        np.concatenate([getattr(b, f) for b in bs])
        for f in ("log_time_ns", "role_index", "stamp_ns", "values")
    )


def check_same_output(path: Path, topics: Mapping[str, str], decoded: int) -> None:
    """The library baseline gives exactly the hand-written readers' output."""
    ours, theirs = _concat(iter_inputs(path, topics)), _concat(lib_iter_inputs(path, topics))
    for a, b in zip(ours, theirs, strict=True):
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), path
    a_raw = [(m.topic, m.log_time_ns, m.data) for m in iter_raw(path)]
    b_raw = [(m.topic, m.log_time_ns, m.data) for m in lib_iter_raw(path)]
    assert a_raw == b_raw, path
    assert list_topics(path) == lib_list_topics(path), path
    for x, y, _ in zip(iter_decoded(path), lib_iter_decoded(path), range(decoded), strict=False):
        assert (x.topic, x.log_time_ns) == (y.channel.topic, y.message.log_time), path
        assert repr(x.message) == repr(y.decoded_message), path


def compare(paths: list[Path], topics: Mapping[str, str], repeat: int, decoded: int) -> dict:
    """Best-of-``repeat`` seconds over all ``paths``: {component: (ours, library, n)}."""

    def best(fn: Callable[[Path], int]) -> tuple[float, int]:
        runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            n = sum(fn(p) for p in paths)
            runs.append((time.perf_counter() - t0, n))
        return min(runs)

    cases = {
        "inputs": (
            lambda p: _inputs(iter_inputs, p, topics),
            lambda p: _inputs(lib_iter_inputs, p, topics),
        ),
        "raw": (lambda p: _count(iter_raw(p)), lambda p: _count(lib_iter_raw(p))),
        "topics": (lambda p: len(list_topics(p)), lambda p: len(lib_list_topics(p))),
        "decoded": (
            lambda p: _count(zip(iter_decoded(p), range(decoded), strict=False)),
            lambda p: _count(zip(lib_iter_decoded(p), range(decoded), strict=False)),
        ),
    }
    out = {}
    for name, (ours, lib) in cases.items():
        (t_ours, n_ours), (t_lib, n_lib) = best(ours), best(lib)
        assert n_ours == n_lib, (name, n_ours, n_lib)
        out[name] = (t_ours, t_lib, n_ours)
    return out


def _print(label: str, res: dict) -> None:
    print(f"{label}:")
    for name, (t_ours, t_lib, n) in res.items():
        print(
            f"  {name:<8} {n:>9,} items  hand-written {t_ours * 1e3:9.1f} ms  "
            f"library {t_lib * 1e3:9.1f} ms  RATIO library/hand-written {t_lib / t_ours:5.2f}x"
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=60.0, help="long synthetic drive")
    ap.add_argument("--compression", default="zstd", choices=["zstd", "lz4", "none"])
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs per reader")
    ap.add_argument("--decoded", type=int, default=2_000, help="messages per bag decoded")
    ap.add_argument("--memory", action="store_true", help="peak RSS over a 1 h, 100 Hz bag")
    ap.add_argument("--keep", type=Path, help="write the long drive here instead of a temp dir")
    ap.add_argument("--fuzz", action="store_true", help="only: fuzz cases on both paths")
    args = ap.parse_args(argv)
    if args.fuzz:
        for title, tally in (
            ("replay on the fuzz suite's truncations and bit flips", fuzz_compare()),
            ("iter_decoded on truncated copies of the small bag", decoded_truncations()),
        ):
            print(f"{title}:")
            for key in sorted({k for t in tally.values() for k in t}):
                cells = "  ".join(f"{s} {t.get(key, 0):>5}" for s, t in tally.items())
                print(f"  {key:<56} {cells}")
        return 0

    bundled = sorted((REPO / "bags").glob("*.mcap"))
    with tempfile.TemporaryDirectory() as tmp:
        path = args.keep or Path(tmp) / "drive_0.mcap"
        t0 = time.perf_counter()
        n = make_drive(path, args.minutes, args.compression)
        print(
            f"long drive: {args.minutes:g} min, {n:,} messages ({path.stat().st_size / 1e6:.1f} "
            f"MB, {args.compression}) written in {time.perf_counter() - t0:.1f} s"
        )
        for p in [*bundled, path]:
            check_same_output(p, BUNDLED_TOPICS, args.decoded)
        print("library baseline output == hand-written output (all bags)")
        _print(
            f"bundled bags ({len(bundled)} files)",
            compare(bundled, BUNDLED_TOPICS, args.repeat, args.decoded),
        )
        _print(
            f"long drive ({args.minutes:g} min)",
            compare([path], BUNDLED_TOPICS, args.repeat, args.decoded),
        )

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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

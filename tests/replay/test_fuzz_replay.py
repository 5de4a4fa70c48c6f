"""Fuzz of the MCAP reading path through the replay, on mutated copies of bundled bags.

Mutations (built in a temporary directory, one file at a time):

* truncation at every chunk boundary (each Chunk record's first and last byte + 1), inside
  every chunk (a third and two thirds in), at every record of the summary section and in
  the magic/header; on two bundled bags and on a copy of one re-chunked into ~20 chunks;
* single-bit flips at a stratified sample of offsets (one seeded random offset in each of
  ``FLIP_STRATA`` equal slices of the file), on the small bag also the structure: every
  top-level record's opcode and a length byte, every chunk header field, the magic;
* wrong schema text: another type's definition, a changed field type, reordered fields,
  missing dependencies, empty or non-UTF-8 text, unknown type name, other schema or
  message encodings (rewritten with the ``mcap`` writer, so the file itself is sound).

Every case runs :func:`liftoff_warning.replay.replay_offline` in-process (with ``-o`` output)
under a per-case timeout (a hang fails), and must end with the documented outcome: a
:class:`ReplayError` (nothing readable: exit code 2 from the CLI) or a result whose
``error`` names the fault, with everything read before it kept: for truncations exactly the
inputs of the complete chunks, evaluated exactly as in the intact bag (a prefix of its
series), and written to the output bag.  A handful run through the CLI in a subprocess:
exit code 2, one line on stderr, no traceback, the output MCAP readable with the margins of
the inputs read.  The counts are printed (``pytest -s`` or the terminal summary) and kept
in RELIABILITY.md.  ``LIFTOFF_FUZZ_STRATA`` raises the number of flip strata per bag.
"""

from __future__ import annotations

import os
import random
import re
import signal
import struct
import subprocess
import sys
import time
import zlib
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
import pytest
import zstandard
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from liftoff_model import build_table, load_trailer
from liftoff_model.table import LiftoffTable
from liftoff_warning.bagio import list_topics
from liftoff_warning.replay import MARGIN_TOPIC, ReplayError, ReplayResult, replay_offline

REPO = Path(__file__).resolve().parents[2]
BAGS = REPO / "bags"
SMALL = "double-lane-change-loaded-left.mcap"  # 2 chunks, 26 s, 3902 inputs
LIFTOFF = "ramp-too-fast-loaded-left.mcap"  # 4 chunks, 45 s, truth liftoff
INPUT_TOPICS = ("/vehicle/speed", "/trailer/imu")
FLIP_STRATA = int(os.environ.get("LIFTOFF_FUZZ_STRATA", "32"))
CASE_TIMEOUT_S = 30.0
RECHUNK_BYTES = 64 * 1024
MAGIC = b"\x89MCAP0\r\n"

#: What the tests tried and saw, per kind (printed at the end of the module).
TALLY: Counter[str] = Counter()


# -- bag structure (an independent top-level walker, not bagio) ---------------------------------
@dataclass(frozen=True)
class Record:
    offset: int
    opcode: int
    length: int

    @property
    def end(self) -> int:
        return self.offset + 9 + self.length


@dataclass(frozen=True)
class Layout:
    records: list[Record]
    chunk_inputs: dict[int, int]  # chunk offset -> input messages in it

    @property
    def chunks(self) -> list[Record]:
        return [r for r in self.records if r.opcode == 0x06]

    def inputs_before(self, cut: int) -> int:
        """Input messages in the chunks complete before byte ``cut``."""
        return sum(self.chunk_inputs[c.offset] for c in self.chunks if c.end <= cut)


def layout(data: bytes) -> Layout:
    assert data[:8] == MAGIC
    records: list[Record] = []
    pos = 8
    while pos + 9 <= len(data) - 8:
        op, length = struct.unpack_from("<BQ", data, pos)
        records.append(Record(pos, op, length))
        pos += 9 + length
        if op == 0x02:
            break
    channels: dict[int, str] = {}
    chunk_inputs: dict[int, int] = {}
    for r in records:
        body = data[r.offset + 9 : r.end]
        if r.opcode == 0x04:
            cid, _sid, n = struct.unpack_from("<HHI", body, 0)
            channels[cid] = body[8 : 8 + n].decode()
        if r.opcode != 0x06:
            continue
        (clen,) = struct.unpack_from("<I", body, 28)
        comp = body[32 : 32 + clen].decode()
        p = 32 + clen + 8
        usize = struct.unpack_from("<Q", body, 16)[0]
        raw = body[p:]
        inner = zstandard.ZstdDecompressor().decompress(raw, max_output_size=usize)
        assert comp == "zstd" and len(inner) == usize
        q, n = 0, 0
        while q < len(inner):
            op, length = struct.unpack_from("<BQ", inner, q)
            b = inner[q + 9 : q + 9 + length]
            if op == 0x04:
                cid, _sid, tl = struct.unpack_from("<HHI", b, 0)
                channels[cid] = b[8 : 8 + tl].decode()
            elif op == 0x05 and channels.get(struct.unpack_from("<H", b, 0)[0]) in INPUT_TOPICS:
                n += 1
            q += 9 + length
        chunk_inputs[r.offset] = n
    return Layout(records, chunk_inputs)


def rewrite(
    src: Path,
    dst: Path,
    *,
    chunk_size: int = 768 * 1024,
    schema: Callable[[str, bytes], tuple[str, str, bytes]] | None = None,
    message_encoding: Callable[[str, str], str] | None = None,
) -> None:
    """Copy a bag with the ``mcap`` writer (new chunking; optionally changed schemas)."""
    with open(src, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        metadata = list(reader.iter_metadata())
        with open(dst, "wb") as out:
            w = Writer(
                out,
                chunk_size=chunk_size,
                compression=CompressionType.ZSTD,
                enable_data_crcs=True,
            )
            w.start(profile="ros2", library="liftoff fuzz rewrite")
            sids: dict[int, int] = {}
            cids: dict[int, int] = {}
            for sc in summary.schemas.values():
                name, enc, text = (sc.name, sc.encoding, sc.data)
                if schema is not None:
                    name, enc, text = schema(sc.name, sc.data)
                sids[sc.id] = w.register_schema(name, enc, text)
            for ch in summary.channels.values():
                enc = ch.message_encoding
                if message_encoding is not None:
                    enc = message_encoding(ch.topic, enc)
                cids[ch.id] = w.register_channel(ch.topic, enc, sids[ch.schema_id], ch.metadata)
            for m in metadata:
                w.add_metadata(m.name, m.metadata)
            f.seek(0)
            for _sc, ch, msg in make_reader(f).iter_messages(log_time_order=True):
                w.add_message(cids[ch.id], msg.log_time, msg.data, msg.publish_time)
            w.finish()


# -- running a case -------------------------------------------------------------------------------
class CaseHang(BaseException):
    """A case ran past its timeout (a BaseException: no ``except Exception`` swallows it)."""


def _alarm(signum: int, frame: FrameType | None) -> None:
    raise CaseHang


@dataclass
class Outcome:
    result: ReplayResult | None
    replay_error: str | None
    output: Path


def run_case(table: LiftoffTable, bag: Path, out: Path) -> Outcome:
    """replay_offline with -o output under CASE_TIMEOUT_S (a hang raises CaseHang).

    An outer SIGALRM timer (pytest-timeout's) is put back afterwards, less the time used.
    """
    outer_left, _ = signal.getitimer(signal.ITIMER_REAL)
    t0 = time.monotonic()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT_S)
    try:
        try:
            res = replay_offline(bag, table, output=out)
            return Outcome(res, None, out)
        except ReplayError as exc:
            return Outcome(None, str(exc), out)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        if outer_left > 0:
            signal.setitimer(signal.ITIMER_REAL, max(outer_left - (time.monotonic() - t0), 1e-3))


def check_output(o: Outcome) -> None:
    """The output bag is a complete MCAP holding what the result says was written."""
    r = o.result
    assert r is not None
    counts = {t.topic: t.message_count for t in list_topics(o.output)}
    assert counts.get(MARGIN_TOPIC, 0) == r.margins_written == r.evaluations
    assert sum(counts.get(t, 0) for t in INPUT_TOPICS) == r.inputs_written == r.inputs_total


def assert_prefix(r: ReplayResult, base: ReplayResult) -> None:
    """Everything evaluated before the fault, exactly as in the intact bag."""
    s, b = r.series, base.series
    assert s is not None and b is not None
    n = len(s)
    assert n <= len(b)
    assert np.array_equal(s.stamp_s, b.stamp_s[:n])
    assert np.array_equal(s.level, b.level[:n])
    assert np.array_equal(s.valid, b.valid[:n])


@pytest.fixture(scope="module")
def table() -> LiftoffTable:
    return build_table(load_trailer("thesis-loaded"))


@dataclass
class Corpus:
    path: Path
    data: bytes
    layout: Layout
    base: ReplayResult


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory, table: LiftoffTable) -> dict[str, Corpus]:
    tmp = tmp_path_factory.mktemp("fuzz-corpus")
    rechunked = tmp / f"rechunked-{SMALL}"
    rewrite(BAGS / SMALL, rechunked, chunk_size=RECHUNK_BYTES)
    out: dict[str, Corpus] = {}
    for name, path in ((SMALL, BAGS / SMALL), (LIFTOFF, BAGS / LIFTOFF), ("rechunked", rechunked)):
        data = path.read_bytes()
        base = replay_offline(path, table)
        assert base.error is None
        out[name] = Corpus(path, data, layout(data), base)
    assert len(out["rechunked"].layout.chunks) >= 15
    assert out["rechunked"].base.inputs_total == out[SMALL].base.inputs_total
    return out


@pytest.fixture(scope="module", autouse=True)
def report(request: pytest.FixtureRequest) -> Iterator[None]:
    yield
    if TALLY:
        lines = [f"  {k}: {v}" for k, v in sorted(TALLY.items())]
        text = "fuzz of the MCAP reading path (cases tried / outcomes):\n" + "\n".join(lines)
        capture = request.config.pluginmanager.get_plugin("capturemanager")
        if capture is not None:  # shown even when the tests pass (as capsys.disabled())
            with capture.global_and_fixture_disabled():
                print("\n" + text)
        else:
            print(text)


def _mutant(tmp_path: Path, data: bytes | bytearray) -> Path:
    p = tmp_path / "mutant.mcap"
    p.write_bytes(bytes(data))
    return p


# -- truncation -----------------------------------------------------------------------------------
def truncation_points(lay: Layout, size: int, dense: bool) -> list[int]:
    """Every chunk boundary (a chunk's first byte, and the byte after its last), inside
    every chunk (``dense``: also its header, last byte, a third and two thirds in), the
    magic and header, and the summary section (DataEnd, summary start and middle, footer,
    closing magic)."""
    cuts = {0, 4, 8, 12, 17, 40}
    for c in lay.chunks:
        cuts |= {c.offset, c.offset + c.length // 2, c.end}
        if dense:
            cuts |= {c.offset + 1, c.offset + 9, c.end - 1}
            cuts |= {c.offset + c.length // 3, c.offset + 2 * c.length // 3}
    data_end = next(r for r in lay.records if r.opcode == 0x0F)
    footer = lay.records[-1]
    cuts |= {data_end.offset, data_end.offset + 5, data_end.end}
    cuts |= {(data_end.end + footer.offset) // 2, footer.offset, footer.offset + 10, footer.end}
    cuts |= {size - 4, size - 1}
    return sorted(c for c in cuts if 0 <= c < size)


@pytest.mark.parametrize("name", [SMALL, LIFTOFF, "rechunked"])
def test_truncation_keeps_what_was_read_before_the_fault(
    name: str, corpus: dict[str, Corpus], table: LiftoffTable, tmp_path: Path
) -> None:
    c = corpus[name]
    cuts = truncation_points(c.layout, len(c.data), dense=name != "rechunked")
    assert len(cuts) >= 3 * len(c.layout.chunks)
    for cut in cuts:
        o = run_case(table, _mutant(tmp_path, c.data[:cut]), tmp_path / "out.mcap")
        TALLY["truncation: cases"] += 1
        expected = c.layout.inputs_before(cut)
        if o.result is None:  # nothing readable: no topics to replay
            TALLY["truncation: ReplayError (exit 2), nothing readable"] += 1
            assert expected == 0, (cut, o.replay_error)
            assert re.search(r"truncated|not an MCAP file|empty|Header", o.replay_error or "")
            continue
        r = o.result
        TALLY["truncation: fault reported, inputs before it kept"] += 1
        assert r.error is not None, cut
        assert re.search(r"truncated|not an MCAP file|empty", r.error), (cut, r.error)
        assert r.inputs_total == expected, (cut, r.inputs_total, expected, r.error)
        assert_prefix(r, c.base)
        check_output(o)
        TALLY["truncation: inputs kept (sum)"] += r.inputs_total


# -- flipped bits ---------------------------------------------------------------------------------
def flip_offsets(lay: Layout, size: int, seed: int, structure: bool) -> list[tuple[int, int]]:
    """(offset, bit): one random offset in each of FLIP_STRATA slices of the file; with
    ``structure`` also every record's opcode (bit 1 too: MessageIndex 0x07 <-> Message 0x05)
    and a length byte, every chunk header field, the magic at both ends."""
    rng = random.Random(seed)
    out: set[tuple[int, int]] = set()
    for i in range(FLIP_STRATA):
        lo, hi = size * i // FLIP_STRATA, size * (i + 1) // FLIP_STRATA
        out.add((rng.randrange(lo, hi), rng.randrange(8)))
    if not structure:
        return sorted(out)
    data_end = next(r.offset for r in lay.records if r.opcode == 0x0F)
    for r in lay.records:
        out.add((r.offset, rng.randrange(8)))
        if r.offset <= data_end:  # data section (the summary is one CRC: a sample suffices)
            out.add((r.offset, 1))
            out.add((r.offset + 1 + rng.randrange(8), rng.randrange(8)))
        if r.opcode == 0x06:  # chunk header: times, sizes, CRC, compression, records length
            for field_at in (0, 8, 16, 24, 28, 32, 36):
                out.add((r.offset + 9 + field_at, rng.randrange(8)))
    for at in (0, 7, size - 1, size - 8):
        out.add((at, rng.randrange(8)))
    return sorted(out)


@pytest.mark.timeout(max(300, 60 + FLIP_STRATA))  # the extended run takes minutes
@pytest.mark.parametrize("name", [SMALL, LIFTOFF])
def test_flipped_bits_are_reported_and_never_crash_or_hang(
    name: str, corpus: dict[str, Corpus], table: LiftoffTable, tmp_path: Path
) -> None:
    c = corpus[name]
    failures: list[str] = []
    last_chunk_end = max(ch.end for ch in c.layout.chunks)
    seed = zlib.crc32(name.encode())
    for offset, bit in flip_offsets(c.layout, len(c.data), seed, structure=name == SMALL):
        mutant = bytearray(c.data)
        mutant[offset] ^= 1 << bit
        TALLY["bit flip: cases"] += 1
        try:
            o = run_case(table, _mutant(tmp_path, mutant), tmp_path / "out.mcap")
        except CaseHang:
            failures.append(f"byte {offset} bit {bit}: HANG (> {CASE_TIMEOUT_S:g} s)")
            continue
        except Exception as exc:  # anything but the documented outcomes is a failure
            failures.append(f"byte {offset} bit {bit}: {type(exc).__name__}: {exc}")
            continue
        if o.result is None:
            TALLY["bit flip: ReplayError (exit 2), nothing readable"] += 1
            continue
        r = o.result
        if r.error is None:
            failures.append(f"byte {offset} bit {bit}: not detected")
            continue
        TALLY["bit flip: fault reported"] += 1
        # at most one bogus message more (a flipped record kind read as a Message)
        assert r.inputs_total <= c.base.inputs_total + 1, (offset, bit)
        if offset >= last_chunk_end:
            # after the last chunk (indexes, summary, footer): every input was read first
            assert r.inputs_total >= c.base.inputs_total, (offset, bit, r.error)
            TALLY["bit flip: after the data, every input read, then reported"] += 1
        check_output(o)
    assert not failures, f"{len(failures)} cases failed:\n" + "\n".join(failures)


# -- wrong schema text ----------------------------------------------------------------------------
def _swap_lines(text: str, a: str, b: str) -> str:
    lines = text.split("\n")
    i, j = lines.index(a), lines.index(b)
    lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines)


def schema_mutations(imu: str, twist: str) -> dict[str, tuple[str, Any]]:
    """name -> (topic's schema to change, change)."""
    imu_t, tw_t = "sensor_msgs/msg/Imu", "geometry_msgs/msg/TwistStamped"
    head = imu.split("=" * 80, 1)[0]
    return {
        "Imu text is TwistStamped's": (imu_t, lambda n, d: (n, "ros2msg", twist.encode())),
        "Imu Vector3 float64 -> float32": (
            imu_t,
            lambda n, d: (n, "ros2msg", imu.replace("float64 z", "float32 z").encode()),
        ),
        "Imu fields reordered": (
            imu_t,
            lambda n, d: (
                n,
                "ros2msg",
                _swap_lines(
                    imu,
                    "geometry_msgs/Quaternion orientation",
                    "geometry_msgs/Vector3 angular_velocity",
                ).encode(),
            ),
        ),
        "Imu dependencies missing": (imu_t, lambda n, d: (n, "ros2msg", head.encode())),
        "Imu text truncated": (imu_t, lambda n, d: (n, "ros2msg", d[: len(d) // 2])),
        "Imu text empty": (imu_t, lambda n, d: (n, "ros2msg", b"")),
        "Imu text not UTF-8": (imu_t, lambda n, d: (n, "ros2msg", b"\xff\xfe\x00" + d[3:])),
        "Imu type name unknown": (imu_t, lambda n, d: ("sensor_msgs/msg/ImuX", "ros2msg", d)),
        "Imu schema encoding ros1msg": (imu_t, lambda n, d: (n, "ros1msg", d)),
        "Imu schema encoding jsonschema": (imu_t, lambda n, d: (n, "jsonschema", b"{}")),
        "TwistStamped text is Imu's": (tw_t, lambda n, d: (n, "ros2msg", imu.encode())),
        "TwistStamped twist field typed Vector3": (
            tw_t,
            lambda n, d: (
                n,
                "ros2msg",
                twist.replace("Twist twist", "geometry_msgs/Vector3 twist", 1).encode(),
            ),
        ),
        "TwistStamped header missing": (
            tw_t,
            lambda n, d: (n, "ros2msg", twist.replace("std_msgs/Header header", "", 1).encode()),
        ),
    }


def test_wrong_schema_text_is_refused_naming_the_topic(
    corpus: dict[str, Corpus], table: LiftoffTable, tmp_path: Path
) -> None:
    src = corpus[SMALL].path
    with open(src, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    texts = {s.name: s.data.decode() for s in summary.schemas.values()}
    imu, twist = texts["sensor_msgs/msg/Imu"], texts["geometry_msgs/msg/TwistStamped"]
    cases: list[tuple[str, Any, Any]] = [
        (label, target, fn) for label, (target, fn) in schema_mutations(imu, twist).items()
    ]
    cases += [
        ("Imu channel encoding json", None, ("/trailer/imu", "json")),
        ("TwistStamped channel encoding ros1", None, ("/vehicle/speed", "ros1")),
    ]
    seen: list[str] = []
    for label, target, change in cases:
        mutant = tmp_path / "schema.mcap"
        if target is not None:

            def schema(
                n: str, d: bytes, target: str = target, change: Any = change
            ) -> tuple[str, str, bytes]:
                return change(n, d) if n == target else (n, "ros2msg", d)

            rewrite(src, mutant, schema=schema)
        else:
            topic, enc = change

            def msg_enc(t: str, e: str, topic: str = topic, enc: str = enc) -> str:
                return enc if t == topic else e

            rewrite(src, mutant, message_encoding=msg_enc)
        TALLY["wrong schema: cases"] += 1
        o = run_case(table, mutant, tmp_path / "out.mcap")
        text = o.replay_error if o.result is None else o.result.error
        assert text, f"{label}: accepted"
        topic = "/vehicle/speed" if "Twist" in label else "/trailer/imu"
        kind = "ReplayError (exit 2)" if o.result is None else "fault reported"
        TALLY[f"wrong schema: {kind}"] += 1
        assert topic in text or "Imu" in text or "TwistStamped" in text, (label, text)
        if o.result is not None:
            assert o.result.inputs_total == 0, (label, o.result.inputs_total)
            check_output(o)
        seen.append(f"{label}: {text}")
    assert len(seen) == len(cases)


# -- the command line -----------------------------------------------------------------------------
def _cli_env() -> dict[str, str]:
    env = dict(os.environ)  # loopback DDS and the test domain from conftest (no DDS is used)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return env


def test_cli_exit_2_one_line_no_traceback_and_output_of_what_was_read(
    corpus: dict[str, Corpus], table: LiftoffTable, tmp_path: Path
) -> None:
    big = corpus[LIFTOFF]
    ch = big.layout.chunks
    data_end = next(r for r in big.layout.records if r.opcode == 0x0F)
    flipped = bytearray(big.data)
    flipped[ch[2].offset + 9 + 60] ^= 0x10  # inside chunk 3's compressed records
    index_flip = bytearray(big.data)
    mi = next(r for r in big.layout.records if r.opcode == 0x07 and r.offset > ch[1].end)
    index_flip[mi.offset] ^= 0x02  # a MessageIndex record read as a Message
    cases: dict[str, bytes] = {
        "truncated mid-chunk 3": big.data[: ch[2].offset + ch[2].length // 2],
        "truncated at chunk 2": big.data[: ch[1].offset],
        "truncated after the data section": big.data[: data_end.end],
        "bit flip in chunk 3": bytes(flipped),
        "MessageIndex opcode flipped to Message": bytes(index_flip),
        "empty file": b"",
        "not an MCAP file": b"# not a bag\n" * 100,
    }
    procs: dict[str, tuple[subprocess.Popen[str], Path, Path]] = {}
    for i, (label, data) in enumerate(cases.items()):
        bag, out = tmp_path / f"cli{i}.mcap", tmp_path / f"cli{i}-out.mcap"
        bag.write_bytes(data)
        cmd = [sys.executable, "-m", "liftoff_warning.replay", str(bag), "-o", str(out)]
        cmd += ["--trailer", "thesis-loaded", "--quiet"]
        procs[label] = (
            subprocess.Popen(
                cmd,
                cwd=REPO,
                env=_cli_env(),
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            ),
            bag,
            out,
        )
    failures = []
    for label, (p, bag, out) in procs.items():
        try:
            _, stderr = p.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
            failures.append(f"{label}: HANG")
            continue
        TALLY["CLI: cases"] += 1
        lines = stderr.strip().splitlines()
        ok = p.returncode == 2 and len(lines) == 1 and "Traceback" not in stderr
        ok = ok and lines[0].startswith("liftoff-replay: error: ")
        if not ok:
            failures.append(f"{label}: exit {p.returncode}, stderr {stderr.strip()[-600:]!r}")
            continue
        TALLY["CLI: exit 2, one line, no traceback"] += 1
        m = re.search(r"processed (\d+) input messages", lines[0])
        if m is None:  # nothing readable: refused before any output is opened
            assert not out.exists(), label
            continue
        n = int(m.group(1))
        lib = run_case(table, bag, tmp_path / "lib-out.mcap")
        assert lib.result is not None and lib.result.inputs_total == n, label
        counts = {t.topic: t.message_count for t in list_topics(out)}
        assert sum(counts.get(t, 0) for t in INPUT_TOPICS) == n, (label, counts)
        assert counts.get(MARGIN_TOPIC, 0) == lib.result.margins_written, (label, counts)
        TALLY["CLI: output MCAP holds the inputs read and their margins"] += 1
    assert not failures, "\n".join(failures)

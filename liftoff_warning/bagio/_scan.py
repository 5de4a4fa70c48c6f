"""A linear, bounded, fault-reporting MCAP scanner (standard library + zstandard/lz4).

Reads the file front to back in one pass (memory: one chunk at a time), validates every
record's framing against the file size, chunk CRCs, the data-section CRC, the summary CRC,
the footer and the closing magic. Every problem becomes a :class:`BagError` naming the byte
offset and record kind. The loop always advances by a validated record length, so garbage
can never make it hang.

The summary at the end of the file (when intact) is read up front only as a hint: channel
list and message counts, and chunk start times that make time ordering exact.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import IO

from ._errors import BagError

MAGIC = b"\x89MCAP0\r\n"

OP_NAMES = {
    0x01: "Header",
    0x02: "Footer",
    0x03: "Schema",
    0x04: "Channel",
    0x05: "Message",
    0x06: "Chunk",
    0x07: "MessageIndex",
    0x08: "ChunkIndex",
    0x09: "Attachment",
    0x0A: "AttachmentIndex",
    0x0B: "Statistics",
    0x0C: "Metadata",
    0x0D: "MetadataIndex",
    0x0E: "SummaryOffset",
    0x0F: "DataEnd",
}
_SUMMARY_OPS = frozenset({0x03, 0x04, 0x08, 0x0A, 0x0B, 0x0D, 0x0E})
_IN_CHUNK_FORBIDDEN = frozenset(range(0x01, 0x10)) - {0x03, 0x04, 0x05}

MAX_CHUNK_BYTES = 1 << 31  # refuse to inflate a single chunk beyond 2 GiB (corrupt header)
_TOPLEVEL_BLOCK_BYTES = 1 << 20
_SKIP_PIECE = 1 << 20

_U8Q = struct.Struct("<BQ")
_Q = struct.Struct("<Q")
_I = struct.Struct("<I")
_H = struct.Struct("<H")
_HH = struct.Struct("<HH")
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression len
_FOOTER = struct.Struct("<BQQQI")


def op_name(op: int) -> str:
    """Human name of an MCAP opcode."""
    return OP_NAMES.get(op, f"opcode 0x{op:02x}")


class _Corrupt(Exception):
    """Internal: a record body does not parse; converted to BagError by the caller."""


def _str(buf: bytes, p: int, end: int) -> tuple[str, int]:
    if p + 4 > end:
        raise _Corrupt("string length runs past the record end")
    (n,) = _I.unpack_from(buf, p)
    p += 4
    if p + n > end:
        raise _Corrupt(f"string of {n} bytes runs past the record end")
    try:
        return bytes(buf[p : p + n]).decode("utf-8"), p + n
    except UnicodeDecodeError:
        raise _Corrupt("string is not UTF-8") from None


def _bytes(buf: bytes, p: int, end: int) -> tuple[bytes, int]:
    if p + 4 > end:
        raise _Corrupt("byte array length runs past the record end")
    (n,) = _I.unpack_from(buf, p)
    p += 4
    if p + n > end:
        raise _Corrupt(f"byte array of {n} bytes runs past the record end")
    return bytes(buf[p : p + n]), p + n


def _str_map(buf: bytes, p: int, end: int) -> tuple[dict[str, str], int]:
    if p + 4 > end:
        raise _Corrupt("map length runs past the record end")
    (n,) = _I.unpack_from(buf, p)
    p += 4
    stop = p + n
    if stop > end:
        raise _Corrupt(f"map of {n} bytes runs past the record end")
    out: dict[str, str] = {}
    while p < stop:
        k, p = _str(buf, p, stop)
        v, p = _str(buf, p, stop)
        out[k] = v
    return out, p


@dataclass(frozen=True)
class SchemaInfo:
    """An MCAP Schema record (``where`` says where it was found)."""

    id: int
    name: str
    encoding: str
    data: bytes
    where: str


@dataclass(frozen=True)
class ChannelInfo:
    """An MCAP Channel record (``where`` says where it was found)."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]
    where: str


@dataclass(frozen=True)
class Summary:
    """What the (CRC-valid) summary section says."""

    schemas: dict[int, SchemaInfo]
    channels: dict[int, ChannelInfo]
    message_counts: dict[int, int] | None
    chunk_starts: dict[int, int]  # chunk offset -> min message_start_time of it and later chunks
    chunk_channels: dict[int, frozenset[int]]  # chunk offset -> channel ids it has messages of


@dataclass(frozen=True)
class Block:
    """A run of records holding messages: one decompressed chunk or top-level messages.

    Attributes
    ----------
    buf : bytes
        Concatenated records (opcode, length, body ...).
    offset : int
        File offset of the Chunk record, or of the first top-level record.
    in_chunk : bool
        Whether ``buf`` is a chunk's decompressed records (offsets in ``buf`` are then
        not file offsets).
    watermark : int or None
        No message after this block has a smaller log time (``None``: unknown; use the
        block's own minimum).
    """

    buf: bytes
    offset: int
    in_chunk: bool
    watermark: int | None

    def where(self, pos: int) -> str:
        """Describe the location of ``buf[pos]``."""
        if self.in_chunk:
            return f"byte {self.offset} (Chunk), +{pos} in its {len(self.buf)} uncompressed bytes"
        return f"byte {self.offset + pos}"


@dataclass
class _State:
    schemas: dict[int, SchemaInfo] = field(default_factory=dict)
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    chunks: int = 0
    skipped_chunks: int = 0


def open_source(
    path: str | os.PathLike[str] | bytes | bytearray | memoryview,
) -> tuple[IO[bytes], int, str]:
    """Open a bag for reading: returns (binary stream, size, display name)."""
    if isinstance(path, bytes | bytearray | memoryview):
        data = bytes(path)
        return io.BytesIO(data), len(data), "<bytes>"
    name = os.fspath(path)
    try:
        fh = open(name, "rb")  # noqa: SIM115 - caller closes
        size = os.fstat(fh.fileno()).st_size
    except OSError as exc:
        raise BagError(f"cannot open: {exc.strerror or exc}", path=name) from exc
    return fh, size, name


def _decompress(comp: str, data: bytes, usize: int) -> bytes:
    if comp == "":
        return data
    if comp == "zstd":
        import zstandard

        declared = zstandard.frame_content_size(data)
        if declared not in (-1, usize):
            raise _Corrupt(f"zstd frame declares {declared} bytes, chunk header {usize}")
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=usize)
    if comp == "lz4":
        import lz4.frame

        d = lz4.frame.LZ4FrameDecompressor()
        out = d.decompress(data, max_length=usize + 1)
        return bytes(out)
    raise _Corrupt(f"unsupported chunk compression {comp!r}")


def read_summary(fh: IO[bytes], size: int) -> Summary | None:
    """Read the summary section if the footer, magic and summary CRC are intact, else None."""
    tail = 8 + _FOOTER.size
    if size < 8 + 9 + tail:
        return None
    try:
        fh.seek(size - tail)
        raw = fh.read(tail)
        if len(raw) != tail or raw[-8:] != MAGIC:
            return None
        op, length, summary_start, _offsets_start, summary_crc = _FOOTER.unpack_from(raw, 0)
        footer_pos = size - tail
        if op != 0x02 or length != 20 or summary_start == 0:
            return None
        if not 16 <= summary_start <= footer_pos:
            return None
        fh.seek(summary_start)
        buf = fh.read(footer_pos - summary_start)
        if len(buf) != footer_pos - summary_start:
            return None
        if summary_crc != 0:
            crc = zlib.crc32(raw[: _FOOTER.size - 4], zlib.crc32(buf))
            if crc != summary_crc:
                return None
        return _parse_summary(buf, summary_start)
    except (OSError, _Corrupt, struct.error, ValueError):
        return None
    finally:
        fh.seek(0)


def _parse_summary(buf: bytes, base: int) -> Summary | None:
    schemas: dict[int, SchemaInfo] = {}
    channels: dict[int, ChannelInfo] = {}
    counts: dict[int, int] | None = None
    starts: list[tuple[int, int]] = []
    chunk_channels: dict[int, frozenset[int]] = {}
    pos, n = 0, len(buf)
    while pos < n:
        if n - pos < 9:
            return None
        op, length = _U8Q.unpack_from(buf, pos)
        b, end = pos + 9, pos + 9 + length
        if end > n:
            return None
        where = f"byte {base + pos} (summary)"
        if op == 0x03:
            s = parse_schema(buf, b, end, where)
            schemas[s.id] = s
        elif op == 0x04:
            c = parse_channel(buf, b, end, where)
            channels[c.id] = c
        elif op == 0x0B:
            if length < 46:
                return None
            (cnt_len,) = _I.unpack_from(buf, b + 42)
            p, stop = b + 46, b + 46 + cnt_len
            if stop > end:
                return None
            counts = {}
            while p + 10 <= stop:
                (cid,) = _H.unpack_from(buf, p)
                (cnt,) = _Q.unpack_from(buf, p + 2)
                counts[cid] = counts.get(cid, 0) + cnt
                p += 10
        elif op == 0x08:
            if length < 36:
                return None
            start_t, _end_t, offset, _length, map_len = struct.unpack_from("<QQQQI", buf, b)
            starts.append((offset, start_t))
            p, stop = b + 36, b + 36 + map_len
            if stop > end:
                return None
            ids = set()
            while p + 10 <= stop:
                ids.add(_H.unpack_from(buf, p)[0])
                p += 10
            if ids:  # no message index written: unknown, never skip this chunk
                chunk_channels[offset] = frozenset(ids)
        pos = end
    starts.sort()
    suffix: dict[int, int] = {}
    running: int | None = None
    for offset, start_t in reversed(starts):
        running = start_t if running is None else min(running, start_t)
        suffix[offset] = running
    return Summary(schemas, channels, counts, suffix, chunk_channels)


def parse_schema(buf: bytes, b: int, end: int, where: str) -> SchemaInfo:
    """Parse a Schema record body ``buf[b:end]``; raises ``_Corrupt``."""
    if end - b < 2:
        raise _Corrupt("Schema record too short")
    (sid,) = _H.unpack_from(buf, b)
    name, p = _str(buf, b + 2, end)
    enc, p = _str(buf, p, end)
    data, p = _bytes(buf, p, end)
    return SchemaInfo(sid, name, enc, data, where)


def parse_channel(buf: bytes, b: int, end: int, where: str) -> ChannelInfo:
    """Parse a Channel record body ``buf[b:end]``; raises ``_Corrupt``."""
    if end - b < 4:
        raise _Corrupt("Channel record too short")
    cid, sid = _HH.unpack_from(buf, b)
    topic, p = _str(buf, b + 4, end)
    enc, p = _str(buf, p, end)
    meta, p = _str_map(buf, p, end)
    return ChannelInfo(cid, sid, topic, enc, meta, where)


class Scanner:
    """One linear pass over an MCAP file.

    Parameters
    ----------
    fh : binary stream
        Positioned anywhere; the scan starts at 0.
    size : int
        File size in bytes.
    name : str
        Name used in error messages.
    validate_crcs : bool
        Check chunk, data-section and summary CRCs (when the file stores them).
    on_channel : callable, optional
        Called with every Channel as it is registered; may raise ``BagError``.
    """

    def __init__(
        self,
        fh: IO[bytes],
        size: int,
        name: str,
        *,
        validate_crcs: bool = True,
        on_channel: Callable[[ChannelInfo], None] | None = None,
    ) -> None:
        self.wanted_channels: set[int] | None = None
        self.fh = fh
        self.size = size
        self.name = name
        self.validate_crcs = validate_crcs
        self.on_channel = on_channel
        self.state = _State()
        self.summary = read_summary(fh, size)
        self.header: tuple[str, str] | None = None
        self.data_end_reached = False

    # -------------------------------------------------------------- helpers
    def error(
        self, what: str, offset: int | None, record: str | None, topic: str | None = None
    ) -> BagError:
        """Build a BagError for this file."""
        return BagError(what, path=self.name, offset=offset, record=record, topic=topic)

    @property
    def schemas(self) -> dict[int, SchemaInfo]:
        """Schemas seen so far (by id)."""
        return self.state.schemas

    @property
    def channels(self) -> dict[int, ChannelInfo]:
        """Channels seen so far (by id)."""
        return self.state.channels

    def register_record(
        self, op: int, buf: bytes, b: int, end: int, where: str, offset: int
    ) -> None:
        """Register a Schema (0x03) or Channel (0x04) record body found at ``where``."""
        try:
            if op == 0x03:
                s = parse_schema(buf, b, end, where)
                self.state.schemas[s.id] = s
                return
            c = parse_channel(buf, b, end, where)
        except (_Corrupt, struct.error) as exc:
            raise self.error(
                f"corrupt {op_name(op)} record at {where}: {exc}", offset, op_name(op)
            ) from None
        self.state.channels[c.id] = c
        if self.on_channel is not None:
            self.on_channel(c)

    # ----------------------------------------------------------------- scan
    def check_start(self) -> None:
        """Check the leading magic and that a Header record follows; raise BagError."""
        self.fh.seek(0)
        head = self._read(17)
        if len(head) < 8 or head[:8] != MAGIC:
            what = "file is empty" if not head else f"bad magic {head[:8]!r}"
            raise self.error(f"not an MCAP file: {what} at byte 0", 0, "magic")
        if len(head) < 17 or head[8] != 0x01:
            raise self.error("corrupt: expected a Header record at byte 8", 8, "Header")

    def blocks(self) -> Iterator[Block]:
        """Yield message-bearing blocks in file order; raise BagError at the first fault.

        Top-level messages read before a fault are yielded before the error is raised.
        Raises after the last block for faults found at the end (data-section CRC,
        truncated/corrupt summary, footer, magic).
        """
        pending: list[bytes] = []
        pending_at = 0
        pending_bytes = 0
        try:
            for item in self._records():
                if isinstance(item, Block):
                    if pending:
                        yield Block(b"".join(pending), pending_at, False, None)
                        pending, pending_bytes = [], 0
                    yield item
                else:  # a top-level Message record: (offset, raw record bytes)
                    offset, raw = item
                    if pending and offset != pending_at + pending_bytes:
                        yield Block(b"".join(pending), pending_at, False, None)
                        pending, pending_bytes = [], 0
                    if not pending:
                        pending_at = offset
                    pending.append(raw)
                    pending_bytes += len(raw)
                    if pending_bytes >= _TOPLEVEL_BLOCK_BYTES:
                        yield Block(b"".join(pending), pending_at, False, None)
                        pending, pending_bytes = [], 0
        except BagError:
            if pending:
                yield Block(b"".join(pending), pending_at, False, None)
            raise
        if pending:
            yield Block(b"".join(pending), pending_at, False, None)

    def _read(self, n: int) -> bytes:
        data = self.fh.read(n)
        return data if data is not None else b""

    def _records(self) -> Iterator[Block | tuple[int, bytes]]:
        fh, size = self.fh, self.size
        fh.seek(0)
        validate = self.validate_crcs
        magic = self._read(8)
        if len(magic) < 8 or magic != MAGIC:
            what = "file is empty" if not magic else f"bad magic {magic[:8]!r}"
            raise self.error(f"not an MCAP file: {what} at byte 0", 0, "magic")
        crc = zlib.crc32(magic) if validate else 0
        pos = 8
        first = True
        last_kind = "magic"
        while True:
            head = self._read(9)
            if len(head) < 9:
                if not head:
                    raise self.error(
                        f"truncated: file ends at byte {pos} inside the data section "
                        f"(after {last_kind}; no DataEnd record)",
                        pos,
                        last_kind,
                    )
                raise self.error(
                    f"truncated: record header at byte {pos} has {len(head)} of 9 bytes "
                    "(file ends)",
                    pos,
                    "record header",
                )
            op, length = _U8Q.unpack(head)
            kind = op_name(op)
            remaining = size - pos - 9
            if length > remaining:
                raise self.error(
                    f"truncated or corrupt: {kind} record at byte {pos} declares {length} "
                    f"bytes but only {max(remaining, 0)} remain in the file",
                    pos,
                    kind,
                )
            if op == 0x00:
                raise self.error(f"corrupt: invalid opcode 0x00 at byte {pos}", pos, kind)
            if first and op != 0x01:
                raise self.error(
                    f"corrupt: expected a Header record at byte 8, found {kind}", pos, kind
                )
            if validate and op != 0x0F:
                crc = zlib.crc32(head, crc)
            if op in (0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F):
                body = self._read(length)
                if len(body) != length:
                    raise self.error(f"truncated: {kind} record at byte {pos}", pos, kind)
                if validate and op != 0x0F:
                    crc = zlib.crc32(body, crc)
            else:  # skipped record kinds: stream through them for the CRC
                left = length
                while left:
                    piece = self._read(min(left, _SKIP_PIECE))
                    if not piece:
                        raise self.error(f"truncated: {kind} record at byte {pos}", pos, kind)
                    if validate:
                        crc = zlib.crc32(piece, crc)
                    left -= len(piece)
                body = b""
            if op == 0x0F:  # DataEnd: the data CRC covers everything before it
                self.data_end_reached = True
                if length < 4:
                    raise self.error(f"corrupt: DataEnd record at byte {pos} too short", pos, kind)
                (stored,) = _I.unpack_from(body, 0)
                if validate and stored != 0 and stored != crc:
                    raise self.error(
                        f"data section CRC mismatch (DataEnd at byte {pos}: stored "
                        f"0x{stored:08x}, computed 0x{crc:08x}); the data section is corrupt",
                        pos,
                        kind,
                    )
                self._check_tail(pos + 9 + length)
                return
            where = f"byte {pos}"
            if op == 0x01:
                first = False
                try:
                    profile, p = _str(body, 0, length)
                    library, _ = _str(body, p, length)
                except _Corrupt as exc:
                    raise self.error(
                        f"corrupt Header record at byte {pos}: {exc}", pos, kind
                    ) from None
                self.header = (profile, library)
            elif op in (0x03, 0x04):
                self.register_record(op, body, 0, length, where, pos)
            elif op == 0x05:
                yield (pos, head + body)
            elif op == 0x06:
                self.state.chunks += 1
                if self._skippable(pos):
                    self.state.skipped_chunks += 1
                else:
                    yield self._chunk(body, pos)
            elif op == 0x02:
                raise self.error(
                    f"corrupt: Footer record at byte {pos} before any DataEnd record", pos, kind
                )
            last_kind = f"{kind} record at byte {pos}"
            pos += 9 + length

    def _skippable(self, pos: int) -> bool:
        if self.wanted_channels is None or self.summary is None:
            return False
        ids = self.summary.chunk_channels.get(pos)
        return ids is not None and ids.isdisjoint(self.wanted_channels)

    def want_only(self, channel_ids: Iterable[int]) -> None:
        """Skip inflating chunks that hold none of these channels (needs an intact summary).

        Such chunks are still read for the data-section CRC, only not decompressed. The
        summary's schemas and channels are registered up front so nothing is missed.
        """
        if self.summary is None:
            return
        self.state.schemas.update(self.summary.schemas)
        self.state.channels.update(self.summary.channels)
        self.wanted_channels = set(channel_ids)

    def _chunk(self, body: bytes, pos: int) -> Block:
        where = f"Chunk record at byte {pos}"
        try:
            start, _end, usize, ucrc, comp_len = _CHUNK_HEAD.unpack_from(body, 0)
            p = _CHUNK_HEAD.size
            if p + comp_len + 8 > len(body):
                raise _Corrupt("compression string runs past the record end")
            comp = body[p : p + comp_len].decode("utf-8")
            p += comp_len
            (rec_len,) = _Q.unpack_from(body, p)
            p += 8
            if rec_len != len(body) - p:
                raise _Corrupt(
                    f"records length {rec_len} disagrees with record size ({len(body) - p})"
                )
            if usize > MAX_CHUNK_BYTES:
                raise _Corrupt(f"implausible uncompressed size {usize}")
            data = _decompress(comp, body[p:], usize)
        except (_Corrupt, struct.error, UnicodeDecodeError) as exc:
            raise self.error(
                f"corrupt {where}: {exc}; its messages were dropped", pos, "Chunk"
            ) from None
        except Exception as exc:  # zstandard.ZstdError, lz4 RuntimeError, MemoryError...
            raise self.error(
                f"corrupt {where}: decompression failed ({type(exc).__name__}: {exc}); "
                "its messages were dropped",
                pos,
                "Chunk",
            ) from None
        if len(data) != usize:
            raise self.error(
                f"corrupt {where}: inflates to {len(data)} bytes, header says {usize}; "
                "its messages were dropped",
                pos,
                "Chunk",
            )
        if self.validate_crcs and ucrc != 0:
            actual = zlib.crc32(data)
            if actual != ucrc:
                raise self.error(
                    f"chunk CRC mismatch in {where} (stored 0x{ucrc:08x}, computed "
                    f"0x{actual:08x}); its messages were dropped",
                    pos,
                    "Chunk",
                )
        wm = self.summary.chunk_starts.get(pos) if self.summary is not None else None
        return Block(data, pos, True, start if wm is None else min(wm, start))

    def _check_tail(self, pos: int) -> None:
        """Validate the summary section, footer and closing magic after DataEnd."""
        size = self.size
        summary_at = pos
        crc = 0
        while True:
            head = self._read(9)
            if len(head) < 9:
                raise self.error(
                    f"truncated: file ends at byte {pos + len(head)} after the data section "
                    "(summary/footer missing); all messages were read",
                    pos,
                    "Footer",
                )
            op, length = _U8Q.unpack(head)
            kind = op_name(op)
            if length > size - pos - 9:
                raise self.error(
                    f"truncated or corrupt: {kind} record at byte {pos} in the summary "
                    f"declares {length} bytes but only {max(size - pos - 9, 0)} remain",
                    pos,
                    kind,
                )
            body = self._read(length)
            if op == 0x02:
                if length != 20:
                    raise self.error(f"corrupt Footer record at byte {pos}", pos, kind)
                summary_start, _ofs, summary_crc = struct.unpack_from("<QQI", body, 0)
                if summary_start not in (0, summary_at) or (
                    summary_start == 0 and pos != summary_at
                ):
                    raise self.error(
                        f"corrupt Footer at byte {pos}: summary_start {summary_start}, "
                        f"summary found at byte {summary_at}",
                        pos,
                        kind,
                    )
                if self.validate_crcs and summary_crc != 0:
                    crc = zlib.crc32(head + body[:16], crc)
                    if crc != summary_crc:
                        raise self.error(
                            f"summary CRC mismatch (Footer at byte {pos}: stored "
                            f"0x{summary_crc:08x}, computed 0x{crc:08x}); all messages were read",
                            pos,
                            kind,
                        )
                magic = self._read(8)
                end_pos = pos + 9 + length
                if magic != MAGIC:
                    raise self.error(
                        f"truncated or corrupt: closing magic at byte {end_pos} is {magic!r}",
                        end_pos,
                        "magic",
                    )
                if end_pos + 8 != size:
                    raise self.error(
                        f"corrupt: {size - end_pos - 8} trailing bytes after the closing magic",
                        end_pos + 8,
                        "magic",
                    )
                return
            if op not in _SUMMARY_OPS and op < 0x10:
                raise self.error(
                    f"corrupt: unexpected {kind} record at byte {pos} in the summary section",
                    pos,
                    kind,
                )
            crc = zlib.crc32(body, zlib.crc32(head, crc))
            pos += 9 + length


def walk_messages(scanner: Scanner, block: Block) -> Iterator[tuple[int, int, int, int, int, int]]:
    """Yield ``(channel_id, log_time, publish_time, data_start, data_end, pos)`` of a block.

    Registers Schema/Channel records found inside chunks. Raises BagError on framing faults
    (after yielding everything before them).
    """
    buf = block.buf
    n = len(buf)
    pos = 0
    unpack = _U8Q.unpack_from
    msg = struct.Struct("<HIQQ").unpack_from
    while pos < n:
        if n - pos < 9:
            raise scanner.error(
                f"corrupt: {n - pos} stray bytes at {block.where(pos)}",
                block.offset,
                "Chunk" if block.in_chunk else "record",
            )
        op, length = unpack(buf, pos)
        end = pos + 9 + length
        if end > n:
            raise scanner.error(
                f"corrupt: {op_name(op)} record at {block.where(pos)} declares {length} bytes "
                f"past the end of its {'chunk' if block.in_chunk else 'block'}",
                block.offset,
                op_name(op),
            )
        if op == 0x05:
            if length < 22:
                raise scanner.error(
                    f"corrupt: Message record at {block.where(pos)} too short ({length} bytes)",
                    block.offset,
                    "Message",
                )
            chan, _seq, log, pub = msg(buf, pos + 9)
            yield chan, log, pub, pos + 31, end, pos
        elif op in (0x03, 0x04):
            scanner.register_record(op, buf, pos + 9, end, block.where(pos), block.offset)
        elif op in _IN_CHUNK_FORBIDDEN and block.in_chunk:
            raise scanner.error(
                f"corrupt: {op_name(op)} record inside {block.where(pos)}",
                block.offset,
                op_name(op),
            )
        pos = end

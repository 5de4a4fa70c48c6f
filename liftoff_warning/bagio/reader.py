"""Read rosbag2 MCAP bags without rclpy: fast input extraction, generic decoding, topics.

Ordering: every iterator here yields messages in non-decreasing log time, ties in file
order. Reading is one linear pass; a block of messages is held back only until the next
block proves nothing earlier can follow (the summary's chunk start times make this exact;
without a summary, chunk header start times are used, exact whenever chunks start in
non-decreasing time as rosbag2 and BagWriter write them).

Faults (see :class:`BagError`): the first fault stops reading. Iterators first yield every
message read before it, then raise. A chunk that fails to inflate or fails its CRC is
dropped whole (the error names its byte offset). Faults found after the data (data-section
CRC, summary, footer, closing magic) are raised after the last message.
"""

from __future__ import annotations

import array
import bisect
import io
import operator
import os
import struct
from collections.abc import Iterable, Iterator, Mapping
from contextlib import closing, redirect_stderr, redirect_stdout
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ._errors import BagError
from ._fast import FAST_LAYOUTS, FastLayout, SchemaMismatch, check_schema
from ._scan import Block, ChannelInfo, Scanner, SchemaInfo, open_source, walk_messages
from ._yaml import qos_preset_of

__all__ = [
    "DecodedMessage",
    "InputBatch",
    "InputData",
    "RawMessage",
    "TopicInfo",
    "TopicSeries",
    "format_topics",
    "iter_decoded",
    "iter_input_records",
    "iter_inputs",
    "iter_raw",
    "list_topics",
    "read_inputs",
]

PathLike = str | os.PathLike[str] | bytes | bytearray | memoryview
_NS = 1_000_000_000


# --------------------------------------------------------------------------- topics
@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag.

    Attributes
    ----------
    topic, type_name : str
        Topic and schema name (``pkg/msg/Type``; ``""`` without a schema).
    message_count : int
    message_encoding, schema_encoding : str
        ``"cdr"`` and ``"ros2msg"`` for rosbag2 bags.
    type_hash : str
        Channel ``topic_type_hash`` (``""`` if absent).
    offered_qos_profiles : str
        Channel metadata YAML (``""`` if absent).
    qos : str or None
        ``"sensor"``, ``"reliable"``, ``"latched"`` from the first offered profile.
    schema_text : str
        The schema's data (concatenated ``.msg`` text for ros2msg; ``""`` without a
        schema), e.g. for ``BagWriter.add_topic(..., schema_text=...)`` without ROS.
    """

    topic: str
    type_name: str
    message_count: int
    message_encoding: str
    schema_encoding: str
    type_hash: str
    offered_qos_profiles: str
    qos: str | None
    schema_text: str = ""


def _topic_infos(
    channels: Mapping[int, ChannelInfo],
    schemas: Mapping[int, SchemaInfo],
    counts: Mapping[int, int],
) -> list[TopicInfo]:
    by_topic: dict[str, TopicInfo] = {}
    for cid, ch in channels.items():
        sc = schemas.get(ch.schema_id)
        n = counts.get(cid, 0)
        old = by_topic.get(ch.topic)
        if old is not None:
            by_topic[ch.topic] = replace(old, message_count=old.message_count + n)
            continue
        qos = ch.metadata.get("offered_qos_profiles", "")
        by_topic[ch.topic] = TopicInfo(
            topic=ch.topic,
            type_name=sc.name if sc else "",
            message_count=n,
            message_encoding=ch.message_encoding,
            schema_encoding=sc.encoding if sc else "",
            type_hash=ch.metadata.get("topic_type_hash", ""),
            offered_qos_profiles=qos,
            qos=qos_preset_of(qos),
            schema_text=sc.data.decode("utf-8", "replace") if sc else "",
        )
    return [by_topic[k] for k in sorted(by_topic)]


def format_topics(infos: Iterable[TopicInfo]) -> str:
    """One line per topic: ``topic  type  count``, aligned (for ``--topic-map`` help)."""
    rows = [(t.topic, t.type_name or "?", f"{t.message_count} msgs") for t in infos]
    if not rows:
        return "(no topics)"
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b:<{w1}}  {c}" for a, b, c in rows)


def _available(infos: Iterable[TopicInfo]) -> str:
    items = [f"{t.topic} ({t.type_name or '?'}, {t.message_count} msgs)" for t in infos]
    return ", ".join(items) if items else "no topics"


def list_topics(
    path: PathLike, *, scan: bool = False, validate_crcs: bool = True
) -> list[TopicInfo]:
    """List topics with type and message count, sorted by topic.

    Parameters
    ----------
    scan : bool
        ``False`` (default): trust an intact (CRC-valid) summary and check only the file's
        start (magic, Header record) - instant. ``True``, or when the summary is missing or
        damaged: read the whole file, counting messages and checking every CRC.

    Raises
    ------
    BagError
        If the bag is unreadable; ``.partial`` holds the topics counted before the fault.
    """
    fh, size, name = open_source(path)
    with closing(fh):
        scanner = Scanner(fh, size, name, validate_crcs=validate_crcs)
        s = scanner.summary
        if not scan and s is not None and s.message_counts is not None:
            scanner.check_start()
            return _topic_infos(s.channels, s.schemas, s.message_counts)
        counts: dict[int, int] = {}
        try:
            for block in scanner.blocks():
                for item in walk_messages(scanner, block):
                    counts[item[0]] = counts.get(item[0], 0) + 1
        except BagError as exc:
            raise exc.with_partial(
                _topic_infos(scanner.channels, scanner.schemas, counts)
            ) from None
        return _topic_infos(scanner.channels, scanner.schemas, counts)


# ------------------------------------------------------------------ generic order
class _ListOrderer:
    """Hold back (time, item) pairs until a watermark proves nothing earlier follows."""

    def __init__(self) -> None:
        self.times: list[int] = []
        self.items: list[Any] = []

    def push(self, times: list[int], items: list[Any], watermark: int | None) -> list[Any]:
        if watermark is None:
            watermark = min(times) if times else None
        out: list[Any] = []
        if watermark is not None and self.times:
            k = bisect.bisect_right(self.times, watermark)
            out, self.items = self.items[:k], self.items[k:]
            self.times = self.times[k:]
        if times:
            t = self.times + times
            it = self.items + items
            if not all(map(operator.le, t, t[1:])):
                order = sorted(range(len(t)), key=t.__getitem__)  # stable: file order on ties
                t = [t[i] for i in order]
                it = [it[i] for i in order]
            self.times, self.items = t, it
        return out

    def flush(self) -> list[Any]:
        out, self.times, self.items = self.items, [], []
        return out


def _resolve_topics(scanner: Scanner, wanted: Iterable[str] | None) -> set[str] | None:
    """Requested topics as a set; with a summary, fail now if one is missing."""
    if wanted is None:
        return None
    topics = {wanted} if isinstance(wanted, str) else set(wanted)
    s = scanner.summary
    if s is not None:
        present = {c.topic for c in s.channels.values()}
        scanner.want_only(c.id for c in s.channels.values() if c.topic in topics)
        missing = sorted(topics - present)
        if missing:
            counts = s.message_counts or {}
            raise scanner.error(
                f"topic {missing[0]!r} not in bag; it has: "
                + _available(_topic_infos(s.channels, s.schemas, counts)),
                None,
                None,
                missing[0],
            )
    return topics


def _missing_error(scanner: Scanner, unseen: set[str], counts: Mapping[int, int]) -> BagError:
    t = sorted(unseen)[0]
    return scanner.error(
        f"topic {t!r} not in bag; it has: "
        + _available(_topic_infos(scanner.channels, scanner.schemas, counts)),
        None,
        None,
        t,
    )


@dataclass(frozen=True, slots=True)
class RawMessage:
    """A message as stored: CDR bytes plus where it came from."""

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@dataclass(frozen=True, slots=True)
class DecodedMessage:
    """A message decoded by ``mcap_ros2`` (attribute access like rclpy messages)."""

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    message: Any


def _decoder_factory() -> Any:
    from mcap_ros2.decoder import DecoderFactory

    return DecoderFactory()


def _iter_generic(
    path: PathLike,
    topics: Iterable[str] | None,
    validate_crcs: bool,
    decode: bool,
) -> Iterator[Any]:
    fh, size, name = open_source(path)
    with closing(fh):
        scanner = Scanner(fh, size, name, validate_crcs=validate_crcs)
        wanted = _resolve_topics(scanner, topics)
        decoders: dict[int, Any] = {}
        factory: Any = _decoder_factory() if decode else None
        orderer = _ListOrderer()
        counts: dict[int, int] = {}
        err: BagError | None = None

        def decoder_for(cid: int, block: Block, pos: int) -> Any:
            ch = scanner.channels[cid]
            sc = scanner.schemas.get(ch.schema_id)
            where = block.where(pos)
            if ch.message_encoding != "cdr":
                raise scanner.error(
                    f"topic {ch.topic!r} has message encoding {ch.message_encoding!r}, not cdr "
                    f"(Message at {where})",
                    block.offset,
                    "Channel",
                    ch.topic,
                )
            if sc is None:
                what = (
                    "has no schema (schema id 0)"
                    if ch.schema_id == 0
                    else f"refers to schema id {ch.schema_id}, which the bag does not define"
                )
                raise scanner.error(
                    f"topic {ch.topic!r} {what}; cannot decode its Message at {where}",
                    block.offset,
                    "Schema",
                    ch.topic,
                )
            if sc.encoding != "ros2msg":
                raise scanner.error(
                    f"topic {ch.topic!r}: schema {sc.name!r} at {sc.where} has encoding "
                    f"{sc.encoding!r}, not ros2msg",
                    block.offset,
                    "Schema",
                    ch.topic,
                )
            from mcap.records import Schema

            try:
                sink = io.StringIO()  # the vendored rosidl parser prints its complaints
                with redirect_stdout(sink), redirect_stderr(sink):
                    schema = Schema(id=sc.id, name=sc.name, encoding=sc.encoding, data=sc.data)
                    fn = factory.decoder_for("cdr", schema)
                if fn is None:
                    raise ValueError("mcap_ros2 has no decoder for it")
            except Exception as exc:
                raise scanner.error(
                    f"topic {ch.topic!r}: schema {sc.name!r} at {sc.where} does not parse as "
                    f"ros2msg ({type(exc).__name__}: {exc})",
                    block.offset,
                    "Schema",
                    ch.topic,
                ) from None
            return fn

        def emit(out: list[Any]) -> Iterator[Any]:
            if not decode:
                yield from out
                return
            for fn, raw, blk, pos in out:
                try:
                    msg = fn(raw.data)
                except Exception as exc:
                    raise scanner.error(
                        f"Message on {raw.topic!r} at {blk.where(pos)} (log time "
                        f"{raw.log_time_ns}) does not decode as {raw.type_name} "
                        f"({type(exc).__name__}: {exc})",
                        blk.offset,
                        "Message",
                        raw.topic,
                    ) from None
                yield DecodedMessage(
                    raw.topic, raw.type_name, raw.log_time_ns, raw.publish_time_ns, msg
                )

        try:
            for block in scanner.blocks():
                times: list[int] = []
                items: list[Any] = []
                try:
                    buf = block.buf
                    for cid, log, pub, a, b, pos in walk_messages(scanner, block):
                        ch = scanner.channels.get(cid)
                        if ch is None:
                            raise scanner.error(
                                f"Message at {block.where(pos)} refers to undefined channel {cid}",
                                block.offset,
                                "Message",
                            )
                        if wanted is not None and ch.topic not in wanted:
                            continue
                        counts[cid] = counts.get(cid, 0) + 1
                        sc = scanner.schemas.get(ch.schema_id)
                        type_name = sc.name if sc else ""
                        data = bytes(buf[a:b])
                        raw = RawMessage(ch.topic, type_name, log, pub, data)
                        if decode:  # decoded when yielded: a slice decodes only itself
                            fn = decoders.get(cid)
                            if fn is None:
                                fn = decoders[cid] = decoder_for(cid, block, pos)
                            items.append((fn, raw, block, pos))
                        else:
                            items.append(raw)
                        times.append(log)
                except BagError as exc:
                    err = exc
                yield from emit(orderer.push(times, items, block.watermark))
                if err is not None:
                    break
        except BagError as exc:
            err = exc
        yield from emit(orderer.flush())
        unseen = (wanted or set()) - {c.topic for c in scanner.channels.values()}
        if err is None and unseen:
            err = _missing_error(scanner, unseen, counts)
        if err is not None:
            raise err


def iter_raw(
    path: PathLike, topics: Iterable[str] | None = None, *, validate_crcs: bool = True
) -> Iterator[RawMessage]:
    """Yield stored messages (CDR bytes) in log-time order, e.g. to republish them.

    Raises
    ------
    BagError
        After yielding everything read before the fault; also for a requested topic that is
        not in the bag (before yielding anything when the summary shows it).
    """
    return _iter_generic(path, topics, validate_crcs, decode=False)


def iter_decoded(
    path: PathLike, topics: Iterable[str] | None = None, *, validate_crcs: bool = True
) -> Iterator[DecodedMessage]:
    """Yield messages decoded with ``mcap_ros2`` (any ros2msg type) in log-time order.

    Raises
    ------
    BagError
        As :func:`iter_raw`, and for schemas that are not ros2msg / do not parse, or
        messages that do not decode.
    """
    return _iter_generic(path, topics, validate_crcs, decode=True)


# ------------------------------------------------------------------ fast inputs
@dataclass(frozen=True)
class InputBatch:
    """Time-ordered input samples of several roles, column-wise.

    Attributes
    ----------
    roles : tuple of str
        Role names; ``role_index`` indexes this tuple.
    fields : tuple of tuple of str
        Value column names per role (``fields[role_index]``; empty while a role's channel
        has not been seen yet, which happens only in bags without an intact summary).
    type_names : tuple of str
        Message type per role (``""`` while unseen).
    log_time_ns : ndarray of int64, shape (n,)
        Receive (log) time, non-decreasing across the whole stream.
    role_index : ndarray of int8, shape (n,)
    stamp_ns : ndarray of int64, shape (n,)
        ``header.stamp`` as ``sec * 1e9 + nanosec``.
    values : ndarray of float64, shape (n, width)
        Role ``r`` uses columns ``[:len(fields[r])]``; the rest is NaN.
    """

    roles: tuple[str, ...]
    fields: tuple[tuple[str, ...], ...]
    type_names: tuple[str, ...]
    log_time_ns: np.ndarray
    role_index: np.ndarray
    stamp_ns: np.ndarray
    values: np.ndarray

    def __len__(self) -> int:
        return int(self.log_time_ns.shape[0])

    def records(self) -> Iterator[tuple[int, str, int, tuple[float, ...]]]:
        """Yield ``(log_time_ns, role, stamp_ns, values)`` tuples (plain Python types)."""
        roles = self.roles
        widths = [len(f) for f in self.fields]
        for t, r, s, v in zip(
            self.log_time_ns.tolist(),
            self.role_index.tolist(),
            self.stamp_ns.tolist(),
            self.values.tolist(),
            strict=True,
        ):
            yield t, roles[r], s, tuple(v[: widths[r]])


@dataclass(frozen=True)
class TopicSeries:
    """All samples of one role, sorted by log time (ties in file order).

    Attributes
    ----------
    role, topic, type_name : str
    fields : tuple of str
        Column names of ``values``.
    log_time_ns, stamp_ns : ndarray of int64, shape (n,)
    values : ndarray of float64, shape (n, len(fields))
    """

    role: str
    topic: str
    type_name: str
    fields: tuple[str, ...]
    log_time_ns: np.ndarray
    stamp_ns: np.ndarray
    values: np.ndarray

    def __len__(self) -> int:
        return int(self.log_time_ns.shape[0])

    def column(self, name: str) -> np.ndarray:
        """Values of one field, e.g. ``series.column("twist.linear.x")``."""
        return self.values[:, self.fields.index(name)]


@dataclass(frozen=True)
class InputData:
    """Result of :func:`read_inputs`: per-role series and the fault, if any.

    Attributes
    ----------
    series : dict of str to TopicSeries
        By role, in the order the roles were given.
    error : BagError or None
        Set (with ``strict=False``) when reading stopped at a fault; ``series`` then holds
        everything read before it.
    """

    series: dict[str, TopicSeries]
    error: BagError | None = None

    def __getitem__(self, role: str) -> TopicSeries:
        return self.series[role]

    def merged_order(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(role_index, row)`` arrays visiting all samples in log-time order.

        Ties keep role order; ``role_index`` indexes ``list(series)``.
        """
        parts = list(self.series.values())
        if not parts:
            return np.zeros(0, np.int8), np.zeros(0, np.int64)
        t = np.concatenate([p.log_time_ns for p in parts])
        r = np.concatenate([np.full(len(p), i, np.int8) for i, p in enumerate(parts)])
        row = np.concatenate([np.arange(len(p), dtype=np.int64) for p in parts])
        order = np.argsort(t, kind="stable")
        return r[order], row[order]


_PEEK = struct.Struct("<BQH")  # opcode, record length, channel id (messages)
_MSG_HEAD = struct.Struct("<HIQQBBHiII")  # channel..publish_time, encapsulation, stamp, len
_BE_HEAD = struct.Struct(">iII")
_WIDTH = max(len(lay.fields) for lay in FAST_LAYOUTS.values())


class _FastReader:
    """Decode the wanted fields of the requested roles from blocks."""

    def __init__(self, scanner: Scanner, topics: Mapping[str, str]) -> None:
        if not topics:
            raise ValueError("topics must map at least one role to a topic")
        by_topic: dict[str, str] = {}
        for role, topic in topics.items():
            if topic in by_topic:
                raise ValueError(
                    f"topic {topic!r} mapped to roles {by_topic[topic]!r} and {role!r}"
                )
            by_topic[topic] = role
        self.scanner = scanner
        self.roles = tuple(topics)
        self.role_topics = dict(topics)
        self.topic_role = {t: i for i, t in enumerate(topics.values())}
        self.layouts: list[FastLayout | None] = [None] * len(self.roles)
        self.chan: dict[int, tuple[int, Any, int]] = {}  # channel id -> (role, unpack, need)
        self.unseen = set(topics.values())
        s = scanner.summary
        if s is not None:
            present = {c.topic: c for c in s.channels.values()}
            for role, topic in topics.items():
                if topic not in present:
                    raise scanner.error(
                        f"topic {topic!r} (role {role!r}) not in bag; it has: "
                        + _available(_topic_infos(s.channels, s.schemas, s.message_counts or {})),
                        None,
                        None,
                        topic,
                    )
            for ch in s.channels.values():
                if ch.topic in self.topic_role:
                    layout = self._layout_for(ch, s.schemas.get(ch.schema_id))
                    self.chan[ch.id] = (
                        self.topic_role[ch.topic],
                        layout.le.unpack_from,
                        layout.need,
                    )
            self.unseen.clear()
            scanner.want_only(self.chan)
        scanner.on_channel = self._on_channel

    def _layout_for(self, ch: ChannelInfo, sc: SchemaInfo | None) -> FastLayout:
        role_i = self.topic_role[ch.topic]
        role = self.roles[role_i]
        err = self.scanner.error
        if ch.message_encoding != "cdr":
            raise err(
                f"topic {ch.topic!r} (role {role!r}, Channel at {ch.where}) has message "
                f"encoding {ch.message_encoding!r}, not cdr",
                None,
                "Channel",
                ch.topic,
            )
        if sc is None:
            raise err(
                f"topic {ch.topic!r} (role {role!r}, Channel at {ch.where}) refers to schema "
                f"id {ch.schema_id}, which is not defined before it",
                None,
                "Schema",
                ch.topic,
            )
        if sc.encoding != "ros2msg":
            raise err(
                f"topic {ch.topic!r} (role {role!r}): schema {sc.name!r} at {sc.where} has "
                f"encoding {sc.encoding!r}, not ros2msg",
                None,
                "Schema",
                ch.topic,
            )
        name = sc.name if sc.name.count("/") == 2 else sc.name.replace("/", "/msg/", 1)
        layout = FAST_LAYOUTS.get(name)
        if layout is None:
            raise err(
                f"topic {ch.topic!r} (role {role!r}) has type {sc.name!r} (schema at "
                f"{sc.where}); the fast reader decodes only {', '.join(FAST_LAYOUTS)} "
                "(use iter_decoded for other types)",
                None,
                "Schema",
                ch.topic,
            )
        try:
            check_schema(layout, sc.name, sc.data.decode("utf-8"))
        except (SchemaMismatch, UnicodeDecodeError) as exc:
            raise err(
                f"topic {ch.topic!r} (role {role!r}): schema {sc.name!r} at {sc.where} does "
                f"not match the expected definition: {exc}",
                None,
                "Schema",
                ch.topic,
            ) from None
        old = self.layouts[role_i]
        if old is not None and old is not layout:
            raise err(
                f"topic {ch.topic!r} (role {role!r}) appears with two types "
                f"({old.type_name} and {layout.type_name})",
                None,
                "Channel",
                ch.topic,
            )
        self.layouts[role_i] = layout
        return layout

    def _on_channel(self, ch: ChannelInfo) -> None:
        if ch.topic not in self.topic_role:
            return
        layout = self._layout_for(ch, self.scanner.schemas.get(ch.schema_id))
        self.chan[ch.id] = (self.topic_role[ch.topic], layout.le.unpack_from, layout.need)
        self.unseen.discard(ch.topic)

    @property
    def fields(self) -> tuple[tuple[str, ...], ...]:
        return tuple(lay.fields if lay else () for lay in self.layouts)

    @property
    def type_names(self) -> tuple[str, ...]:
        return tuple(lay.type_name if lay else "" for lay in self.layouts)

    def parse(self, block: Block) -> tuple[tuple[np.ndarray, ...], BagError | None]:
        """Decode one block into file-ordered columns; return them and the fault, if any."""
        logs = array.array("q")
        roles = array.array("b")
        stamps = array.array("q")
        vals = [array.array("d") for _ in self.roles]
        err: BagError | None = None
        try:
            self._parse_into(block, logs, roles, stamps, vals)
        except BagError as exc:
            err = exc
        except OverflowError:  # log time >= 2**63 does not fit int64
            err = self.scanner.error(
                f"log time out of range (>= 2**63 ns) in a Message at {block.where(0)}",
                block.offset,
                "Message",
            )
            n = min(len(logs), len(roles), len(stamps))
            del logs[n:], roles[n:], stamps[n:]
        return self._columns(logs, roles, stamps, vals), err

    def _parse_into(
        self,
        block: Block,
        logs: array.array,
        roles_out: array.array,
        stamps: array.array,
        vals: list[array.array],
    ) -> None:
        buf = block.buf
        n = len(buf)
        pos = 0
        chan = self.chan
        peek = _PEEK.unpack_from
        head = _MSG_HEAD.unpack_from
        log_append = logs.append
        role_append = roles_out.append
        stamp_append = stamps.append
        extend = [v.extend for v in vals]
        scanner = self.scanner
        while pos < n:
            if n - pos < 11:
                self._frame_error(block, pos)
            op, rlen, cid = peek(buf, pos)
            end = pos + 9 + rlen
            if end > n:
                self._frame_error(block, pos)
            if op == 5:
                spec = chan.get(cid)
                if spec is not None:
                    if rlen < 38:
                        self._short_error(block, pos, cid)
                    _c, _s, log, _p, e0, e1, _o, sec, nsec, flen = head(buf, pos + 9)
                    r, unpack, need = spec
                    voff = pos + 35 + ((flen + 19) & -8)
                    if e1 != 1 or e0 != 0:
                        sec, nsec, voff, unpack = self._other_endian(block, pos, cid, e0, e1)
                    if voff + need > end:
                        self._short_error(block, pos, cid)
                    log_append(log)
                    role_append(r)
                    stamp_append(sec * _NS + nsec)
                    extend[r](unpack(buf, voff))
            elif op == 3 or op == 4:
                scanner.register_record(op, buf, pos + 9, end, block.where(pos), block.offset)
            elif block.in_chunk and 0 < op < 0x10:
                self._frame_error(block, pos, f"unexpected record opcode 0x{op:02x}")
            pos = end

    def _other_endian(
        self, block: Block, pos: int, cid: int, e0: int, e1: int
    ) -> tuple[int, int, int, Any]:
        ch = self.scanner.channels[cid]
        if e0 == 0 and e1 == 0:  # CDR_BE
            sec, nsec, flen = _BE_HEAD.unpack_from(block.buf, pos + 35)
            layout = self.layouts[self.topic_role[ch.topic]]
            assert layout is not None
            return sec, nsec, pos + 35 + ((flen + 19) & -8), layout.be.unpack_from
        raise self.scanner.error(
            f"Message on {ch.topic!r} at {block.where(pos)} has CDR encapsulation "
            f"0x{e0:02x}{e1:02x}; only plain CDR (0x0001 little endian, 0x0000 big endian) "
            "is supported",
            block.offset,
            "Message",
            ch.topic,
        )

    def _frame_error(self, block: Block, pos: int, what: str | None = None) -> None:
        raise self.scanner.error(
            f"corrupt: {what or 'record framing broken'} at {block.where(pos)}",
            block.offset,
            "Chunk" if block.in_chunk else "Message",
        )

    def _short_error(self, block: Block, pos: int, cid: int) -> None:
        ch = self.scanner.channels[cid]
        layout = self.layouts[self.topic_role[ch.topic]]
        raise self.scanner.error(
            f"Message on {ch.topic!r} at {block.where(pos)} is too short for "
            f"{layout.type_name if layout else '?'} (corrupt CDR)",
            block.offset,
            "Message",
            ch.topic,
        )

    def _columns(
        self,
        logs: array.array,
        roles: array.array,
        stamps: array.array,
        vals: list[array.array],
    ) -> tuple[np.ndarray, ...]:
        t = np.frombuffer(logs, dtype=np.int64) if len(logs) else np.zeros(0, np.int64)
        r = np.frombuffer(roles, dtype=np.int8) if len(roles) else np.zeros(0, np.int8)
        s = np.frombuffer(stamps, dtype=np.int64) if len(stamps) else np.zeros(0, np.int64)
        v = np.full((len(t), _WIDTH), np.nan)
        for i, arr in enumerate(vals):
            if len(arr):
                lay = self.layouts[i]
                assert lay is not None
                w = len(lay.fields)
                v[r == i, :w] = np.frombuffer(arr, dtype=np.float64).reshape(-1, w)
        # uint64 log times above 2**63 would wrap; rosbag2 times are far below that
        return t, r, s, v


class _ArrayOrderer:
    """numpy version of :class:`_ListOrderer` for column tuples (log time first)."""

    def __init__(self) -> None:
        self.pending: tuple[np.ndarray, ...] | None = None

    @staticmethod
    def _take(cols: tuple[np.ndarray, ...], idx: Any) -> tuple[np.ndarray, ...]:
        return tuple(c[idx] for c in cols)

    def push(
        self, cols: tuple[np.ndarray, ...], watermark: int | None
    ) -> tuple[np.ndarray, ...] | None:
        n = len(cols[0])
        if watermark is None and n:
            watermark = int(cols[0].min())
        out = None
        rest = self.pending
        if rest is not None and watermark is not None and len(rest[0]):
            k = int(np.searchsorted(rest[0], watermark, side="right"))
            if k:
                out = self._take(rest, slice(0, k))
                rest = self._take(rest, slice(k, None))
        if n:
            if rest is not None and len(rest[0]):
                both = tuple(np.concatenate([a, b]) for a, b in zip(rest, cols, strict=True))
            else:
                both = cols
            t = both[0]
            if len(t) > 1 and bool(np.any(t[1:] < t[:-1])):
                both = self._take(both, np.argsort(t, kind="stable"))
            rest = both
        self.pending = rest
        return out

    def flush(self) -> tuple[np.ndarray, ...] | None:
        out, self.pending = self.pending, None
        return out


def iter_inputs(
    path: PathLike, topics: Mapping[str, str], *, validate_crcs: bool = True
) -> Iterator[InputBatch]:
    """Stream the liftoff node's inputs as time-ordered column batches (about one per chunk).

    Parameters
    ----------
    path : path or bytes
        The ``.mcap`` file.
    topics : mapping of str to str
        Role -> topic, e.g. ``{"speed": "/vehicle/twist", "imu": "/imu/data"}``. Each topic
        must be ``geometry_msgs/msg/TwistStamped`` (``twist.linear.x``) or
        ``sensor_msgs/msg/Imu`` (orientation x, y, z, w; angular_velocity x, y, z).

    Yields
    ------
    InputBatch
        Memory stays at about two chunks whatever the bag's length.

    Raises
    ------
    BagError
        Requested topic missing (listing the bag's topics), wrong type/schema, or a
        truncated/corrupt file - after yielding every sample read before the fault.
    ValueError
        If ``topics`` is empty or maps one topic twice.
    """
    fh, size, name = open_source(path)
    with closing(fh):
        scanner = Scanner(fh, size, name, validate_crcs=validate_crcs)
        fast = _FastReader(scanner, topics)
        orderer = _ArrayOrderer()
        err: BagError | None = None

        def batch(cols: tuple[np.ndarray, ...] | None) -> InputBatch | None:
            if cols is None or not len(cols[0]):
                return None
            t, r, s, v = cols
            return InputBatch(fast.roles, fast.fields, fast.type_names, t, r, s, v)

        try:
            for block in scanner.blocks():
                cols, err = fast.parse(block)
                b = batch(orderer.push(cols, block.watermark))
                if b is not None:
                    yield b
                if err is not None:
                    break
        except BagError as exc:
            err = exc
        b = batch(orderer.flush())
        if b is not None:
            yield b
        if err is None and fast.unseen:
            t = sorted(fast.unseen)[0]
            role = fast.roles[fast.topic_role[t]]
            err = scanner.error(
                f"topic {t!r} (role {role!r}) not in bag; it has: "
                + _available(_topic_infos(scanner.channels, scanner.schemas, {})),
                None,
                None,
                t,
            )
        if err is not None:
            raise err


def iter_input_records(
    path: PathLike, topics: Mapping[str, str], *, validate_crcs: bool = True
) -> Iterator[tuple[int, str, int, tuple[float, ...]]]:
    """Like :func:`iter_inputs`, one ``(log_time_ns, role, stamp_ns, values)`` tuple each."""
    for b in iter_inputs(path, topics, validate_crcs=validate_crcs):
        yield from b.records()


def read_inputs(
    path: PathLike,
    topics: Mapping[str, str],
    *,
    strict: bool = True,
    validate_crcs: bool = True,
) -> InputData:
    """Read the liftoff node's inputs into numpy arrays, one :class:`TopicSeries` per role.

    Parameters
    ----------
    strict : bool
        ``True``: raise :class:`BagError` on a fault (its ``.partial`` is the
        :class:`InputData` read before it). ``False``: return that data with ``.error`` set.

    See :func:`iter_inputs` for ``topics`` and the fault semantics.
    """
    roles = tuple(topics)
    parts: list[list[tuple[np.ndarray, ...]]] = [[] for _ in roles]
    fields: tuple[tuple[str, ...], ...] = tuple(() for _ in roles)
    types: tuple[str, ...] = tuple("" for _ in roles)
    err: BagError | None = None
    try:
        for b in iter_inputs(path, topics, validate_crcs=validate_crcs):
            fields, types = b.fields, b.type_names
            for i in range(len(roles)):
                m = b.role_index == i
                if m.any():
                    w = len(b.fields[i])
                    parts[i].append((b.log_time_ns[m], b.stamp_ns[m], b.values[m, :w]))
    except BagError as exc:
        err = exc
    series: dict[str, TopicSeries] = {}
    for i, role in enumerate(roles):
        w = len(fields[i])
        if parts[i]:
            t = np.concatenate([p[0] for p in parts[i]])
            s = np.concatenate([p[1] for p in parts[i]])
            v = np.concatenate([p[2] for p in parts[i]])
        else:
            t = np.zeros(0, np.int64)
            s = np.zeros(0, np.int64)
            v = np.zeros((0, w), np.float64)
        series[role] = TopicSeries(role, topics[role], types[i], fields[i], t, s, v)
    data = InputData(series, err)
    if err is not None and strict:
        raise err.with_partial(data)
    return data

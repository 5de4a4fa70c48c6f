"""Write rosbag2 (Jazzy) compatible MCAP files without rclpy.

The layout is the one rosbag2's MCAP storage plugin writes: profile ``ros2``; one schema per
type (name ``pkg/msg/Type``, encoding ``ros2msg``, concatenated ``.msg`` text); one channel
per topic (encoding ``cdr``, metadata ``offered_qos_profiles`` and ``topic_type_hash``); a
metadata record ``rosbag2`` whose ``serialized_metadata`` is the bag's metadata YAML
(version 9). Output depends only on the input: no wall clock, no host names, fixed library
string, so the same calls give the same bytes (for the same mcap/zstandard/lz4 versions).
"""

from __future__ import annotations

import array
import contextlib
import dataclasses
import io
import operator
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Literal

import numpy as np
from mcap.writer import CompressionType, Writer

from ._msgdefs import (
    DefinitionLibrary,
    MessageDefinition,
    field_defaults,
    rihs01_hash,
    split_type_name,
)
from ._yaml import QOS_PRESETS, QosProfile, dump_yaml

__all__ = ["LIBRARY", "BagSummary", "BagWriter", "to_plain"]

LIBRARY = "liftoff_warning bagio 1"
ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
_TIME_MAX = 9223372036854775807  # rosbag2's starting_time for an empty bag
_U64 = 1 << 64

Compression = Literal["zstd", "lz4", "none"]
_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}


def to_plain(value: Any) -> Any:
    """Convert a message (dict, rclpy message, dataclass, simple object) to dicts and lists.

    numpy arrays and scalars become lists and Python numbers; ``bytes`` stay bytes
    (``uint8[]`` fields).
    """
    if value is None or isinstance(value, str | bytes | bool | int | float):
        return value
    if isinstance(value, Mapping):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_plain(v) for v in value]
    if isinstance(value, bytearray | memoryview):
        return bytes(value)
    if isinstance(value, array.array):
        return value.tolist()
    tolist = getattr(value, "tolist", None)  # numpy ndarray / numpy scalar
    if callable(tolist):
        return to_plain(tolist())
    fields = getattr(value, "get_fields_and_field_types", None)  # rclpy message
    if callable(fields):
        return {name: to_plain(getattr(value, name)) for name in fields()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    slots = getattr(type(value), "__slots__", None)
    if slots:
        names = [slots] if isinstance(slots, str) else list(slots)
        return {n: to_plain(getattr(value, n)) for n in names if hasattr(value, n)}
    if hasattr(value, "__dict__"):
        return {k: to_plain(v) for k, v in vars(value).items() if not k.startswith("_")}
    raise TypeError(f"cannot convert {type(value).__name__} to a ROS message field")


# ROS 2 primitive -> numpy dtype of rosbags' arrays and sequences of that primitive.
_DTYPES = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}
_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4  # rosbags.typesys.Nodetype values


class CdrEncoder:
    """Plain values (see :func:`to_plain`) -> CDR bytes, with ``rosbags``' public typestore.

    The type (``pkg/msg/Type``) and its dependencies come from the concatenated ``ros2msg``
    text (``get_types_from_msg``, ``Typestore.register``); ``Typestore.serialize_cdr``
    writes XCDR1 little endian as rmw_fastrtps does, padding bytes zero. Fields missing from
    the value get ROS defaults (0, ``""``, ``False``, zeroed arrays, empty sequences); keys
    that are not fields are ignored.
    """

    def __init__(self, type_name: str, text: str) -> None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        self.type_name = type_name
        self.store = get_typestore(Stores.EMPTY)
        self.store.register(get_types_from_msg(text, type_name))
        self._defaults = field_defaults(type_name, text)
        self._plans: dict[str, tuple[type, list[tuple[str, int, Any, Any]]]] = {}

    def _plan(self, type_name: str) -> tuple[type, list[tuple[str, int, Any, Any]]]:
        plan = self._plans.get(type_name)
        if plan is None:
            _consts, fields = self.store.fielddefs[type_name]
            defaults = self._defaults.get(type_name, {})
            plan = self._plans[type_name] = (
                self.store.types[type_name],
                [(name, int(desc[0]), desc[1], defaults.get(name)) for name, desc in fields],
            )
        return plan

    def _value(self, node: int, desc: Any, v: Any, where: str) -> Any:
        if node == _NAME:
            return self._build(desc, {} if v is None else v, f"{where}.")
        if node == _BASE:
            prim = desc[0]
            if v is None:
                return "" if prim in ("string", "wstring") else (False if prim == "bool" else 0)
            if prim in ("string", "wstring"):
                if not isinstance(v, str):
                    raise TypeError(f"{where}: expected str, got {type(v).__name__}")
            elif isinstance(v, bytes | str) and len(v) == 1:  # rclpy byte / char values
                return v[0] if isinstance(v, bytes) else ord(v)
            return v
        (sub_node, sub_desc), size = desc
        if sub_node == _BASE and sub_desc[0] in _DTYPES:
            dtype = _DTYPES[sub_desc[0]]
            if v is None:
                return np.zeros(size if node == _ARRAY else 0, dtype)
            if isinstance(v, list) and v and all(isinstance(x, bytes) for x in v):
                v = b"".join(v)  # rclpy byte[]: a list of 1-byte bytes
            if isinstance(v, bytes):
                return np.frombuffer(v, np.uint8).astype(dtype)
            return np.asarray(v, dtype=dtype).reshape(-1)
        if v is None:
            v = [None] * size if node == _ARRAY else []
        return [self._value(sub_node, sub_desc, x, f"{where}[{i}]") for i, x in enumerate(v)]

    def _build(self, type_name: str, value: Any, where: str) -> Any:
        cls, fields = self._plan(type_name)
        if not isinstance(value, Mapping):
            raise TypeError(f"{where or 'message'}: expected a mapping for {type_name}")
        return cls(
            **{
                name: self._value(node, desc, value.get(name, default), f"{where}{name}")
                for name, node, desc, default in fields
            }
        )

    def __call__(self, value: Any) -> bytes:
        """Encode ``value`` (plain dicts/lists/numbers, e.g. from :func:`to_plain`)."""
        msg = self._build(self.type_name, value, "")
        return bytes(self.store.serialize_cdr(msg, self.type_name))


def _time(value: Any, name: str) -> int:
    try:
        t = operator.index(value)  # int, numpy integers; not float
    except TypeError:
        raise ValueError(f"{name} must be an integer (ns): {value!r}") from None
    if not 0 <= t < _U64:
        raise ValueError(f"{name} must be in [0, 2**64): {t}")
    return t


@dataclass(frozen=True)
class TopicCount:
    """Per-topic result of a written bag."""

    topic: str
    type_name: str
    message_count: int


@dataclass(frozen=True)
class BagSummary:
    """What :meth:`BagWriter.close` wrote.

    Attributes
    ----------
    file_name : str
        Name recorded in the rosbag2 metadata (``relative_file_paths``).
    message_count : int
    start_time_ns, end_time_ns : int
        Smallest and largest log time (0 and 0 for an empty bag).
    topics : tuple of TopicCount
        Sorted by topic name.
    metadata_yaml : str
        The ``serialized_metadata`` text stored in the bag.
    """

    file_name: str
    message_count: int
    start_time_ns: int
    end_time_ns: int
    topics: tuple[TopicCount, ...]
    metadata_yaml: str


@dataclass
class _Topic:
    name: str
    type_name: str
    qos: QosProfile
    definition: MessageDefinition
    channel_id: int
    encoder: Any
    count: int = 0


class BagWriter:
    """Write a rosbag2-compatible MCAP bag (context manager).

    Parameters
    ----------
    target : path or binary stream
        ``.mcap`` file to create (parent directories are created) or a writable binary
        stream (left open).
    compression : {"zstd", "lz4", "none"}
        Chunk compression. ``zstd`` (default) and ``lz4`` come with the ``mcap`` package.
    chunk_size : int
        Uncompressed bytes per chunk before it is written (rosbag2's default is 768 KiB).
    msg_dirs : mapping of str to path, optional
        Extra ``.msg`` sources: package -> directory of ``<Type>.msg`` (searched first),
        e.g. ``{"liftoff_msgs": "msg_schemas/msg"}``.
    share_dirs : sequence of path, optional
        ``share`` roots to search instead of the installed ones.
    custom_data : mapping of str to str, optional
        rosbag2 ``custom_data``.
    file_name : str, optional
        File name recorded in the metadata; default: the target's name, or ``bag_0.mcap``.
    write_metadata_yaml : bool
        Also write ``metadata.yaml`` next to the file, as rosbag2 does for a bag directory
        (use one directory per bag: the file is overwritten).
    library : str
        MCAP header library string.
    """

    def __init__(
        self,
        target: str | os.PathLike[str] | IO[bytes],
        *,
        compression: Compression = "zstd",
        chunk_size: int = 768 * 1024,
        msg_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
        share_dirs: Sequence[str | os.PathLike[str]] | None = None,
        custom_data: Mapping[str, str] | None = None,
        file_name: str | None = None,
        write_metadata_yaml: bool = False,
        library: str = LIBRARY,
    ) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(_COMPRESSION)}: {compression!r}")
        self._path: Path | None = None
        if isinstance(target, str | os.PathLike):
            self._path = Path(target)
            self._path.parent.mkdir(parents=True, exist_ok=True)
            self._stream: IO[bytes] = open(self._path, "wb")  # noqa: SIM115 - closed in close()
            self._own_stream = True
        else:
            self._stream = target
            self._own_stream = False
        if write_metadata_yaml and self._path is None:
            raise ValueError("write_metadata_yaml needs a file path target")
        self._file_name = file_name or (self._path.name if self._path else "bag_0.mcap")
        self._write_metadata_yaml = write_metadata_yaml
        self._custom = dict(custom_data or {})
        for k, v in self._custom.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise TypeError("custom_data keys and values must be str")
        self._defs = DefinitionLibrary(msg_dirs, share_dirs)
        self._writer = Writer(
            self._stream,
            chunk_size=chunk_size,
            compression=_COMPRESSION[compression],
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._writer.start(profile="ros2", library=library)
        self._schemas: dict[str, int] = {}
        self._encoders: dict[str, CdrEncoder] = {}
        self._topics: dict[str, _Topic] = {}
        self._count = 0
        self._t_min = _TIME_MAX
        self._t_max = 0
        self._summary: BagSummary | None = None

    # ------------------------------------------------------------------ topics
    def add_topic(
        self,
        topic: str,
        type_name: str,
        qos: str | QosProfile = "sensor",
        *,
        schema_text: str | None = None,
        type_hash: str | None = None,
    ) -> MessageDefinition:
        """Register ``topic`` with ``type_name`` (``pkg/msg/Type``) and offered QoS.

        ``qos`` is ``"sensor"`` (best effort, volatile), ``"reliable"`` (reliable, volatile),
        ``"latched"`` (reliable, transient local) or a :class:`QosProfile`. Registering the
        same topic again with the same type and QoS is a no-op.

        ``schema_text`` (concatenated ros2msg text, e.g. :attr:`TopicInfo.schema_text` of the
        input bag) is the fallback when the type's ``.msg`` files are not found (no ROS
        install); ``type_hash`` then defaults to the input's hash if given, else the one
        computed from the text (``RIHS01``, via rosbags).

        Raises
        ------
        LookupError
            If the type's ``.msg`` (or a dependency's) is not found and no ``schema_text``
            is given.
        ValueError
            If the topic exists with another type/QoS, or arguments are invalid.
        """
        self._check_open()
        if isinstance(qos, str):
            if qos not in QOS_PRESETS:
                raise ValueError(f"qos must be one of {sorted(QOS_PRESETS)} or a QosProfile")
            profile = QOS_PRESETS[qos]
        elif isinstance(qos, QosProfile):
            profile = qos
        else:
            raise TypeError("qos must be a preset name or a QosProfile")
        if not topic or not isinstance(topic, str):
            raise ValueError("topic must be a non-empty string")
        definition = self._definition(type_name, schema_text, type_hash)
        if topic in self._topics:
            old = self._topics[topic]
            if old.type_name != definition.type_name or old.qos != profile:
                raise ValueError(
                    f"topic {topic!r} already added as {old.type_name} with another QoS/type"
                )
            return old.definition
        schema_id = self._schemas.get(definition.type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=definition.type_name,
                encoding="ros2msg",
                data=definition.text.encode("utf-8"),
            )
            self._schemas[definition.type_name] = schema_id
        channel_id = self._writer.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={
                "offered_qos_profiles": dump_yaml([profile.to_node()]),
                "topic_type_hash": definition.type_hash,
            },
        )
        encoder = self._encoders.get(definition.type_name)
        if encoder is None:
            encoder = CdrEncoder(definition.type_name, definition.text)
            self._encoders[definition.type_name] = encoder
        self._topics[topic] = _Topic(
            topic, definition.type_name, profile, definition, channel_id, encoder
        )
        return definition

    def _definition(
        self, type_name: str, schema_text: str | None, type_hash: str | None
    ) -> MessageDefinition:
        try:
            return self._defs.get(type_name)
        except LookupError:
            if schema_text is None:
                raise
        pkg, name = split_type_name(type_name)
        full = f"{pkg}/msg/{name}"
        return MessageDefinition(full, schema_text, type_hash or rihs01_hash(full, schema_text), ())

    # ---------------------------------------------------------------- messages
    def _topic(self, topic: str) -> _Topic:
        try:
            return self._topics[topic]
        except KeyError:
            raise ValueError(f"topic {topic!r} not added; call add_topic() first") from None

    def _add(self, t: _Topic, data: bytes, log_time_ns: int, publish_time_ns: int | None) -> None:
        log = _time(log_time_ns, "log_time_ns")
        pub = log if publish_time_ns is None else _time(publish_time_ns, "publish_time_ns")
        self._writer.add_message(t.channel_id, log, data, pub, sequence=0)
        t.count += 1
        self._count += 1
        self._t_min = min(self._t_min, log)
        self._t_max = max(self._t_max, log)

    def write(
        self,
        topic: str,
        msg: Any,
        log_time_ns: int,
        publish_time_ns: int | None = None,
    ) -> None:
        """Encode ``msg`` (dict, rclpy message or simple object) to CDR and append it.

        Missing fields get ROS defaults; numpy arrays are accepted. ``publish_time_ns``
        defaults to ``log_time_ns`` (rosbag2 stores receive time as log time).

        Raises
        ------
        ValueError
            Unknown topic, bad times, or a message that does not fit the type.
        """
        self._check_open()
        t = self._topic(topic)
        try:
            data = t.encoder(to_plain(msg))
        except Exception as exc:  # rosbags/numpy raise ValueError/struct.error/TypeError...
            raise ValueError(
                f"cannot encode message for topic {topic!r} as {t.type_name}: {exc}"
            ) from exc
        self._add(t, data, log_time_ns, publish_time_ns)

    def write_raw(
        self,
        topic: str,
        cdr: bytes | bytearray | memoryview,
        log_time_ns: int,
        publish_time_ns: int | None = None,
    ) -> None:
        """Append already serialised CDR (e.g. from ``rclpy.serialization``) unchanged.

        Raises
        ------
        ValueError
            Unknown topic, bad times, or data without a CDR encapsulation header.
        """
        self._check_open()
        t = self._topic(topic)
        data = bytes(cdr)
        if len(data) < 4 or data[0] != 0 or data[1] > 0x0B:
            raise ValueError(f"data for topic {topic!r} has no CDR encapsulation header")
        self._add(t, data, log_time_ns, publish_time_ns)

    # ---------------------------------------------------------------- metadata
    def _metadata_node(self) -> dict[str, Any]:
        empty = self._count == 0
        start = _TIME_MAX if empty else self._t_min
        duration = 0 if empty else self._t_max - self._t_min
        topics = [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type_name,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": [t.qos.to_node()],
                    "type_description_hash": t.definition.type_hash,
                },
                "message_count": t.count,
            }
            for t in sorted(self._topics.values(), key=lambda t: t.name)
        ]
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self._count,
            "topics_with_message_count": topics,
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self._file_name],
            "files": [
                {
                    "path": self._file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": self._count,
                }
            ],
            "custom_data": self._custom or None,
            "ros_distro": ROS_DISTRO,
        }

    def metadata_yaml(self) -> str:
        """Return ``metadata.yaml`` text for the messages written so far."""
        return dump_yaml({"rosbag2_bagfile_information": self._metadata_node()})

    # ----------------------------------------------------------------- closing
    def _check_open(self) -> None:
        if self._summary is not None:
            raise ValueError("BagWriter is closed")

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._summary is not None

    def close(self) -> BagSummary:
        """Write the rosbag2 metadata record, summary and footer; close an owned file.

        Idempotent: later calls return the same summary.
        """
        if self._summary is not None:
            return self._summary
        serialized = dump_yaml(self._metadata_node())
        try:
            self._writer.flush()  # finish the open chunk so the metadata record follows it
            self._writer.add_metadata("rosbag2", {"serialized_metadata": serialized})
            self._writer.finish()
            self._stream.flush()
        finally:
            if self._own_stream:
                self._stream.close()
        if self._write_metadata_yaml and self._path is not None:
            (self._path.parent / "metadata.yaml").write_text(self.metadata_yaml(), "utf-8")
        self._summary = BagSummary(
            file_name=self._file_name,
            message_count=self._count,
            start_time_ns=0 if self._count == 0 else self._t_min,
            end_time_ns=self._t_max,
            topics=tuple(
                TopicCount(t.name, t.type_name, t.count)
                for t in sorted(self._topics.values(), key=lambda t: t.name)
            ),
            metadata_yaml=serialized,
        )
        return self._summary

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            # keep what was written readable, but never mask the original exception
            with contextlib.suppress(Exception):
                self.close()


def write_bytes(
    topics: Sequence[tuple[str, str, str]],
    messages: Sequence[tuple[str, Any, int]],
    **kwargs: Any,
) -> bytes:
    """Write a small bag to memory: ``topics`` = (topic, type, qos), messages = (topic, msg, t).

    Convenience for tests and tools; returns the MCAP bytes.
    """
    buf = io.BytesIO()
    with BagWriter(buf, **kwargs) as w:
        for topic, type_name, qos in topics:
            w.add_topic(topic, type_name, qos)
        for topic, msg, t in messages:
            w.write(topic, msg, t)
    return buf.getvalue()

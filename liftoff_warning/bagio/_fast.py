"""Direct CDR field extraction for the liftoff node's input types.

CDR (XCDR1, as ROS 2 Jazzy's rmw_fastrtps writes it): 4-byte encapsulation header
``00 01 00 00`` (little endian; ``00 00`` = big endian), then the fields with natural
alignment relative to the byte after the header. Both inputs start with std_msgs/Header::

    +0  int32  stamp.sec
    +4  uint32 stamp.nanosec
    +8  uint32 frame_id length L (including the NUL)
    +12 L bytes of frame_id
    a = align8(12 + L): first float64 after the header

TwistStamped: twist.linear.x at a (the message is a + 48 bytes).
Imu: orientation x, y, z, w at a .. a+32, 9 covariance doubles, angular_velocity x, y, z at
a + 104, 9 covariance doubles, linear_acceleration at a + 200, 9 covariance doubles (the
message is a + 296 bytes). Of each covariance only element 0 is read: -1 there means "not
provided" (REP 145).
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass

__all__ = ["FAST_LAYOUTS", "FastLayout", "check_schema"]


@dataclass(frozen=True)
class FastLayout:
    """How to pull the wanted fields out of one message type.

    Attributes
    ----------
    type_name : str
        ``pkg/msg/Type``.
    fields : tuple of str
        Names of the value columns, in order.
    le, be : struct.Struct
        Value extractor from the first aligned float64 (little / big endian).
    need : int
        Bytes the full message occupies from that position (for bounds checks).
    """

    type_name: str
    fields: tuple[str, ...]
    le: struct.Struct
    be: struct.Struct
    need: int


FAST_LAYOUTS: dict[str, FastLayout] = {
    "geometry_msgs/msg/TwistStamped": FastLayout(
        "geometry_msgs/msg/TwistStamped",
        ("twist.linear.x",),
        struct.Struct("<d"),
        struct.Struct(">d"),
        48,
    ),
    "sensor_msgs/msg/Imu": FastLayout(
        "sensor_msgs/msg/Imu",
        (
            "orientation.x",
            "orientation.y",
            "orientation.z",
            "orientation.w",
            "orientation_covariance[0]",
            "angular_velocity.x",
            "angular_velocity.y",
            "angular_velocity.z",
            "angular_velocity_covariance[0]",
            "linear_acceleration.x",
            "linear_acceleration.y",
            "linear_acceleration.z",
            "linear_acceleration_covariance[0]",
        ),
        struct.Struct("<4dd64x3dd64x3dd"),
        struct.Struct(">4dd64x3dd64x3dd"),
        296,
    ),
}

# Minimal canonical definitions: field types and names that the offsets above rely on.
_CANON_TEXT = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    "geometry_msgs/Twist": "Vector3 linear\nVector3 angular",
    "geometry_msgs/TwistStamped": "std_msgs/Header header\nTwist twist",
    "sensor_msgs/Imu": (
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
        "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
        "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
        "float64[9] linear_acceleration_covariance"
    ),
}

_PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    }
)
_TYPE_TOKEN = re.compile(r"([A-Za-z][A-Za-z0-9_]*(?:/[A-Za-z0-9_]+){0,2})(<=\d+)?(\[(?:<=)?\d*\])?")
_FIELD_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_SEPARATOR = re.compile(r"^={3,}[ \t]*$", re.MULTILINE)
_MSG_LINE = re.compile(r"MSG:\s*(\S+)\s*$")

Signature = tuple[tuple[str, str], ...]


class SchemaMismatch(ValueError):
    """The schema text does not describe the layout the fast reader expects."""


def _short(name: str) -> str:
    parts = name.split("/")
    if len(parts) == 3 and parts[1] in ("msg", "srv"):
        return f"{parts[0]}/{parts[2]}"
    return name


def _norm_type(token: str, pkg: str) -> str:
    m = _TYPE_TOKEN.fullmatch(token)
    if m is None:
        raise SchemaMismatch(f"bad field type {token!r}")
    base, bound, arr = m.group(1), m.group(2) or "", m.group(3) or ""
    if base in _PRIMITIVES:
        return base + bound + arr
    if "/" in base:
        base = _short(base)
    elif base == "Header":
        base = "std_msgs/Header"
    else:
        base = f"{pkg}/{base}"
    return base + arr


def _signature(text: str, pkg: str) -> Signature:
    fields: list[tuple[str, str]] = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        toks = line.split()
        if len(toks) < 2:
            raise SchemaMismatch(f"line {raw.strip()[:40]!r} is not a field")
        typ, name = toks[0], toks[1]
        if "=" in name or (len(toks) > 2 and toks[2].startswith("=")):
            _norm_type(typ, pkg)  # constant: type must still be valid
            continue
        if _FIELD_NAME.fullmatch(name) is None:
            raise SchemaMismatch(f"bad field name {name!r}")
        fields.append((_norm_type(typ, pkg), name))
    return tuple(fields)


def parse_sections(schema_name: str, text: str) -> dict[str, Signature]:
    """Split concatenated ros2msg text into ``{pkg/Type: ((type, name), ...)}``.

    Raises
    ------
    SchemaMismatch
        If a section header or a field line does not parse.
    """
    out: dict[str, Signature] = {}
    for i, part in enumerate(_SEPARATOR.split(text)):
        if i == 0:
            name, body = _short(schema_name), part
        else:
            lines = part.lstrip("\n").split("\n", 1)
            m = _MSG_LINE.match(lines[0].strip())
            if m is None:
                raise SchemaMismatch(f"section {i} does not start with 'MSG: pkg/Type'")
            name, body = _short(m.group(1)), lines[1] if len(lines) > 1 else ""
        pkg = name.split("/")[0]
        out.setdefault(name, _signature(body, pkg))
    return out


_CANON: dict[str, Signature] = {
    name: _signature(text, name.split("/")[0]) for name, text in _CANON_TEXT.items()
}


def check_schema(layout: FastLayout, schema_name: str, text: str) -> None:
    """Check that ``text`` describes ``layout``'s type exactly where the offsets matter.

    Raises
    ------
    SchemaMismatch
        Naming the first type whose fields differ or which is missing.
    """
    sections = parse_sections(schema_name, text)
    todo = [_short(layout.type_name)]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        want = _CANON[name]
        got = sections.get(name)
        if got is None:
            raise SchemaMismatch(f"schema text has no definition of {name}")
        if got != want:
            raise SchemaMismatch(f"{name} fields {list(got)} differ from the expected {list(want)}")
        for typ, _ in want:
            base = typ.split("[", 1)[0]
            if base not in _PRIMITIVES:
                todo.append(base)

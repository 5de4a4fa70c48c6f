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
QuaternionStamped: quaternion x, y, z, w at a .. a+32 (the message is a + 32 bytes).
Imu: orientation x, y, z, w at a .. a+32, 9 covariance doubles, angular_velocity x, y, z at
a + 104, 9 covariance doubles, linear_acceleration at a + 200, 9 covariance doubles (the
message is a + 296 bytes). Of each covariance only element 0 is read: -1 there means "not
provided" (REP 145).
"""

from __future__ import annotations

import functools
import struct
from dataclasses import dataclass
from typing import Any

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
    # the optional axle_load input of the calibration (rear axle group's vertical load, N)
    "geometry_msgs/msg/WrenchStamped": FastLayout(
        "geometry_msgs/msg/WrenchStamped",
        ("wrench.force.z",),
        struct.Struct("<16xd"),
        struct.Struct(">16xd"),
        24,
    ),
    # the drive simulator's truth (liftoff_msgs/DriveTruth, msg_schemas/): seven float64
    # (speed ... inner_wheel_load at +48), bool lifted at +56, float64 steady_roll at +64
    "liftoff_msgs/msg/DriveTruth": FastLayout(
        "liftoff_msgs/msg/DriveTruth",
        ("inner_wheel_load", "lifted"),
        struct.Struct("<48xd?"),
        struct.Struct(">48xd?"),
        72,
    ),
    # the optional road_bank input (REP 103 road roll from the quaternion's roll)
    "geometry_msgs/msg/QuaternionStamped": FastLayout(
        "geometry_msgs/msg/QuaternionStamped",
        ("quaternion.x", "quaternion.y", "quaternion.z", "quaternion.w"),
        struct.Struct("<4d"),
        struct.Struct(">4d"),
        32,
    ),
}

# Minimal canonical definitions: field types and names that the offsets above rely on.
_CANON_TEXT = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/msg/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/msg/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    "geometry_msgs/msg/Twist": "Vector3 linear\nVector3 angular",
    "geometry_msgs/msg/TwistStamped": "std_msgs/Header header\nTwist twist",
    "geometry_msgs/msg/QuaternionStamped": "std_msgs/Header header\nQuaternion quaternion",
    "liftoff_msgs/msg/DriveTruth": (
        "std_msgs/Header header\nfloat64 speed\nfloat64 yaw_rate\nfloat64 curvature\n"
        "float64 lateral_accel\nfloat64 roll\nfloat64 roll_rate\nfloat64 inner_wheel_load\n"
        "bool lifted\nfloat64 steady_roll"
    ),
    "geometry_msgs/msg/Wrench": "Vector3 force\nVector3 torque",
    "geometry_msgs/msg/WrenchStamped": "std_msgs/Header header\nWrench wrench",
    "sensor_msgs/msg/Imu": (
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
        "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
        "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
        "float64[9] linear_acceleration_covariance"
    ),
}
_NAME = 2  # rosbags.typesys.Nodetype.NAME


class SchemaMismatch(ValueError):
    """The schema text does not describe the layout the fast reader expects."""


@functools.lru_cache(maxsize=64)
def _parse(text: str, type_name: str) -> dict[str, Any]:
    """``{pkg/msg/Type: fields}`` of concatenated ros2msg text, parsed by rosbags.

    Cached by text: a fleet opens thousands of bags with the same few schemas, and a parse
    costs a few ms (the callers only read the result).
    """
    from rosbags.typesys import get_types_from_msg

    try:
        return {
            name: fields for name, (_consts, fields) in get_types_from_msg(text, type_name).items()
        }
    except Exception as exc:  # rosbags' TypesysError and friends
        raise SchemaMismatch(f"does not parse as ros2msg ({type(exc).__name__}: {exc})") from None


_CANON: dict[str, Any] = {}


def _canon(name: str) -> Any:
    if name not in _CANON:
        _CANON[name] = _parse(_CANON_TEXT[name], name)[name]
    return _CANON[name]


def _type_str(node: int, desc: Any) -> str:
    if node == _NAME:
        return str(desc)
    if node == 1:  # BASE: (type, string bound)
        return str(desc[0])
    (sub_node, sub_desc), size = desc  # ARRAY (3) / SEQUENCE (4)
    return f"{_type_str(sub_node, sub_desc)}[{size if node == 3 else ''}]"


def _show(fields: Any) -> list[str]:
    return [f"{_type_str(node, desc)} {name}" for name, (node, desc) in fields]


def check_schema(layout: FastLayout, schema_name: str, text: str) -> None:
    """Check that ``text`` describes ``layout``'s type exactly where the offsets matter.

    The text is parsed with ``rosbags.typesys.get_types_from_msg``; the root type and every
    type it contains must have exactly the canonical fields (types, names, order, array
    sizes; constants and comments do not matter).

    Raises
    ------
    SchemaMismatch
        Naming the first type whose fields differ or which is missing.
    """
    root = schema_name if schema_name.count("/") == 2 else schema_name.replace("/", "/msg/", 1)
    sections = _parse(text, root)
    todo = [layout.type_name]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        want = _canon(name)
        got = sections.get(name)
        if got is None:
            raise SchemaMismatch(f"schema text has no definition of {name}")
        if list(got) != list(want):
            raise SchemaMismatch(
                f"{name} fields {_show(got)} differ from the expected {_show(want)}"
            )
        for _field, (node, desc) in want:
            if node == _NAME:
                todo.append(desc)

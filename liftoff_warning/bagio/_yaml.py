"""rosbag2-style YAML (as yaml-cpp's ``YAML::Dump`` writes it) and QoS profiles.

Only what rosbag2 metadata needs: block maps and sequences of maps/scalars, ints, bools,
strings, null. No trailing newline, sequences in maps indented by two, empty sequences as
``[]`` on their own line, null as ``~``, like the files rosbag2 writes.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["QOS_PRESETS", "QosPreset", "QosProfile", "dump_yaml", "qos_preset_of"]

# RMW_DURATION_INFINITE as rosbag2 Jazzy records it.
INFINITE: tuple[int, int] = (9223372036, 854775807)

QosPreset = Literal["sensor", "reliable", "latched"]


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile as rosbag2 (metadata version 9) serialises it.

    The defaults are what rosbag2 Jazzy records for a publisher seen through graph
    introspection: history and depth are not discoverable (``unknown``/``0``), deadline,
    lifespan and lease are infinite, liveliness automatic.
    """

    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "unknown"
    depth: int = 0
    deadline: tuple[int, int] = INFINITE
    lifespan: tuple[int, int] = INFINITE
    liveliness: str = "automatic"
    liveliness_lease_duration: tuple[int, int] = INFINITE
    avoid_ros_namespace_conventions: bool = False

    def to_node(self) -> dict[str, Any]:
        """Return the profile as an ordered mapping in rosbag2's key order."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": {"sec": self.deadline[0], "nsec": self.deadline[1]},
            "lifespan": {"sec": self.lifespan[0], "nsec": self.lifespan[1]},
            "liveliness": self.liveliness,
            "liveliness_lease_duration": {
                "sec": self.liveliness_lease_duration[0],
                "nsec": self.liveliness_lease_duration[1],
            },
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }


QOS_PRESETS: dict[str, QosProfile] = {
    # sensor data: best effort, volatile (rclpy qos_profile_sensor_data)
    "sensor": QosProfile(reliability="best_effort", durability="volatile"),
    "reliable": QosProfile(reliability="reliable", durability="volatile"),
    # latched: reliable + transient local (e.g. /tf_static, parameters published once)
    "latched": QosProfile(reliability="reliable", durability="transient_local"),
}

_PLAIN = re.compile(r"[A-Za-z_/][A-Za-z0-9_./\-]*")
_RESERVED = frozenset(
    {"~", "null", "true", "false", "yes", "no", "on", "off", "y", "n", ".inf", ".nan"}
)


def _scalar(v: Any) -> str:
    if v is None:
        return "~"
    if v is True:
        return "true"
    if v is False:
        return "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    s = str(v)
    if _PLAIN.fullmatch(s) and s.lower() not in _RESERVED:
        return s
    esc = (
        s.replace("\\", "\\\\")
        .replace('"', '\\"')
        .replace("\n", "\\n")
        .replace("\t", "\\t")
        .replace("\r", "\\r")
    )
    return f'"{esc}"'


def _entry(head: str, v: Any, indent: int, out: list[str]) -> None:
    if isinstance(v, Mapping):
        out.append(head)
        if v:
            _map(v, indent + 2, out)
        else:
            out.append(" " * (indent + 2) + "{}")
    elif isinstance(v, list | tuple):
        out.append(head)
        if v:
            _seq(v, indent + 2, out)
        else:
            out.append(" " * (indent + 2) + "[]")
    else:
        out.append(f"{head} {_scalar(v)}")


def _map(d: Mapping[str, Any], indent: int, out: list[str]) -> None:
    pad = " " * indent
    for k, v in d.items():
        _entry(f"{pad}{_scalar(k)}:", v, indent, out)


def _seq(items: list[Any] | tuple[Any, ...], indent: int, out: list[str]) -> None:
    pad = " " * indent
    for it in items:
        if isinstance(it, Mapping) and it:
            for i, (k, v) in enumerate(it.items()):
                lead = f"{pad}- " if i == 0 else f"{pad}  "
                _entry(f"{lead}{_scalar(k)}:", v, indent + 2, out)
        elif isinstance(it, Mapping | list | tuple):
            raise ValueError("nested empty maps / sequences of sequences are not supported")
        else:
            out.append(f"{pad}- {_scalar(it)}")


def dump_yaml(node: Mapping[str, Any] | list[Any]) -> str:
    """Serialise ``node`` the way yaml-cpp's ``YAML::Dump`` does (no trailing newline)."""
    out: list[str] = []
    if isinstance(node, Mapping):
        if not node:
            return "{}"
        _map(node, 0, out)
    else:
        if not node:
            return "[]"
        _seq(node, 0, out)
    return "\n".join(out)


_REL = re.compile(r"^\s*-?\s*reliability:\s*(\S+)", re.MULTILINE)
_DUR = re.compile(r"^\s*-?\s*durability:\s*(\S+)", re.MULTILINE)
# metadata versions <= 8 store the enums as integers (rmw_qos_*_policy_t)
_REL_INT = {"1": "reliable", "2": "best_effort"}
_DUR_INT = {"1": "transient_local", "2": "volatile"}


def qos_preset_of(offered_qos_profiles: str) -> str | None:
    """Map serialised offered QoS profiles onto ``"sensor"``/``"reliable"``/``"latched"``.

    Reads the first profile only (string or integer enums). Returns ``None`` if the text has
    no recognisable reliability/durability.
    """
    r = _REL.search(offered_qos_profiles)
    d = _DUR.search(offered_qos_profiles)
    if r is None or d is None:
        return None
    rel = _REL_INT.get(r.group(1), r.group(1).strip("\"'"))
    dur = _DUR_INT.get(d.group(1), d.group(1).strip("\"'"))
    if rel == "best_effort":
        return "sensor"
    if rel == "reliable":
        return "latched" if dur == "transient_local" else "reliable"
    return None

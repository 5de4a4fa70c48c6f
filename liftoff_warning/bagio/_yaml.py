"""rosbag2-style YAML (as yaml-cpp's ``YAML::Dump`` writes it) and QoS profiles, via PyYAML.

What rosbag2 metadata needs: block maps and sequences of maps/scalars, ints, bools, strings,
null. No trailing newline, sequences in maps indented by two, empty sequences as ``[]`` on
their own line, null as ``~``, like the files rosbag2 writes (PyYAML's emitter, configured
in :class:`_Dumper`; the bundled bags are byte-identical to the former hand-written emitter).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import yaml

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


class _Dumper(yaml.SafeDumper):
    """PyYAML configured to write what yaml-cpp's ``YAML::Dump`` writes for rosbag2.

    Differences from PyYAML's defaults: sequences in maps are indented, ``None`` is ``~``,
    strings are plain only when yaml-cpp leaves them plain (else double-quoted, never
    single-quoted), no line wrapping, and an empty map/sequence that is a map value goes on
    its own line (``key:\n  []``).
    """

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)

    def choose_scalar_style(self) -> str:
        style = super().choose_scalar_style()
        return '"' if style == "'" else style

    def _own_line(self) -> None:
        if self.flow_level == 0 and self.mapping_context and not self.root_context:
            indent: int | None = self.indent  # type: ignore[has-type]
            self.indent = (indent or 0) + self.best_indent
            self.write_indent()
            self.indent = indent

    def expect_flow_sequence(self) -> None:
        self._own_line()
        super().expect_flow_sequence()

    def expect_flow_mapping(self) -> None:
        self._own_line()
        super().expect_flow_mapping()


def _represent_str(dumper: yaml.SafeDumper, s: str) -> yaml.ScalarNode:
    plain = _PLAIN.fullmatch(s) is not None and s.lower() not in _RESERVED
    return dumper.represent_scalar("tag:yaml.org,2002:str", s, style=None if plain else '"')


def _represent_none(dumper: yaml.SafeDumper, _: None) -> yaml.ScalarNode:
    return dumper.represent_scalar("tag:yaml.org,2002:null", "~")


_Dumper.add_representer(str, _represent_str)
_Dumper.add_representer(type(None), _represent_none)
_Dumper.add_representer(tuple, yaml.SafeDumper.represent_list)


def dump_yaml(node: Mapping[str, Any] | list[Any]) -> str:
    """Serialise ``node`` the way yaml-cpp's ``YAML::Dump`` does (no trailing newline)."""
    text = yaml.dump(
        node,
        Dumper=_Dumper,
        default_flow_style=False,
        sort_keys=False,
        allow_unicode=True,
        indent=2,
        width=1 << 30,
    )
    return text.rstrip("\n")


# metadata versions <= 8 store the enums as integers (rmw_qos_*_policy_t)
_REL_INT = {"1": "reliable", "2": "best_effort"}
_DUR_INT = {"1": "transient_local", "2": "volatile"}
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def qos_preset_of(offered_qos_profiles: str) -> str | None:
    """Map serialised offered QoS profiles onto ``"sensor"``/``"reliable"``/``"latched"``.

    Reads the first profile only (string or integer enums). Returns ``None`` if the text is
    not YAML or has no recognisable reliability/durability.
    """
    try:
        doc = yaml.load(offered_qos_profiles, Loader=_Loader)  # CSafeLoader / SafeLoader
    except yaml.YAMLError:
        return None
    first = doc[0] if isinstance(doc, list) and doc else doc
    if not isinstance(first, dict):
        return None
    r, d = first.get("reliability"), first.get("durability")
    if r is None or d is None:
        return None
    rel = _REL_INT.get(str(r), str(r))
    dur = _DUR_INT.get(str(d), str(d))
    if rel == "best_effort":
        return "sensor"
    if rel == "reliable":
        return "latched" if dur == "transient_local" else "reliable"
    return None

"""Names shared by the replay's modules: topics, types, the error, constants."""

from __future__ import annotations

from collections.abc import Sequence

from liftoff_model.errors import LiftoffError
from liftoff_warning.bagio import TopicInfo
from liftoff_warning.monitor import Level

PROG = "liftoff-replay"
SPEED_TYPE = "geometry_msgs/msg/TwistStamped"
IMU_TYPE = "sensor_msgs/msg/Imu"
BANK_TYPE = "geometry_msgs/msg/QuaternionStamped"
AXLE_TYPE = "geometry_msgs/msg/WrenchStamped"
TRUTH_TYPE = "liftoff_msgs/msg/DriveTruth"
MARGIN_TYPE = "liftoff_msgs/msg/LiftoffMargin"
WARNING_TYPE = "liftoff_msgs/msg/LiftoffWarning"
MARGIN_TOPIC = "/liftoff/margin"
WARNING_TOPIC = "/liftoff/warning"
NODE_NAME = "liftoff_warning_node"
NS = 1_000_000_000
#: /clock publication grid of the live replay, emulated by the offline heartbeat timer.
CLOCK_TICK_NS = 50_000_000
ALARMS = (Level.ADVISORY, Level.WARNING, Level.CRITICAL)
ROLE_KEYS = ("speed", "yaw_rate", "roll", "imu", "truth", "road_bank", "axle_load")


class ReplayError(LiftoffError):
    """A user error (topic map, output, missing node): one line, exit code 2."""


def norm_type(name: str) -> str:
    """``pkg/Type`` -> ``pkg/msg/Type`` (ROS 1 style names in some bags)."""
    return name.replace("/", "/msg/", 1) if name.count("/") == 1 else name


def listing(infos: Sequence[TopicInfo]) -> str:
    """The bag's topics in one line (for error messages)."""
    items = [f"{t.topic} ({t.type_name or '?'}, {t.message_count} msgs)" for t in infos]
    return "; ".join(items) if items else "no topics"

"""Replay recorded drives through the liftoff service: offline (no ROS) or live (rclpy).

Modules, one concern each: :mod:`.topics` (which topic feeds which input),
:mod:`.truth` (when the wheels really lifted), :mod:`.offline` (the deterministic replay
through the node's own core), :mod:`.result` (the summary), :mod:`.writer` (the output
MCAP), :mod:`.plot`, :mod:`.live` (against a running node; the only one that imports
rclpy, when called), :mod:`.cli` (``liftoff-replay``).
"""

from __future__ import annotations

from typing import Any

from ._common import MARGIN_TOPIC, WARNING_TOPIC, ReplayError
from .cli import main
from .offline import replay_offline
from .plot import plot_result
from .result import Extreme, ReplayResult, ReplaySeries
from .topics import TopicMap, bag_custom_data, parse_topic_map, resolve_topic_map
from .truth import truth_liftoff

__all__ = [
    "MARGIN_TOPIC",
    "WARNING_TOPIC",
    "Extreme",
    "ReplayError",
    "ReplayResult",
    "ReplaySeries",
    "TopicMap",
    "bag_custom_data",
    "main",
    "parse_topic_map",
    "plot_result",
    "replay_live",
    "replay_offline",
    "resolve_topic_map",
    "truth_liftoff",
]


def replay_live(*args: Any, **kwargs: Any) -> Any:
    """:func:`liftoff_warning.replay.live.replay_live` (imports rclpy when called)."""
    from .live import replay_live as _live

    return _live(*args, **kwargs)

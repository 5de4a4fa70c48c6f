"""The one place the fleet tool touches :mod:`liftoff_warning.replay` and the service layer.

``liftoff_warning.replay`` is being reorganised; everything the fleet package needs from it
goes through the functions here, so re-pointing them is a one-file change.  Stable public
names only, except :func:`parse_params` and :func:`check_topic_map`, which call the replay
tool's own parsers so that ``liftoff-fleet --param`` / ``--topic-map`` accept and refuse
exactly what ``liftoff-replay`` does.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

from liftoff_model import DEFAULT_PRESET, MODEL_VERSION, ConfigError
from liftoff_model.banked import BankedTable
from liftoff_model.errors import LiftoffError
from liftoff_model.table import LiftoffTable
from liftoff_warning.monitor import MonitorParams
from liftoff_warning.replay import ReplayError, ReplayResult, replay_offline
from liftoff_warning.service import load_liftoff_table

__all__ = [
    "DEFAULT_PRESET",
    "MODEL_VERSION",
    "ConfigError",
    "FleetUserError",
    "LoadedTrailer",
    "ReplayError",
    "ReplayResult",
    "check_topic_map",
    "load_trailer_table",
    "params_dict",
    "parse_params",
    "replay_drive",
]


class FleetUserError(LiftoffError):
    """A user error of ``liftoff-fleet`` (bad glob, CSV, --param ...): one line, exit 2."""


class LoadedTrailer:
    """A liftoff table plus the label ``liftoff-replay`` prints for it."""

    def __init__(self, source: str, table: LiftoffTable | BankedTable, label: str) -> None:
        self.source = source
        self.table = table
        self.label = label


def parse_params(items: Sequence[str]) -> MonitorParams:
    """``--param NAME=VALUE`` items -> validated :class:`MonitorParams` (as liftoff-replay).

    Raises
    ------
    FleetUserError
        Naming the item and the field (unknown name, not a number, out of range).
    """
    from liftoff_warning.replay.cli import parse_monitor_params

    try:
        return parse_monitor_params(list(items))
    except ReplayError as exc:
        raise FleetUserError(str(exc)) from None


def params_dict(params: MonitorParams) -> dict[str, Any]:
    """Every monitor parameter by name (for cache keys and the report)."""
    return asdict(params)


def check_topic_map(text: str | None) -> None:
    """Refuse a malformed ``--topic-map`` before any drive is submitted."""
    from liftoff_warning.replay import parse_topic_map

    try:
        parse_topic_map(text)
    except ReplayError as exc:
        raise FleetUserError(str(exc)) from None


def load_trailer_table(source: str, banks_rad: Sequence[float] | None = None) -> LoadedTrailer:
    """Table for a preset / TOML / JSON table (``service.load_liftoff_table``); over
    curvature x bank with ``banks_rad`` (``service.banks_for(params.bank_source)``).

    Raises
    ------
    FleetUserError
        The model's one-line message for a bad trailer.
    """
    try:
        loaded = load_liftoff_table(source, (), banks_rad)
    except (ConfigError, OSError) as exc:
        raise FleetUserError(f"trailer {source!r}: {exc}") from None
    label = f"{loaded.table.trailer.name} ({loaded.description})"
    return LoadedTrailer(source, loaded.table, label)


def replay_drive(
    path: str | os.PathLike[str],
    table: LiftoffTable | BankedTable,
    params: MonitorParams,
    topic_map: str | None,
    *,
    heartbeat_period_s: float,
    trailer_label: str,
) -> ReplayResult:
    """Offline replay of one drive, exactly as ``liftoff-replay --json`` runs it (no -o).

    The per-evaluation series is kept (the fleet metrics are computed from it).  Without an
    output file the replay does not import rclpy (checked by tests/test_fleet.py).
    """
    return replay_offline(
        path,
        table,
        params,
        topic_map,
        None,
        heartbeat_period_s=heartbeat_period_s,
        frame_id="base_link",
        trailer=trailer_label,
        keep_series=True,
        progress=None,
    )

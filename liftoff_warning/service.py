"""The service layer under the node and the replay: what both adapters share, free of ROS.

Neither :mod:`liftoff_warning.node` nor :mod:`liftoff_warning.replay` re-implements what is
here: the one place that knows the kinds of trailer source (a preset name, a trailer TOML
file, a JSON table file).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from liftoff_model import PRESETS, ConfigError, build_table, load_table
from liftoff_model import load_trailer as _load_trailer
from liftoff_model.table import LiftoffTable

__all__ = ["LoadedTable", "load_liftoff_table"]


@dataclass(frozen=True)
class LoadedTable:
    """A liftoff table and where it came from."""

    table: LiftoffTable
    source: str
    overrides: tuple[str, ...]
    build_time_s: float

    @property
    def description(self) -> str:
        """``preset NAME`` / ``TOML file PATH`` / ``table file PATH``."""
        if self.source.lower().endswith(".json"):
            return f"table file {self.source}"
        if self.source in PRESETS:
            return f"preset {self.source}"
        return f"TOML file {self.source}"


def load_liftoff_table(source: str, overrides: Sequence[str] = ()) -> LoadedTable:
    """Table for a preset name, a TOML trailer file or a JSON table file.

    Raises
    ------
    ConfigError
        With the model's message for an unknown preset, a bad file or a bad override.
    """
    t0 = time.perf_counter()  # duration for the diagnostics only, never used in logic
    if not source.strip():
        raise ConfigError(
            f"trailer is empty (a preset: {', '.join(PRESETS)}; a TOML trailer "
            "file; or a JSON table file)"
        )
    if source.lower().endswith(".json"):
        if overrides:
            raise ConfigError(
                f"trailer_overrides cannot be applied to the precomputed table "
                f"{source}; use a preset or a TOML trailer file"
            )
        table = load_table(source)
    else:
        table = build_table(_load_trailer(source, overrides))
    return LoadedTable(table, source, tuple(overrides), time.perf_counter() - t0)

"""The service layer under the node and the replay: what both adapters share, free of ROS.

Neither :mod:`liftoff_warning.node` nor :mod:`liftoff_warning.replay` re-implements what is
here: the one place that knows the kinds of trailer source (a preset name, a trailer TOML
file, a JSON table file); the heartbeat's check-time rule (:class:`CheckClock`); the input
health, rate and rejection bookkeeping that ``/diagnostics`` reports.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from liftoff_model import PRESETS, ConfigError, build_table, load_table
from liftoff_model import load_trailer as _load_trailer
from liftoff_model.table import LiftoffTable
from liftoff_warning.monitor import Evaluation, Level, LiftoffMonitor
from liftoff_warning.reasons import InputFault, Reason

__all__ = [
    "CheckClock",
    "DiagLevel",
    "InputHealth",
    "InputHealthTracker",
    "LoadedTable",
    "load_liftoff_table",
    "monitor_health",
]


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


# -- heartbeat / check time ------------------------------------------------------------
class CheckClock:
    """The time at which the periodic heartbeat runs ``monitor.check``: one rule for all.

    The node clock ``now``, or later: if the sensors stamp ahead of the node clock,
    ``check(now)`` alone would never see them fall silent; the newest input stamp is then
    extrapolated by the node-clock time elapsed since it was first seen.  The node's timer
    and the offline replay's emulated timer both ask this object.
    """

    def __init__(self) -> None:
        self._newest = -math.inf
        self._seen_at = math.nan

    def check_time(self, monitor: LiftoffMonitor, now_s: float) -> float:
        """Check time for the heartbeat at node-clock time ``now_s``."""
        newest = max(s.last_stamp_s for s in monitor.input_status().values())
        if newest != self._newest:
            self._newest, self._seen_at = newest, now_s
        if not math.isfinite(newest):
            return now_s
        return max(now_s, newest + (now_s - self._seen_at))

    def heartbeat(self, monitor: LiftoffMonitor, now_s: float) -> Evaluation:
        """Run the heartbeat's check at node-clock time ``now_s``."""
        return monitor.check(self.check_time(monitor, now_s))


# -- input health ----------------------------------------------------------------------
class DiagLevel(enum.IntEnum):
    """Health level of a diagnostic item (the values of ``diagnostic_msgs/DiagnosticStatus``)."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class InputHealth:
    """What the diagnostics report about one input."""

    name: str
    """Monitor input: ``speed``, ``yaw_rate`` or ``roll``."""
    topic: str
    received: int
    rejected: int
    rejected_recent: int
    """Rejected since the previous report."""
    rate_hz: float
    """Message rate measured on the header stamps (msg/s; NaN before two reports)."""
    age_s: float
    """Clock now minus the last stamp (s; inf before the first message)."""
    fault: str
    fault_code: InputFault
    stale_timeout_s: float
    clock_offset_s: float
    """Last stamp minus clock now while messages arrive (s; NaN when none arrived since the
    previous report)."""

    def level(self) -> tuple[DiagLevel, str]:
        """Diagnostic level and message.

        STALE before the first message, ERROR while faulted or silent beyond the stale
        timeout, WARN when messages were rejected since the previous report, OK otherwise.
        """
        if self.received == 0:
            return DiagLevel.STALE, "no message received yet"
        if self.fault:
            return DiagLevel.ERROR, f"rejected: {self.fault}"
        if not self.age_s <= self.stale_timeout_s:
            if math.isfinite(self.clock_offset_s):
                return DiagLevel.ERROR, (
                    f"stale: messages arrive but their stamps are {-self.clock_offset_s:.2f} s "
                    "behind the clock (sensor clock / use_sim_time?)"
                )
            return DiagLevel.ERROR, f"stale: no message for {self.age_s:.2f} s"
        rate = f"{self.rate_hz:.1f} msg/s" if math.isfinite(self.rate_hz) else "receiving"
        if self.rejected_recent:
            return DiagLevel.WARN, f"{rate}, {self.rejected_recent} rejected since the last report"
        return DiagLevel.OK, rate


class InputHealthTracker:
    """Per-input rate and rejection bookkeeping between diagnostics reports."""

    def __init__(self, topics: Mapping[str, str]) -> None:
        self.topics = dict(topics)
        self._snapshot: dict[str, tuple[int, float]] = {}
        self._rates: dict[str, float] = {}
        self._rejected: dict[str, int] = {}

    def report(self, monitor: LiftoffMonitor, now_s: float) -> list[InputHealth]:
        """Health of every input at clock time ``now_s`` (advances the bookkeeping)."""
        out = []
        for name, s in monitor.input_status().items():
            received, last = s.received, s.last_stamp_s
            prev = self._snapshot.get(name)
            if prev is not None and last > prev[1]:
                self._rates[name] = (received - prev[0]) / (last - prev[1])
            elif prev is not None and received == prev[0]:
                self._rates[name] = 0.0
            arriving = prev is not None and received > prev[0] and math.isfinite(last)
            self._snapshot[name] = (received, last)
            recent = s.rejected - self._rejected.get(name, 0)
            self._rejected[name] = s.rejected
            out.append(
                InputHealth(
                    name=name,
                    topic=self.topics.get(name, name),
                    received=received,
                    rejected=s.rejected,
                    rejected_recent=recent,
                    rate_hz=self._rates.get(name, math.nan),
                    age_s=now_s - last if math.isfinite(last) else math.inf,
                    fault=s.fault,
                    fault_code=s.fault_code,
                    stale_timeout_s=monitor.params.stale_timeout_s,
                    clock_offset_s=last - now_s if arriving else math.nan,
                )
            )
        return out


def monitor_health(ev: Evaluation | None) -> tuple[DiagLevel, str]:
    """Diagnostic level and message of the monitor.

    This is the health of the warning function, not the warning itself: any available
    level (OK .. CRITICAL) is diagnostic OK; UNAVAILABLE is STALE while waiting for the
    first inputs and ERROR otherwise.
    """
    if ev is None:
        return DiagLevel.STALE, "no evaluation yet"
    text = f"{ev.level.name}: {ev.reason}"
    if ev.level != Level.UNAVAILABLE:
        return DiagLevel.OK, text
    if ev.reason_code & Reason.WAITING_FOR_INPUT:
        return DiagLevel.STALE, text
    return DiagLevel.ERROR, text

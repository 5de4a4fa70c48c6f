"""What a replay found: the summary (:class:`ReplayResult`) and how it is accumulated."""

from __future__ import annotations

import array
import math
import operator
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from liftoff_warning.monitor import Evaluation, Level
from liftoff_warning.reasons import Reason

from ._common import ALARMS, PROG
from .topics import TopicMap

_SERIES_FLOATS = (
    "stamp_s",
    "speed_mps",
    "liftoff_speed_mps",
    "speed_ratio",
    "roll_rad",
    "liftoff_roll_rad",
    "expected_roll_rad",
    "roll_ratio",
    "road_bank_rad",
)
#: One series row of an evaluation but its heartbeat flag, read in one C call.
_ROW = operator.attrgetter(*_SERIES_FLOATS, "level", "valid")


@dataclass(frozen=True)
class ReplaySeries:
    """Per-evaluation time series (the margins the node publishes), numpy arrays.

    ``stamp_s`` is the evaluation (header) stamp; ``heartbeat`` marks evaluations made by the
    heartbeat (published as margins because they changed the level; offline only).
    """

    stamp_s: np.ndarray
    level: np.ndarray
    valid: np.ndarray
    heartbeat: np.ndarray
    speed_mps: np.ndarray
    liftoff_speed_mps: np.ndarray
    speed_ratio: np.ndarray
    roll_rad: np.ndarray
    liftoff_roll_rad: np.ndarray
    expected_roll_rad: np.ndarray
    roll_ratio: np.ndarray
    road_bank_rad: np.ndarray
    """Road roll the roll figures were corrected for (rad, REP 103; 0 with bank_source zero)."""

    def __len__(self) -> int:
        return int(self.stamp_s.shape[0])

    def levels_by_stamp(self) -> dict[int, int]:
        """The level after the last evaluation at each stamp (ns, as the header carries it),
        heartbeat evaluations included: the node publishes their level changes as margins
        too, so a live and an offline replay of one bag give the same map."""
        stamps = np.round(self.stamp_s * 1e9).astype(np.int64)
        return dict(zip(stamps.tolist(), self.level.tolist(), strict=True))


@dataclass(frozen=True)
class LevelChange:
    """A level change as the node publishes it on ``liftoff/warning``: when, to what, why."""

    stamp_s: float
    """Header stamp (s)."""
    t_s: float
    """Seconds from the bag start."""
    level: str
    """The new level's name."""
    reason_code: int
    """Bits of :class:`liftoff_warning.reasons.Reason`."""
    reason_names: tuple[str, ...]
    reason: str
    """The human text beside the code."""
    heartbeat: bool
    """Made by the heartbeat (a silent input), not by an input message."""
    index: int
    """Index of this evaluation in :class:`ReplaySeries` (with ``keep_series``)."""


@dataclass(frozen=True)
class Extreme:
    """An extreme value over the valid evaluations and when (s from bag start) it occurred."""

    value: float
    at_s: float


@dataclass(frozen=True)
class ReplayResult:
    """Outcome of a replay (offline or live): what a person reads in the summary.

    Times ``*_s`` are seconds from the bag start (the first evaluation's stamp,
    ``start_stamp_s``); ``None`` means "never".  ``lead_time_s[level]`` is the truth
    liftoff time minus the first time the level (or a higher one) was reached: positive
    means the warning came before the liftoff.
    """

    bag: str
    mode: str
    trailer: str
    topics: TopicMap
    start_stamp_s: float
    duration_s: float
    inputs: dict[str, int]
    rejected: dict[str, dict[str, int]] | None
    inputs_unanswered: int | None
    evaluations: int
    heartbeat_changes: int
    clock_resets: int
    first_level_s: dict[str, float | None]
    truth_topic: str | None
    truth_liftoff_s: float | None
    lead_time_s: dict[str, float | None]
    min_speed_margin: Extreme | None
    max_speed_ratio: Extreme | None
    max_roll_ratio: Extreme | None
    min_time_to_liftoff: Extreme | None
    time_in_level_s: dict[str, float]
    output: str | None
    margins_written: int
    warnings_written: int
    inputs_written: int
    error: str | None = None
    series: ReplaySeries | None = None
    #: every level change, offline (the live replay sees margins, which carry no reason)
    level_changes: tuple[LevelChange, ...] = ()

    @property
    def ok(self) -> bool:
        """No fault while reading (or playing) the bag."""
        return self.error is None

    @property
    def unavailable_s(self) -> float:
        """Time spent UNAVAILABLE (s)."""
        return self.time_in_level_s.get(Level.UNAVAILABLE.name, 0.0)

    @property
    def inputs_total(self) -> int:
        """Input messages read (offline) or published (live)."""
        return sum(self.inputs.values())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (no series; non-finite numbers become ``None``)."""

        def clean(v: Any) -> Any:
            if isinstance(v, float):
                return v if math.isfinite(v) else None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, Extreme):
                return {"value": clean(v.value), "at_s": clean(v.at_s)}
            if isinstance(v, TopicMap):
                return {f.name: getattr(v, f.name) for f in fields(v)}
            if isinstance(v, LevelChange):
                return {f.name: clean(getattr(v, f.name)) for f in fields(v)}
            if isinstance(v, tuple):
                return [clean(x) for x in v]
            return v

        out = {f.name: clean(getattr(self, f.name)) for f in fields(self) if f.name != "series"}
        out["unavailable_s"] = clean(self.unavailable_s)
        out["truth_liftoff"] = self.truth_text()
        return out

    def truth_text(self) -> str:
        """``"at 12.30 s"``, ``"no liftoff in truth"`` or ``"no truth topic"``."""
        if self.truth_topic is None:
            return "no truth topic"
        if self.truth_liftoff_s is None:
            return "no liftoff in truth"
        return f"at {self.truth_liftoff_s:.2f} s"

    def text(self) -> str:
        """The summary a person reads."""
        lines = [f"{PROG} ({self.mode}): {self.bag}", f"  trailer          {self.trailer}"]
        if self.evaluations:
            lines.append(
                f"  duration         {self.duration_s:.2f} s of bag time (stamps from "
                f"{self.start_stamp_s:.3f} s)"
            )
        else:
            lines.append("  duration         no input message evaluated")
        ins = ", ".join(
            f"{t} {n} ({self.topics.roles_of(t) or 'truth'})" for t, n in self.inputs.items()
        )
        lines.append(f"  inputs {'read' if self.mode == 'offline' else 'sent'}      {ins}")
        if self.rejected is None:
            rej = "not observable live (the node's /diagnostics count them)"
        elif not any(self.rejected.values()):
            rej = "none"
        else:
            rej = "; ".join(
                f"{name} {sum(r.values())} (" + ", ".join(f"{k}: {v}" for k, v in r.items()) + ")"
                for name, r in self.rejected.items()
                if r
            )
        lines.append(f"  inputs rejected  {rej}")
        if self.inputs_unanswered:
            lines.append(
                f"  NOT ANSWERED     {self.inputs_unanswered} inputs got no margin within the "
                "answer timeout (dropped on the way? the node's input QoS is best effort)"
            )
        extra = (
            f" ({self.heartbeat_changes} of them level changes at heartbeats)"
            if self.mode == "offline"
            else " (margins received)"
        )
        lines.append(f"  evaluations      {self.evaluations}{extra}")
        if self.clock_resets:
            lines.append(f"  clock resets     {self.clock_resets}")
        for lvl in ALARMS:
            t = self.first_level_s.get(lvl.name)
            if t is None:
                lines.append(f"  first {lvl.name:<10} never")
                continue
            lead = self.lead_time_s.get(lvl.name)
            if self.truth_topic is None:
                how = "(no truth topic)"
            elif self.truth_liftoff_s is None:
                how = "(no liftoff in truth)"
            elif lead is not None and lead >= 0:
                how = f"lead time {lead:.2f} s before the truth liftoff"
            else:
                how = f"LATE: {-(lead or 0.0):.2f} s after the truth liftoff"
            lines.append(f"  first {lvl.name:<10} at {t:8.2f} s   {how}")
        src = f" ({self.truth_topic})" if self.truth_topic else ""
        lines.append(f"  truth liftoff    {self.truth_text()}{src}")

        def ext(e: Extreme | None, fmt: str, unit: str) -> str:
            if e is None or not math.isfinite(e.value):
                return "n/a (no valid evaluation in a turn)"
            return f"{e.value:{fmt}}{unit} at {e.at_s:.2f} s"

        lines.append(f"  min speed margin {ext(self.min_speed_margin, '.2f', ' m/s')}")
        lines.append(f"  max speed ratio  {ext(self.max_speed_ratio, '.3f', '')}")
        lines.append(f"  max roll ratio   {ext(self.max_roll_ratio, '.3f', '')}")
        ttl = self.min_time_to_liftoff
        lines.append(
            "  min time to lift "
            + (ext(ttl, ".2f", " s") if ttl is not None and math.isfinite(ttl.value) else "never")
        )
        lines.append(
            "  time in level    "
            + ", ".join(
                f"{k} {v:.2f} s"
                for k, v in self.time_in_level_s.items()
                if k != Level.UNAVAILABLE.name
            )
        )
        lines.append(f"  UNAVAILABLE      {self.unavailable_s:.2f} s")
        if self.output:
            lines.append(
                f"  output           {self.output} ({self.inputs_written} inputs, "
                f"{self.margins_written} margins, {self.warnings_written} warnings)"
            )
        if self.error:
            lines.append(f"  ERROR            {self.error}")
        return "\n".join(lines)


class Accumulator:
    """Summary statistics and series over evaluations, in publication order."""

    def __init__(self, keep_series: bool = True) -> None:
        self.n = 0
        self.heartbeat_changes = 0
        self.t0 = math.nan
        self.t_prev = math.nan
        self.lvl_prev = Level.UNAVAILABLE
        self.time_in = dict.fromkeys(Level, 0.0)
        self.first: dict[Level, float] = {}
        self.top = -1
        self.margin = (math.inf, math.nan)
        self.speed_ratio = (-math.inf, math.nan)
        self.roll_ratio = (-math.inf, math.nan)
        self.ttl = (math.inf, math.nan)
        self.keep = keep_series
        # one interleaved row per evaluation (the floats, then level, valid, heartbeat):
        # one ``extend`` of an attrgetter tuple and one ``append`` per evaluation
        self.rows = array.array("d")
        self.changes: list[tuple[float, Evaluation, bool, int]] = []

    def add(self, ev: Evaluation, heartbeat: bool = False) -> None:
        t = ev.stamp_s
        lvl = ev.level
        if self.n:
            dt = t - self.t_prev
            if dt > 0:
                self.time_in[self.lvl_prev] += dt
        else:
            self.t0 = t
        self.n += 1
        self.t_prev = t
        self.lvl_prev = lvl
        if ev.level_changed:
            self.changes.append((t, ev, heartbeat, self.n - 1))
        if heartbeat:
            self.heartbeat_changes += 1
        if lvl != Level.UNAVAILABLE and lvl > self.top:
            for a in ALARMS:
                if a <= lvl and a not in self.first:
                    self.first[a] = t
            self.top = int(lvl)
        if ev.valid:
            if ev.speed_margin_mps < self.margin[0]:
                self.margin = (ev.speed_margin_mps, t)
            if ev.speed_ratio > self.speed_ratio[0]:
                self.speed_ratio = (ev.speed_ratio, t)
            if ev.roll_ratio > self.roll_ratio[0]:
                self.roll_ratio = (ev.roll_ratio, t)
            if ev.time_to_liftoff_s < self.ttl[0]:
                self.ttl = (ev.time_to_liftoff_s, t)
        if self.keep:
            rows = self.rows
            rows.extend(_ROW(ev))
            rows.append(heartbeat)

    def series(self) -> ReplaySeries | None:
        if not self.keep:
            return None
        nf = len(_SERIES_FLOATS)
        # column-major copy: each series is a contiguous, writable row of ``by_col``
        by_col = np.frombuffer(self.rows, dtype=np.float64).reshape(-1, nf + 3).T.copy()
        cols = {n: by_col[j] for j, n in enumerate(_SERIES_FLOATS)}
        return ReplaySeries(
            level=by_col[nf].astype(np.uint8),
            valid=by_col[nf + 1] != 0.0,
            heartbeat=by_col[nf + 2] != 0.0,
            **cols,
        )

    def result(self, **kw: Any) -> ReplayResult:
        t0 = self.t0 if self.n else math.nan
        rel = (lambda t: t - t0) if self.n else (lambda t: t)

        def ext(pair: tuple[float, float]) -> Extreme | None:
            v, t = pair
            return None if math.isnan(t) else Extreme(v, rel(t))

        truth_abs = kw.pop("truth_abs")
        truth = rel(truth_abs) if truth_abs is not None else None
        first = {a.name: (rel(self.first[a]) if a in self.first else None) for a in ALARMS}
        lead = {
            k: (truth - v if truth is not None and v is not None else None)
            for k, v in first.items()
        }
        return ReplayResult(
            start_stamp_s=t0,
            duration_s=(self.t_prev - t0) if self.n else 0.0,
            evaluations=self.n,
            heartbeat_changes=self.heartbeat_changes,
            first_level_s=first,
            truth_liftoff_s=truth,
            lead_time_s=lead,
            min_speed_margin=ext(self.margin),
            max_speed_ratio=ext(self.speed_ratio),
            max_roll_ratio=ext(self.roll_ratio),
            min_time_to_liftoff=ext(self.ttl),
            time_in_level_s={lv.name: self.time_in[lv] for lv in Level},
            series=self.series(),
            level_changes=tuple(
                LevelChange(
                    stamp_s=t,
                    t_s=rel(t),
                    level=ev.level.name,
                    reason_code=int(ev.reason_code),
                    reason_names=tuple(Reason(ev.reason_code).names),
                    reason=ev.reason,
                    heartbeat=hb,
                    index=i,
                )
                for t, ev, hb, i in self.changes
            ),
            **kw,
        )

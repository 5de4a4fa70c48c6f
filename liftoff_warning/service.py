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
from dataclasses import dataclass, replace

from liftoff_model import PRESETS, ConfigError, build_table, liftoff, load_table
from liftoff_model import load_trailer as _load_trailer
from liftoff_model.banked import BankedTable, load_banked_table
from liftoff_model.road import parse_angle
from liftoff_model.statics import box_weight_from_axle_load
from liftoff_model.table import LiftoffTable
from liftoff_model.trailer import Trailer
from liftoff_warning.calibration import (
    CalibrationError,
    CalibrationEstimate,
    CalibrationParams,
    CalibrationState,
    Segment,
    SegmentDetector,
    SegmentParams,
    estimate,
)
from liftoff_warning.calibration.store import CalibrationStore, trailer_fingerprint
from liftoff_warning.monitor import Evaluation, Level, LiftoffMonitor
from liftoff_warning.reasons import InputFault, Reason

__all__ = [
    "SERVICE_BANKS_RAD",
    "CalibrationMode",
    "CalibrationService",
    "CheckClock",
    "DiagLevel",
    "InputHealth",
    "InputHealthTracker",
    "LoadedTable",
    "banks_for",
    "load_liftoff_table",
    "monitor_health",
]


#: The bank axis of the table the node and the replay build when ``bank_source`` is not
#: zero (superelevation, + = falls toward the curve centre; ``liftoff_model.road``): an
#: adverse crown of 4 % to the 10 % above the usual highway maximum (AASHTO e_max 8-10 %),
#: 4 % steps (bilinear lookup error vs direct solves ~1.5e-4 in speed, loaded thesis trailer
#: at 100 m); beyond it the nearest bank's limits are used and the reason says so.
SERVICE_BANKS_RAD: tuple[float, ...] = tuple(
    parse_angle(a) for a in ("-4%", "0", "4%", "8%", "10%")
)


def banks_for(bank_source: str) -> tuple[float, ...] | None:
    """The bank axis a monitor with ``bank_source`` needs (``None``: a flat table)."""
    return None if bank_source == "zero" else SERVICE_BANKS_RAD


@dataclass(frozen=True)
class LoadedTable:
    """A liftoff table and where it came from."""

    table: LiftoffTable | BankedTable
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


def load_liftoff_table(
    source: str, overrides: Sequence[str] = (), banks_rad: Sequence[float] | None = None
) -> LoadedTable:
    """Table for a preset name, a TOML trailer file or a JSON table file.

    With ``banks_rad`` (see :func:`banks_for`) a :class:`BankedTable` over curvature x bank:
    built at those banks from a trailer, or read from a JSON file (``liftoff-table/2``; a
    flat ``liftoff-table/1`` file becomes a one-bank table, whose limits the monitor uses at
    every bank and flags ``BANK_OUTSIDE_TABLE`` where the bank differs).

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
        table = load_table(source) if banks_rad is None else load_banked_table(source)
    elif banks_rad is not None:
        table = build_table(_load_trailer(source, overrides), banks_rad=banks_rad)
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


# -- online calibration (issue 11) -----------------------------------------------------
class CalibrationMode(enum.Enum):
    """The node parameter ``calibration``."""

    OFF = "off"
    ADVISE = "advise"
    APPLY = "apply"

    @classmethod
    def parse(cls, raw: str) -> CalibrationMode:
        try:
            return cls(str(raw).strip().lower())
        except ValueError:
            raise ConfigError(
                f"calibration = {raw!r}: expected one of off, advise, apply"
            ) from None


#: Half-width ratio needed before a *higher* liftoff speed than the applied one is applied.
APPLY_HIGHER_RATIO = 0.025
#: An estimate is re-applied only when a figure moved by more than this ratio.
REAPPLY_RATIO = 0.005
#: Time constant of the mean of the axle-load input (s): bumps, braking and cornering move
#: the measured load for a second or two; the cargo changes only at a stop.
AXLE_LOAD_TAU_S = 30.0
#: The measured box weight is re-taken (and the estimate refitted) when it moved by more.
AXLE_LOAD_UPDATE_RATIO = 0.01


class CalibrationService:
    """Segments, fit, store and the apply rule: one object, called by node and replay alike.

    ``on_evaluation(ev)`` per monitor evaluation (cheap: bin sums); it returns a new
    :class:`~liftoff_warning.calibration.CalibrationEstimate` when a segment finished or a
    long stop reset the learning, else ``None``.  In ``apply`` mode ``table_to_apply`` then
    holds the table the caller swaps into the monitor (``monitor.set_table``).

    Applying is conservative: an estimate with a lower liftoff speed (at every radius and
    direction of the figures) than the applied trailer is applied as soon as it is confident
    (or a mismatch); otherwise only once every interval half-width is <= 2.5 % *and* the box
    weight is measured (``known_box_weight_n``): at the configured weight a lighter box
    looks like a lower CG and its liftoff speed comes out 15-18 % too high.
    """

    def __init__(
        self,
        configured: Trailer,
        mode: CalibrationMode = CalibrationMode.OFF,
        *,
        trailer_id: str = "",
        store_path: str | None = None,
        params: CalibrationParams | None = None,
        segment_params: SegmentParams | None = None,
        banks_rad: Sequence[float] | None = None,
    ) -> None:
        self.configured = configured
        #: bank axis of the tables it applies (the monitor's, :func:`banks_for`)
        self.banks_rad = None if banks_rad is None else tuple(banks_rad)
        self.mode = mode
        self.trailer_id = trailer_id or configured.name
        self.params = params or CalibrationParams()
        self.params.validate()
        self.detector = SegmentDetector(segment_params)
        self.store = CalibrationStore(store_path)
        self._fp = trailer_fingerprint(configured)
        self.segments: list[Segment] = self.store.load(self.trailer_id, self._fp)
        self.applied: Trailer | None = None
        self.table_to_apply: LiftoffTable | BankedTable | None = None
        self.resets = 0
        self.estimate: CalibrationEstimate | None = None
        #: axle-load samples taken and refused (non-finite, out of order, impossible)
        self.axle_load_samples = 0
        self.axle_load_rejected = 0
        self._axle_mean_n = math.nan
        self._axle_stamp_s = -math.inf
        if self.segments and mode != CalibrationMode.OFF:
            self._refit()

    @property
    def enabled(self) -> bool:
        return self.mode != CalibrationMode.OFF

    def on_evaluation(self, ev: Evaluation) -> CalibrationEstimate | None:
        if self.mode is CalibrationMode.OFF:
            return None
        segs, stopped = self.detector.add(ev)
        if stopped:
            self.reset(f"stop of at least {self.detector.params.forget_after_stop_s:g} s (reload?)")
            return self.estimate
        if not segs:
            return None
        self.segments += segs
        self.store.save(self.trailer_id, self._fp, self.segments)
        return self._refit()

    def on_message(
        self, ev: Evaluation, axle_load: tuple[float, float] | None = None
    ) -> CalibrationEstimate | None:
        """After each input message's evaluation (node and replay alike): the evaluation,
        then the axle load ``(stamp s, N)`` if the message was one.  The newest estimate
        produced, or None."""
        est = self.on_evaluation(ev)
        if axle_load is not None:
            est = self.on_axle_load(*axle_load) or est
        return est

    def on_axle_load(self, stamp_s: float, load_n: float) -> CalibrationEstimate | None:
        """A rear axle-group load sample (N, both sides; trailer EBS or air bellows).

        Its running mean (:data:`AXLE_LOAD_TAU_S`) gives the cargo-box weight through the
        static moment balance (:func:`liftoff_model.statics.box_weight_from_axle_load`),
        which the steady roll cannot separate from the CG height.  Returns the refitted
        estimate when the measured weight moved by more than :data:`AXLE_LOAD_UPDATE_RATIO`
        (or was first taken), else None.  A non-finite, out-of-order or impossible sample
        is counted in ``axle_load_rejected`` and changes nothing.
        """
        if self.mode is CalibrationMode.OFF:
            return None
        if not (math.isfinite(stamp_s) and stamp_s > self._axle_stamp_s and stamp_s > 0.0):
            self.axle_load_rejected += 1
            return None
        try:  # the sample itself must be a possible load of this trailer
            replace(
                self.params, known_box_weight_n=box_weight_from_axle_load(self.configured, load_n)
            ).validate()
        except (ConfigError, CalibrationError):
            self.axle_load_rejected += 1
            return None
        dt = stamp_s - self._axle_stamp_s
        self._axle_stamp_s = stamp_s
        if math.isfinite(self._axle_mean_n):
            self._axle_mean_n += (1.0 - math.exp(-dt / AXLE_LOAD_TAU_S)) * (
                load_n - self._axle_mean_n
            )
        else:
            self._axle_mean_n = load_n
        # a mean of possible loads is a possible load
        weight = box_weight_from_axle_load(self.configured, self._axle_mean_n)
        self.axle_load_samples += 1
        cur = self.params.known_box_weight_n
        if cur is not None and abs(weight / cur - 1.0) <= AXLE_LOAD_UPDATE_RATIO:
            return None
        self.params = replace(self.params, known_box_weight_n=weight)
        return self._refit()

    @property
    def axle_load_mean_n(self) -> float:
        """The running mean of the axle-load input (N; NaN before the first sample)."""
        return self._axle_mean_n

    def finish(self) -> CalibrationEstimate | None:
        """End of the data (offline): close an open segment."""
        if self.mode is CalibrationMode.OFF:
            return None
        segs = self.detector.flush()
        if not segs:
            return None
        self.segments += segs
        self.store.save(self.trailer_id, self._fp, self.segments)
        return self._refit()

    def new_drive(self) -> CalibrationEstimate | None:
        """Between recorded drives (``liftoff-calibrate``): close the open segment and start
        a fresh detector, keeping the learned segments."""
        est = self.finish()
        self.detector = SegmentDetector(self.detector.params)
        return est

    def reset(self, why: str) -> None:
        self.segments = []
        self.resets += 1
        self.store.save(self.trailer_id, self._fp, [])
        self.estimate = estimate(self.configured, [], self.params)
        self.estimate = replace(self.estimate, notes=(*self.estimate.notes, f"reset: {why}"))
        if self.applied is not None and self.mode is CalibrationMode.APPLY:
            self.applied = None
            self.table_to_apply = self._build(self.configured)

    def _refit(self) -> CalibrationEstimate:
        est = estimate(self.configured, self.segments, self.params)
        self.estimate = est
        if self.mode is CalibrationMode.APPLY:
            self._maybe_apply(est)
        return est

    def _maybe_apply(self, est: CalibrationEstimate) -> None:
        if est.state == CalibrationState.LEARNING:
            return
        current = [f.configured_mps for f in est.figures]
        if self.applied is not None:
            current = [
                liftoff(self.applied, f.radius_m, f.direction).speed_mps for f in est.figures
            ]
        new = [f.speed_mps for f in est.figures]
        if max(abs(n / c - 1.0) for n, c in zip(new, current, strict=True)) <= REAPPLY_RATIO:
            return
        lower = all(n <= c for n, c in zip(new, current, strict=True))
        if not lower and not est.weight_measured:
            # Only W_C x h is known: a lighter box (higher, unsafe figure) cannot be told
            # from a lower CG; a higher liftoff speed needs a measured weight.
            return
        if lower or est.max_half_width_ratio <= APPLY_HIGHER_RATIO:
            self.applied = est.trailer
            self.table_to_apply = self._build(est.trailer)

    def _build(self, trailer: Trailer) -> LiftoffTable | BankedTable:
        if self.banks_rad is None:
            return build_table(trailer)
        return build_table(trailer, banks_rad=self.banks_rad)

    def take_table(self) -> LiftoffTable | BankedTable | None:
        """The table to swap in now (once), or None."""
        t, self.table_to_apply = self.table_to_apply, None
        return t

    def annotate(self, ev: Evaluation) -> Evaluation:
        """``ev`` with the mismatch note appended to its reason (the published warning)."""
        if self.estimate is None or self.estimate.state != CalibrationState.MISMATCH:
            return ev
        return ev._replace(reason=f"{ev.reason}; {self.mismatch_note()}")

    def mismatch_note(self) -> str:
        """Text for the warning reason and diagnostics while the estimate is a mismatch."""
        est = self.estimate
        if est is None or est.state != CalibrationState.MISMATCH:
            return ""
        f = min(est.figures, key=lambda x: x.speed_mps / x.configured_mps)
        where = "left" if f.direction > 0 else "right"
        return (
            f"calibration mismatch: learned liftoff speed at R = {f.radius_m:g} m {where} "
            f"{f.speed_mps:.1f} m/s [{f.low_mps:.1f}, {f.high_mps:.1f}] vs configured "
            f"{f.configured_mps:.1f} m/s" + (" (applied)" if self.applied is not None else "")
        )

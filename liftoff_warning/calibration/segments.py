"""Quasi-steady segment detection on the monitor's evaluations (pure, no ROS).

Valid :class:`~liftoff_warning.monitor.Evaluation` records (filtered speed, signed curvature,
kinematic lateral acceleration ``v^2 kappa`` and filtered roll) are averaged into short bins;
a bin is *steady* when the trailing window of bins ending at it has a small roll rate and
nearly constant speed, curvature and lateral acceleration.  A run of steady bins of one
kind (a left curve, a right curve, straight road, standstill) that lasts long enough becomes
one :class:`Segment`: the means over the run.  Transients (curve entry and exit, lane
changes, braking) never pass the window test.  A stop of ``forget_after_stop_s`` below
``stop_speed_mps`` (long enough to reload) is reported so the estimator can forget.

Per evaluation the cost is a few additions (the node calls this on its hot path).
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass

from liftoff_warning.monitor import Evaluation

__all__ = ["Segment", "SegmentDetector", "SegmentKind", "SegmentParams"]


class SegmentKind(enum.IntEnum):
    """What a segment is."""

    CURVE = 0
    STRAIGHT = 1
    REST = 2


@dataclass(frozen=True)
class Segment:
    """Means over one quasi-steady run (SI, REP 103 signs)."""

    kind: SegmentKind
    start_s: float
    end_s: float
    speed_mps: float
    curvature_per_m: float
    """Signed, > 0 turning left."""
    lateral_accel_mps2: float
    """Signed ``v^2 kappa``, > 0 toward the left."""
    roll_rad: float
    """Measured roll (REP 103, > 0 leaning right), roll bias not yet removed."""
    roll_std_rad: float
    """Standard deviation of the bin means of the roll within the run (rad)."""
    bins: int

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def direction(self) -> int:
        """+1 left turn, -1 right turn, 0 straight or rest."""
        if self.kind != SegmentKind.CURVE:
            return 0
        return 1 if self.curvature_per_m > 0 else -1


@dataclass(frozen=True)
class SegmentParams:
    """Thresholds of the segment detection (SI)."""

    bin_s: float = 0.25
    window_s: float = 2.0
    min_curve_s: float = 3.0
    min_straight_s: float = 5.0
    max_segment_s: float = 30.0
    min_lateral_accel_mps2: float = 0.6
    """|a_y| for a curve segment: well above the noise of ``v^2 kappa`` (~0.05 m/s^2)."""
    max_straight_accel_mps2: float = 0.05
    max_roll_rate_rps: float = math.radians(0.15)
    max_speed_change: float = 0.03
    """Relative speed spread over the window."""
    max_curvature_change: float = 0.06
    """Relative curvature (and lateral accel) spread over the window."""
    min_speed_mps: float = 5.0
    """Below this a curve is not used (the curvature estimate is damped near standstill)."""
    stop_speed_mps: float = 0.5
    forget_after_stop_s: float = 300.0
    max_road_bank_rad: float = 0.01
    """A road banked more than this under the trailer (the monitor's ``road_bank_rad``, with
    ``bank_source`` topic or estimate; 0 otherwise) ends the segment and is not used: the
    fit is against the flat-road model (about 1 %, 0.6 deg)."""

    def validate(self) -> None:
        for name, lo, hi in (
            ("bin_s", 0.01, 5.0),
            ("window_s", 0.1, 60.0),
            ("min_curve_s", 0.5, 120.0),
            ("min_lateral_accel_mps2", 0.05, 10.0),
            ("forget_after_stop_s", 1.0, 86400.0),
            ("max_road_bank_rad", 0.0, 0.2),
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{name} = {v!r}: allowed range [{lo:g}, {hi:g}]")


@dataclass
class _Bin:
    t: float
    v: float
    k: float
    a: float
    roll: float


class SegmentDetector:
    """Feed evaluations with :meth:`add`; finished segments come out of it."""

    def __init__(self, params: SegmentParams | None = None) -> None:
        self.params = params or SegmentParams()
        self.params.validate()
        self._nwin = max(2, round(self.params.window_s / self.params.bin_s))
        self._reset_bin()
        self._bins: deque[_Bin] = deque(maxlen=self._nwin)
        self._run: list[_Bin] = []
        self._run_kind: tuple[SegmentKind, int] | None = None
        self._stop_since = math.inf
        self._stop_reported = False
        self.stops = 0
        #: evaluations not used because the road under the trailer was banked
        self.banked_evaluations = 0

    def _reset_bin(self) -> None:
        self._b0 = math.nan
        self._n = 0
        self._sv = self._sk = self._sa = self._sr = 0.0

    def add(self, ev: Evaluation) -> tuple[list[Segment], bool]:
        """Take one evaluation; return ``(finished segments, long stop just detected)``."""
        banked = ev.valid and abs(ev.road_bank_rad) > self.params.max_road_bank_rad
        if not ev.valid or banked:
            out = self._close_run()
            self._bins.clear()
            self._reset_bin()
            if not banked:
                return out, False
            self.banked_evaluations += 1
            return out, self._stop(ev.stamp_s, ev.speed_mps)  # a stop on a bank still counts
        t = ev.stamp_s
        stop = self._stop(t, ev.speed_mps)
        if self._n and t - self._b0 >= self.params.bin_s:
            n = self._n
            b = _Bin(self._b0, self._sv / n, self._sk / n, self._sa / n, self._sr / n)
            self._reset_bin()
            segs = self._on_bin(b)
        else:
            segs = []
        if not self._n:
            self._b0 = t
        self._n += 1
        self._sv += ev.speed_mps
        self._sk += ev.curvature_per_m
        self._sa += ev.lateral_accel_mps2
        self._sr += ev.roll_rad
        return segs, stop

    def _stop(self, t: float, v: float) -> bool:
        p = self.params
        if abs(v) < p.stop_speed_mps:
            if not self._stop_since < math.inf:
                self._stop_since = t
                self._stop_reported = False
            if not self._stop_reported and t - self._stop_since >= p.forget_after_stop_s:
                self._stop_reported = True
                self.stops += 1
                self._run = []
                self._run_kind = None
                return True
        else:
            self._stop_since = math.inf
        return False

    def _kind(self, w: deque[_Bin]) -> tuple[SegmentKind, int] | None:
        p = self.params
        first, last = w[0], w[-1]
        dt = last.t - first.t
        if dt <= 0:
            return None
        rolls = [b.roll for b in w]
        if (max(rolls) - min(rolls)) / dt > p.max_roll_rate_rps:
            return None
        vs = [b.v for b in w]
        if max(abs(v) for v in vs) < p.stop_speed_mps:
            return SegmentKind.REST, 0
        vmean = sum(vs) / len(vs)
        if vmean < p.min_speed_mps or (max(vs) - min(vs)) > p.max_speed_change * vmean:
            return None
        accs = [b.a for b in w]
        amax = max(abs(a) for a in accs)
        if amax <= p.max_straight_accel_mps2:
            return SegmentKind.STRAIGHT, 0
        amin = min(accs) if accs[0] > 0 else -max(accs)
        if amin < p.min_lateral_accel_mps2:
            return None
        ks = [b.k for b in w]
        kmean = sum(ks) / len(ks)
        if (max(ks) - min(ks)) > p.max_curvature_change * abs(kmean):
            return None
        if (amax - amin) > p.max_curvature_change * amax * 1.5:
            return None
        return SegmentKind.CURVE, 1 if kmean > 0 else -1

    def _on_bin(self, b: _Bin) -> list[Segment]:
        self._bins.append(b)
        if len(self._bins) < self._nwin:
            return []
        kind = self._kind(self._bins)
        out: list[Segment] = []
        if kind != self._run_kind:
            out += self._close_run()
            self._run_kind = kind
        if kind is not None:
            self._run.append(b)
            if (b.t - self._run[0].t) >= self.params.max_segment_s:
                out += self._close_run()
                self._run_kind = kind
        return out

    def _close_run(self) -> list[Segment]:
        run, kind = self._run, self._run_kind
        self._run, self._run_kind = [], None
        if not run or kind is None:
            return []
        p = self.params
        duration = run[-1].t - run[0].t + p.bin_s
        need = p.min_curve_s if kind[0] == SegmentKind.CURVE else p.min_straight_s
        if duration < need:
            return []
        n = len(run)
        roll = sum(b.roll for b in run) / n
        std = math.sqrt(sum((b.roll - roll) ** 2 for b in run) / max(1, n - 1))
        return [
            Segment(
                kind=kind[0],
                start_s=run[0].t,
                end_s=run[-1].t + p.bin_s,
                speed_mps=sum(b.v for b in run) / n,
                curvature_per_m=sum(b.k for b in run) / n,
                lateral_accel_mps2=sum(b.a for b in run) / n,
                roll_rad=roll,
                roll_std_rad=std,
                bins=n,
            )
        ]

    def flush(self) -> list[Segment]:
        """End of data: close the open run."""
        return self._close_run()

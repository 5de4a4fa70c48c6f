"""Peer warning algorithms, fed the same samples as the liftoff monitor (pure, no rclpy).

Each peer is a :class:`~liftoff_warning.monitor.LiftoffMonitor` whose level comes from one
*index* (larger = closer to rollover) instead of the liftoff model's margins; input
handling, UNAVAILABLE rules, the hold time and :func:`liftoff_warning.samples.feed` are the
monitor's own, so every algorithm sees exactly the same samples the same way.

Thresholds: each peer has one swept WARNING threshold ``w`` on its index; ADVISORY and
CRITICAL sit at the same ratios to it as the monitor's own levels in lateral acceleration
(ADVISORY 0.49 / 0.64 = 0.77, CRITICAL 0.75 / 0.64 = 1.17 of WARNING).  Stepping down needs
the index 3 % (relative) below a threshold, plus the hold time.

Peers (configured with the trailer the user entered, in the thesis idealisation):

:class:`StaticThresholdPeer`
    What on-board roll-stability systems do: the measured lateral acceleration (the IMU's
    lateral specific force, low-pass filtered; ``v * yaw rate`` when the IMU gives none)
    over the 2-D static rollover threshold ``g T / (2 h_cg)``, ``h_cg`` the combined CG
    height of box, undercarriage and hung cargo over the ground.
:class:`LtrPeer`
    Load-transfer ratio estimated from the measured roll through the model: at a steady
    roll ``phi`` the model's wheel-load transfer grows with the roll from its value at zero
    lateral acceleration (``phi_0``, offset cargo) to 1 at the liftoff roll ``phi_lift``;
    ``LTR = (phi - phi_0) / (phi_lift - phi_0)`` on the outer side.
:class:`TtrPeer`
    Time to rollover (Chen & Peng 2001, kinematic form): the time until the outward roll,
    extrapolated with the measured roll rate, reaches the model's liftoff roll; the index is
    ``1 / TTR`` (1/s), so a WARNING threshold of ``w`` is TTR <= ``1/w``.
"""

from __future__ import annotations

import math
from typing import Any

from liftoff_model import Trailer
from liftoff_model.table import LiftoffTable
from liftoff_warning.monitor import INF, Level, LiftoffMonitor, MonitorParams, _Trend

#: ADVISORY and CRITICAL thresholds over the WARNING threshold (as the monitor's levels in
#: lateral acceleration: 0.49 / 0.64 and 0.75 / 0.64).
ADVISORY_OVER_WARNING = 0.49 / 0.64
CRITICAL_OVER_WARNING = 0.75 / 0.64
#: Relative hysteresis band for stepping down.
HYSTERESIS = 0.03
_LEVELS = (Level.OK, Level.ADVISORY, Level.WARNING, Level.CRITICAL)


def combined_cg_height_m(trailer: Trailer) -> float:
    """Height over the ground of the trailer's combined centre of gravity at rest (m)."""
    q, d = trailer.roll_centre_height_m, trailer.fifth_wheel_over_roll_centre_m
    parts = [
        (trailer.box_weight_n, q + d + trailer.cg_height_m),
        (trailer.undercarriage_weight_n, q - trailer.roll_centre_over_undercarriage_cg_m),
    ]
    for c in trailer.hung_cargos:
        parts.append((c.weight_n, q + d + c.height_m - c.cord_length_m))
    w = sum(p[0] for p in parts)
    return sum(p[0] * p[1] for p in parts) / w


def static_rollover_threshold_mps2(trailer: Trailer) -> float:
    """The 2-D static rollover threshold ``g T / (2 h_cg)`` (m/s^2)."""
    return trailer.gravity_mps2 * trailer.track_width_m / (2.0 * combined_cg_height_m(trailer))


class PeerMonitor(LiftoffMonitor):
    """A monitor whose level is a threshold on :meth:`index` (override it)."""

    NAME = "peer"

    def __init__(
        self,
        table: LiftoffTable,
        warning_threshold: float,
        params: MonitorParams | None = None,
    ) -> None:
        if not (math.isfinite(warning_threshold) and warning_threshold > 0):
            raise ValueError(f"warning_threshold must be > 0, got {warning_threshold!r}")
        self.warning_threshold = float(warning_threshold)
        self._peer_thr = (
            (Level.CRITICAL, CRITICAL_OVER_WARNING * self.warning_threshold),
            (Level.WARNING, self.warning_threshold),
            (Level.ADVISORY, ADVISORY_OVER_WARNING * self.warning_threshold),
        )
        super().__init__(table, params)

    def index(
        self, v: float, kappa: float, roll: float, side: int, k_eff: float, a_lift: float
    ) -> float:
        """The peer's severity index now (larger = closer to rollover)."""
        raise NotImplementedError

    def _margins(self, now: float) -> tuple[Level, str, tuple[Any, ...], int] | None:
        v, kappa, roll, w, straight, k_eff = self._turn_state()
        v_lift, a_lift, roll_lift, side, _, _ = self.table.limits(k_eff)
        if not math.isfinite(a_lift):
            return None
        if straight:
            side = 1 if roll >= 0 else -1
            v_lift = INF
            roll_lift = side * abs(roll_lift)
        a_lat = v * v * kappa
        x = self.index(v, kappa, roll, side, k_eff, a_lift)
        if x != x:
            return None
        cur = self._level if self._level != Level.UNAVAILABLE else Level.OK
        lvl = Level.OK
        for level, thr in self._peer_thr:
            if level <= cur:
                thr *= 1.0 - HYSTERESIS
            if x >= thr:
                lvl = level
                break
        reason = f"{self.NAME} index {x:.3f} (WARNING at {self.warning_threshold:.3g})"
        speed_ratio = v / v_lift if v_lift < INF and v_lift > 0 else 0.0
        fields_ = (
            v,
            w,
            kappa,
            INF if straight else 1.0 / kappa,
            0 if straight else side,
            v_lift,
            v_lift - v if v_lift < INF else INF,
            speed_ratio,
            a_lat,
            a_lift,
            abs(a_lat) / a_lift if a_lift > 0 else INF,
            roll,
            roll_lift,
            (side * roll) / abs(roll_lift) if roll_lift else 0.0,
            0.0,
            0.0,
            INF,
        )
        return lvl, reason, fields_, 0


class StaticThresholdPeer(PeerMonitor):
    """Measured lateral acceleration over the static rollover threshold ``g T / (2 h_cg)``."""

    NAME = "static-threshold"

    def __init__(
        self, table: LiftoffTable, warning_threshold: float, params: MonitorParams | None = None
    ) -> None:
        super().__init__(table, warning_threshold, params)
        self.srt_mps2 = static_rollover_threshold_mps2(table.trailer)

    def index(
        self, v: float, kappa: float, roll: float, side: int, k_eff: float, a_lift: float
    ) -> float:
        ay = self._ay.value
        if not (math.isfinite(ay) and self._now - self._ay_stamp <= self.params.stale_timeout_s):
            ay = v * v * kappa
        return abs(ay) / self.srt_mps2


class LtrPeer(PeerMonitor):
    """Load-transfer ratio from the measured roll through the model."""

    NAME = "ltr"

    def index(
        self, v: float, kappa: float, roll: float, side: int, k_eff: float, a_lift: float
    ) -> float:
        k = k_eff if k_eff != 0.0 else side * 1e-6
        lim = self.table.limits(k)
        roll_lift = lim[2]
        roll0 = self.table.expected_roll_rad(k, 0.0)
        span = side * (roll_lift - roll0)
        if not span > 0:
            return 0.0
        return max(side * (roll - roll0) / span, 0.0)


class TtrPeer(PeerMonitor):
    """Time to rollover from roll and roll rate (index ``1 / TTR``, 1/s)."""

    NAME = "ttr"
    #: Time constant of the roll-rate estimate (s).
    RATE_TAU_S = 0.25
    #: Largest index (TTR of 0.01 s).
    MAX_INDEX = 100.0

    def __init__(
        self, table: LiftoffTable, warning_threshold: float, params: MonitorParams | None = None
    ) -> None:
        super().__init__(table, warning_threshold, params)
        self._rr = _Trend()

    def _reset_state(self) -> None:
        super()._reset_state()
        self._rr = _Trend()

    def index(
        self, v: float, kappa: float, roll: float, side: int, k_eff: float, a_lift: float
    ) -> float:
        st = self._roll.stamp
        if st == st and st != self._rr.stamp:
            self._rr.update(roll, st, 0.0, self.RATE_TAU_S)
        k = k_eff if k_eff != 0.0 else side * 1e-6
        roll_lift = abs(self.table.limits(k)[2])
        out = side * roll
        if out >= roll_lift:
            return self.MAX_INDEX
        rate = side * self._rr.rate
        if not rate > 0:
            return 0.0
        ttr = (roll_lift - out) / rate
        return min(1.0 / ttr, self.MAX_INDEX)


PEERS: dict[str, type[PeerMonitor]] = {
    StaticThresholdPeer.NAME: StaticThresholdPeer,
    LtrPeer.NAME: LtrPeer,
    TtrPeer.NAME: TtrPeer,
}

__all__ = [
    "ADVISORY_OVER_WARNING",
    "CRITICAL_OVER_WARNING",
    "PEERS",
    "LtrPeer",
    "PeerMonitor",
    "StaticThresholdPeer",
    "TtrPeer",
    "combined_cg_height_m",
    "static_rollover_threshold_mps2",
]

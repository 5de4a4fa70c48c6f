"""The liftoff monitor: pure logic shared by the ROS node and the replay tool (no rclpy).

Inputs arrive one sample at a time with their header stamps (seconds): speed (m/s), yaw rate
(rad/s, REP 103: left turn > 0) and cargo-box roll (rad, REP 103: leaning right > 0).  Each
sample yields one :class:`Evaluation` (the content of a ``LiftoffMargin`` message and of the
warning level).  Time comes only from the stamps passed in, never from a wall clock, so the
same sequence always gives the same output (replay == live).

Curvature is estimated in its robust form ``kappa = omega v / max(v, v_min)**2``: finite on a
straight road and as ``v -> 0``, with the sign giving the turn direction.  Speed, curvature
and roll are low-pass filtered; their trends drive the time-to-liftoff prediction.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, NamedTuple

from liftoff_model.banked import BankedTable
from liftoff_model.road import MAX_ANGLE_RAD
from liftoff_model.solve import static_roll_rad
from liftoff_model.table import LiftoffTable
from liftoff_warning.reasons import InputFault, Reason

INF = math.inf


class Level(enum.IntEnum):
    """Warning levels, as in ``liftoff_msgs/msg/LiftoffWarning``."""

    OK = 0
    ADVISORY = 1
    WARNING = 2
    CRITICAL = 3
    UNAVAILABLE = 255


_OK, _ADVISORY, _WARNING, _CRITICAL, _UNAVAILABLE = (
    Level.OK,
    Level.ADVISORY,
    Level.WARNING,
    Level.CRITICAL,
    Level.UNAVAILABLE,
)
_LEVELS = (Level.OK, Level.ADVISORY, Level.WARNING, Level.CRITICAL)
# plain ints on the hot path (IntFlag operations cost ~1 us each)
_NO_REASON = Reason.MARGINS_OK
_SPEED_RATIO, _ROLL_RATIO, _TTL, _ROLL_EXCESS, _HOLDING = (
    int(Reason.SPEED_RATIO),
    int(Reason.ROLL_RATIO),
    int(Reason.TIME_TO_LIFTOFF),
    int(Reason.ROLL_EXCESS),
    int(Reason.HOLDING),
)
_BANK_UNKNOWN, _BANK_OUTSIDE = int(Reason.BANK_UNKNOWN), int(Reason.BANK_OUTSIDE_TABLE)

#: Values of ``MonitorParams.bank_source`` (the index is the monitor's internal mode).
BANK_SOURCES = ("zero", "parameter", "topic", "estimate")
_BANK_ZERO, _BANK_PARAMETER, _BANK_TOPIC, _BANK_ESTIMATE = range(4)

AnyTable = LiftoffTable | BankedTable
#: |lateral acceleration| below which a straight teaches the estimate its tilt offset (m/s^2)
_BIAS_MAX_ACCEL_MPS2 = 0.3
#: curvature at which a straight looks up a side's liftoff roll (1/m; the first table node)
_TINY_CURVATURE = 1e-12
#: relative curvature gain that ends a forgiven pause in the long rise (a spiral's rise gains
#: it within a fraction of a second; an arc's noise does not)
_LONG_RISE_GAIN = 0.03
#: least outward roll travel from the static lean to the liftoff roll the roll ratio uses (rad)
_MIN_ROLL_TRAVEL_RAD = 1e-4


def _rest_rolls(table: AnyTable) -> tuple[float, dict[int, float]]:
    """The table's load at rest on a level road: its roll (REP 103, rad; a lateral offset's
    lean, 0 when centred), and each side's liftoff roll as the radius grows without bound
    (the first table node; a banked table's flat road), the straight's reference."""
    if isinstance(table, BankedTable):
        lean = table.expected_roll_rad(0.0, 0.0, 0.0)
    elif table.road_bank_rad == 0.0:
        lean = table.expected_roll_rad(0.0, 0.0)
    else:  # a table of one banked road: the model's rest roll on the level road
        try:
            lean = static_roll_rad(table.trailer)
        except ValueError:
            lean = 0.0
    far = {side: table.limits(side * _TINY_CURVATURE).roll_rad for side in (1, -1)}
    return (lean if math.isfinite(lean) else 0.0), far


@dataclass(frozen=True)
class MonitorParams:
    """Thresholds, filters and input limits of the monitor (all SI).

    Default thresholds: the model's liftoff speed is a *steady-state* figure, and in real
    manoeuvres rollover has been observed well below the static threshold (dynamic
    thresholds about 25 % below static in a field test).  Lateral acceleration goes with
    the square of speed, so the dynamic threshold, 0.75 of the static lateral acceleration,
    is a speed ratio of sqrt(0.75) = 0.866: that is CRITICAL.  WARNING comes at 0.80
    (0.64 of the static lateral acceleration, 0.11 below the dynamic threshold), ADVISORY at
    0.70 (0.49).  Roll ratios follow the lateral-acceleration ratios (the steady roll
    beyond the load's lean at rest is nearly linear in lateral acceleration): 0.50 / 0.64 /
    0.75; they raise no level on a straight.  The time-to-liftoff levels
    (6 / 3.5 / 1.5 s) give a driver at least the ~2.5 s perception-reaction time before a
    predicted liftoff; they apply only once the speed ratio is at least 0.6 so that short
    transients (a lane change) at low severity do not raise alarms, or at least 0.45 once
    the curvature has kept rising on one side for 1.2 s (longer than nearly every lane
    change's curvature rises: a curve's run-in).
    """

    advisory_speed_ratio: float = 0.70
    warning_speed_ratio: float = 0.80
    critical_speed_ratio: float = 0.866
    advisory_roll_ratio: float = 0.50
    warning_roll_ratio: float = 0.64
    critical_roll_ratio: float = 0.75
    advisory_ttl_s: float = 6.0
    warning_ttl_s: float = 3.5
    critical_ttl_s: float = 1.5
    ttl_min_speed_ratio: float = 0.60
    # Issue 9 (stop 19): a lane change's curvature rises for a quarter of the change (0.4-1.4
    # s at 20-30 m/s over 50-110 m, over 1.2 s only for the longest at the lowest speeds), a
    # curve's run-in (clothoid, spiral) for as long as it lasts; once the curvature has kept
    # rising on one side for ttl_rise_s it is hardly a lane change's swing, and the time to
    # liftoff counts from this lower speed ratio (1.2 s / 0.45 chosen on dev: README).
    ttl_rise_s: float = 1.2
    ttl_rise_min_speed_ratio: float = 0.45
    ttl_horizon_s: float = 10.0
    hysteresis_ratio: float = 0.03
    hysteresis_ttl_s: float = 1.0
    hold_time_s: float = 1.0
    stale_timeout_s: float = 0.5
    speed_filter_tau_s: float = 0.15
    # Issue 9 (stop 20): the curvature's low-pass and the trends' (speed, curvature, roll,
    # lateral acceleration) were 0.25 / 0.6 s; a curve's run-in reached the time to liftoff
    # that much later. 0.1 / 0.3 s on the development set: timely 86.8 -> 93.4 %, >= 2.5 s
    # with 4 s available 72.6 -> 82.3 %, benign drives warned 51.3 -> 53.1 %; along the
    # threshold sweep the timely rate is higher at equal false warnings (README "Warning
    # quality").
    curvature_filter_tau_s: float = 0.1
    roll_filter_tau_s: float = 0.15
    trend_filter_tau_s: float = 0.3
    min_speed_for_curvature_mps: float = 2.0
    straight_curvature_per_m: float = 2.0e-4
    roll_excess_rad: float = math.radians(1.0)
    roll_excess_fraction: float = 0.35
    roll_excess_hold_s: float = 1.0
    roll_excess_min_accel_ratio: float = 0.2
    # Issue 9's compliance correction and roll gating: off by default (0 = the monitor as
    # released), because on the held-out plant population the tuned values (0.3, 0.35,
    # roll_excess_fraction 0.5) traded timely warnings (84.4 -> 74.0 %) for fewer false ones
    # (50.0 -> 35.2 %); see README "Warning quality". Set them to opt in.
    compliance_tau_s: float = 1.0
    compliance_min_accel_ratio: float = 0.3
    max_compliance_derate: float = 0.0
    ttl_persist_s: float = 0.0
    # The curvature's acceleration in the time-to-liftoff extrapolation (issue 9): a
    # decreasing-radius spiral's curvature grows faster than linearly (kappa'' > 0), a
    # clothoid's linearly, a lane change's slower; 0 = linear extrapolation (the monitor
    # before). 0.5 / 1 s chosen on the development set (README "Warning quality").
    curvature_accel_weight: float = 0.5
    curvature_accel_tau_s: float = 1.0
    # Issue 9 (stop 21): a decreasing-radius spiral's curvature keeps rising for 10-20 s and
    # grows as 1/(R0 - c t), faster than the half-weighted quadratic predicts; a lane change's
    # rises for under 1.5 s, a clothoid run-in's for its length. Once the curvature has kept
    # rising on one side for 4 s its acceleration counts in full: dev timely 93.4 -> 94.9 %,
    # >= 2.5 s with 4 s available 82.3 -> 87.1 %, benign warned 53.1 -> 54.1 % (README).
    # Stop 22: where the curvature's shape kappa'' kappa / kappa'^2 (2 on a spiral, 0 on a
    # clothoid; from values lagged alike) reaches 1.8, weight 1.5: kappa + kappa' tau +
    # 0.75 kappa'' tau^2 meets the spiral's 1/(R0 - c t) where the curvature is 1.5 times
    # the present (weight 2 there warned bags/ramp-correct-loaded-right); dev timely 94.9 ->
    # 95.9 %, >= 2.5 s with 4 s available 87.1 -> 90.3 %, benign warned 54.1 -> 54.4 %.
    # Stop 24: the acceleration's part raises the extrapolated curvature no further than
    # 1 / 30 m (a decreasing-radius curve ends at a road's design radius; truck roads' loop
    # ramps and spirals are rarely tighter, roundabouts' 15-25 m are reached by clothoids);
    # beyond, the linear extrapolation alone. It lets weight 2, exact for the spiral at
    # twice the present curvature, no longer warn bags/ramp-correct-loaded-right (a spiral to
    # 50 m at 8.4 m/s that would lift only if it went on to 19 m): dev timely 95.9 -> 98.5 %,
    # >= 2.5 s with 4 s available 90.3 -> 98.4 %, benign warned 54.4 -> 55.4 % (README).
    curvature_accel_long_rise_s: float = 4.0
    curvature_accel_long_weight: float = 2.0
    curvature_accel_long_min_shape: float = 1.8
    curvature_accel_min_radius_m: float = 30.0
    # Stop 25: the long rise ended at the first sample whose curvature trend turned down, so
    # the yaw-rate noise on a slow spiral's rise started it again (dev-0206: 403 -> 95 m at
    # 19.7 m/s, the rise restarted 3.8 s into the spiral and reached 4 s only 2.4 s before
    # liftoff). A pause of at most 0.5 s is forgiven once the curvature has gained 3 % over
    # its value where the pause began (an arc's plateau never does): dev timely 99.0 ->
    # 99.5 %, >= 2.5 s with 4 s available 98.4 -> 100 %, benign warned 56.4 -> 56.4 %,
    # curve +0.23 points (README).
    curvature_accel_long_tolerance_s: float = 0.5
    # Stop 24: a falling speed is extrapolated for at most 1 s, then held: a driver brakes
    # to a curve's speed, not to a stop, and braking extrapolated over the 10 s horizon hid a
    # braked ramp's liftoff until its speed ratio warned (dev-0075: no prediction at all
    # from 6.6 s, WARNING 2.22 s before liftoff where 2.26 s were due; 2.87 s now). Dev
    # (0 / 2 / 1 / 0.5 s): timely 98.5 / 99.0 / 99.0 / 99.0 %, benign warned 55.4 / 55.6 /
    # 56.4 / 57.4 %, curve against 0 +0.97 / +2.13 / +2.13 points (README).
    braking_horizon_s: float = 1.0
    roll_ratio_min_accel_ratio: float = 0.0
    max_speed_mps: float = 70.0
    min_speed_mps: float = -0.5
    max_yaw_rate_rps: float = 2.0
    max_roll_rad: float = math.radians(45.0)
    max_clock_jump_s: float = 5.0
    recovery_samples: int = 3
    # Road bank (issue 10): the IMU's roll is relative to gravity, i.e. road roll + box roll
    # relative to the road. "zero" = flat road assumed (the monitor as released).
    bank_source: str = "zero"
    road_bank_rad: float = 0.0
    bank_filter_tau_s: float = 1.0
    bank_timeout_s: float = 0.5
    bank_bias_tau_s: float = 5.0
    bank_roll_deadband_rad: float = 0.01

    def validate(self) -> None:
        """Raise ``ValueError`` naming the parameter and allowed range if inconsistent."""
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in PARAM_CHOICES:
                allowed, meaning = PARAM_CHOICES[f.name]
                if not (isinstance(v, str) and v in allowed):
                    raise ValueError(
                        f"{f.name} = {v!r}: allowed values {', '.join(allowed)} ({meaning})"
                    )
                continue
            spec = PARAM_RANGES[f.name]
            wrong_type = isinstance(v, bool) or (
                f.name == "recovery_samples" and not isinstance(v, int)
            )
            if wrong_type or not (
                isinstance(v, int | float) and math.isfinite(v) and spec[0] <= v <= spec[1]
            ):
                raise ValueError(
                    f"{f.name} = {v!r}: allowed range [{spec[0]:g}, {spec[1]:g}] ({spec[2]})"
                )
        for kind in ("speed_ratio", "roll_ratio"):
            a, w, c = (
                getattr(self, f"{lvl}_{kind}") for lvl in ("advisory", "warning", "critical")
            )
            if not a < w < c:
                raise ValueError(
                    f"thresholds must increase: advisory_{kind} < warning_{kind} "
                    f"< critical_{kind} (got {a:g}, {w:g}, {c:g})"
                )
        if not self.advisory_ttl_s > self.warning_ttl_s > self.critical_ttl_s:
            raise ValueError(
                "thresholds must decrease: advisory_ttl_s > warning_ttl_s > "
                f"critical_ttl_s (got {self.advisory_ttl_s:g}, "
                f"{self.warning_ttl_s:g}, {self.critical_ttl_s:g})"
            )
        if self.advisory_ttl_s > self.ttl_horizon_s:
            raise ValueError("advisory_ttl_s must not exceed ttl_horizon_s")
        if self.ttl_rise_min_speed_ratio > self.ttl_min_speed_ratio:
            raise ValueError(
                f"ttl_rise_min_speed_ratio = {self.ttl_rise_min_speed_ratio:g} must not exceed "
                f"ttl_min_speed_ratio = {self.ttl_min_speed_ratio:g} (it lowers that gate "
                "while the curvature keeps rising)"
            )


#: Allowed range and meaning of every parameter (used by validation and ROS descriptors).
PARAM_RANGES: dict[str, tuple[float, float, str]] = {
    "advisory_speed_ratio": (0.1, 2.0, "speed / liftoff speed for ADVISORY"),
    "warning_speed_ratio": (0.1, 2.0, "speed / liftoff speed for WARNING"),
    "critical_speed_ratio": (0.1, 2.0, "speed / liftoff speed for CRITICAL"),
    "advisory_roll_ratio": (0.05, 2.0, "outward roll / liftoff roll for ADVISORY"),
    "warning_roll_ratio": (0.05, 2.0, "outward roll / liftoff roll for WARNING"),
    "critical_roll_ratio": (0.05, 2.0, "outward roll / liftoff roll for CRITICAL"),
    "advisory_ttl_s": (0.1, 60.0, "time to liftoff for ADVISORY (s)"),
    "warning_ttl_s": (0.1, 60.0, "time to liftoff for WARNING (s)"),
    "critical_ttl_s": (0.05, 60.0, "time to liftoff for CRITICAL (s)"),
    "ttl_min_speed_ratio": (0.0, 1.0, "speed ratio below which time to liftoff is ignored"),
    "ttl_rise_s": (
        0.0,
        30.0,
        "time the curvature must have kept rising on one side before time to liftoff counts "
        "from ttl_rise_min_speed_ratio (s)",
    ),
    "ttl_rise_min_speed_ratio": (
        0.0,
        1.0,
        "speed ratio from which time to liftoff counts once the curvature has kept rising "
        "for ttl_rise_s (at most ttl_min_speed_ratio; equal to it = off)",
    ),
    "ttl_horizon_s": (0.5, 120.0, "prediction horizon (s)"),
    "hysteresis_ratio": (0.0, 0.5, "ratio band below a threshold before stepping down"),
    "hysteresis_ttl_s": (0.0, 30.0, "time-to-liftoff band before stepping down (s)"),
    "hold_time_s": (0.0, 30.0, "minimum time at a level before stepping down (s)"),
    "stale_timeout_s": (0.01, 30.0, "input silence before UNAVAILABLE (s)"),
    "speed_filter_tau_s": (0.0, 10.0, "speed low-pass time constant (s)"),
    "curvature_filter_tau_s": (0.0, 10.0, "curvature (R estimate) low-pass time constant (s)"),
    "roll_filter_tau_s": (0.0, 10.0, "roll low-pass time constant (s)"),
    "trend_filter_tau_s": (
        0.01,
        30.0,
        "time constant of the speed, curvature, roll and lateral-acceleration trends (s)",
    ),
    "min_speed_for_curvature_mps": (0.1, 20.0, "speed below which curvature is damped (m/s)"),
    "straight_curvature_per_m": (0.0, 0.01, "curvature treated as straight road (1/m)"),
    "roll_excess_rad": (0.0, 0.5, "roll above the model's expected roll to flag (rad)"),
    "roll_excess_fraction": (0.0, 5.0, "relative roll excess to flag"),
    "roll_excess_hold_s": (0.0, 30.0, "how long the roll excess must persist (s)"),
    "roll_excess_min_accel_ratio": (0.0, 1.0, "lateral accel ratio needed to judge roll"),
    "compliance_tau_s": (0.01, 60.0, "time constant of the measured/model roll estimate (s)"),
    "compliance_min_accel_ratio": (0.05, 1.0, "lateral accel ratio needed to learn compliance"),
    "max_compliance_derate": (0.0, 0.6, "largest liftoff-accel reduction for compliance (-)"),
    "ttl_persist_s": (0.0, 5.0, "time a predicted liftoff must persist to raise a level (s)"),
    "curvature_accel_weight": (
        0.0,
        1.0,
        "share of the curvature's measured acceleration (when > 0) in the time-to-liftoff "
        "extrapolation (0 = linear)",
    ),
    "curvature_accel_tau_s": (0.05, 30.0, "time constant of the curvature's acceleration (s)"),
    "curvature_accel_long_rise_s": (
        0.0,
        60.0,
        "once the curvature has kept rising on one side this long, its acceleration's share is "
        "curvature_accel_long_weight (s; 0 = never; none with curvature_accel_weight 0)",
    ),
    "curvature_accel_long_weight": (
        0.0,
        3.0,
        "share of the curvature's acceleration after curvature_accel_long_rise_s of rise "
        "(above 1 only where curvature_accel_long_min_shape is reached; 1 elsewhere)",
    ),
    "curvature_accel_long_min_shape": (
        0.0,
        2.0,
        "a long weight above 1 counts only where the curvature's shape kappa'' kappa / "
        "kappa'^2 reaches this (2 on a decreasing-radius spiral, 0 on a clothoid; 0 = always)",
    ),
    "curvature_accel_long_tolerance_s": (
        0.0,
        10.0,
        "a pause in the curvature's rise at most this long does not end the long rise "
        "(curvature_accel_long_rise_s) if the curvature then gains "
        f"{_LONG_RISE_GAIN:.0%} over its value where the pause began (s; 0 = the first "
        "sample not rising ends it)",
    ),
    "curvature_accel_min_radius_m": (
        0.0,
        1000.0,
        "the curvature's acceleration raises the extrapolated curvature no further than "
        "1 / this radius; beyond, the linear extrapolation alone (m; 0 = up to the table's "
        "smallest radius)",
    ),
    "braking_horizon_s": (
        0.0,
        60.0,
        "time to liftoff: a falling speed is extrapolated for at most this long, then held "
        "(a driver brakes to a curve's speed, not to a stop; s, 0 = over the whole horizon)",
    ),
    "roll_ratio_min_accel_ratio": (0.0, 1.0, "lateral accel ratio needed for roll levels"),
    "max_speed_mps": (1.0, 150.0, "largest plausible speed (m/s)"),
    "min_speed_mps": (-10.0, 0.0, "most negative plausible speed (m/s)"),
    "max_yaw_rate_rps": (0.1, 10.0, "largest plausible yaw rate (rad/s)"),
    "max_roll_rad": (0.01, 1.5, "largest plausible roll (rad)"),
    "max_clock_jump_s": (0.1, 3600.0, "backward stamp jump treated as a clock reset (s)"),
    "recovery_samples": (1, 1000, "good samples needed before a faulted input is trusted"),
    "road_bank_rad": (
        -MAX_ANGLE_RAD,
        MAX_ANGLE_RAD,
        "road roll under the trailer for bank_source parameter (rad, REP 103: + = right side"
        " down; a left-hand curve superelevated by 6 % is -atan(0.06))",
    ),
    "bank_filter_tau_s": (0.0, 30.0, "low-pass time constant of the estimated road roll (s)"),
    "bank_timeout_s": (0.01, 30.0, "road_bank topic silence before the bank falls back to 0 (s)"),
    "bank_bias_tau_s": (
        0.0,
        600.0,
        "estimate: time constant of the accelerometer-vs-orientation tilt offset learned on "
        "straight road, and the straight driving needed before the estimate is used (s; 0 = "
        "not learned)",
    ),
    "bank_roll_deadband_rad": (
        0.0,
        0.1,
        "estimate: superelevation below which the measured roll is not corrected; above it "
        "by the estimate minus this (rad; the limits use the whole estimate)",
    ),
}

#: Allowed values and meaning of the parameters that are words, not numbers (validation,
#: ROS descriptors, ``--help`` and ``liftoff-replay --param`` all read this).
PARAM_CHOICES: dict[str, tuple[tuple[str, ...], str]] = {
    "bank_source": (
        BANK_SOURCES,
        "road bank under the trailer: zero (flat road); parameter (road_bank_rad); topic "
        "(the road_bank input, REP 103 road roll); estimate (from the IMU's lateral specific "
        "force against v*omega and the model's box roll); read at start-up",
    ),
}


class Evaluation(NamedTuple):
    """One evaluation of the margins: the content of a LiftoffMargin + the level.

    An immutable typed record (a NamedTuple: built once per input sample, so it must be
    cheap; a frozen dataclass costs seven times as much to construct).
    """

    stamp_s: float
    valid: bool
    level: Level
    reason: str
    speed_mps: float = math.nan
    yaw_rate_rps: float = math.nan
    curvature_per_m: float = math.nan
    path_radius_m: float = math.nan
    turn_direction: int = 0
    liftoff_speed_mps: float = math.nan
    speed_margin_mps: float = math.nan
    speed_ratio: float = math.nan
    lateral_accel_mps2: float = math.nan
    liftoff_lateral_accel_mps2: float = math.nan
    lateral_accel_ratio: float = math.nan
    roll_rad: float = math.nan
    liftoff_roll_rad: float = math.nan
    roll_ratio: float = math.nan
    expected_roll_rad: float = math.nan
    roll_excess_rad: float = math.nan
    time_to_liftoff_s: float = math.nan
    level_changed: bool = False
    #: why: :class:`~liftoff_warning.reasons.Reason` bits (``reason`` is the human text)
    reason_code: int = 0
    #: road roll the margins were corrected for (rad, REP 103, + = right side down; 0 with
    #: ``bank_source`` zero or on a fallback).  ``roll_rad`` is then the box roll relative to
    #: the road (IMU roll minus this; with ``estimate`` only where the road is superelevated
    #: for the turn, less ``bank_roll_deadband_rad``); the superelevation of the turn
    #: (+ = falls toward its centre) is ``-turn_direction * road_bank_rad`` (a straight's
    #: limits are the flat road's).
    road_bank_rad: float = 0.0


class InputStatus(NamedTuple):
    """What the monitor knows about one input (for diagnostics and the replay)."""

    last_stamp_s: float
    """Stamp of the newest sample, accepted or refused for its value (-inf before any)."""
    fault: str
    """Why the latest sample was refused ("" while the input is healthy)."""
    fault_code: InputFault
    received: int
    rejected: int
    age_s: float
    """Monitor time minus ``last_stamp_s`` (s)."""


@dataclass
class _Input:
    name: str
    last_stamp: float = -INF
    value: float = math.nan
    filtered: float = math.nan
    fault: str = ""
    fault_code: InputFault = InputFault.NONE
    good_run: int = 0
    rejected: int = 0
    backwards_run: int = 0
    received: int = 0


@dataclass
class _Trend:
    """Low-pass value and filtered derivative on irregular stamps (``tau_rate`` 0: value only)."""

    value: float = math.nan
    rate: float = 0.0
    stamp: float = math.nan

    def update(self, x: float, t: float, tau: float, tau_rate: float) -> None:
        if not math.isfinite(self.value) or not math.isfinite(self.stamp):
            self.value, self.rate, self.stamp = x, 0.0, t
            return
        dt = t - self.stamp
        if dt <= 0:
            return
        alpha = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
        prev = self.value
        self.value = prev + alpha * (x - prev)
        if tau_rate > 0:  # (0: a low-pass value only, no derivative kept)
            beta = 1.0 - math.exp(-dt / tau_rate)
            self.rate += beta * ((self.value - prev) / dt - self.rate)
        self.stamp = t


@dataclass
class _Rise:
    """Since when the curvature has kept rising on one side (``since``: INF while it does
    not).  A pause in the rise of at most ``tolerance_s`` is forgiven once the curvature has
    gained :data:`_LONG_RISE_GAIN` over its value where the pause began (noise on a spiral's
    rise; an arc's plateau and a lane change's falling half never gain it); tolerance 0: the
    first sample not rising ends the rise."""

    since: float = INF
    side: int = 0
    pause_since: float = INF
    pause_kappa: float = 0.0

    def update(
        self, k_abs: float, side: int, off: bool, rising: bool, t: float, tolerance_s: float
    ) -> None:
        """One curvature sample: ``|kappa|``, its side, off the straight, rising there."""
        paused = self.pause_since < INF
        if not off or side != self.side or (paused and t - self.pause_since >= tolerance_s):
            self._restart(t, side, rising)
        elif paused:
            if rising and k_abs >= self.pause_kappa * (1.0 + _LONG_RISE_GAIN):
                self.pause_since = INF
        elif not rising:
            if tolerance_s > 0.0:
                self.pause_since, self.pause_kappa = t, k_abs
            else:
                self._restart(t, side, False)

    def _restart(self, t: float, side: int, rising: bool) -> None:
        """No pause; a rise from ``t`` on ``side`` if the curvature rises there, else none."""
        self.pause_since = INF
        self.since, self.side = (t, side) if rising else (INF, 0)


@dataclass
class MonitorStats:
    """Counters for diagnostics."""

    evaluations: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    clock_resets: int = 0
    unavailable: int = 0
    #: refused samples per input and :class:`InputFault`
    rejected_faults: dict[tuple[str, InputFault], int] = field(default_factory=dict)

    def rejected_by_kind(self) -> dict[str, dict[str, int]]:
        """``{input: {fault label: count}}`` for every input (empty when none refused)."""
        out: dict[str, dict[str, int]] = {n: {} for n in LiftoffMonitor.INPUTS}
        for (name, code), n in self.rejected_faults.items():
            out[name][code.label] = n
        return out


class LiftoffMonitor:
    """Stateful margin and level computation from speed, yaw-rate and roll samples.

    Parameters
    ----------
    table
        Liftoff lookup table of the configured trailer.
    params
        Thresholds and filters; validated.
    """

    INPUTS = ("speed", "yaw_rate", "roll")

    def __init__(self, table: AnyTable, params: MonitorParams | None = None) -> None:
        self.params = params or MonitorParams()
        self.params.validate()
        self.table = table
        self._lean, self._far_roll = _rest_rolls(table)
        self._bank_mode = BANK_SOURCES.index(self.params.bank_source)
        self.stats = MonitorStats()
        self._reset_state()

    # -- configuration --------------------------------------------------------------------
    def set_table(self, table: AnyTable) -> None:
        """Swap the trailer table (filters and levels keep running).

        A :class:`~liftoff_model.banked.BankedTable` gives the limits at (curvature, bank);
        a flat :class:`LiftoffTable` those of its own bank (``road_bank_rad``).
        """
        self.table = table
        self._lean, self._far_roll = _rest_rolls(table)

    def set_params(self, params: MonitorParams) -> None:
        """Swap parameters after validating them (raises ``ValueError``, keeps the old)."""
        params.validate()
        self.params = params
        self._bank_mode = BANK_SOURCES.index(params.bank_source)

    def with_params(self, **changes: Any) -> MonitorParams:
        """Current parameters with some changed, validated (not applied)."""
        p = replace(self.params, **changes)
        p.validate()
        return p

    def _reset_state(self) -> None:
        self._in = {n: _Input(n) for n in self.INPUTS}
        self._speed = _Trend()
        self._curv = _Trend()
        self._curv_rate = _Trend()  # its rate's trend: the curvature's acceleration
        # The curvature and its rate delayed as much as that acceleration is (the shape
        # kappa'' kappa / kappa'^2 from values of one instant, not of three).
        self._curv_lagged = _Trend()
        self._curv_rate_lagged = _Trend()
        self._rise = _Rise()  # the rise gate's (ttl_rise_s): no pause forgiven
        self._long_rise = _Rise()  # curvature_accel_long_rise_s's
        self._roll = _Trend()
        self._ay = _Trend()
        self._compliance = 1.0
        self._compliance_stamp = -INF
        self._ttl_since: list[float] = [INF, INF, INF]
        self._ay_stamp = -INF
        self._accel_faults = 0
        # road bank: the topic's latest sample, the estimate's state, the bank last used
        self._bank_topic = math.nan
        self._bank_topic_stamp = -INF
        self._bank_topic_fault = "no message yet"
        self._bank_faults = 0
        self._bank_est = math.nan
        self._bank_est_stamp = -INF
        self._bank_used = 0.0
        self._bank_lookup = 0.0
        self._tilt_bias = 0.0
        self._tilt_bias_stamp = -INF
        self._tilt_bias_time = 0.0
        self._level = Level.UNAVAILABLE
        self._level_since = -INF
        self._below_since = -INF
        self._excess_since = INF
        self._now = -INF
        self._last: Evaluation | None = None
        self._thr_for: MonitorParams | None = None
        self._thr: tuple[tuple[Level, float, float, float], ...] = ()

    @property
    def level(self) -> Level:
        """Current level."""
        return self._level

    @property
    def last(self) -> Evaluation | None:
        """The latest evaluation."""
        return self._last

    def input_status(self) -> dict[str, InputStatus]:
        """Per-input status: last stamp, fault (text and code), received and rejected counts."""
        return {
            n: InputStatus(
                i.last_stamp,
                i.fault,
                i.fault_code,
                i.received,
                i.rejected,
                self._now - i.last_stamp,
            )
            for n, i in self._in.items()
        }

    # -- inputs ---------------------------------------------------------------------------
    # ``fault``: the message conversion (:mod:`liftoff_warning.samples`) refused the field
    # (zero stamp, "not provided"); the sample is counted and refused with that code.
    def on_speed(self, stamp_s: float, speed_mps: float, fault: int = 0) -> Evaluation:
        """A speed sample (TwistStamped ``twist.linear.x``)."""
        if fault:
            self._refuse("speed", stamp_s, InputFault(fault))
        else:
            self._accept("speed", stamp_s, speed_mps)
        return self._evaluate(stamp_s)

    def on_yaw_rate(self, stamp_s: float, yaw_rate_rps: float, fault: int = 0) -> Evaluation:
        """A yaw-rate sample (Imu ``angular_velocity.z``)."""
        if fault:
            self._refuse("yaw_rate", stamp_s, InputFault(fault))
        else:
            self._accept("yaw_rate", stamp_s, yaw_rate_rps)
        return self._evaluate(stamp_s)

    def on_roll(self, stamp_s: float, roll_rad: float, fault: int = 0) -> Evaluation:
        """A roll sample (from the Imu orientation)."""
        if fault:
            self._refuse("roll", stamp_s, InputFault(fault))
        else:
            self._accept("roll", stamp_s, roll_rad)
        return self._evaluate(stamp_s)

    def on_imu(
        self,
        stamp_s: float,
        yaw_rate_rps: float,
        roll_rad: float,
        yaw_fault: int = 0,
        roll_fault: int = 0,
        lateral_accel_mps2: float = math.nan,
        accel_fault: int = -1,
    ) -> Evaluation:
        """Yaw rate and roll from one IMU message (when both inputs share a topic).

        ``lateral_accel_mps2`` is the IMU's ``linear_acceleration.y`` (box-frame specific
        force, + = left), optional: ``accel_fault`` -1 (the default) = not given, 0 = good,
        else the :class:`InputFault` of the conversion (e.g. ``NOT_PROVIDED``, REP 145).
        An optional input: its absence or faults never make the output UNAVAILABLE.
        """
        if yaw_fault:
            self._refuse("yaw_rate", stamp_s, InputFault(yaw_fault))
        else:
            self._accept("yaw_rate", stamp_s, yaw_rate_rps)
        if roll_fault:
            self._refuse("roll", stamp_s, InputFault(roll_fault))
        else:
            self._accept("roll", stamp_s, roll_rad)
        if accel_fault == 0:
            self._accept_accel(stamp_s, lateral_accel_mps2)
        elif accel_fault > 0:
            self._accel_faults += 1
        return self._evaluate(stamp_s)

    def _accept_accel(self, stamp_s: float, value: float) -> None:
        """An optional lateral specific-force sample (used only if finite and plausible)."""
        try:
            t, a = float(stamp_s), float(value)
        except (TypeError, ValueError):
            self._accel_faults += 1
            return
        if not (math.isfinite(t) and math.isfinite(a) and abs(a) < 50.0) or t <= self._ay_stamp:
            self._accel_faults += 1
            return
        self._ay_stamp = t
        p = self.params
        self._ay.update(a, t, p.roll_filter_tau_s, p.trend_filter_tau_s)

    def on_road_bank(self, stamp_s: float, road_roll_rad: float, fault: int = 0) -> Evaluation:
        """A road-bank sample (the ``road_bank`` input; used with ``bank_source`` topic).

        ``road_roll_rad`` is the REP 103 roll of the road surface under the trailer (rad,
        + = right side down), relative to gravity.  An optional input: a refused sample
        (``fault``, a bad stamp, non-finite or beyond +-30 deg) or silence beyond
        ``bank_timeout_s`` makes the bank 0 with :attr:`Reason.BANK_UNKNOWN`, never
        UNAVAILABLE.  Like every input it gives one evaluation, at its stamp.
        """
        try:
            t, b = float(stamp_s), float(road_roll_rad)
        except (TypeError, ValueError):
            t, b, fault = math.nan, math.nan, int(InputFault.NOT_A_NUMBER)
        if fault:
            why = InputFault(fault).label
        elif not (math.isfinite(t) and t > 0.0):
            why = InputFault.STAMP_NOT_FINITE.label
        elif t <= self._bank_topic_stamp:
            why = "stamp went back" if t < self._bank_topic_stamp else "duplicated stamp"
        elif not math.isfinite(b):
            why = f"value is {b}"
        elif not abs(b) <= MAX_ANGLE_RAD:
            why = f"implausible value {b:.4g} (allowed +-{MAX_ANGLE_RAD:.4g} rad)"
        else:
            why = ""
        if math.isfinite(t) and t > max(self._bank_topic_stamp, 0.0):
            self._bank_topic_stamp = t
            self._now = max(self._now, t)
        if why:
            self._bank_faults += 1
            self._bank_topic_fault = why
            self._bank_topic = math.nan
        else:
            self._bank_topic_fault = ""
            self._bank_topic = b
        return self._evaluate(t if math.isfinite(t) else self._now)

    @property
    def bank_faults(self) -> int:
        """Road-bank samples refused (bad stamp, non-finite, implausible, not provided)."""
        return self._bank_faults

    @property
    def road_bank_estimate_rad(self) -> float:
        """The estimator's road roll (rad, REP 103; NaN before it has a value)."""
        return self._bank_est

    @property
    def accel_faults(self) -> int:
        """Lateral-acceleration samples refused (not provided, non-finite, out of order)."""
        return self._accel_faults

    def _refuse(self, name: str, stamp_s: float, fault: InputFault) -> None:
        """Count a sample refused by the conversion.

        A stamp that is finite, positive and newer than the input's last one (a field marked
        "not provided" on a well-stamped message) advances the input's clock, as a refused
        value does; a zero or bad stamp advances nothing.
        """
        inp = self._in[name]
        inp.received += 1
        if 0.0 < stamp_s < INF and stamp_s > inp.last_stamp:
            inp.last_stamp = stamp_s
            self._now = max(self._now, stamp_s)
        self._reject(inp, fault, fault.label)

    def check(self, now_s: float) -> Evaluation:
        """Periodic evaluation at ``now_s`` without a new sample (staleness, heartbeat)."""
        if math.isfinite(now_s) and now_s > self._now:
            self._now = now_s
        return self._evaluate(self._now)

    def _limits(self, name: str) -> tuple[float, float]:
        p = self.params
        if name == "speed":
            return p.min_speed_mps, p.max_speed_mps
        if name == "yaw_rate":
            return -p.max_yaw_rate_rps, p.max_yaw_rate_rps
        return -p.max_roll_rad, p.max_roll_rad

    def _accept(self, name: str, stamp: float, value: float) -> None:
        p = self.params
        inp = self._in[name]
        inp.received += 1
        try:
            stamp = float(stamp)
            value = float(value)
        except (TypeError, ValueError):
            self._reject(inp, InputFault.NOT_A_NUMBER, "not a number")
            return
        if not math.isfinite(stamp):
            self._reject(inp, InputFault.STAMP_NOT_FINITE, "stamp is not finite")
            return
        if stamp <= inp.last_stamp:
            back = inp.last_stamp - stamp
            inp.backwards_run += 1
            if back > p.max_clock_jump_s and inp.backwards_run >= p.recovery_samples:
                self.stats.clock_resets += 1
                prev = self._level  # kept so the drop to UNAVAILABLE is reported as a change
                self._reset_state()  # the clock restarted (e.g. a replay looped): start anew
                self._level = prev
                self._accept(name, stamp, value)
                return
            if back == 0:
                self._reject(inp, InputFault.DUPLICATED_STAMP, "duplicated stamp")
            else:
                self._reject(inp, InputFault.STAMP_BACKWARDS, f"stamp went back {back:.3f} s")
            return
        inp.backwards_run = 0
        lo, hi = self._limits(name)
        if not math.isfinite(value):
            inp.last_stamp = stamp
            self._now = max(self._now, stamp)
            self._reject(inp, InputFault.VALUE_NOT_FINITE, f"value is {value}")
            return
        if not lo <= value <= hi:
            inp.last_stamp = stamp
            self._now = max(self._now, stamp)
            self._reject(
                inp,
                InputFault.IMPLAUSIBLE_VALUE,
                f"implausible value {value:.4g} (allowed {lo:g}..{hi:g})",
            )
            return
        inp.last_stamp = stamp
        self._now = max(self._now, stamp)
        inp.value = value
        if inp.fault:
            inp.good_run += 1
            if inp.good_run >= p.recovery_samples:
                inp.fault = ""
                inp.fault_code = InputFault.NONE
        if name == "speed":
            self._speed.update(max(value, 0.0), stamp, p.speed_filter_tau_s, p.trend_filter_tau_s)
        elif name == "roll":
            self._roll.update(value, stamp, p.roll_filter_tau_s, p.trend_filter_tau_s)
        else:
            self._update_curvature(stamp)

    def _reject(self, inp: _Input, code: InputFault, why: str) -> None:
        inp.fault = why
        inp.fault_code = code
        inp.good_run = 0
        inp.rejected += 1
        st = self.stats
        st.rejected[inp.name] = st.rejected.get(inp.name, 0) + 1
        key = (inp.name, code)
        st.rejected_faults[key] = st.rejected_faults.get(key, 0) + 1

    def _update_curvature(self, stamp: float) -> None:
        p = self.params
        v = self._speed.value
        w = self._in["yaw_rate"].value
        if not (math.isfinite(v) and math.isfinite(w)):
            return
        vmin = p.min_speed_for_curvature_mps
        kappa = w * v / max(v, vmin) ** 2
        self._curv.update(kappa, stamp, p.curvature_filter_tau_s, p.trend_filter_tau_s)
        if p.curvature_accel_weight > 0.0:
            tau_a = p.curvature_accel_tau_s
            self._curv_rate.update(self._curv.rate, stamp, 0.0, tau_a)
            tau_k = tau_a + p.trend_filter_tau_s
            self._curv_lagged.update(self._curv.value, stamp, tau_k, 0.0)
            self._curv_rate_lagged.update(self._curv.rate, stamp, tau_a, 0.0)
        k = self._curv.value
        side = 1 if k >= 0 else -1
        k_abs = abs(k)
        off = k_abs > p.straight_curvature_per_m
        rising = off and side * self._curv.rate > 0.0
        self._rise.update(k_abs, side, off, rising, stamp, 0.0)
        self._long_rise.update(k_abs, side, off, rising, stamp, p.curvature_accel_long_tolerance_s)

    # -- evaluation -----------------------------------------------------------------------
    def _unavailable_reason(self, now: float) -> tuple[str, Reason]:
        p = self.params
        limit = now - p.stale_timeout_s
        sp, yr, ro = self._in["speed"], self._in["yaw_rate"], self._in["roll"]
        if (
            not (sp.fault or yr.fault or ro.fault)
            and sp.last_stamp >= limit
            and yr.last_stamp >= limit
            and ro.last_stamp >= limit
            and self._speed.value < INF
            and self._curv.value < INF
            and self._roll.value < INF
        ):
            return "", _NO_REASON  # fast path: everything fresh and finite
        missing = [n for n, i in self._in.items() if i.received == 0]
        if missing:
            return "waiting for input: " + ", ".join(missing), Reason.WAITING_FOR_INPUT
        problems = []
        code = _NO_REASON
        for n, i in self._in.items():
            if i.fault:
                problems.append(f"{n}: {i.fault}")
                code |= Reason.INPUT_FAULT
            elif now - i.last_stamp > p.stale_timeout_s:
                code |= Reason.INPUT_STALE
                problems.append(
                    f"{n} stale: no message for {now - i.last_stamp:.2f} s "
                    f"(timeout {p.stale_timeout_s:g} s)"
                )
        if not problems and not (
            math.isfinite(self._speed.value)
            and math.isfinite(self._curv.value)
            and math.isfinite(self._roll.value)
        ):
            problems.append("warming up")
            code |= Reason.WARMING_UP
        return "; ".join(problems), code

    def _evaluate(self, now: float) -> Evaluation:
        self.stats.evaluations += 1
        if now < self._now:
            now = self._now
        why, code = self._unavailable_reason(now)
        if why:
            return self._publish(now, False, _UNAVAILABLE, why, None, code)
        m = self._margins(now)
        if m is None:
            why = "no liftoff figures for this state (outside the model)"
            return self._publish(now, False, _UNAVAILABLE, why, None, Reason.OUTSIDE_MODEL)
        return self._publish(now, True, m[0], m[1], m[2], m[3])

    def _turn_state(self) -> tuple[float, float, float, float, bool, float]:
        """``(v, kappa, roll, yaw rate, straight, curvature for the lookup)`` now: the filtered
        state every margin computation (the monitor's and the peers') starts from."""
        kappa = self._curv.value
        straight = abs(kappa) < self.params.straight_curvature_per_m
        return (
            self._speed.value,
            kappa,
            self._roll.value,
            self._in["yaw_rate"].value,
            straight,
            0.0 if straight else kappa,
        )

    def _margins(self, now: float) -> tuple[Level, str, tuple[Any, ...], int] | None:
        """Level, reason and the margin fields (in :class:`Evaluation` order) at ``now``."""
        p = self.params
        tab = self.table
        v, kappa, roll, w, straight, k_eff = self._turn_state()
        banked = self._bank_mode != _BANK_ZERO
        bank_code = 0
        bank_note = ""
        bank = b_off = 0.0
        if not banked:
            v_lift, a_lift, roll_lift, side, _, _ = tab.limits(k_eff)
        else:
            # The IMU's roll is relative to gravity: road roll + box roll relative to the
            # road (REP 103 both), so the box roll is the difference.  The road's
            # superelevation for this turn, + = falling toward the curve centre
            # (liftoff_model.road), is -side * road roll: a left turn (side +1) on a road
            # falling to the left (REP 103 roll < 0) is superelevated.
            phi_road, bank_code, bank_note = self._road_roll(now, v, kappa, straight, k_eff)
            self._bank_used = phi_road
            # a straight has no curve centre to fall toward: limits of the flat road there
            bank = 0.0 if straight else -(1 if kappa > 0 else -1) * phi_road
            if self._bank_mode != _BANK_ESTIMATE:
                roll = roll - phi_road
            elif bank > p.bank_roll_deadband_rad:
                # The estimate cannot tell an adverse bank from roll the model does not
                # explain (a heavier or softer trailer): an adverse estimate lowers the
                # limits but leaves the measured roll as it is (never less cautious than
                # "zero"); a superelevation corrects the roll by its part beyond the
                # estimate's own error (1 % of speed or yaw rate is 0.2-0.3 deg at 3 m/s^2).
                roll = roll - phi_road * (bank - p.bank_roll_deadband_rad) / bank
            if isinstance(tab, BankedTable):
                b_off = tab.clamp_bank(bank)
                v_lift, a_lift, roll_lift, side, _, _ = tab.limits(k_eff, bank)
            else:
                b_off = tab.road_bank_rad
                v_lift, a_lift, roll_lift, side, _, _ = tab.limits(k_eff)
            self._bank_lookup = bank
            if abs(b_off - bank) > 1e-9:
                bank_code |= _BANK_OUTSIDE
                note = (
                    f"road bank {math.degrees(bank):+.2f} deg beyond the table "
                    f"(limits at {math.degrees(b_off):+.2f} deg)"
                )
                bank_note = f"{bank_note}; {note}" if bank_note else note
            # The table's rolls are relative to gravity at its bank b_off (extended model):
            # outward box roll relative to the road = outward roll to gravity + b_off.
            if not straight:  # (a straight's limits are the flat road's: b_off 0)
                roll_lift = side * (side * roll_lift + b_off)
        if not math.isfinite(a_lift):
            return None
        a_lat = v * v * kappa  # signed, + = left (centripetal)
        a_abs = abs(a_lat)
        a_rigid = a_lift
        # The configured load's lean at rest on a level road (a lateral offset's; 0 for a
        # centred load): the roll levels measure the roll travel from it to the liftoff
        # roll, which grows linearly with the lateral acceleration as the thresholds assume.
        lean = self._lean
        if straight:
            side = 1 if roll >= lean else -1
            v_lift = INF
            radius = INF
            far = self._far_roll[side]  # that side's liftoff roll far from any curve
            roll_lift = far if math.isfinite(far) else side * abs(roll_lift)
            expected = lean
        else:
            radius = 1.0 / kappa
            expected = (
                self._expected_roll(k_eff, a_abs, bank, b_off)
                if banked
                else (tab.expected_roll_rad(k_eff, a_abs))
            )
            self._learn_compliance(now, side * roll, side * expected, a_abs / a_lift)
        # Compliance (tyres, suspension lash: not in the rigid model): the measured roll
        # runs ``c`` times the model's; the extra roll (c - 1) phi_lift at liftoff shifts
        # the centre of gravity outward by h (c - 1) phi_lift, which costs
        # g (c - 1) phi_lift of liftoff lateral acceleration (a_y/g = T/2h - dy/h).
        derate = 0.0
        c = self._compliance
        if c > 1.0:
            derate = min(
                tab.trailer.gravity_mps2 * (c - 1.0) * abs(roll_lift),
                p.max_compliance_derate * a_lift,
            )
        if derate > 0.0:
            a_lift = a_rigid - derate
            if v_lift < INF:
                v_lift *= math.sqrt(a_lift / a_rigid)
        a_ratio = a_abs / a_lift if a_lift > 0 else INF
        speed_ratio = 0.0 if straight else (v / v_lift if v_lift > 0 else INF)
        # Roll ratio: the measured outward roll beyond the static lean over the model's
        # outward roll from the lean to the (compliance-corrected) liftoff, c times the
        # model's steady roll there.
        travel = side * (roll_lift - lean)
        if not travel > _MIN_ROLL_TRAVEL_RAD:
            travel = abs(roll_lift)  # (a lean at or beyond the liftoff roll: no travel left)
            lean = 0.0
        if straight or derate == 0.0:
            roll_ref = travel
        else:
            at_lift = (
                self._expected_roll(k_eff, a_lift, bank, b_off)
                if banked
                else tab.expected_roll_rad(k_eff, a_lift)
            )
            roll_ref = c * side * (at_lift - lean)
            if not roll_ref > 0:
                roll_ref = c * travel
        roll_ratio = side * (roll - lean) / roll_ref if roll_ref else math.nan
        excess = side * (roll - expected)
        ttl = self._time_to_liftoff(v, kappa, a_lift, a_rigid, now)

        # A roll near the liftoff roll without the lateral acceleration to cause it is a
        # start-up transient, a bank or a mounting error, not the first phase of rollover.
        # On a straight there is no outward side to roll toward and no lateral acceleration
        # to lift a wheel: roll there is the road's (crown, cross-slope, the run-in to a
        # superelevation) or a lean, so the roll levels wait for a curve.
        roll_gated = roll_ratio if a_ratio >= p.roll_ratio_min_accel_ratio and not straight else 0.0
        lvl, reason, code = self._margin_level(speed_ratio, roll_gated, ttl, now)
        # Measured roll well above the model: trailer heavier or higher than configured.
        if a_ratio >= p.roll_excess_min_accel_ratio and excess > max(
            p.roll_excess_rad, p.roll_excess_fraction * abs(expected)
        ):
            if not self._excess_since < INF:
                self._excess_since = now
            flagged = now - self._excess_since >= p.roll_excess_hold_s
        else:
            self._excess_since = INF
            flagged = False
        if flagged:
            raised = _LEVELS[min(max(lvl + 1, 1), 3)]
            note = (
                f"measured roll {math.degrees(side * roll):.2f} deg exceeds the model's "
                f"{math.degrees(side * expected):.2f} deg by {math.degrees(excess):.2f} deg:"
                " trailer heavier or higher than configured"
            )
            reason = note if lvl == _OK else f"{reason}; {note}"
            code |= _ROLL_EXCESS
            lvl = raised
        if bank_code:
            reason = f"{reason}; {bank_note}"
            code |= bank_code
        margin = v_lift - v if v_lift < INF else INF
        fields_ = (
            v,
            w,
            kappa,
            radius,
            0 if straight else side,
            v_lift,
            margin,
            speed_ratio,
            a_lat,
            a_lift,
            a_ratio,
            roll,
            roll_lift,
            roll_ratio,
            expected,
            excess,
            ttl,
        )
        for x in fields_:
            if x != x:  # NaN: never a NaN margin marked valid
                return None
        return lvl, reason, fields_, code

    def _expected_roll(self, k: float, a_abs: float, bank: float, b_off: float) -> float:
        """Model's steady box roll relative to the road (REP 103 sign) at a bank (rad).

        The table's steady roll is relative to gravity at its bank ``b_off``; the box roll
        relative to the road adds ``b_off`` outward (``ExtendedSteady``: gravity roll =
        road-relative roll minus bank).
        """
        tab = self.table
        side = 1 if k >= 0 else -1
        if isinstance(tab, BankedTable):
            return tab.expected_roll_rad(k, a_abs, bank) + side * b_off
        return tab.expected_roll_rad(k, a_abs) + side * b_off

    def _road_roll(
        self, now: float, v: float, kappa: float, straight: bool, k_eff: float
    ) -> tuple[float, int, str]:
        """Road roll (rad, REP 103) of the bank source, its Reason bits and note."""
        p = self.params
        mode = self._bank_mode
        if mode == _BANK_PARAMETER:
            return p.road_bank_rad, 0, ""
        if mode == _BANK_TOPIC:
            age = now - self._bank_topic_stamp
            if self._bank_topic_fault:
                why = f"road_bank input: {self._bank_topic_fault}"
            elif not age <= p.bank_timeout_s:
                why = (
                    f"road_bank input stale: no message for {age:.2f} s "
                    f"(timeout {p.bank_timeout_s:g} s)"
                )
            else:
                return self._bank_topic, 0, ""
        else:
            why = self._estimate_road_roll(now, v, kappa, straight, k_eff)
            if not why:
                return self._bank_est, 0, ""
        return 0.0, _BANK_UNKNOWN, f"road bank unknown ({why}): 0 used"

    def _estimate_road_roll(
        self, now: float, v: float, kappa: float, straight: bool, k_eff: float
    ) -> str:
        """Update the road-roll estimate; "" when it has a value, else why not.

        The IMU's lateral specific force, in the box frame, in a steady turn: the
        centripetal acceleration ``a_c = v omega = v^2 kappa`` (horizontal, + = left; at the
        undercarriage ``a_c sqrt(1 - (kappa L/2)^2)``, eq. (3.29)) and
        the reaction to gravity ``g`` (up), projected on the box's y axis, which is rolled
        by the IMU's roll ``phi`` relative to gravity (REP 103, + = right side down)::

            a_y = a_c cos(phi) + g sin(phi)  =>  phi = asin(a_y / hypot(a_c, g)) - atan2(a_c, g)

        (in the road's frame with the thesis's bank ``b = -side * phi_road`` and no box
        roll this is ``a_y = v omega cos(b) - g sin(b)``).  ``phi`` is road roll plus box
        roll relative to the road; a box-mounted IMU cannot tell them apart (its
        orientation measures the same ``phi``), so the box's part is the model's steady
        roll (eq. (3.20), extended to the bank: :meth:`_expected_roll`) at the current
        curvature, lateral acceleration and bank estimate, and the road roll is
        ``phi - box roll``: one fixed-point step per sample (the box roll changes by about
        -0.3 of a bank change, a contraction), low-passed with ``bank_filter_tau_s``.
        Consequence: in a steady turn any roll beyond the model's (a heavier or softer
        trailer) is read as an adverse bank; that lowers the liftoff limits (safe-sided),
        and the roll is then not corrected (see :meth:`_margins`), so the roll ratio and
        excess see it as with ``zero``; a superelevation corrects the roll only beyond
        ``bank_roll_deadband_rad`` (for a light box, liftoff roll 1.5 deg, the estimate's
        0.3 deg error from 1 % of speed would be a fifth of its roll ratio).
        """
        p = self.params
        age = now - self._ay_stamp
        if not age <= p.bank_timeout_s:
            self._bank_est = math.nan
            if self._ay_stamp == -INF:
                return "estimate: no lateral acceleration from the IMU"
            return f"estimate: lateral acceleration stale for {age:.2f} s"
        tr = self.table.trailer
        g = tr.gravity_mps2
        a_c = v * v * kappa
        # the undercarriage (A and P on the path) moves on the chord's midpoint circle: its
        # lateral acceleration is omega^2 sqrt(R^2 - (L/2)^2) = a_c sqrt(1 - (kappa L/2)^2),
        # eq. (3.29) [Li2001] (2 % at R = 25 m: 0.5 deg of bank if ignored)
        kl = kappa * 0.5 * tr.kingpin_to_roll_centre_m
        a_imu = a_c * math.sqrt(1.0 - kl * kl) if kl * kl < 1.0 else 0.0
        x = self._ay.value / math.hypot(a_imu, g)
        tilt = math.asin(1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)) - math.atan2(a_imu, g)
        # The accelerometer's bias (0.03 m/s^2 = 0.18 deg) and the orientation's mounting
        # error (~0.1 deg) differ, and for a light box (liftoff roll 1.5 deg) that is a
        # fifth of its roll ratio: on straight road both see the same tilt (crossfall plus
        # a lean of ~0), so their difference is learned there and the tilt put on the
        # orientation's reference.
        tau_b = p.bank_bias_tau_s
        if tau_b > 0 and straight and abs(a_c) < _BIAS_MAX_ACCEL_MPS2:
            d = self._roll.value - tilt
            db = now - self._tilt_bias_stamp
            if not db < INF:
                self._tilt_bias = d
            elif db > 0:
                self._tilt_bias += (1.0 - math.exp(-db / tau_b)) * (d - self._tilt_bias)
                if db < 1.0:  # gaps (a curve in between) do not count
                    self._tilt_bias_time += db
            self._tilt_bias_stamp = now
        if tau_b > 0 and self._tilt_bias_time < tau_b:
            self._bank_est = math.nan
            return (
                f"estimate: learning the accelerometer's tilt offset on straight road "
                f"({self._tilt_bias_time:.1f} of {tau_b:g} s)"
            )
        tilt += self._tilt_bias
        first = self._bank_est != self._bank_est  # NaN: no value yet
        prev = 0.0 if first else self._bank_est
        side = 1 if k_eff >= 0 else -1
        bank = -side * prev
        tab = self.table
        b_off = tab.clamp_bank(bank) if isinstance(tab, BankedTable) else tab.road_bank_rad
        box = self._expected_roll(k_eff, 0.0 if straight else abs(a_c), bank, b_off)
        if box != box:
            box = 0.0  # beyond the model (no steady state): the tilt is all road
        raw = min(max(tilt - box, -MAX_ANGLE_RAD), MAX_ANGLE_RAD)
        dt = now - self._bank_est_stamp
        if first or not dt < INF:
            self._bank_est = raw
        elif dt > 0:
            tau = p.bank_filter_tau_s
            alpha = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
            self._bank_est += alpha * (raw - self._bank_est)
        self._bank_est_stamp = now
        return ""

    def _learn_compliance(
        self, now: float, roll_out: float, expected_out: float, accel_ratio: float
    ) -> None:
        """Low-pass the measured / model outward roll in turns (clamped to 1 .. 3)."""
        p = self.params
        if accel_ratio < p.compliance_min_accel_ratio or not expected_out > 1e-3:
            return
        r = min(max(roll_out / expected_out, 1.0), 3.0)
        dt = now - self._compliance_stamp
        self._compliance_stamp = now
        if not dt < INF:
            self._compliance = r
            return
        if dt > 0:
            self._compliance += (1.0 - math.exp(-dt / p.compliance_tau_s)) * (r - self._compliance)

    @property
    def compliance_ratio(self) -> float:
        """Measured over model roll in turns, learned (1 until judged; >= 1)."""
        return self._compliance

    def _thresholds(self) -> tuple[tuple[Level, float, float, float], ...]:
        p = self.params
        if self._thr_for is not p:
            self._thr = tuple(
                (
                    lvl,
                    getattr(p, f"{nm}_speed_ratio"),
                    getattr(p, f"{nm}_roll_ratio"),
                    getattr(p, f"{nm}_ttl_s"),
                )
                for lvl, nm in (
                    (_CRITICAL, "critical"),
                    (_WARNING, "warning"),
                    (_ADVISORY, "advisory"),
                )
            )
            self._thr_for = p
        return self._thr

    def _margin_level(
        self, speed_ratio: float, roll_ratio: float, ttl: float, now: float = -INF
    ) -> tuple[Level, str, int]:
        """Raw level from the thresholds, with hysteresis against the current level.

        A time to liftoff counts from the speed ratio ``ttl_min_speed_ratio``, or from
        ``ttl_rise_min_speed_ratio`` once the curvature has kept rising on one side for
        ``ttl_rise_s`` (longer than a lane change's swing rises), and raises a level only
        once it has stayed within that level's threshold for ``ttl_persist_s`` (a lane
        change's brief curvature spike extrapolates to a liftoff that never comes).
        """
        p = self.params
        cur = self._level if self._level != _UNAVAILABLE else _OK
        gate = p.ttl_min_speed_ratio
        if now - self._rise.since >= p.ttl_rise_s:
            gate = p.ttl_rise_min_speed_ratio
        ttl_gate = speed_ratio >= gate
        since = self._ttl_since
        for i, (_lvl, _s, _r, t_thr) in enumerate(self._thresholds()):
            if ttl_gate and ttl <= t_thr + (p.hysteresis_ttl_s if _lvl <= cur else 0.0):
                if not since[i] < INF:
                    since[i] = now
            else:
                since[i] = INF
        for i, (lvl, s_thr, r_thr, t_thr) in enumerate(self._thresholds()):
            # Hysteresis: to stay at (or above) the current level, a smaller value suffices.
            if lvl <= cur:
                s_thr -= p.hysteresis_ratio
                r_thr -= p.hysteresis_ratio
                t_thr += p.hysteresis_ttl_s
            hit_s = speed_ratio >= s_thr
            hit_r = roll_ratio >= r_thr
            hit_t = ttl_gate and ttl <= t_thr and (lvl <= cur or now - since[i] >= p.ttl_persist_s)
            if hit_s or hit_r or hit_t:
                hits = []
                code = 0
                if hit_s:
                    hits.append(f"speed {speed_ratio:.0%} of liftoff speed")
                    code |= _SPEED_RATIO
                if hit_r:
                    hits.append(f"roll {roll_ratio:.0%} of liftoff roll")
                    code |= _ROLL_RATIO
                if hit_t:
                    hits.append(f"liftoff predicted in {ttl:.1f} s")
                    code |= _TTL
                return lvl, "; ".join(hits), code
        return _OK, "margins OK", 0

    def _time_to_liftoff(
        self, v: float, kappa: float, a_lift: float, a_rigid: float, now: float
    ) -> float:
        """Time until speed meets the liftoff speed, extrapolating speed and curvature trends.

        ``a_lift`` is the (compliance-corrected) liftoff lateral acceleration at the current
        curvature, ``a_rigid`` the rigid model's there (the correction's ratio is kept at
        the extrapolated curvatures); ``now`` is the evaluation's time, against which the
        curvature's rise is timed (``curvature_accel_long_rise_s``).  The speed follows its
        trend, a falling one for ``braking_horizon_s`` only (then held); the curvature its
        trend plus, while it grows, the weighted acceleration, whose part ends at
        ``1 / curvature_accel_min_radius_m`` (then the linear trend alone).
        """
        scale = a_lift / a_rigid if a_rigid else 1.0
        side = 1 if kappa >= 0 else -1
        vr = self._speed.rate
        k = abs(kappa)
        kr = side * self._curv.rate
        if not a_lift < INF:
            return INF
        if v * v * k >= a_lift:
            return 0.0
        p = self.params
        t_brake = p.braking_horizon_s if vr < 0.0 and p.braking_horizon_s > 0.0 else INF
        if 2 * v * vr * k + v * v * kr <= 0 and not (t_brake < INF and kr > 0.0):
            return INF  # not approaching (nor, the braking held to t_brake, later)
        horizon = p.ttl_horizon_s
        kmax = self.table.max_curvature_per_m
        # kappa(tau) = k + kr tau + ka tau^2: the curvature's acceleration while it grows
        ka = 0.0
        if p.curvature_accel_weight > 0.0 and kr > 0.0:
            w = p.curvature_accel_weight
            if 0.0 < p.curvature_accel_long_rise_s <= now - self._long_rise.since:
                w = p.curvature_accel_long_weight
            kacc = max(side * self._curv_rate.rate, 0.0)
            # A weight above 1 is for a spiral's shape (kappa'' kappa / kappa'^2 = 2), not a
            # clothoid's (0) whose kappa'' is noise: below the shape threshold, weight 1.
            # The shape from the curvature and its rate lagged as kappa'' is (one instant).
            if w > 1.0:
                k_l = side * self._curv_lagged.value
                kr_l = side * self._curv_rate_lagged.value
                if not kacc * k_l >= p.curvature_accel_long_min_shape * kr_l * kr_l:
                    w = 1.0
            ka = 0.5 * w * kacc
        # Quick bound: even the largest speed and curvature within the horizon stay below.
        v_hi = max(v, v + vr * horizon)
        k_hi = min(max(k, k + (kr + ka * horizon) * horizon), kmax)
        if v_hi * v_hi * k_hi < 0.9 * a_lift:
            return INF

        # The acceleration's part ends at the radius a decreasing-radius curve ends at
        # (a road's design radius): from there the linear extrapolation alone.
        k_cap = kmax
        if ka > 0.0 and p.curvature_accel_min_radius_m > 0.0:
            k_cap = min(kmax, 1.0 / p.curvature_accel_min_radius_m)

        def curvature(tau: float) -> float:
            kk = k + (kr + ka * tau) * tau
            if kk > k_cap:
                kk = max(k_cap, k + kr * tau)
            return 0.0 if kk < 0.0 else (kmax if kk > kmax else kk)

        def excess(tau: float, a_l: float) -> float:
            vv = v + vr * (tau if tau < t_brake else t_brake)
            if vv < 0.0:
                vv = 0.0
            return vv * vv * curvature(tau) - a_l

        steps = 20
        hi = INF
        for _refine in range(2):
            prev_t = 0.0
            hit = None
            for i in range(1, steps + 1):
                t = horizon * i / steps
                if excess(t, a_lift) >= 0:
                    hit = (prev_t, t)
                    break
                prev_t = t
            if hit is None:
                return INF
            lo, hi = hit
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                if excess(mid, a_lift) >= 0:
                    hi = mid
                else:
                    lo = mid
                if hi - lo < 1e-3:
                    break
            kk = max(curvature(hi), 1e-12)
            tab = self.table
            if isinstance(tab, BankedTable):
                a_new = tab.accel_limit(kk, side, self._bank_lookup) * scale
            else:
                a_new = tab.accel_limit(kk, side) * scale
            if not a_new < INF or abs(a_new - a_lift) < 1e-9 * a_lift:
                return hi
            a_lift = a_new
        return hi

    def _publish(
        self,
        now: float,
        valid: bool,
        target: Level,
        reason: str,
        margins: tuple[Any, ...] | None,
        code: int,
    ) -> Evaluation:
        """Apply the hold time when stepping down; record level changes; build the output."""
        cur = self._level
        if target == _UNAVAILABLE or cur == _UNAVAILABLE or target > cur:
            new = target
            self._below_since = INF
        elif target < cur:
            if not self._below_since < INF:
                self._below_since = now
            if now - self._below_since >= self.params.hold_time_s:
                new = target
                self._below_since = INF
            else:
                new = cur
                reason = f"holding {cur.name} ({reason})"
                code |= _HOLDING
        else:
            new = cur
            self._below_since = INF
        changed = new != cur
        if changed:
            self._level = new
            self._level_since = now
        if new == _UNAVAILABLE:
            self.stats.unavailable += 1
        if margins is None:
            i = self._in
            ev = Evaluation(
                now,
                valid,
                new,
                reason,
                speed_mps=i["speed"].value,
                yaw_rate_rps=i["yaw_rate"].value,
                roll_rad=i["roll"].value,
                level_changed=changed,
                reason_code=int(code),
            )
        else:
            ev = Evaluation(now, valid, new, reason, *margins, changed, int(code), self._bank_used)  # type: ignore[call-arg]
        self._last = ev
        return ev

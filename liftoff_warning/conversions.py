"""Conversions between ROS 2 messages and the monitor's plain values (no node, no DDS).

Pure functions in the style of pyrobosim's ``ros_conversions``: the node calls them and
holds no logic of its own.  Units are SI and signs REP 103 (x forward, y left, z up; a left
turn has positive yaw rate; roll is positive with the right side down).

Time: header stamps become float seconds.  A zero stamp (an unstamped driver) is replaced
by ``now()``, a callable giving the node clock, so that no wall clock enters the logic.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from liftoff_msgs.msg import LiftoffMargin, LiftoffWarning
from sensor_msgs.msg import Imu

from liftoff_model.table import LiftoffLookup
from liftoff_warning.monitor import Evaluation, Level, MonitorStats

Clock = Callable[[], float]

_INT32_MAX = 2**31 - 1

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE


# -- time -------------------------------------------------------------------------------
def stamp_to_s(stamp: Time) -> float:
    """Seconds of a ``builtin_interfaces/Time`` (0.0 for an unset stamp)."""
    return stamp.sec + stamp.nanosec * 1e-9


def header_stamp_s(stamp: Time, now: Clock) -> float:
    """Seconds of a header stamp; a zero stamp means "now" on the node clock."""
    if stamp.sec == 0 and stamp.nanosec == 0:
        return float(now())
    return stamp.sec + stamp.nanosec * 1e-9


def s_to_stamp(t: float) -> Time:
    """A ``builtin_interfaces/Time`` for ``t`` s (clamped to int32 seconds; 0 if not finite)."""
    if not math.isfinite(t) or t <= 0.0:
        return Time(sec=0, nanosec=0)
    if t >= _INT32_MAX:
        return Time(sec=_INT32_MAX, nanosec=999_999_999)
    sec = math.floor(t)
    nsec = round((t - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=int(nsec))


# -- orientation ----------------------------------------------------------------------
def quaternion_to_roll(x: float, y: float, z: float, w: float) -> float:
    """REP 103 roll (rad, about x, + = right side down) of an orientation quaternion.

    The roll of the fixed-axis roll-pitch-yaw decomposition ``R = Rz(yaw) Ry(pitch) Rx(roll)``,
    ``atan2(2 (w x + y z), w^2 - x^2 - y^2 + z^2)``: homogeneous in the quaternion, so a
    quaternion that is not quite unit gives the same angle.  NaN for a zero or non-finite
    quaternion (e.g. the all-zero default of an unset ``Imu.orientation``).
    """
    n2 = x * x + y * y + z * z + w * w
    if not (math.isfinite(n2) and n2 > 1e-12):
        return math.nan
    return math.atan2(2.0 * (w * x + y * z), w * w - x * x - y * y + z * z)


def roll_to_quaternion(roll_rad: float) -> tuple[float, float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` of a pure roll about x (REP 103)."""
    return (math.sin(roll_rad / 2.0), 0.0, 0.0, math.cos(roll_rad / 2.0))


# -- inputs ---------------------------------------------------------------------------
def twist_to_speed(msg: TwistStamped, now: Clock) -> tuple[float, float]:
    """``(stamp_s, speed_mps)`` from a TwistStamped (``twist.linear.x``)."""
    return header_stamp_s(msg.header.stamp, now), float(msg.twist.linear.x)


def imu_to_yaw_rate(msg: Imu, now: Clock) -> tuple[float, float]:
    """``(stamp_s, yaw_rate_rps)`` from an Imu (``angular_velocity.z``).

    NaN when the driver marks the angular velocity as absent (covariance[0] == -1).
    """
    w = math.nan if msg.angular_velocity_covariance[0] == -1.0 else msg.angular_velocity.z
    return header_stamp_s(msg.header.stamp, now), float(w)


def imu_to_roll(msg: Imu, now: Clock) -> tuple[float, float]:
    """``(stamp_s, roll_rad)`` from an Imu orientation (REP 103 roll).

    NaN when the driver marks the orientation as absent (covariance[0] == -1) or leaves it
    all zero.
    """
    if msg.orientation_covariance[0] == -1.0:
        roll = math.nan
    else:
        q = msg.orientation
        roll = quaternion_to_roll(q.x, q.y, q.z, q.w)
    return header_stamp_s(msg.header.stamp, now), roll


def imu_to_yaw_rate_roll(msg: Imu, now: Clock) -> tuple[float, float, float]:
    """``(stamp_s, yaw_rate_rps, roll_rad)`` from one Imu carrying both inputs."""
    t, w = imu_to_yaw_rate(msg, now)
    _, roll = imu_to_roll(msg, lambda: t)
    return t, w, roll


def speed_to_twist(stamp_s: float, speed_mps: float, frame_id: str = "base_link") -> TwistStamped:
    """A TwistStamped carrying a forward speed (for tests, benchmarks and replay)."""
    msg = TwistStamped()
    msg.header.stamp = s_to_stamp(stamp_s)
    msg.header.frame_id = frame_id
    msg.twist.linear.x = float(speed_mps)
    return msg


def yaw_rate_roll_to_imu(
    stamp_s: float, yaw_rate_rps: float, roll_rad: float, frame_id: str = "base_link"
) -> Imu:
    """An Imu with a yaw rate and a pure-roll orientation (linear acceleration absent)."""
    msg = Imu()
    msg.header.stamp = s_to_stamp(stamp_s)
    msg.header.frame_id = frame_id
    msg.angular_velocity.z = float(yaw_rate_rps)
    x, y, z, w = roll_to_quaternion(roll_rad)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    msg.linear_acceleration_covariance[0] = -1.0
    return msg


# -- outputs --------------------------------------------------------------------------
def evaluation_to_margin_msg(ev: Evaluation, frame_id: str = "") -> LiftoffMargin:
    """LiftoffMargin from an :class:`Evaluation` (inf and NaN pass through as float64)."""
    msg = LiftoffMargin(
        valid=bool(ev.valid),
        speed=float(ev.speed_mps),
        yaw_rate=float(ev.yaw_rate_rps),
        curvature=float(ev.curvature_per_m),
        path_radius=float(ev.path_radius_m),
        liftoff_speed=float(ev.liftoff_speed_mps),
        speed_margin=float(ev.speed_margin_mps),
        speed_ratio=float(ev.speed_ratio),
        lateral_accel=float(ev.lateral_accel_mps2),
        liftoff_lateral_accel=float(ev.liftoff_lateral_accel_mps2),
        lateral_accel_ratio=float(ev.lateral_accel_ratio),
        roll=float(ev.roll_rad),
        liftoff_roll=float(ev.liftoff_roll_rad),
        roll_ratio=float(ev.roll_ratio),
        expected_roll=float(ev.expected_roll_rad),
        roll_excess=float(ev.roll_excess_rad),
        time_to_liftoff=float(ev.time_to_liftoff_s),
        turn_direction=max(-1, min(1, int(ev.turn_direction))),
        level=int(ev.level),
    )
    msg.header.stamp = s_to_stamp(ev.stamp_s)
    msg.header.frame_id = frame_id
    return msg


def evaluation_to_warning_msg(ev: Evaluation, frame_id: str = "") -> LiftoffWarning:
    """LiftoffWarning (level, reason, ratios) from an :class:`Evaluation`."""
    msg = LiftoffWarning(
        level=int(ev.level),
        reason=ev.reason,
        speed_ratio=float(ev.speed_ratio),
        roll_ratio=float(ev.roll_ratio),
        time_to_liftoff=float(ev.time_to_liftoff_s),
    )
    msg.header.stamp = s_to_stamp(ev.stamp_s)
    msg.header.frame_id = frame_id
    return msg


def margin_msg_to_evaluation(msg: LiftoffMargin, reason: str = "") -> Evaluation:
    """The :class:`Evaluation` a LiftoffMargin carries (``reason`` is not in the message)."""
    try:
        level = Level(msg.level)
    except ValueError:
        level = Level.UNAVAILABLE
    return Evaluation(
        stamp_s=stamp_to_s(msg.header.stamp),
        valid=msg.valid,
        level=level,
        reason=reason,
        speed_mps=msg.speed,
        yaw_rate_rps=msg.yaw_rate,
        curvature_per_m=msg.curvature,
        path_radius_m=msg.path_radius,
        turn_direction=msg.turn_direction,
        liftoff_speed_mps=msg.liftoff_speed,
        speed_margin_mps=msg.speed_margin,
        speed_ratio=msg.speed_ratio,
        lateral_accel_mps2=msg.lateral_accel,
        liftoff_lateral_accel_mps2=msg.liftoff_lateral_accel,
        lateral_accel_ratio=msg.lateral_accel_ratio,
        roll_rad=msg.roll,
        liftoff_roll_rad=msg.liftoff_roll,
        roll_ratio=msg.roll_ratio,
        expected_roll_rad=msg.expected_roll,
        roll_excess_rad=msg.roll_excess,
        time_to_liftoff_s=msg.time_to_liftoff,
    )


# -- diagnostics ----------------------------------------------------------------------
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
    """Node clock now minus the last stamp (s; inf before the first message)."""
    fault: str
    stale_timeout_s: float


@dataclass(frozen=True)
class SolverHealth:
    """What the diagnostics report about the liftoff table and the model at this radius."""

    trailer_name: str
    source: str
    """``preset NAME``, ``TOML file PATH`` or ``table file PATH``."""
    overrides: tuple[str, ...]
    build_time_s: float
    """Time to load and build (or read) the table (s)."""
    min_radius_m: float
    table_changes: int
    """Tables swapped in at run time."""
    last_rejected: str
    """Reason of the latest rejected trailer change ("" if none)."""
    lookup: LiftoffLookup | None
    """Model figures at the current curvature (None without a valid evaluation)."""


def _kv(key: str, value: object) -> KeyValue:
    text = f"{value:.6g}" if isinstance(value, float) else str(value)
    return KeyValue(key=key, value=text)


def input_diagnostic_level(h: InputHealth) -> tuple[bytes, str]:
    """Diagnostic level and message of one input.

    STALE before the first message, ERROR while faulted or silent beyond the stale timeout,
    WARN when messages were rejected since the previous report, OK otherwise.
    """
    if h.received == 0:
        return STALE, "no message received yet"
    if h.fault:
        return ERROR, f"rejected: {h.fault}"
    if not h.age_s <= h.stale_timeout_s:
        return ERROR, f"stale: no message for {h.age_s:.2f} s"
    rate = f"{h.rate_hz:.1f} msg/s" if math.isfinite(h.rate_hz) else "receiving"
    if h.rejected_recent:
        return WARN, f"{rate}, {h.rejected_recent} rejected since the last report"
    return OK, rate


def solver_diagnostic_level(s: SolverHealth) -> tuple[bytes, str]:
    """Diagnostic level and message of the table / model at the current radius."""
    head = f"trailer {s.trailer_name} ({s.source})"
    lk = s.lookup
    if lk is None:
        return OK, f"{head}: table loaded"
    if lk.direction != 0 and not lk.in_table:
        return WARN, (
            f"{head}: radius {1.0 / abs(lk.curvature_per_m):.1f} m below the "
            f"table minimum {s.min_radius_m:.1f} m (figures held)"
        )
    if not lk.valid:
        return WARN, f"{head}: the model has no liftoff solution at this radius"
    return OK, f"{head}: liftoff speed {lk.speed_mps:.2f} m/s at this radius"


def monitor_diagnostic_level(ev: Evaluation | None) -> tuple[bytes, str]:
    """Diagnostic level and message of the monitor.

    This is the health of the warning function, not the warning itself: any available
    level (OK .. CRITICAL) is diagnostic OK; UNAVAILABLE is STALE while waiting for the
    first inputs and ERROR otherwise.
    """
    if ev is None:
        return STALE, "no evaluation yet"
    text = f"{ev.level.name}: {ev.reason}"
    if ev.level != Level.UNAVAILABLE:
        return OK, text
    if ev.reason.startswith("waiting for input"):
        return STALE, text
    return ERROR, text


def diagnostics(
    stamp_s: float,
    node_name: str,
    inputs: Sequence[InputHealth],
    solver: SolverHealth,
    ev: Evaluation | None,
    stats: MonitorStats,
) -> DiagnosticArray:
    """A DiagnosticArray: one status per input, one for the table, one for the monitor.

    Parameters
    ----------
    stamp_s
        Node clock now (s).
    node_name
        Fully qualified node name, the prefix of every status name and the hardware id.
    inputs
        Per-input health, see :class:`InputHealth`.
    solver
        Table and model state, see :class:`SolverHealth`.
    ev
        The latest evaluation (or None).
    stats
        Monitor counters.
    """
    arr = DiagnosticArray()
    arr.header.stamp = s_to_stamp(stamp_s)
    for h in inputs:
        level, message = input_diagnostic_level(h)
        arr.status.append(
            DiagnosticStatus(
                level=level,
                name=f"{node_name}: input {h.name}",
                message=message,
                hardware_id=node_name,
                values=[
                    _kv("topic", h.topic),
                    _kv("rate_hz", h.rate_hz),
                    _kv("age_s", h.age_s),
                    _kv("received", h.received),
                    _kv("rejected", h.rejected),
                    _kv("rejected_since_last_report", h.rejected_recent),
                    _kv("fault", h.fault or "none"),
                    _kv("stale_timeout_s", h.stale_timeout_s),
                ],
            )
        )
    level, message = solver_diagnostic_level(solver)
    values = [
        _kv("table_loaded", True),
        _kv("trailer", solver.trailer_name),
        _kv("source", solver.source),
        _kv("overrides", " ".join(solver.overrides)),
        _kv("table_build_time_ms", solver.build_time_s * 1e3),
        _kv("table_min_radius_m", solver.min_radius_m),
        _kv("table_changes", solver.table_changes),
        _kv("last_rejected_change", solver.last_rejected or "none"),
    ]
    lk = solver.lookup
    if lk is not None:
        radius = 1.0 / lk.curvature_per_m if lk.curvature_per_m else math.inf
        values += [
            _kv("path_radius_m", radius),
            _kv("liftoff_speed_mps", lk.speed_mps),
            _kv("liftoff_status", "converged" if lk.valid else "no solution"),
            _kv("radius_in_table", lk.in_table),
        ]
    arr.status.append(
        DiagnosticStatus(
            level=level,
            name=f"{node_name}: liftoff table",
            message=message,
            hardware_id=node_name,
            values=values,
        )
    )
    level, message = monitor_diagnostic_level(ev)
    values = [
        _kv("level", ev.level.name if ev else Level.UNAVAILABLE.name),
        _kv("reason", ev.reason if ev else ""),
        _kv("valid", bool(ev and ev.valid)),
        _kv("evaluations", stats.evaluations),
        _kv("unavailable_evaluations", stats.unavailable),
        _kv("clock_resets", stats.clock_resets),
    ]
    if ev is not None and ev.valid:
        values += [
            _kv("speed_ratio", ev.speed_ratio),
            _kv("roll_ratio", ev.roll_ratio),
            _kv("time_to_liftoff_s", ev.time_to_liftoff_s),
        ]
    arr.status.append(
        DiagnosticStatus(
            level=level,
            name=f"{node_name}: liftoff monitor",
            message=message,
            hardware_id=node_name,
            values=values,
        )
    )
    return arr

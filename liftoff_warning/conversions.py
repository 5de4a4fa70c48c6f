"""Conversions between ROS 2 messages and the service's plain values (the ROS adapter).

Thin on purpose: the input rules live in :mod:`liftoff_warning.samples` (one conversion for
the node and the replay), the output encoding in :mod:`liftoff_warning.outputs`, the health
rules in :mod:`liftoff_warning.service`.  What is here turns those into and out of rclpy
message objects (tests, the live replay) and builds ``/diagnostics``.  Units SI, signs
REP 103 (x forward, y left, z up; a left turn has positive yaw rate; roll positive with the
right side down).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from liftoff_msgs.msg import LiftoffMargin, LiftoffWarning
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu

from liftoff_model.table import LiftoffLookup
from liftoff_warning import outputs, samples
from liftoff_warning.monitor import Evaluation, Level, MonitorStats
from liftoff_warning.samples import quaternion_to_roll
from liftoff_warning.service import DiagLevel, InputHealth, monitor_health

__all__ = [
    "InputHealth",
    "SolverHealth",
    "diagnostics",
    "evaluation_to_margin_msg",
    "evaluation_to_warning_msg",
    "margin_msg_to_evaluation",
    "message_sample",
    "quaternion_to_roll",
    "roll_to_quaternion",
    "s_to_stamp",
    "speed_to_twist",
    "stamp_to_s",
    "yaw_rate_roll_to_imu",
]

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE
_DIAG = {DiagLevel.OK: OK, DiagLevel.WARN: WARN, DiagLevel.ERROR: ERROR, DiagLevel.STALE: STALE}


# -- time -------------------------------------------------------------------------------
def stamp_to_s(stamp: Time) -> float:
    """Seconds of a ``builtin_interfaces/Time`` (0.0 for an unset stamp)."""
    return stamp.sec + stamp.nanosec * 1e-9


def s_to_stamp(t: float) -> Time:
    """A ``builtin_interfaces/Time`` for ``t`` s (clamped to int32 seconds; 0 if not finite)."""
    sec, nsec = outputs.stamp_parts(t)
    return Time(sec=sec, nanosec=nsec)


# -- inputs -----------------------------------------------------------------------------
def roll_to_quaternion(roll_rad: float) -> tuple[float, float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` of a pure roll about x (REP 103)."""
    return (math.sin(roll_rad / 2.0), 0.0, 0.0, math.cos(roll_rad / 2.0))


def message_sample(msg: TwistStamped | Imu) -> tuple[int, tuple[float, ...]]:
    """``(stamp_ns, columns)`` of a message, through the node's own decoding of its CDR."""
    type_name = (
        "geometry_msgs/msg/TwistStamped" if isinstance(msg, TwistStamped) else "sensor_msgs/msg/Imu"
    )
    return samples.decode_cdr(type_name, serialize_message(msg))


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
    """LiftoffMargin from an :class:`Evaluation`: the node's published bytes, decoded."""
    return deserialize_message(outputs.margin_cdr(ev, frame_id), LiftoffMargin)


def evaluation_to_warning_msg(ev: Evaluation, frame_id: str = "") -> LiftoffWarning:
    """LiftoffWarning (level, reason, ratios, code) from an :class:`Evaluation`."""
    return deserialize_message(outputs.warning_cdr(ev, frame_id), LiftoffWarning)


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
        road_bank_rad=msg.road_bank,
    )


# -- diagnostics ----------------------------------------------------------------------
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
    """Diagnostic level (DiagnosticStatus byte) and message of the monitor."""
    level, text = monitor_health(ev)
    return _DIAG[level], text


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
        hl, message = h.level()
        level = _DIAG[hl]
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
                    _kv("fault_code", h.fault_code.name),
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

"""The one sample conversion: message fields -> monitor samples, for the node and the replay.

The node (raw CDR from DDS) and the offline replay (CDR columns from an MCAP file) both
decode the same fields with the same layouts (:data:`liftoff_warning.bagio.FAST_LAYOUTS`)
and hand them to :func:`feed`, so that the two cannot disagree on stamps, REP 145
"not provided" flags or the quaternion-to-roll rule.  No rclpy here.

Rules (each with its reason code, :class:`~liftoff_warning.reasons.InputFault`):

- header stamp in seconds = ``sec + nanosec * 1e-9``; a zero stamp (an unstamped driver) is
  refused as ``ZERO_STAMP`` (offline there is no node clock to put in its place);
- an Imu field whose covariance[0] is -1 is "not provided" (REP 145): ``NOT_PROVIDED``;
  the same holds for ``linear_acceleration`` (its ``y``, the lateral specific force, is an
  optional input of the IMU role: passed to :meth:`LiftoffMonitor.on_imu`, never required);
- roll is the REP 103 roll of the orientation quaternion (:func:`quaternion_to_roll`); an
  all-zero quaternion gives NaN, refused by the monitor as a non-finite value;
- the optional road bank (role :data:`ROAD_BANK`, ``geometry_msgs/QuaternionStamped``, used
  with ``bank_source`` topic) is the REP 103 roll of the road surface's orientation under
  the trailer relative to gravity, by the same :func:`quaternion_to_roll` (+ = right side
  down; its pitch, the grade, is not used).  A stamped type, not ``std_msgs/Float64``: the
  monitor's time comes only from header stamps, so staleness and node == replay need one;
- the optional axle load (role :data:`AXLE_LOAD`, ``geometry_msgs/WrenchStamped``
  ``wrench.force.z``, N, with ``calibration`` advise or apply) goes to the calibration
  (:func:`axle_load`); for the monitor it is a tick at its stamp (one evaluation per
  message, as every input).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

from liftoff_model.errors import LiftoffError
from liftoff_warning.bagio._fast import FAST_LAYOUTS
from liftoff_warning.monitor import Evaluation, LiftoffMonitor
from liftoff_warning.reasons import InputFault

__all__ = [
    "AXLE_LOAD",
    "IMU",
    "ROAD_BANK",
    "ROLE_CODES",
    "ROLL",
    "SPEED",
    "YAW_RATE",
    "SampleDecodeError",
    "axle_load",
    "decode_cdr",
    "feed",
    "quaternion_to_roll",
    "stamp_ns_to_s",
]

NS = 1_000_000_000
#: Input roles as small ints (the replay's hot loop and the node's callbacks).
SPEED, IMU, YAW_RATE, ROLL, ROAD_BANK, AXLE_LOAD = 0, 1, 2, 3, 4, 5
ROLE_CODES = {
    "speed": SPEED,
    "imu": IMU,
    "yaw_rate": YAW_RATE,
    "roll": ROLL,
    "road_bank": ROAD_BANK,
    "axle_load": AXLE_LOAD,
}
#: Which layout each role reads.
ROLE_TYPES = {
    SPEED: "geometry_msgs/msg/TwistStamped",
    IMU: "sensor_msgs/msg/Imu",
    YAW_RATE: "sensor_msgs/msg/Imu",
    ROLL: "sensor_msgs/msg/Imu",
    ROAD_BANK: "geometry_msgs/msg/QuaternionStamped",
    AXLE_LOAD: "geometry_msgs/msg/WrenchStamped",
}
# Imu columns of FAST_LAYOUTS["sensor_msgs/msg/Imu"].fields
_IMU_FIELDS = FAST_LAYOUTS["sensor_msgs/msg/Imu"].fields
_QX, _QY, _QZ, _QW = (_IMU_FIELDS.index(f"orientation.{c}") for c in "xyzw")
_OCOV = _IMU_FIELDS.index("orientation_covariance[0]")
_WZ = _IMU_FIELDS.index("angular_velocity.z")
_WCOV = _IMU_FIELDS.index("angular_velocity_covariance[0]")
_AY = _IMU_FIELDS.index("linear_acceleration.y")
_ACOV = _IMU_FIELDS.index("linear_acceleration_covariance[0]")
_NOT_PROVIDED = int(InputFault.NOT_PROVIDED)
_ZERO = int(InputFault.ZERO_STAMP)
_HEAD = struct.Struct("<iII")
_HEAD_BE = struct.Struct(">iII")


class SampleDecodeError(LiftoffError, ValueError):
    """A CDR message that does not hold the expected fields (too short, bad header)."""


def stamp_ns_to_s(stamp_ns: int) -> float:
    """Header stamp (integer ns) in seconds, exactly ``sec + nanosec * 1e-9``."""
    sec, nsec = divmod(stamp_ns, NS)
    return sec + nsec * 1e-9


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


def decode_cdr(type_name: str, data: bytes) -> tuple[int, tuple[float, ...]]:
    """``(stamp_ns, values)`` of one CDR message of a fast-layout type (the node's path).

    ``values`` are the columns of ``FAST_LAYOUTS[type_name].fields``, exactly what the
    replay's column reader yields for the same bytes.

    Raises
    ------
    SampleDecodeError
        A message too short for its header or fields, or an unknown encapsulation.
    """
    layout = FAST_LAYOUTS[type_name]
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise SampleDecodeError(f"{type_name}: not a CDR message ({len(data)} bytes)")
    le = data[1] == 1
    sec, nsec, n = (_HEAD if le else _HEAD_BE).unpack_from(data, 4)
    a = 12 + n
    a += -a % 8
    if 4 + a + layout.need > len(data):
        raise SampleDecodeError(f"{type_name}: message of {len(data)} bytes is too short")
    vals = (layout.le if le else layout.be).unpack_from(data, 4 + a)
    return sec * NS + nsec, vals


def feed(monitor: LiftoffMonitor, role: int, stamp_ns: int, v: Sequence[float]) -> Evaluation:
    """Hand one decoded input message to the monitor; one evaluation per message.

    Parameters
    ----------
    monitor
        The monitor.
    role
        :data:`SPEED`, :data:`IMU` (yaw rate and roll from one Imu), :data:`YAW_RATE` or
        :data:`ROLL`, or :data:`ROAD_BANK` (the road's orientation).
    stamp_ns
        Header stamp in integer nanoseconds (``sec * 1e9 + nanosec``).
    v
        The layout's columns (see :func:`decode_cdr`).
    """
    if stamp_ns:
        sec, nsec = divmod(stamp_ns, NS)
        t = sec + nsec * 1e-9
        fault = 0
    else:
        t = 0.0
        fault = _ZERO
    if role == SPEED:
        return monitor.on_speed(t, v[0], fault)
    if role == IMU:
        yaw_fault = fault or (_NOT_PROVIDED if v[_WCOV] == -1.0 else 0)
        roll_fault = fault or (_NOT_PROVIDED if v[_OCOV] == -1.0 else 0)
        roll = quaternion_to_roll(v[_QX], v[_QY], v[_QZ], v[_QW]) if not roll_fault else math.nan
        acc_fault = fault or (_NOT_PROVIDED if v[_ACOV] == -1.0 else 0)
        return monitor.on_imu(t, v[_WZ], roll, yaw_fault, roll_fault, v[_AY], acc_fault)
    if role == YAW_RATE:
        return monitor.on_yaw_rate(t, v[_WZ], fault or (_NOT_PROVIDED if v[_WCOV] == -1.0 else 0))
    if role == ROAD_BANK:
        return monitor.on_road_bank(t, quaternion_to_roll(v[0], v[1], v[2], v[3]), fault)
    if role == AXLE_LOAD:  # the calibration's input (see axle_load); the monitor only ticks
        return monitor.check(t)
    roll_fault = fault or (_NOT_PROVIDED if v[_OCOV] == -1.0 else 0)
    roll = quaternion_to_roll(v[_QX], v[_QY], v[_QZ], v[_QW]) if not roll_fault else math.nan
    return monitor.on_roll(t, roll, roll_fault)


def axle_load(stamp_ns: int, v: Sequence[float]) -> tuple[float, float]:
    """``(stamp s, load N)`` of an axle-load message (``wrench.force.z``, the road's force on
    the rear axle group's tyres, + up); a zero stamp gives 0.0 s, which the calibration
    refuses (:meth:`~liftoff_warning.service.CalibrationService.on_axle_load`)."""
    sec, nsec = divmod(stamp_ns, NS)
    return (sec + nsec * 1e-9 if stamp_ns else 0.0), v[0]

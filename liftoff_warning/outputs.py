"""CDR encoding of the service's outputs, ``LiftoffMargin`` and ``LiftoffWarning``, without ROS.

The node publishes these bytes (``publisher.publish(bytes)``) and the offline replay writes
the same bytes into its output MCAP, so both carry identical messages.  Hand-written
because it is on the hot path of both (one margin per input): ``struct.pack`` of a
precompiled layout is ~20x quicker than building an rclpy message and serialising it, and
the node's CPU budget (<= 1.3x a bare relay) needs that.  The field order follows
``msg_schemas/msg/*.msg``; tests decode these bytes with rclpy and with mcap_ros2 and
compare field for field.  Padding bytes are zero, so output files are reproducible.
"""

from __future__ import annotations

import math
import struct

from liftoff_warning.monitor import Evaluation

__all__ = ["margin_cdr", "stamp_parts", "warning_cdr"]

_INT32_MAX = 2**31 - 1
_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR, little endian


def stamp_parts(t: float) -> tuple[int, int]:
    """``(sec, nanosec)`` of a ``builtin_interfaces/Time`` for ``t`` s.

    Clamped to int32 seconds; ``(0, 0)`` for a stamp that is not finite or not positive.
    """
    if not math.isfinite(t) or t <= 0.0:
        return 0, 0
    if t >= _INT32_MAX:
        return _INT32_MAX, 999_999_999
    sec = math.floor(t)
    nsec = round((t - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return int(sec), int(nsec)


def _header(frame: bytes) -> bytes:
    return struct.pack("<I", len(frame) + 1) + frame + b"\x00"


class _MarginLayout:
    """Precompiled LiftoffMargin layout for one frame id."""

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        frame = frame_id.encode("utf-8")
        self.head = _header(frame)
        off = 8 + len(self.head) + 1  # stamp, frame string, bool valid
        pad = -off % 8
        # valid (bool), 17 float64, turn_direction (int8), level (uint8)
        self.packer = struct.Struct(f"<iI{len(self.head)}s?{pad}x17dbB")


_margin_layouts: dict[str, _MarginLayout] = {}


def margin_cdr(ev: Evaluation, frame_id: str = "") -> bytes:
    """CDR bytes of the ``liftoff_msgs/msg/LiftoffMargin`` for ``ev``."""
    lay = _margin_layouts.get(frame_id)
    if lay is None:
        lay = _margin_layouts[frame_id] = _MarginLayout(frame_id)
    sec, nsec = stamp_parts(ev.stamp_s)
    td = ev.turn_direction
    return _ENCAPSULATION + lay.packer.pack(
        sec,
        nsec,
        lay.head,
        bool(ev.valid),
        ev.speed_mps,
        ev.yaw_rate_rps,
        ev.curvature_per_m,
        ev.path_radius_m,
        ev.liftoff_speed_mps,
        ev.speed_margin_mps,
        ev.speed_ratio,
        ev.lateral_accel_mps2,
        ev.liftoff_lateral_accel_mps2,
        ev.lateral_accel_ratio,
        ev.roll_rad,
        ev.liftoff_roll_rad,
        ev.roll_ratio,
        ev.expected_roll_rad,
        ev.roll_excess_rad,
        ev.time_to_liftoff_s,
        ev.road_bank_rad,
        -1 if td < 0 else (1 if td > 0 else 0),
        int(ev.level),
    )


def warning_cdr(ev: Evaluation, frame_id: str = "") -> bytes:
    """CDR bytes of the ``liftoff_msgs/msg/LiftoffWarning`` for ``ev``."""
    sec, nsec = stamp_parts(ev.stamp_s)
    out = bytearray(struct.pack("<iI", sec, nsec))
    out += _header(frame_id.encode("utf-8"))
    out.append(int(ev.level))
    out += b"\x00" * (-len(out) % 4)
    out += _header(ev.reason.encode("utf-8"))
    out += b"\x00" * (-len(out) % 8)
    out += struct.pack("<3d", ev.speed_ratio, ev.roll_ratio, ev.time_to_liftoff_s)
    out += struct.pack("<I", int(ev.reason_code) & 0xFFFFFFFF)
    return _ENCAPSULATION + bytes(out)

"""The drive's truth: when the inner wheels really lifted (``liftoff_msgs/msg/DriveTruth``)."""

from __future__ import annotations

import os
import struct

from liftoff_warning.bagio import BagError, iter_decoded, iter_raw

from ._common import TRUTH_TYPE


def truth_liftoff(path: str | os.PathLike[str], topic: str) -> tuple[float | None, int, str]:
    """First truth liftoff: ``lifted`` or ``inner_wheel_load <= 0`` on the DriveTruth topic.

    Returns
    -------
    (stamp_s or None, messages read, error text or "")
        Reading stops at the first liftoff; a bag fault ends it with the error text.
    """
    n = 0
    try:
        first = True
        for m in iter_raw(path, [topic]):
            fast = _truth_fields(m.data) if m.type_name == TRUTH_TYPE else None
            if first:
                # Check the fast layout against a full decode once; otherwise decode all.
                ref = next(iter_decoded(path, [topic]), None)
                ok = (
                    fast is not None
                    and ref is not None
                    and fast[2:] == (ref.message.inner_wheel_load, ref.message.lifted)
                )
                if not ok:
                    return _truth_liftoff_decoded(path, topic)
                first = False
            n += 1
            if fast is None:
                continue  # a corrupt record (the bag error, if any, comes at the end)
            sec, nsec, load, lifted = fast
            if lifted or load <= 0.0:
                t = sec + nsec * 1e-9 if (sec or nsec) else m.log_time_ns * 1e-9
                return t, n, ""
    except BagError as exc:
        return None, n, str(exc)
    return None, n, ""


def _truth_liftoff_decoded(
    path: str | os.PathLike[str], topic: str
) -> tuple[float | None, int, str]:
    """:func:`truth_liftoff` decoding every message with mcap_ros2 (any truth layout)."""
    n = 0
    try:
        for m in iter_decoded(path, [topic]):
            n += 1
            msg = m.message
            if msg.lifted or msg.inner_wheel_load <= 0.0:
                st = msg.header.stamp
                t = st.sec + st.nanosec * 1e-9 if (st.sec or st.nanosec) else m.log_time_ns * 1e-9
                return t, n, ""
    except BagError as exc:
        return None, n, str(exc)
    return None, n, ""


_STAMP = struct.Struct("<iI")
_LEN = struct.Struct("<I")
_LOAD_LIFTED = struct.Struct("<d?")


def _truth_fields(data: bytes) -> tuple[int, int, float, bool] | None:
    """Stamp, inner-wheel load and ``lifted`` from DriveTruth CDR (little-endian), or None.

    Layout (msg_schemas/msg/DriveTruth.msg): Header (stamp, frame_id), seven float64 (speed,
    yaw_rate, curvature, lateral_accel, roll, roll_rate, inner_wheel_load), bool lifted, ...
    Offsets are relative to the CDR payload after the 4-byte encapsulation header.
    """
    if len(data) < 16 or data[1] != 1:  # 0x0001 = CDR little-endian
        return None
    sec, nsec = _STAMP.unpack_from(data, 4)
    (slen,) = _LEN.unpack_from(data, 12)
    pos = 12 + slen  # payload offset of the byte after frame_id (8 + 4 + len)
    pos = (pos + 7) & ~7  # float64 alignment
    off = 4 + pos + 6 * 8
    if off + 9 > len(data):
        return None
    load, lifted = _LOAD_LIFTED.unpack_from(data, off)
    return sec, nsec, load, lifted

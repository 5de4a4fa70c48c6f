"""The drive's truth: when the inner wheels really lifted (``liftoff_msgs/msg/DriveTruth``)."""

from __future__ import annotations

import os

import numpy as np

from liftoff_warning.bagio import BagError, iter_decoded, iter_inputs


def truth_liftoff(path: str | os.PathLike[str], topic: str) -> tuple[float | None, int, str]:
    """First truth liftoff: ``lifted`` or ``inner_wheel_load <= 0`` on the DriveTruth topic.

    The fast column reader (``bagio.iter_inputs`` with the DriveTruth layout: a chunk of
    samples per step, no per-message objects) where the bag's schema text is this project's
    DriveTruth field for field (``bagio`` checks it, as for every input); otherwise every
    message is decoded with mcap_ros2 (any truth layout).

    Returns
    -------
    (stamp_s or None, messages read, error text or "")
        Reading stops at the first liftoff; a bag fault ends it with the error text.
    """
    n = 0
    batches = iter_inputs(path, {"truth": topic})
    try:
        batch = next(batches, None)
    except BagError:  # not this layout (or a fault before the first chunk): decode all
        return _truth_liftoff_decoded(path, topic)
    try:
        while batch is not None:
            hit = np.flatnonzero((batch.values[:, 1] != 0.0) | (batch.values[:, 0] <= 0.0))
            if hit.size:
                i = int(hit[0])
                sec, nsec = divmod(int(batch.stamp_ns[i]), 1_000_000_000)
                t = sec + nsec * 1e-9 if (sec or nsec) else int(batch.log_time_ns[i]) * 1e-9
                return t, n + i + 1, ""
            n += len(batch)
            batch = next(batches, None)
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

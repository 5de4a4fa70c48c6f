"""One knob for every threshold: the monitor at another point of its measured trade-off.

``make quality`` measures the monitor's timely-warning rate against its false-warning rate
by moving **every** threshold with one number, the WARNING lateral-acceleration ratio
(0.64 as released): speed ratios scale with its square root (lateral acceleration goes with
speed squared), roll ratios with it (capped just under their range's top), times to
liftoff inversely, and the time to liftoff's speed-ratio gates with the speed ratios.  A
fleet that wants fewer false warnings at the cost of later ones picks a point of that
curve (README, "Warning quality on the plant") and sets the parameters this module derives
from it; nothing else changes.  The benchmark's sweep and the ``liftoff-operating-point``
tool both call :func:`at_operating_point`, so a point the README quotes is the point a user
gets.

Pure: no rclpy.  The thresholds stay ordinary monitor parameters (declared once, in
:data:`liftoff_warning.monitor.PARAM_RANGES`); this only computes their values.
"""

from __future__ import annotations

import math
from dataclasses import replace

from liftoff_warning.monitor import PARAM_RANGES, MonitorParams

#: The released defaults' WARNING lateral-acceleration ratio (``warning_speed_ratio`` 0.8
#: squared).
NOMINAL_WARNING_ACCEL_RATIO = 0.64
#: Allowed operating points (beyond them some threshold leaves its parameter's range).
OPERATING_POINT_RANGE = (0.3, 3.0)
#: The parameters an operating point sets (the others keep their values).
SCALED_PARAMS = (
    "advisory_speed_ratio",
    "warning_speed_ratio",
    "critical_speed_ratio",
    "advisory_roll_ratio",
    "warning_roll_ratio",
    "critical_roll_ratio",
    "advisory_ttl_s",
    "warning_ttl_s",
    "critical_ttl_s",
    "ttl_horizon_s",
    "ttl_min_speed_ratio",
    "ttl_rise_min_speed_ratio",
)


def at_operating_point(
    warning_accel_ratio: float, base: MonitorParams | None = None
) -> MonitorParams:
    """``base`` (default: the released defaults) with every threshold moved by ``ratio / 0.64``.

    Raises
    ------
    ValueError
        For a ratio outside :data:`OPERATING_POINT_RANGE` (naming it and the range), or a
        base whose scaled thresholds leave a parameter's range (naming the parameter).
    """
    lo, hi = OPERATING_POINT_RANGE
    if not lo <= warning_accel_ratio <= hi:  # (False for NaN)
        raise ValueError(
            f"operating point (WARNING lateral-acceleration ratio) {warning_accel_ratio!r} "
            f"outside {lo} to {hi} (released: {NOMINAL_WARNING_ACCEL_RATIO})"
        )
    b = MonitorParams() if base is None else base
    c = warning_accel_ratio / NOMINAL_WARNING_ACCEL_RATIO
    r = math.sqrt(c)
    # A roll ratio pushed past its range's top (twice the liftoff roll: reached, if at all,
    # only after liftoff) stays just under it, in order: that level's roll is out of reach.
    top = PARAM_RANGES["critical_roll_ratio"][1]
    p = replace(
        b,
        advisory_speed_ratio=b.advisory_speed_ratio * r,
        warning_speed_ratio=b.warning_speed_ratio * r,
        critical_speed_ratio=b.critical_speed_ratio * r,
        advisory_roll_ratio=min(b.advisory_roll_ratio * c, top - 0.02),
        warning_roll_ratio=min(b.warning_roll_ratio * c, top - 0.01),
        critical_roll_ratio=min(b.critical_roll_ratio * c, top),
        advisory_ttl_s=b.advisory_ttl_s / c,
        warning_ttl_s=b.warning_ttl_s / c,
        critical_ttl_s=b.critical_ttl_s / c,
        ttl_horizon_s=max(b.ttl_horizon_s, b.advisory_ttl_s / c),
        ttl_min_speed_ratio=min(b.ttl_min_speed_ratio * r, 1.0),
        ttl_rise_min_speed_ratio=min(b.ttl_rise_min_speed_ratio * r, 1.0),
    )
    p.validate()
    return p


def scaled_values(params: MonitorParams) -> dict[str, float]:
    """The values of :data:`SCALED_PARAMS` in ``params``, by name, in that order."""
    return {name: float(getattr(params, name)) for name in SCALED_PARAMS}

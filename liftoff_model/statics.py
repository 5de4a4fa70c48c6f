"""The trailer at rest on a level road: the rear axle group's load and the box weight from it.

A trailer EBS (or the air-bellows pressure through its calibration curve) measures the rear
axle group's vertical load ``N``.  At rest on a level road the trailer's weights are carried
by the fifth wheel A and the axle group under the roll centre P (the undercarriage centre of
gravity Q lies over the axle: ``r_BQ`` of eq. (3.30) has no longitudinal component, and B is
at ``-L`` from A, eq. (3.27) [Li2001]).  The moment balance about A (pitch axis) gives

    N L = W_C a + W_U L + sum(W_k x_k)                                   (hung cargo, liquid)

with ``a`` the box CG's distance behind A (``r_AC^0``, eq. (3.32)).  Solved for the cargo box
weight ``W_C``, it is what the online calibration cannot learn from the steady roll alone
(which fixes only ``W_C`` times the CG height; see ``liftoff_warning.calibration``).  The box
CG's longitudinal position ``a`` is taken from the configuration: a load placed further aft
than configured reads as a heavier box (an error of ``da / a`` in ``W_C``).
"""

from __future__ import annotations

import math

from liftoff_model.config import ConfigError
from liftoff_model.trailer import Trailer

__all__ = ["axle_load_n", "box_weight_from_axle_load"]


def _other_moments_nm(trailer: Trailer) -> float:
    """Moment about A of everything but the cargo box (N m; + = loading the axle)."""
    L = trailer.kingpin_to_roll_centre_m
    m = trailer.undercarriage_weight_n * L  # Q over the axle: eqs. (3.27), (3.30) [Li2001]
    m += sum(c.weight_n * c.long_pos_m for c in trailer.hung_cargos)  # ch. 5 [Li2001]
    # equal compartments centred on the tank's middle: the liquid acts at long_pos_m
    m += sum(tank.liquid_weight_n * tank.long_pos_m for tank in trailer.tanks)
    return m


def axle_load_n(trailer: Trailer) -> float:
    """Static vertical load of the rear axle group, both sides (N), level road, at rest."""
    L = trailer.kingpin_to_roll_centre_m
    return (trailer.box_weight_n * trailer.cg_long_m + _other_moments_nm(trailer)) / L


def box_weight_from_axle_load(trailer: Trailer, axle_load_n: float) -> float:
    """Cargo-box weight ``W_C`` (N) that makes the static axle load ``axle_load_n`` (N).

    Everything else (geometry, undercarriage, hung cargo, liquid) as configured.

    Raises
    ------
    ConfigError
        A non-finite load, or one at or below what the trailer weighs without its box
        (names the value and the smallest load this trailer can have).
    """
    L = trailer.kingpin_to_roll_centre_m
    a = trailer.cg_long_m
    rest = _other_moments_nm(trailer)
    least = rest / L
    if not (math.isfinite(axle_load_n) and axle_load_n > least) or not a > 0.0:
        raise ConfigError(
            f"axle_load = {axle_load_n!r} N: must be finite and above {least:.0f} N "
            "(the axle's share of the trailer without its cargo box)"
        )
    return (axle_load_n * L - rest) / a

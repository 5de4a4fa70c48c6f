"""Residuals of the steady turn beyond the rigid idealisation (section 7.2 of [Li2001]).

The thesis's equations (3.19)/(3.20) (and (5.15)-(5.17) with hung cargo) assume rigid tyres,
a flat road and solid cargo.  Here the same moment balances are written for

* **tyre compliance** -- the rear axle group's tyres are vertical springs ``k_t`` per side:
  the undercarriage, the roll centre P and the whole trailer roll relative to the road by the
  tyre roll ``phi_t`` about the axis from the fifth wheel A to the ground point under the axle
  centre ``G``; the contact points B (outer) and B' (inner) roll with it and stay on the road.
  Compatibility: ``T sin(phi_t) = (N_o - N_i) / k_t`` with the tyre loads ``N_o``, ``N_i`` from
  the moment balances about the lines A-B' and A-B.  Lateral tyre stiffness ``k_y`` per side:
  the rear lateral force ``F_y`` (from the yaw-moment balance about A) shifts the axle by
  ``y_t = -F_y / (2 k_y)`` relative to the contact patches, a yaw of the trailer about A.
* **lash** -- the roll spring engages only beyond a free roll ``lash`` (suspension lash plus
  fifth-wheel free play): spring moment ``k0 (theta - lash)``.
* **road bank and grade** -- gravity and the vertical yaw axis expressed in the road frame
  (:mod:`liftoff_model.road`).
* **liquid cargo** -- quasi-static free surface (:mod:`liftoff_model.liquid`): each tank
  compartment's liquid is a point mass at its centre of gravity E, which lies on the
  closed-form path of the section for the local apparent gravity ``g - a_E`` (a fixed point,
  like the cord of (5.17)); its weight and inertial force act at E.

Rotations act on vectors from A (every axis passes through A): body point ``r0`` of the cargo
box is at ``R_yaw R_tyre R_susp r0``, of the undercarriage at ``R_yaw R_tyre r0``.  With
``k_t = k_y = inf``, no lash, no tank and a flat road every extra term is exactly zero and the
residuals are those of :mod:`liftoff_model.equations` (tests/model/test_compliance.py).
Plain arithmetic throughout: complex-step safe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .equations import Moments, _cross, _dot, moment_balances
from .road import FLAT, Road
from .trailer import Trailer

Array = Any
Vec = tuple[Array, Array, Array]


@dataclass(frozen=True)
class ExtendedResiduals:
    """Moment balances of the compliant trailer on a banked road, and the tyre forces."""

    roll: Array
    """(3.20) extended: box moment about the rolled A-P axis incl. the spring (N m^2)."""
    lift: Array
    """(3.19) extended: moment of all loads about the line A-B (N m^2)."""
    inner_load_n: Array
    """Vertical load on the inner tyres ``N_i`` (N); zero at liftoff."""
    outer_load_n: Array
    """Vertical load on the outer tyres ``N_o`` (N)."""
    lateral_force_n: Array
    """Rear tyres' lateral force along ``U2`` (N)."""
    compatibility: Array
    """``T sin(phi_t) - (N_o - N_i) / k_t`` (m); zero in equilibrium."""
    lateral: Array
    """``y_t + F_y / (2 k_y)`` (m); zero in equilibrium."""
    box_up: Vec
    """The cargo box's up axis ``u3`` in the road frame."""
    vertical: tuple[float, float, float]
    """The true vertical in the road frame."""


def _compliance(stiffness: float) -> float:
    return 0.0 if math.isinf(stiffness) else 1.0 / stiffness


def extended_residuals(
    trailer: Trailer,
    psi: Array,
    tyre_roll: Array | None,
    shift: Array | None,
    accel: Array,
    kappa: Array,
    side: int,
    road: Road = FLAT,
) -> ExtendedResiduals:
    """Eqs. (3.19)/(3.20) and (5.15)-(5.17) of [Li2001] with tyres, lash, bank and liquid.

    The moment balances are the thesis's own (:func:`~liftoff_model.equations.moment_balances`
    with the compliance terms switched on); here they are closed with the tyre forces.

    Parameters
    ----------
    psi
        Outward suspension roll of the box about the A-P axis (rad), the thesis's ``psi``.
    tyre_roll
        Outward tyre roll ``phi_t`` of the whole trailer about the axis A-G (rad); ``None``
        = exactly zero (rigid tyres).
    shift
        Lateral displacement ``y_t`` of the axle relative to its contact patches along
        ``U2`` (m); negative = to the right; ``None`` = exactly zero.
    accel, kappa, side
        Lateral acceleration ``v^2/R`` (m/s^2), curvature (1/m), +1 left / -1 right.
    road
        Bank and grade.
    """
    tr = trailer
    w2 = accel * kappa  # omega**2, eq. (3.22)
    # omega**2 sqrt(R^2 - (L/2)^2), eq. (3.29)
    lat = accel * np.sqrt(1.0 - (kappa * 0.5 * tr.kingpin_to_roll_centre_m) ** 2)
    m = moment_balances(
        tr,
        psi,
        w2,
        lat,
        side,
        tyre_roll=tyre_roll,
        shift=shift,
        road=road,
        lash_rad=tr.lash_rad,
        liquid=True,
    )
    return close_tyre_forces(tr, m, tyre_roll, shift)


def close_tyre_forces(
    trailer: Trailer, m: Moments, tyre_roll: Array | None, shift: Array | None
) -> ExtendedResiduals:
    """Tyre loads from the moment balances and the tyres' compatibility equations.

    The tyres' forces ``N U3`` at B, B' and ``F U2`` (no moment about A-B from ``F``): ``N``
    from the balances about A-B and A-B' (eq. (3.19) [Li2001] with the inner-wheel term),
    ``F`` from the yaw balance about A.
    """
    tr = trailer
    r_ab, r_ab_in, total = m.r_ab, m.r_ab_in, m.total
    up = (0.0, 0.0, 1.0)
    inner = m.lift / _dot(r_ab, _cross(r_ab_in, up))
    outer = _dot(r_ab_in, total) / _dot(r_ab_in, _cross(r_ab, up))
    lateral_force = total[2] / (0.5 * (r_ab[0] + r_ab_in[0]))  # yaw balance about A
    sin_t = 0.0 if tyre_roll is None else np.sin(tyre_roll)
    compat = tr.track_width_m * sin_t - _compliance(tr.tyre_vertical_stiffness_npm) * (
        outer - inner
    )
    y_t = 0.0 if shift is None else shift
    lateral = y_t + 0.5 * _compliance(tr.tyre_lateral_stiffness_npm) * lateral_force
    return ExtendedResiduals(
        roll=m.roll,
        lift=m.lift,
        inner_load_n=inner,
        outer_load_n=outer,
        lateral_force_n=lateral_force,
        compatibility=compat,
        lateral=lateral,
        box_up=m.box_up,
        vertical=m.vertical,
    )


def box_roll_angles(res: ExtendedResiduals, side: int) -> tuple[Array, Array]:
    """Outward roll of the cargo box relative to the road and to gravity (rad).

    Relative to the road: the lean of the box's up axis from the road normal ``U3`` in the
    ``U2-U3`` plane.  Relative to gravity (what an IMU measures): the lean from the true
    vertical toward the outside of the curve; on a bank ``b`` (+ toward the centre) it is the
    road-relative roll minus ``b``: a superelevated road tilts the box inward.
    """
    return roll_angles(res.box_up, res.vertical, side)


def roll_angles(u: Vec, z: Vec, side: int) -> tuple[Array, Array]:
    """:func:`box_roll_angles` from the box's up axis ``u`` and the vertical ``z`` (road frame)."""
    road = np.arctan2(-side * np.real(u[1]), np.real(u[2]))
    # Outward horizontal direction: -side (z x e1) with e1 ~ U1 (grade only tilts it).
    out = _cross((1.0, 0.0, 0.0), z)
    out_n = math.sqrt(_dot(out, out))
    o = (side * out[0] / out_n, side * out[1] / out_n, side * out[2] / out_n)
    grav = np.arctan2(np.real(_dot(u, o)), np.real(_dot(u, z)))
    return road, grav

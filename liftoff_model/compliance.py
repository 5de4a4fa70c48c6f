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

from .equations import _cross, _dot, _rotate
from .liquid import liquid_cg_offset
from .road import FLAT, Road, vertical_in_road
from .trailer import Trailer

Array = Any
Vec = tuple[Array, Array, Array]

_FIXED_POINT_ITERATIONS = 40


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


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    n = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    return (v[0] / n, v[1] / n, v[2] / n)


def _rotator(axis: tuple[float, float, float], angle: Array) -> tuple:
    return (axis, np.cos(angle), np.sin(angle))


def _apply(ops: list[tuple], v: Vec) -> Vec:
    for axis, c, s in ops:
        v = _rotate(axis, c, s, v)
    return v


def _apply_t(ops: list[tuple], v: Vec) -> Vec:
    for axis, c, s in reversed(ops):
        v = _rotate(axis, c, -s, v)
    return v


def _spring_angle(theta: Array, lash: float) -> Array:
    """``theta`` minus the free play: zero inside ``|theta| <= lash`` (complex-step safe)."""
    if lash == 0.0:
        return theta
    re = np.real(theta)
    return np.where(re > lash, theta - lash, np.where(re < -lash, theta + lash, 0.0 * theta))


def extended_residuals(
    trailer: Trailer,
    psi: Array,
    tyre_roll: Array,
    shift: Array,
    accel: Array,
    kappa: Array,
    side: int,
    road: Road = FLAT,
) -> ExtendedResiduals:
    """Eqs. (3.19)/(3.20) and (5.15)-(5.17) of [Li2001] with tyres, lash, bank and liquid.

    Parameters
    ----------
    psi
        Outward suspension roll of the box about the A-P axis (rad), the thesis's ``psi``.
    tyre_roll
        Outward tyre roll ``phi_t`` of the whole trailer about the axis A-G (rad).
    shift
        Lateral displacement ``y_t`` of the axle relative to its contact patches along
        ``U2`` (m); negative = to the right.
    accel, kappa, side
        Lateral acceleration ``v^2/R`` (m/s^2), curvature (1/m), +1 left / -1 right.
    road
        Bank and grade.
    """
    tr = trailer
    L = tr.kingpin_to_roll_centre_m
    T = tr.track_width_m
    d = tr.fifth_wheel_over_roll_centre_m
    p = tr.roll_centre_over_undercarriage_cg_m
    q = tr.roll_centre_height_m
    g = tr.gravity_mps2
    m_c = tr.box_mass_kg
    m_u = tr.undercarriage_mass_kg

    w2 = accel * kappa  # omega**2, eq. (3.22)
    lat = accel * np.sqrt(1.0 - (kappa * 0.5 * L) ** 2)  # omega**2 sqrt(R^2 - (L/2)^2), (3.29)

    # Road: vertical z, gravity -g z; horizontal forward e1h and toward the centre h.
    z = vertical_in_road(road, side)
    c1 = math.sqrt(1.0 - z[0] ** 2)
    e1h = ((1.0 - z[0] ** 2) / c1, -z[0] * z[1] / c1, -z[0] * z[2] / c1)
    zxe = _cross(z, e1h)
    h = (side * zxe[0], side * zxe[1], side * zxe[2])
    a_a = tuple(-w2 * 0.5 * L * e1h[i] + lat * h[i] for i in range(3))  # acceleration of A
    grav = (-g * z[0], -g * z[1], -g * z[2])

    def acc(r: Vec) -> Vec:
        """``omega x (omega x r_OX)`` about the vertical axis, eqs. (3.8), (3.31) generalised."""
        zr = _dot(z, r)
        return tuple(a_a[i] - w2 * (r[i] - z[i] * zr) for i in range(3))

    def load(r: Vec, m: float) -> Vec:
        """``r_AX x m [omega x (omega x r_OX) - g]``, the body terms of (3.19)/(3.20)."""
        a = acc(r)
        return _cross(r, tuple(m * (a[i] - grav[i]) for i in range(3)))

    # Rotations: suspension roll about A-P (eq. (3.26)), tyre roll about A-G, yaw about A.
    tyre_axis = _unit((L, 0.0, q + d))
    sin_yaw = -shift / L
    yaw = ((0.0, 0.0, 1.0), np.sqrt(1.0 - sin_yaw * sin_yaw), sin_yaw)
    under_ops = [_rotator(tyre_axis, side * tyre_roll), yaw]
    box_ops = [_rotator(tr.roll_axis, side * psi), *under_ops]

    # Cargo box, eq. (3.32) with the extra rotations.
    r_ac = _apply(box_ops, (-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m))
    box_term = load(r_ac, m_c)
    i0 = tr.box_inertia_kgm2
    zb = _apply_t(box_ops, z)
    izb = tuple(i0[r][0] * zb[0] + i0[r][1] * zb[1] + i0[r][2] * zb[2] for r in range(3))
    iz = _apply(box_ops, izb)
    gyro_c = tuple(w2 * c for c in _cross(z, iz))  # omega x (I_C omega), eq. (3.26)

    # Undercarriage, eq. (3.25) rotated by tyre roll and yaw.
    iq11, iq22, iq33, iq13 = tr.undercarriage_inertia_kgm2
    zu = _apply_t(under_ops, z)
    izu = (iq11 * zu[0] + iq13 * zu[2], iq22 * zu[1], iq13 * zu[0] + iq33 * zu[2])
    gyro_q = tuple(w2 * c for c in _cross(z, _apply(under_ops, izu)))
    under_term = load(_apply(under_ops, (-L, 0.0, -d - p)), m_u)

    box_vec = [gyro_c[i] + box_term[i] for i in range(3)]
    for cargo in tr.hung_cargos:  # eqs. (5.15)-(5.17), cord along g - a_E
        r_as = _apply(box_ops, (-cargo.long_pos_m, cargo.lat_pos_m, cargo.height_m))
        ell = cargo.cord_length_m
        e: Vec = (0.0 * w2, 0.0 * w2, -1.0 + 0.0 * w2)
        for _ in range(_FIXED_POINT_ITERATIONS):
            a_e = acc(tuple(r_as[i] + ell * e[i] for i in range(3)))
            f = tuple(grav[i] - a_e[i] for i in range(3))
            norm = np.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
            e = (f[0] / norm, f[1] / norm, f[2] / norm)
        cargo_term = _cross(r_as, tuple(cargo.weight_n / g * (a_e[i] - grav[i]) for i in range(3)))
        for i in range(3):
            box_vec[i] = box_vec[i] + cargo_term[i]
    u2 = _apply(box_ops, (0.0, 1.0, 0.0))
    u3 = _apply(box_ops, (0.0, 0.0, 1.0))
    for tank in tr.tanks:  # quasi-static free surface, liquid CG E on its section path
        m_k = tank.liquid_weight_n / (g * tank.compartments)
        for x_k in tank.compartment_long_pos_m():
            r_s = _apply(box_ops, (-x_k, tank.lat_pos_m, tank.axis_height_m))
            o_l, o_v = 0.0 * w2, -tank.rest_cg_depth_m + 0.0 * w2
            for _ in range(_FIXED_POINT_ITERATIONS):  # contraction ~ omega^2 d / g
                r_e = tuple(r_s[i] + o_l * u2[i] + o_v * u3[i] for i in range(3))
                a_e = acc(r_e)
                f = tuple(grav[i] - a_e[i] for i in range(3))
                n_l, n_v = liquid_cg_offset(tank, _dot(f, u2), _dot(f, u3))
                change = np.max(np.abs(n_l - o_l) + np.abs(n_v - o_v))
                o_l, o_v = n_l, n_v
                if change <= 1e-16 * tank.semi_axis_vert_m:
                    break
            r_e = tuple(r_s[i] + o_l * u2[i] + o_v * u3[i] for i in range(3))
            tank_term = load(r_e, m_k)
            for i in range(3):
                box_vec[i] = box_vec[i] + tank_term[i]

    # eq. (3.20) [Li2001], extended: box moments about the A-P axis rolled with the tyres,
    # spring k0 (theta - lash) along U1 (r_AP . U1 = -L is invariant under the rotations).
    r_ap = _apply(under_ops, (-L, 0.0, -d))
    spring = -L * tr.roll_stiffness_nm_per_rad * _spring_angle(side * psi, tr.lash_rad)
    roll = _dot(r_ap, box_vec) + spring

    # eq. (3.19) [Li2001], extended: contact points B, B' roll with the tyres (on the road).
    ground = -q - d
    tyre_ops = under_ops[:1]
    b_out = _apply(tyre_ops, (-L, -side * 0.5 * T, ground))
    b_in = _apply(tyre_ops, (-L, side * 0.5 * T, ground))
    r_ab = (b_out[0], b_out[1], ground + 0.0 * b_out[2])
    r_ab_in = (b_in[0], b_in[1], ground + 0.0 * b_in[2])
    total = [box_vec[i] + gyro_q[i] + under_term[i] for i in range(3)]
    lift = _dot(r_ab, total)
    # The tyres' forces N U3 at B, B' and F U2 (no moment about A-B from F): N from the balance.
    up = (0.0, 0.0, 1.0)
    inner = lift / _dot(r_ab, _cross(r_ab_in, up))
    outer = _dot(r_ab_in, total) / _dot(r_ab_in, _cross(r_ab, up))
    lateral_force = total[2] / (0.5 * (r_ab[0] + r_ab_in[0]))  # yaw balance about A
    compat = T * np.sin(tyre_roll) - _compliance(tr.tyre_vertical_stiffness_npm) * (outer - inner)
    lateral = shift + 0.5 * _compliance(tr.tyre_lateral_stiffness_npm) * lateral_force
    return ExtendedResiduals(
        roll=roll,
        lift=lift,
        inner_load_n=inner,
        outer_load_n=outer,
        lateral_force_n=lateral_force,
        compatibility=compat,
        lateral=lateral,
        box_up=u3,
        vertical=z,
    )


def box_roll_angles(res: ExtendedResiduals, side: int) -> tuple[Array, Array]:
    """Outward roll of the cargo box relative to the road and to gravity (rad).

    Relative to the road: the lean of the box's up axis from the road normal ``U3`` in the
    ``U2-U3`` plane.  Relative to gravity (what an IMU measures): the lean from the true
    vertical toward the outside of the curve; on a bank ``b`` (+ toward the centre) it is the
    road-relative roll minus ``b``: a superelevated road tilts the box inward.
    """
    u = res.box_up
    z = res.vertical
    road = np.arctan2(-side * np.real(u[1]), np.real(u[2]))
    # Outward horizontal direction: -side (z x e1) with e1 ~ U1 (grade only tilts it).
    out = _cross((1.0, 0.0, 0.0), z)
    out_n = math.sqrt(_dot(out, out))
    o = (side * out[0] / out_n, side * out[1] / out_n, side * out[2] / out_n)
    grav = np.arctan2(np.real(_dot(u, o)), np.real(_dot(u, z)))
    return road, grav

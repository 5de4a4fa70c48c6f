"""The plane circular steady-turning equations (3.19)-(3.33) and (5.15)-(5.20) of [Li2001].

Everything is vectorised over numpy arrays and written with plain arithmetic, so that the
same code accepts complex arguments: derivatives are taken by the complex-step method
(``f'(x) = Im f(x + i h) / h``), exact to machine precision.

The state of a steady turn is described here by

``psi``
    outward roll of the cargo box about the A-P axis (rad), the thesis's ``psi`` for a left
    turn; for a right turn the box rotates by ``-psi`` about the axis;
``accel``
    lateral (centripetal) acceleration of the undercarriage, ``a = v**2 / R`` (m/s^2);
``kappa``
    path curvature ``1 / R`` >= 0 (1/m); ``kappa = 0`` is the straight-road limit;
``side``
    turn direction, +1 for a left turn (``omega > 0``, REP 103), -1 for a right turn.

Using ``(accel, kappa)`` instead of ``(v, R)`` keeps every quantity finite on a straight
road: ``omega**2 = accel * kappa`` and the lateral offset of the path centre enters only as
``omega**2 * sqrt(R**2 - (L/2)**2) = accel * sqrt(1 - (kappa L / 2)**2)``, eq. (3.29).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .trailer import Trailer

Array = Any  # numpy array (float or complex) or scalar

#: Fixed-point iterations for the hanging cord direction (contraction ``omega**2 l / g``).
_CORD_ITERATIONS = 40


def _cross(a: tuple[Array, Array, Array], b: tuple[Array, Array, Array]) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: tuple[Array, ...] | list[Array], b: tuple[Array, ...] | list[Array]) -> Array:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _rotate(n: tuple[float, float, float], cos: Array, sin: Array, v: tuple) -> tuple:
    """Rodrigues rotation of ``v`` about unit axis ``n``: ``R_(U-u)^T v`` of eq. (3.32)."""
    nxv = _cross(n, v)
    ndv = _dot(n, v)
    one_c = 1.0 - cos
    return tuple(v[i] * cos + nxv[i] * sin + n[i] * ndv * one_c for i in range(3))


@dataclass(frozen=True)
class CargoState:
    """Cord direction of each hung cargo in the undercarriage frame ``(U1, U2, U3)``.

    ``direction[i]`` is the unit vector from S to E (3-tuple of arrays); the swing and
    azimuth angles of section 5.2 follow from it (see :func:`cargo_angles`).
    """

    direction: tuple[tuple[Array, Array, Array], ...]


@dataclass(frozen=True)
class Residuals:
    """Residuals of the roll moment (3.20)/(5.16) and the liftoff moment (3.19)/(5.15).

    Both are moments (N m) dotted with a length vector (m), as in the thesis; ``roll`` is
    zero in every steady turn, ``lift`` is zero when the inner wheels carry no load.
    """

    roll: Array
    lift: Array
    cargo: CargoState


def residuals(trailer: Trailer, psi: Array, accel: Array, kappa: Array, side: Array) -> Residuals:
    """Evaluate eqs. (3.19) and (3.20) in [Li2001] (with (5.15)-(5.17) for hung cargos).

    Parameters
    ----------
    trailer
        The trailer.
    psi, accel, kappa, side
        Outward roll (rad), lateral acceleration (m/s^2), curvature (1/m) and turn direction
        (+1 left, -1 right); broadcastable arrays, real or complex.

    Returns
    -------
    Residuals
        ``roll`` = (3.20) / (5.16), ``lift`` = (3.19) / (5.15) without the inner-wheel term.
    """
    w2 = accel * kappa  # omega**2, eq. (3.22)
    lateral = accel * np.sqrt(1.0 - (kappa * 0.5 * trailer.kingpin_to_roll_centre_m) ** 2)
    return residuals_w(trailer, psi, w2, lateral, side)


def residuals_w(trailer: Trailer, psi: Array, w2: Array, lateral: Array, side: Array) -> Residuals:
    """(3.19) and (3.20) with ``omega**2 = w2`` and ``omega**2 sqrt(R**2 - (L/2)**2) = lateral``.

    The two path quantities enter linearly; :func:`residuals` ties them to ``(a, kappa)``.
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
    n = tr.roll_axis

    half_chord = 0.5 * L

    theta = side * psi  # rotation angle about the A-P axis
    cos = np.cos(theta)
    sin = np.sin(theta)

    # Lever arms in (U1, U2, U3), eqs. (3.27)-(3.31); r_AB's first component is -L.
    r_ab = (-L, -side * 0.5 * T, -q - d)
    r_ap = (-L, 0.0, -d)
    r_bq = (0.0, side * 0.5 * T, q - p)

    def centripetal(x_from_a: Array, y_from_a: Array) -> tuple:
        """``omega x (omega x r_OX)`` for a point X at ``r_AX`` (x, y); eqs. (3.8), (3.31)."""
        return (-w2 * (half_chord + x_from_a), side * lateral - w2 * y_from_a, 0.0)

    # Cargo box: r_AC = R_(U-u)^T r_AC^0, eq. (3.32).
    r_ac0 = (-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m)
    r_ac = _rotate(n, cos, sin, r_ac0)
    acc_c = centripetal(r_ac[0], r_ac[1])
    # r_AC x m_C [omega x (omega x r_OC) - g], with g = -g U3, eq. (3.23).
    box_term = _cross(r_ac, (m_c * acc_c[0], m_c * acc_c[1], m_c * g))

    # Gyroscopic term omega x (I_C . omega) with I_C = R^T I_C^0 R, eq. (3.26).
    i0 = tr.box_inertia_kgm2
    e3_body = _rotate(n, cos, -sin, (0.0, 0.0, 1.0))  # R_(U-u) U3
    i_e3_body = tuple(
        i0[r][0] * e3_body[0] + i0[r][1] * e3_body[1] + i0[r][2] * e3_body[2] for r in range(3)
    )
    i_e3 = _rotate(n, cos, sin, i_e3_body)  # I_C . U3
    gyro_c = (-w2 * i_e3[1], w2 * i_e3[0], 0.0)
    # Undercarriage: I_Q . U3 = (I_Q13, 0, I_Q33), eq. (3.25).
    gyro_q = (0.0, w2 * tr.undercarriage_inertia_kgm2[3], 0.0)

    acc_q = (w2 * half_chord, side * lateral, 0.0)  # omega x (omega x r_OQ), eq. (3.29)
    under_term = _cross(r_bq, (m_u * acc_q[0], m_u * acc_q[1], m_u * g))

    # Spring moment k psi along U1, eqs. (3.12), (3.24).
    spring = (tr.roll_stiffness_nm_per_rad * theta, 0.0, 0.0)

    roll_vec = [gyro_c[i] + box_term[i] + spring[i] for i in range(3)]
    lift_vec = [gyro_c[i] + gyro_q[i] + box_term[i] + under_term[i] for i in range(3)]

    directions = []
    for cargo in tr.hung_cargos:
        m_e = cargo.weight_n / g
        r_as = _rotate(n, cos, sin, (-cargo.long_pos_m, cargo.lat_pos_m, cargo.height_m))
        e = cord_direction(r_as, cargo.cord_length_m, w2, side * lateral, half_chord, g)
        directions.append(e)
        acc_e = centripetal(
            r_as[0] + cargo.cord_length_m * e[0], r_as[1] + cargo.cord_length_m * e[1]
        )
        # r_AS x m_E [omega x (omega x r_OE) - g], eqs. (5.15), (5.16), (5.19).
        cargo_term = _cross(r_as, (m_e * acc_e[0], m_e * acc_e[1], m_e * g))
        for i in range(3):
            roll_vec[i] = roll_vec[i] + cargo_term[i]
            lift_vec[i] = lift_vec[i] + cargo_term[i]

    return Residuals(
        roll=_dot(r_ap, roll_vec),
        lift=_dot(r_ab, lift_vec),
        cargo=CargoState(tuple(directions)),
    )


def cord_direction(
    r_as: tuple, length: float, w2: Array, lateral: Array, half_chord: float, g: float
) -> tuple:
    """Unit vector S->E of a taut cord in steady turning, eq. (5.17) in [Li2001].

    (5.17) says ``r_SE x m_E [omega x (omega x r_OE) - g] = 0``: the cord is parallel to
    ``g - a_E``; of the two parallel solutions the hanging one (cord in tension) is taken.
    ``a_E`` depends on E's own position, so the direction is the fixed point of
    ``e = unit(g - a_E(r_S + l e))``, a contraction with factor ``omega**2 l / g``.
    """
    # g - a_S = (w2 (L/2 + x_S), w2 y_S - side*lateral, -g), cf. eq. (3.8).
    cx = w2 * (half_chord + r_as[0])
    cy = w2 * r_as[1] - lateral
    ex: Array = 0.0 * cx
    ey: Array = 0.0 * cy
    norm: Array = g
    for _ in range(_CORD_ITERATIONS):
        fx = cx + w2 * length * ex
        fy = cy + w2 * length * ey
        norm = np.sqrt(fx * fx + fy * fy + g * g)
        new_x, new_y = fx / norm, fy / norm
        change = np.max(np.abs(new_x - ex) + np.abs(new_y - ey))
        ex, ey = new_x, new_y
        if change < 1e-17:
            break
    return (ex, ey, -g / norm)


def inner_wheel_load_n(trailer: Trailer, lift_residual: Array, side: Array) -> Array:
    """Vertical load on the inner wheels implied by the (3.19) residual (N).

    With both wheel sides on the ground the inner tyres carry a force ``N U3`` at
    ``B' = B + side T U2``; adding its moment to (3.19) gives
    ``lift_residual = -side L T N``.  ``N`` is zero exactly at liftoff.
    """
    return -lift_residual / (side * trailer.kingpin_to_roll_centre_m * trailer.track_width_m)


def cargo_angles(
    trailer: Trailer, psi: Array, side: Array, direction: tuple
) -> tuple[Array, Array]:
    """Swing and azimuth of a hung cargo's cord (rad), the phi and theta of section 5.2.

    The cord direction is expressed in the cargo-box frame ``(v1, v2, v3)`` of Fig 5.3
    (backward, port, down; rolls with the box), eq. (5.20).

    Returns
    -------
    swing
        Angle between the cord and the box's own downward axis ``v3`` (rad).
    azimuth
        Direction of the swing in the box floor plane, measured from the outboard direction
        toward the rear (rad): 0 = swung straight outboard, positive = swung backward.
    """
    n = trailer.roll_axis
    theta = side * psi
    # Body components: R_(U-u) e = rotation by -theta.
    eb = _rotate(n, np.cos(theta), -np.sin(theta), direction)
    backward = -eb[0]
    outboard = -side * eb[1]
    down = -eb[2]
    swing = np.arctan2(np.sqrt(backward * backward + outboard * outboard), down)
    azimuth = np.arctan2(backward, outboard)
    return swing, azimuth

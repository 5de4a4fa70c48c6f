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

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .road import Road, vertical_in_road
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
    m = moment_balances(trailer, psi, w2, lateral, side)
    return Residuals(roll=m.roll, lift=m.lift, cargo=CargoState(m.cargo_direction))


# --------------------------------------------------------------------------------------
# The moment balances, shared by the thesis model and its extension (compliance.py).
# Vectors are 3-tuples of arrays; exact Python-float zeros are skipped (no array work).
# --------------------------------------------------------------------------------------
Vec = tuple[Array, Array, Array]
Mat = tuple[Vec, Vec, Vec]
"""3x3 matrix as a tuple of rows."""


# Exact Python-float zeros and ones (the constant parts of vectors and matrices) are skipped;
# numpy values are always computed.  ``x.__class__ is float`` is the cheapest such test.
def _mul(a: Array, b: Array) -> Array:
    if a.__class__ is float:
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
    if b.__class__ is float:
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
    return a * b


def _add(*terms: Array) -> Array:
    out: Array = None
    for t in terms:
        if t.__class__ is float and t == 0.0:
            continue
        out = t if out is None else out + t
    return 0.0 if out is None else out


def _sub(a: Array, b: Array) -> Array:
    if b.__class__ is float and b == 0.0:
        return a
    if a.__class__ is float and a == 0.0:
        return -b
    return a - b


def _floats(*xs: Array) -> bool:
    """All Python floats (a real scalar evaluation): plain arithmetic beats the skipping."""
    for x in xs:  # noqa: SIM110 (a loop: no generator on this hot path)
        if x.__class__ is not float:
            return False
    return True


def _mv(m: Mat, v: Vec) -> Vec:
    """``M v``."""
    if _floats(*m[0], *m[1], *m[2], *v):
        return (
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        )
    return (
        _add(_mul(m[0][0], v[0]), _mul(m[0][1], v[1]), _mul(m[0][2], v[2])),
        _add(_mul(m[1][0], v[0]), _mul(m[1][1], v[1]), _mul(m[1][2], v[2])),
        _add(_mul(m[2][0], v[0]), _mul(m[2][1], v[1]), _mul(m[2][2], v[2])),
    )


def _mtv(m: Mat, v: Vec) -> Vec:
    """``M^T v``."""
    return _mv(
        ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]), (m[0][2], m[1][2], m[2][2])), v
    )


def _mm(a: Mat, b: Mat) -> Mat:
    """``A B``."""
    bt: Mat = (
        (b[0][0], b[1][0], b[2][0]),
        (b[0][1], b[1][1], b[2][1]),
        (b[0][2], b[1][2], b[2][2]),
    )
    return (_mv(bt, a[0]), _mv(bt, a[1]), _mv(bt, a[2]))


def _vadd(a: Vec, b: Vec) -> Vec:
    return (_add(a[0], b[0]), _add(a[1], b[1]), _add(a[2], b[2]))


def _xp(a: Vec, b: Vec) -> Vec:
    """``a x b``."""
    if _floats(*a, *b):
        return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    return (
        _sub(_mul(a[1], b[2]), _mul(a[2], b[1])),
        _sub(_mul(a[2], b[0]), _mul(a[0], b[2])),
        _sub(_mul(a[0], b[1]), _mul(a[1], b[0])),
    )


def _dp(a: Vec, b: Vec) -> Array:
    """``a . b``."""
    if _floats(*a, *b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return _add(_mul(a[0], b[0]), _mul(a[1], b[1]), _mul(a[2], b[2]))


def _scale(c: Array, v: Vec) -> Vec:
    return (_mul(c, v[0]), _mul(c, v[1]), _mul(c, v[2]))


def _py_float(x: Array) -> Array:
    """``x`` as a Python float when it is a real scalar (int, float, numpy 0-d); else ``x``."""
    if x.__class__ is float:
        return x
    if isinstance(x, int | np.floating) or (
        isinstance(x, np.ndarray) and x.ndim == 0 and x.dtype.kind in "fiu"
    ):
        return float(x)
    return x


def rotation_matrix(axis: tuple[float, float, float], angle: Array) -> Mat:
    """Rodrigues ``cos I + sin [n]x + (1 - cos) n n^T`` about the unit ``axis``, eq. (3.26)."""
    n0, n1, n2 = axis
    if angle.__class__ is float:  # a real scalar: plain Python arithmetic, much faster
        c, s = math.cos(angle), math.sin(angle)
        o = 1.0 - c
        return (
            (c + o * n0 * n0, o * n0 * n1 - s * n2, o * n0 * n2 + s * n1),
            (o * n1 * n0 + s * n2, c + o * n1 * n1, o * n1 * n2 - s * n0),
            (o * n2 * n0 - s * n1, o * n2 * n1 + s * n0, c + o * n2 * n2),
        )
    c, s = np.cos(angle), np.sin(angle)
    one_c = 1.0 - c

    def off(i: float, j: float, k: float, sign: float) -> Array:
        return _add(_mul(one_c, i * j), _mul(s, sign * k))

    return (
        (_add(c, _mul(one_c, n0 * n0)), off(n0, n1, n2, -1.0), off(n0, n2, n1, 1.0)),
        (off(n1, n0, n2, 1.0), _add(c, _mul(one_c, n1 * n1)), off(n1, n2, n0, -1.0)),
        (off(n2, n0, n1, -1.0), off(n2, n1, n0, 1.0), _add(c, _mul(one_c, n2 * n2))),
    )


@dataclass(frozen=True)
class Moments:
    """The moment balances of a steady turn about the fifth wheel A, eqs. (3.19), (3.20).

    Shared by the thesis model (:func:`residuals_w`) and its extension beyond the rigid
    idealisation (:func:`liftoff_model.compliance.extended_residuals`).
    """

    roll: Array
    """(3.20): box moments about the A-P axis, spring included (N m^2)."""
    lift: Array
    """(3.19) without the inner-wheel term: moment of all loads about the line A-B (N m^2)."""
    total: Vec
    """Moment about A of every load on both bodies (N m), the vector dotted in (3.19)."""
    r_ab: Vec
    """A to the outer contact point B (m)."""
    r_ab_in: Vec
    """A to the inner contact point B' (m)."""
    box_up: Vec
    """The cargo box's up axis ``u3`` in ``(U1, U2, U3)``."""
    vertical: Vec
    """The true vertical ``z`` in ``(U1, U2, U3)`` (``U3`` on a flat road)."""
    cargo_direction: tuple[Vec, ...]
    """Unit cord direction S->E of each hung cargo, eq. (5.17)."""


def moment_balances(
    trailer: Trailer,
    psi: Array,
    w2: Array,
    lateral: Array,
    side: Array,
    *,
    tyre_roll: Array | None = None,
    shift: Array | None = None,
    road: Road | None = None,
    lash_rad: float = 0.0,
    liquid: bool = False,
) -> Moments:
    """Eqs. (3.19)/(3.20) and (5.15)-(5.17) of [Li2001], with the optional terms beyond them.

    ``w2 = omega**2`` and ``lateral = omega**2 sqrt(R**2 - (L/2)**2)`` (eq. (3.29)) enter
    linearly.  The thesis's model is the call without keywords.  The options (all exactly
    zero terms when absent): ``tyre_roll`` rolls the whole trailer about the axis from A to
    the ground under the axle centre (its contact points move outward by ``r_c sin(tyre_roll)``
    with the trailer's tyre crown radius ``r_c``), ``shift`` yaws it about A by
    ``asin(-shift / L)``, ``road`` tilts the vertical (gravity ``-g z``, yaw axis ``z``),
    ``lash_rad`` is the free roll before the spring engages; ``liquid`` adds the
    free-surface loads of the trailer's tanks (the thesis's model has none).  Body point
    ``r0`` of the box is at ``R_yaw R_tyre R_susp r0``, of the undercarriage at
    ``R_yaw R_tyre r0`` (every axis passes through A).  Complex-step safe.
    """
    tr = trailer
    L = tr.kingpin_to_roll_centre_m
    T = tr.track_width_m
    d = tr.fifth_wheel_over_roll_centre_m
    p = tr.roll_centre_over_undercarriage_cg_m
    q = tr.roll_centre_height_m
    g = tr.gravity_mps2
    half_chord = 0.5 * L
    # Real scalars (a root finder's calls) in Python floats: a few times faster than numpy's.
    psi, w2, lateral = _py_float(psi), _py_float(w2), _py_float(lateral)
    tyre_roll = None if tyre_roll is None else _py_float(tyre_roll)
    shift = None if shift is None else _py_float(shift)

    # Road: vertical z, gravity -g z; horizontal forward e1h and toward the centre h.
    if road is None or road.flat:
        z: Vec = (0.0, 0.0, 1.0)
        e1h: Vec = (1.0, 0.0, 0.0)
        h: Vec = (0.0, float(side) if isinstance(side, int) else side, 0.0)
        flat = True
    else:
        z = vertical_in_road(road, int(side))
        c1 = math.sqrt(1.0 - z[0] ** 2)
        e1h = ((1.0 - z[0] ** 2) / c1, -z[0] * z[1] / c1, -z[0] * z[2] / c1)
        h = _scale(float(side), _xp(z, e1h))
        flat = False
    # Acceleration of A: omega x (omega x r_OA), eqs. (3.8), (3.29).
    a_a = tuple(_sub(_mul(lateral, h[i]), _mul(w2, half_chord * e1h[i])) for i in range(3))
    grav = _scale(-g, z)

    def acc(r: Vec) -> Vec:
        """``omega x (omega x r_OX)`` for X at ``r_AX``: eqs. (3.8), (3.31) about ``z``."""
        if flat:
            return (_sub(a_a[0], _mul(w2, r[0])), _sub(a_a[1], _mul(w2, r[1])), 0.0)
        zr = _dp(z, r)
        return tuple(_sub(a_a[i], _mul(w2, _sub(r[i], _mul(z[i], zr)))) for i in range(3))

    def force(r: Vec, m: float) -> Vec:
        """``m [omega x (omega x r_OX) - g]`` (N), eq. (3.23)."""
        a = acc(r)
        return (
            _mul(m, _sub(a[0], grav[0])),
            _mul(m, _sub(a[1], grav[1])),
            _mul(m, _sub(a[2], grav[2])),
        )

    # Rotations: suspension roll about A-P (eq. (3.26)), tyre roll about A-G, yaw about A.
    theta = side * psi
    m_box = rotation_matrix(tr.roll_axis, theta)
    under: list[Mat] = []
    if tyre_roll is not None:  # the axis from A to the ground under the axle centre
        n = math.sqrt(L * L + (q + d) ** 2)
        m_tyre = rotation_matrix((L / n, 0.0, (q + d) / n), side * tyre_roll)
        under.append(m_tyre)
    if shift is not None:
        sin_yaw = -shift / L
        cos_yaw = np.sqrt(1.0 - sin_yaw * sin_yaw)
        m_yaw: Mat = ((cos_yaw, -sin_yaw, 0.0), (sin_yaw, cos_yaw, 0.0), (0.0, 0.0, 1.0))
        under.insert(0, m_yaw)
    m_under: Mat | None = None
    for m in under:  # m_under = R_yaw R_tyre
        m_under = m if m_under is None else _mm(m_under, m)
    if m_under is not None:
        m_box = _mm(m_under, m_box)

    def under_pt(v: Vec) -> Vec:
        return v if m_under is None else _mv(m_under, v)

    # Cargo box: r_AC = R^T r_AC^0, eq. (3.32); its load r_AC x m_C [a_C - g], eq. (3.23).
    r_ac = _mv(m_box, (-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m))
    box_vec = _xp(r_ac, force(r_ac, tr.box_mass_kg))
    # Gyroscopic term omega x (I_C omega) with I_C = R^T I_C^0 R, eq. (3.26).
    i0 = tr.box_inertia_kgm2
    zb = _mtv(m_box, z)
    i_zb = _mv(i0, zb)  # type: ignore[arg-type]
    gyro_c = _scale(w2, _xp(z, _mv(m_box, i_zb)))
    box_vec = _vadd(box_vec, gyro_c)

    # Hung cargos, eqs. (5.15)-(5.17): the cord lies along g - a_E (the hanging solution).
    directions = []
    for cargo in tr.hung_cargos:
        r_as = _mv(m_box, (-cargo.long_pos_m, cargo.lat_pos_m, cargo.height_m))
        e, f_e = _cord(r_as, cargo.cord_length_m, acc, grav)
        directions.append(e)
        # r_AS x m_E [omega x (omega x r_OE) - g], eqs. (5.15), (5.16), (5.19).
        cargo_term = _xp(r_as, _scale(-cargo.weight_n / g, f_e))
        box_vec = _vadd(box_vec, cargo_term)

    u3 = (m_box[0][2], m_box[1][2], m_box[2][2])
    if (
        liquid and tr.tanks
    ):  # quasi-static free surface, liquid CG E on its section path (liquid.py)
        from .liquid import liquid_cg_offset

        u2 = (m_box[0][1], m_box[1][1], m_box[2][1])
        for tank in tr.tanks:
            m_k = tank.liquid_weight_n / (g * tank.compartments)
            for x_k in tank.compartment_long_pos_m():
                r_s = _mv(m_box, (-x_k, tank.lat_pos_m, tank.axis_height_m))
                o_l, o_v = 0.0 * psi, -tank.rest_cg_depth_m + 0.0 * psi
                for _ in range(_CORD_ITERATIONS):  # contraction ~ omega^2 d / g
                    r_e = tuple(r_s[i] + o_l * u2[i] + o_v * u3[i] for i in range(3))
                    a_e = acc(r_e)
                    f = tuple(_sub(grav[i], a_e[i]) for i in range(3))
                    n_l, n_v = liquid_cg_offset(tank, _dp(f, u2), _dp(f, u3))
                    change = np.max(np.abs(n_l - o_l) + np.abs(n_v - o_v))
                    o_l, o_v = n_l, n_v
                    if change <= 1e-16 * tank.semi_axis_vert_m:
                        break
                r_e = tuple(r_s[i] + o_l * u2[i] + o_v * u3[i] for i in range(3))
                tank_term = _xp(r_e, force(r_e, m_k))
                box_vec = _vadd(box_vec, tank_term)

    # eq. (3.20) [Li2001]: box moments about the A-P axis (rolled with the tyres), spring
    # k0 (theta - lash) along U1 (r_AP . U1 = -L is invariant under the rotations), (3.24).
    r_ap = under_pt((-L, 0.0, -d))
    spring = theta if lash_rad == 0.0 else _spring_angle(theta, lash_rad)
    roll = _dp(r_ap, box_vec) - L * tr.roll_stiffness_nm_per_rad * spring

    # Undercarriage, eqs. (3.25), (3.29): gyroscopic omega x (I_Q omega) and its load.
    iq11, iq22, iq33, iq13 = tr.undercarriage_inertia_kgm2
    zu = z if m_under is None else _mtv(m_under, z)
    izu = (
        _add(_mul(iq11, zu[0]), _mul(iq13, zu[2])),
        _mul(iq22, zu[1]),
        _add(_mul(iq13, zu[0]), _mul(iq33, zu[2])),
    )
    gyro_q = _scale(w2, _xp(z, under_pt(izu)))
    r_aq = under_pt((-L, 0.0, -d - p))
    under_term = _xp(r_aq, force(r_aq, tr.undercarriage_mass_kg))

    # eq. (3.19) [Li2001]: moments about the line A-B; the contact points B, B' roll with the
    # tyres and stay on the road (no yaw: they are the axis of the yaw's lateral deflection).
    ground = -q - d
    b_out: Vec = (-L, -side * 0.5 * T, ground)
    b_in: Vec = (-L, side * 0.5 * T, ground)
    if tyre_roll is not None:
        b_out, b_in = _mv(m_tyre, b_out), _mv(m_tyre, b_in)
        # a round tread's contact stays under its crown's centre: r_c sin(phi_t) outward
        dy = (
            0.0
            if tr.tyre_crown_radius_m == 0.0
            else -side * tr.tyre_crown_radius_m * np.sin(tyre_roll)
        )
        b_out, b_in = (b_out[0], _add(b_out[1], dy), ground), (b_in[0], _add(b_in[1], dy), ground)
    total = tuple(_add(box_vec[i], gyro_q[i], under_term[i]) for i in range(3))
    return Moments(
        roll=roll,
        lift=_dp(b_out, total),
        total=total,
        r_ab=b_out,
        r_ab_in=b_in,
        box_up=u3,
        vertical=z,
        cargo_direction=tuple(directions),
    )


def _spring_angle(theta: Array, lash: float) -> Array:
    """``theta`` minus the free play: zero inside ``|theta| <= lash`` (complex-step safe)."""
    re = np.real(theta)
    return np.where(re > lash, theta - lash, np.where(re < -lash, theta + lash, 0.0 * theta))


def _cord(r_as: Vec, length: float, acc: Callable[[Vec], Vec], grav: Vec) -> tuple[Vec, Vec]:
    """Unit vector S->E of a taut cord, and ``g - a_E``, eq. (5.17) in [Li2001].

    (5.17) says ``r_SE x m_E [omega x (omega x r_OE) - g] = 0``: the cord is parallel to
    ``g - a_E``; of the two parallel solutions the hanging one (cord in tension) is taken.
    ``a_E`` depends on E's own position, so the direction is the fixed point of
    ``e = unit(g - a_E(r_S + l e))``, a contraction with factor ``omega**2 l / g``.
    """
    e: Vec = (0.0, 0.0, 0.0)
    f: Vec = grav
    for _ in range(_CORD_ITERATIONS):
        a_e = acc(tuple(_add(r_as[i], _mul(length, e[i])) for i in range(3)))
        f = tuple(_sub(grav[i], a_e[i]) for i in range(3))
        ff = _dp(f, f)  # >= 0
        norm = math.sqrt(ff) if ff.__class__ is float else np.sqrt(ff)
        new = (f[0] / norm, f[1] / norm, f[2] / norm)
        change = np.max(np.abs(new[0] - e[0]) + np.abs(new[1] - e[1]) + np.abs(new[2] - e[2]))
        e = new
        if change < 1e-17:
            break
    return e, f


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

"""Linearised roll dynamics of the compliant trailer: box on its hinge, trailer on its tyres.

:mod:`liftoff_model.dynamics` integrates the thesis's one degree of freedom, the cargo box
rolling about the A-P axis over a rigid undercarriage (eq. (3.13) [Li2001]).  With vertically
compliant tyres (section 7.2) the undercarriage rolls too, and the box's measured roll is the
sum.  This module is the small-motion model of that two-body system about its upright
equilibrium at rest on a level road, for system identification and mode analysis (it is the
instrument of ``benchmarks/roll_identifiability.py``, issue 11).

Coordinates (REP 103, A fixed; the tractor's planar motion enters as the lateral acceleration
``a`` of the trailer's frame): the undercarriage's roll ``alpha`` and pitch ``gamma`` about
the x and y axes through the fifth wheel A, and the box's roll ``theta`` relative to the
undercarriage about the A-P axis ``n`` (eq. (3.24)'s spring ``k0``).  The undercarriage's yaw
is held (P follows the path, as in the thesis); the box yaws by ``n_z theta`` with it.  The
box's roll relative to gravity (the IMU's) is ``alpha + n_x theta``.

* Stiffness ``K``: the Hessian of the exact potential (weights of box and undercarriage, the
  hinge spring, one vertical tyre spring per side at ``y = +-T/2`` under P carrying the static
  rear load ``(W_C a / L + W_U) / 2`` of eq. (3.27)-(3.30), acting at the contact point on the
  road), by central differences of exact rotations.  The tyre preload's second-order work,
  and the pitch that couples it, are what a hand linearisation loses.
* Mass ``M``: ``J^T I_A J`` per body with the inertia tensors about A (parallel axis).
* Forcing ``Q`` per unit ``a``: the inertial forces ``-m a y`` at the box CG ``C = A + (-a, t,
  h)`` (eq. (3.26)) and the undercarriage CG ``Q`` (eq. (3.25)), and the rear tyres' lateral
  force at the contacts from the yaw balance about A.
* Damping ``C``: a viscous hinge damper, and per-side tyre dampers along the springs.

Cross-checks (tests/model/test_roll_modes.py): with rigid tyres the roll mode equals
:func:`~liftoff_model.dynamics.roll_dynamics`'s natural frequency and the steady gain equals
the slope of eq. (3.20)'s steady roll; with compliant tyres the steady gain equals the
extended model's (:func:`~liftoff_model.extended.solve_steady_extended`) within 0.5 %.
Neglected: the ``omega^2`` terms of the curve (the centrifugal field's gradient along the
trailer) and lateral tyre compliance; small at the curvatures of ordinary driving.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .trailer import Trailer

__all__ = ["LinearRollModel", "linear_roll_model"]

#: Central-difference step of the potential's Hessian (rad).
_STEP_RAD = 1.0e-4


@dataclass(frozen=True)
class LinearRollModel:
    """``M x'' + C x' + K x = Q a``, ``x = (alpha, gamma, theta)``; roll output ``y = c . x``.

    SI units: ``M`` kg m^2, ``C`` N m s/rad, ``K`` N m/rad, ``Q`` N m per m/s^2 (kg m),
    ``output`` rad/rad.  Build with :func:`linear_roll_model`.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    forcing: np.ndarray
    output: np.ndarray

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of the state ``(x, x')`` with input ``a`` and output the box roll."""
        mi = np.linalg.inv(self.mass)
        a = np.block([[np.zeros((3, 3)), np.eye(3)], [-mi @ self.stiffness, -mi @ self.damping]])
        b = np.concatenate([np.zeros(3), mi @ self.forcing])[:, None]
        c = np.concatenate([self.output, np.zeros(3)])[None, :]
        return a, b, c, np.zeros((1, 1))

    @property
    def steady_gain_rad_per_mps2(self) -> float:
        """Steady box roll relative to gravity per unit lateral acceleration (rad/(m/s^2))."""
        return float(self.output @ np.linalg.solve(self.stiffness, self.forcing))

    def modes(self) -> list[tuple[float, float]]:
        """``(natural frequency Hz, damping ratio)`` of each oscillatory mode, lowest first."""
        ev = np.linalg.eigvals(self.state_space()[0])
        ev = ev[ev.imag > 0]
        return sorted((abs(e) / (2 * math.pi), -e.real / abs(e)) for e in ev)


def linear_roll_model(
    trailer: Trailer,
    *,
    tyre_stiffness_n_per_m: float,
    tyre_damping_ns_per_m: float = 0.0,
    hinge_damping_nms_per_rad: float = 0.0,
) -> LinearRollModel:
    """The linearised model of ``trailer`` (see the module docstring).

    ``tyre_stiffness_n_per_m`` / ``tyre_damping_ns_per_m``: all tyres of one side together;
    a very large stiffness (1e11) reproduces the rigid-tyre thesis model.
    """
    if not tyre_stiffness_n_per_m > 0:
        raise ValueError(f"tyre_stiffness_n_per_m must be > 0, got {tyre_stiffness_n_per_m}")
    if trailer.hung_cargos:
        raise ValueError("hung cargo is a further degree of freedom; not in this model")
    tr = trailer
    big_l, d, q = (
        tr.kingpin_to_roll_centre_m,
        tr.fifth_wheel_over_roll_centre_m,
        tr.roll_centre_height_m,
    )
    p, half_t, g = tr.roll_centre_over_undercarriage_cg_m, 0.5 * tr.track_width_m, tr.gravity_mps2
    n = np.array(tr.roll_axis)
    k_t = float(tyre_stiffness_n_per_m)
    m_b, m_u = tr.box_mass_kg, tr.undercarriage_mass_kg
    r_c = np.array([-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m])  # eq. (3.26) [Li2001]
    r_q = np.array([-big_l, 0.0, -d - p])  # Q = P + (0, 0, -p), eq. (3.25) [Li2001]
    ground = -(d + q)
    contacts = [np.array([-big_l, y, ground]) for y in (half_t, -half_t)]
    preload = 0.5 * (tr.box_weight_n * tr.cg_long_m / big_l + tr.undercarriage_weight_n)

    def rotations(x: np.ndarray) -> tuple[Rotation, Rotation]:
        under = Rotation.from_rotvec([x[0], 0.0, 0.0]) * Rotation.from_rotvec([0.0, x[1], 0.0])
        return under, under * Rotation.from_rotvec(x[2] * n)

    def springs(x: np.ndarray) -> np.ndarray:
        """Compression of each side's tyre along the undercarriage's z axis (m)."""
        under, _ = rotations(x)
        uz = under.apply([0.0, 0.0, 1.0])[2]
        return np.array([(ground - under.apply(c)[2]) / uz for c in contacts])

    def potential(x: np.ndarray) -> float:
        under, box = rotations(x)
        v = m_b * g * box.apply(r_c)[2] + m_u * g * under.apply(r_q)[2]
        v += 0.5 * tr.roll_stiffness_nm_per_rad * x[2] ** 2  # eq. (3.24) [Li2001]
        return float(v + sum(0.5 * k_t * (s + preload / k_t) ** 2 for s in springs(x)))

    h, e = _STEP_RAD, np.eye(3)
    stiff = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            stiff[i, j] = (
                potential(h * (e[i] + e[j]))
                - potential(h * (e[i] - e[j]))
                - potential(h * (e[j] - e[i]))
                + potential(-h * (e[i] + e[j]))
            ) / (4 * h * h)
    ds = np.array([(springs(h * e[i]) - springs(-h * e[i])) / (2 * h) for i in range(3)])
    damp = tyre_damping_ns_per_m * ds @ ds.T
    damp[2, 2] += hinge_damping_nms_per_rad

    i_b = tr.box_inertia_matrix() + m_b * (r_c @ r_c * np.eye(3) - np.outer(r_c, r_c))
    iq11, iq22, iq33, iq13 = tr.undercarriage_inertia_kgm2
    i_q = np.array([[iq11, 0.0, iq13], [0.0, iq22, 0.0], [iq13, 0.0, iq33]])
    i_u = i_q + m_u * (r_q @ r_q * np.eye(3) - np.outer(r_q, r_q))
    j_b = np.stack([e[0], e[1], n], axis=1)
    j_u = np.stack([e[0], e[1], np.zeros(3)], axis=1)
    mass = j_b.T @ i_b @ j_b + j_u.T @ i_u @ j_u

    y_axis = np.array([0.0, 1.0, 0.0])
    forcing = j_b.T @ np.cross(r_c, -m_b * y_axis) + j_u.T @ np.cross(r_q, -m_u * y_axis)
    tyre_force = (m_b * tr.cg_long_m + m_u * big_l) / big_l  # yaw balance about A, per m/s^2
    for c in contacts:
        forcing = forcing + j_u.T @ np.cross(c, 0.5 * tyre_force * y_axis)
    return LinearRollModel(
        mass=mass,
        damping=damp,
        stiffness=stiff,
        forcing=forcing,
        output=np.array([1.0, 0.0, n[0]]),
    )

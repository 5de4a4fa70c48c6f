"""Lagrange's equation for the steady turn, section 4.2 in [Li2001], as an independent check.

This module shares nothing with :mod:`liftoff_model.equations` but the trailer data: it
builds the rotation ``R_(U-u)`` literally as the thesis writes it (products of ``R_u1`` and
``R_u2`` matrices), the kinetic energy (4.7) and potential energy of the cargo box, and
differentiates them with respect to ``psi`` by the complex-step method (exact to rounding).

Why the thesis finds a 0.089 % difference
-----------------------------------------
The Newtonian model represents the suspension by a moment ``k0 psi U1`` about the
*horizontal* axis ``U1`` (eqs. (3.12), (3.24)) and projects it on the roll axis A-P in (3.20):
its generalised force is ``k0 psi cos(epsilon)``, ``epsilon = atan(d / L)`` the inclination of
A-P.  The thesis's Lagrangian uses ``V = W_C (r_OC . u3) + k0 psi**2 / 2`` below (4.9), i.e.
a torsion spring about the A-P axis itself, stiffer by ``1 / cos(epsilon)`` (0.085 % for
d = 20 in, L = 40.5 ft).  The roll angle responds to the net stiffness ``k0 - (gravity
term)``, which turns the 0.085 % into 0.089 % for the unloaded trailer.  With the spring's
potential taken consistently, ``k0 cos(epsilon) psi**2 / 2``, both formulations agree to
rounding error (tests/test_lagrange.py).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from scipy.optimize import brentq

from .trailer import Trailer

SpringModel = Literal["thesis", "consistent"]

_H = 1e-30


def _r_u1(psi: complex) -> np.ndarray:
    """``R_u1(psi)`` of section 3.3."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]], dtype=complex)


def _r_u2(angle: float) -> np.ndarray:
    """``R_u2(angle)`` of section 3.3."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]], dtype=complex)


def _r_u_from_u(trailer: Trailer, psi: complex) -> np.ndarray:
    """``R_(U-u) = R_u2(-(90 - delta))^T R_u1(psi) R_u2(-(90 - delta))``, eq. (3.26)."""
    delta = math.atan2(trailer.kingpin_to_roll_centre_m, trailer.fifth_wheel_over_roll_centre_m)
    r2 = _r_u2(-(math.pi / 2 - delta))
    return r2.T @ _r_u1(psi) @ r2


def energies(
    trailer: Trailer,
    psi: complex,
    speed_mps: float,
    radius_m: float,
    side: int = 1,
    spring: SpringModel = "consistent",
) -> tuple[complex, complex]:
    """Kinetic energy (4.7) and potential energy of the cargo box at roll ``psi``.

    ``psi`` is the outward roll (the box turns by ``side * psi`` about A-P); it may be
    complex for complex-step differentiation.  No hung cargo (section 4.2 treats chapter 3).
    """
    tr = trailer
    L = tr.kingpin_to_roll_centre_m
    rot = _r_u_from_u(tr, side * psi)
    omega = np.array([0.0, 0.0, side * speed_mps / radius_m])
    r_oa = np.array(
        [
            L / 2,
            -side * math.sqrt(radius_m**2 - (L / 2) ** 2),
            tr.fifth_wheel_over_roll_centre_m + tr.roll_centre_over_undercarriage_cg_m,
        ]
    )
    r_ac0 = np.array([-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m])
    r_oc = r_oa + rot.T @ r_ac0  # eqs. (3.32), (3.33)
    v_c = np.cross(omega, r_oc)  # eq. (4.8)
    i_c = rot.T @ tr.box_inertia_matrix() @ rot  # eq. (3.26)
    kinetic = 0.5 * tr.box_mass_kg * (v_c @ v_c) + 0.5 * omega @ i_c @ omega  # eq. (4.7)
    k = tr.roll_stiffness_nm_per_rad
    if spring == "consistent":
        k = k * L / math.hypot(L, tr.fifth_wheel_over_roll_centre_m)  # k0 U1 . n
    potential = tr.box_weight_n * r_oc[2] + 0.5 * k * (side * psi) ** 2
    return kinetic, potential


def lagrange_residual(
    trailer: Trailer,
    psi: float,
    speed_mps: float,
    radius_m: float,
    side: int = 1,
    spring: SpringModel = "consistent",
) -> float:
    """``-dT/dpsi + dV/dpsi`` of eq. (4.6) in [Li2001] (N m); zero in a steady turn."""
    kin, pot = energies(trailer, psi + 1j * _H, speed_mps, radius_m, side, spring)
    return float((-np.imag(kin) + np.imag(pot)) / _H)


def lagrange_roll_rad(
    trailer: Trailer,
    speed_mps: float,
    radius_m: float,
    side: int = 1,
    spring: SpringModel = "consistent",
    bracket_rad: tuple[float, float] = (-0.6, 0.6),
) -> float:
    """Roll angle solving Lagrange's equation (4.11) for a given speed and radius (rad)."""

    def f(psi: float) -> float:
        return lagrange_residual(trailer, psi, speed_mps, radius_m, side, spring)

    return float(brentq(f, *bracket_rad, xtol=1e-16, rtol=4 * np.finfo(float).eps))

"""Roll dynamics of the cargo box about the A-P axis, from eq. (3.13), and wheel-load truth (3.11).

Roll dynamics
-------------
Let ``n`` be the unit A-P axis (:attr:`Trailer.roll_axis`), ``theta`` the rotation of the box
about it (REP 103: ``theta > 0`` leans the box to the right, outward in a left turn; the
thesis's ``psi`` is ``side * theta``) and ``r_AP = -|AP| n`` with ``|AP| = hypot(L, d)``.
With the motion of A and P prescribed by the path, the box's relative angular acceleration is
``theta_ddot n`` and A, on the axis, does not move with it, so the ``alpha_C`` terms of (3.13),
``I_C alpha_C + r_AC x m_C (alpha_C x r_AC)``, add up to ``I_A n theta_ddot`` with the
parallel-axis tensor ``I_A = I_C + m_C (|r_AC|^2 1 - r_AC r_AC^T)``.  Adding a viscous roll
damper ``c theta_dot n`` at P beside the spring ``k`` of (3.12), (3.13) reads

    ``r_AP . I_A n theta_ddot + f_roll + r_AP . c theta_dot n = 0``
    ``=>  J_n theta_ddot = f_roll(theta, a, kappa) / |AP| - c theta_dot``,

where ``f_roll`` is the steady (3.20) residual :func:`~liftoff_model.equations.residuals`
``.roll`` at the instantaneous lateral acceleration ``a = v^2 kappa`` and curvature ``kappa``
and ``J_n = n . I_A n``.  ``J_n`` does not depend on ``theta``: ``I_A(theta) = R I_A^0 R^T``
with ``R^T n = n``, so it is evaluated once, upright.  Sign check: at rest ``f_roll =
-L (k0 - W_C (n_z a + n_x h)) theta + O(theta^2)`` is negative for ``theta > 0``: the spring is
restoring (tested).

Signed road quantities: with the signed curvature ``kappa_s`` (> 0 left) and signed lateral
acceleration ``a_s = v^2 kappa_s``, ``residuals(theta, a_s, kappa_s, +1)`` equals
``residuals(side*theta, |a_s|, |kappa_s|, side)`` for ``side = sign(kappa_s)`` in its roll
component (``omega^2 = a_s kappa_s`` and the lateral term flips with ``a_s``), so one smooth
expression covers left turns, right turns and straights, where the roll equation written in
``theta`` is side-independent.  The same trick with ``side = -sign(kappa_s)`` gives the load on
the *outer* wheels from (3.19) taken about the inner contact line.

The damping ``c = 2 zeta sqrt(k_net J_n)`` (N m s/rad) comes from a damping ratio ``zeta``
(default 0.2; trailer roll modes with dampers are typically 0.1-0.3) and the linearised net
roll stiffness about the axis at rest, ``k_net = -d(f_roll/|AP|)/d theta`` (spring minus the
box's gravity destabilisation).  Thesis presets: loaded ``k_net = 6.8e5 N m/rad``, ``J_n =
5.6e4 kg m^2`` (0.56 Hz, ``c = 7.8e4 N m s/rad``); unloaded 1.3 Hz.

The road's arc length ``s``, curvature and speed belong to the trailer as a whole, as in the
thesis's single-circle kinematics (A, P and Q on one circle of radius ``1/kappa``, (3.29),
(3.31)); read ``s`` as the road point abreast of the box's centre of gravity, so that the
dominant mass sees ``v^2 kappa`` to first order in the curvature gradient.

Neglected terms (rigid bodies, A and P on the path, kinematics (3.8)), with their size in the
scenarios here:

* rate-dependent gyroscopic/Coriolis terms ``Omega theta_dot`` (``Omega`` = yaw rate): about
  ``n`` they vanish at ``theta = 0`` for a box symmetric in its ``u1-u3`` plane and are
  ``O(Omega theta_dot theta) ~ 2e5 kg m^2 * 0.25 * 0.05 * 0.12 ~ 300 N m`` near liftoff in a
  loop ramp, <0.5 % of the spring moment; ``theta_dot^2`` terms vanish exactly about a fixed
  axis.  In the wheel loads the ``theta_dot^2 r_AB . (n x I_A n)`` and ``Omega theta_dot``
  terms are < 100 N (0.1 % of the static load) at the largest roll rate (0.07 rad/s);
* tangential acceleration / pitch: a longitudinal inertial force has no moment about ``n`` at
  ``theta = 0`` (``O(n_z theta)`` otherwise); on the wheel loads it shifts load to the kingpin,
  about 600 N per wheel side per m/s^2 of braking for the loaded preset (<1 % of the static
  load); braking forces at the inner tyres are not modelled;
* yaw acceleration ``Omega_dot``: its rotational part ``(I_C + I_Q) U3 Omega_dot`` in (3.11)
  and (3.13) (``Omega_dot <= 0.09 rad/s^2`` in the loop ramp, 0.16 in the roundabout) is about
  1.5 % of the lateral-acceleration roll moment in the ramp's spiral; including it delays the
  loaded ``ramp-too-fast`` liftoff by 0.15 s (checked with an independent ``solve_ivp``
  integration); its translational part is the curvature gradient along the trailer, absorbed
  to first order by the choice of reference point above.

Inner-wheel load truth
----------------------
The first motion equation (3.11) about the outer contact line B (r_AB of (3.27), first
component ``-L``) with the inner-wheel normal force ``N`` at ``B + side T U2`` gives

    ``N = -(f_lift + theta_ddot r_AB . (I_A n)) / (side L T)``,

``f_lift`` being the (3.19) residual; at ``theta_ddot = 0`` this is exactly
:func:`~liftoff_model.equations.inner_wheel_load_n`.  (With ``theta`` the rotation angle about
``n`` no extra ``side`` factor multiplies ``theta_ddot``: ``side * psi_ddot = theta_ddot``.)
An outward roll acceleration lowers the box's inward acceleration and *raises* ``N`` (checked
for both turn directions).  Liftoff truth is the first time either wheel side's load reaches 0;
afterwards the rigid model keeps integrating but is no longer physical.

References
----------
[Li2001] J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis,
    University of Tennessee, Knoxville, 2001.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .equations import residuals
from .reduced import basis, reduce_model
from .solve import Status, solve_liftoff, solve_steady, static_roll_rad
from .trailer import Trailer

#: Default roll damping ratio ``zeta`` (-).
DEFAULT_DAMPING_RATIO = 0.2


# ======================================================================================
# Roll dynamics
# ======================================================================================
def _rotate(n: np.ndarray, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of vectors ``v`` (3, ...) about unit ``n`` by ``theta``."""
    c = np.cos(theta)
    s = np.sin(theta)
    nxv = np.cross(n, v, axis=0)
    ndv = np.tensordot(n, v, axes=(0, 0))
    return v * c + nxv * s + n.reshape((3,) + (1,) * (v.ndim - 1)) * ndv * (1.0 - c)


@dataclass(frozen=True)
class RollDynamics:
    """Roll-about-the-A-P-axis model of one trailer (see the module docstring).

    Attributes are SI; build with :func:`roll_dynamics`.
    """

    trailer: Trailer
    axis: np.ndarray
    """Unit A-P axis ``n`` in ``(U1, U2, U3)``."""
    ap_length_m: float
    """``|AP| = hypot(L, d)`` (m)."""
    inertia_about_axis_kgm2: float
    """``J_n = n . I_A n`` (kg m^2), independent of ``theta``."""
    inertia_a_kgm2: np.ndarray
    """``I_A^0``: box inertia about A, upright, parallel-axis theorem (kg m^2)."""
    stiffness_nm_per_rad: float
    """``k_net = -d(f_roll/|AP|)/d theta`` at rest (N m/rad)."""
    static_roll_rad: float
    """Equilibrium ``theta`` at rest (rad)."""
    damping_ratio: float
    """``zeta`` (-)."""
    damping_nms_per_rad: float
    """``c = 2 zeta sqrt(k_net J_n)`` (N m s/rad)."""
    roll_coefficients: np.ndarray
    """(3.20) as ``(static, per omega^2, per lateral term) x basis`` (3, 6), from
    :func:`~liftoff_model.reduced.reduce_model` for ``side = +1``."""

    @property
    def natural_frequency_hz(self) -> float:
        """Undamped roll natural frequency at rest (Hz)."""
        return math.sqrt(self.stiffness_nm_per_rad / self.inertia_about_axis_kgm2) / (2 * math.pi)

    def roll_moment(
        self, theta: np.ndarray, accel_s: np.ndarray, kappa_s: np.ndarray
    ) -> np.ndarray:
        """``f_roll`` (the (3.20) residual, N m^2) for signed ``a_s``, ``kappa_s``; exact."""
        return np.real(residuals(self.trailer, theta, accel_s, kappa_s, 1).roll)

    def coefficients(self, accel_s: np.ndarray, kappa_s: np.ndarray) -> np.ndarray:
        """``C`` (..., 6) with ``f_roll = C . (1, cos, sin, cos 2theta, sin 2theta, theta)``.

        (3.20) is exactly such a trigonometric polynomial, affine in ``omega^2 = a kappa`` and
        the lateral term ``a sqrt(1 - (kappa L/2)^2)`` (:mod:`liftoff_model.reduced`); with
        signed ``a_s``, ``kappa_s`` and ``side = +1`` one set covers both turn directions.
        """
        accel_s = np.asarray(accel_s, float)
        kappa_s = np.asarray(kappa_s, float)
        half = 0.5 * self.trailer.kingpin_to_roll_centre_m
        w2 = accel_s * kappa_s
        lat = accel_s * np.sqrt(1.0 - (kappa_s * half) ** 2)
        c = self.roll_coefficients
        return c[0] + w2[..., None] * c[1] + lat[..., None] * c[2]

    def roll_moment_fast(self, theta: np.ndarray, coef: np.ndarray) -> np.ndarray:
        """``f_roll`` from :meth:`coefficients` (N m^2), as integrated by RK4."""
        return np.sum(coef * np.stack(basis(np.asarray(theta, float)), axis=-1), axis=-1)

    def roll_accel(
        self, theta: np.ndarray, theta_dot: np.ndarray, accel_s: np.ndarray, kappa_s: np.ndarray
    ) -> np.ndarray:
        """``theta_ddot = (f_roll/|AP| - c theta_dot) / J_n`` (rad/s^2), exact residuals."""
        m = self.roll_moment(theta, accel_s, kappa_s) / self.ap_length_m
        return (m - self.damping_nms_per_rad * theta_dot) / self.inertia_about_axis_kgm2

    def wheel_loads(
        self, theta: np.ndarray, theta_ddot: np.ndarray, accel_s: np.ndarray, kappa_s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Loads on the left and right wheels from (3.11) (N).

        For wheel side ``w`` (+1 left) the moment balance about the opposite contact line is
        ``residuals(w theta, w a_s, w kappa_s, w).lift + theta_ddot r_AB(w) . I_A n
        = -w L T N_w``.
        """
        tr = self.trailer
        L, T = tr.kingpin_to_roll_centre_m, tr.track_width_m
        theta = np.asarray(theta, float)
        ian = _rotate(
            self.axis,
            theta,
            (self.inertia_a_kgm2 @ self.axis).reshape((3,) + (1,) * theta.ndim)
            * np.ones_like(theta),
        )
        loads = []
        for w in (1, -1):
            lift = np.real(
                residuals(tr, w * theta, w * np.asarray(accel_s), w * np.asarray(kappa_s), w).lift
            )
            r_ab = np.array(
                [-L, -w * 0.5 * T, -tr.roll_centre_height_m - tr.fifth_wheel_over_roll_centre_m]
            )
            dyn = theta_ddot * np.tensordot(r_ab, ian, axes=(0, 0))
            loads.append(-(lift + dyn) / (w * L * T))
        return loads[0], loads[1]


def roll_dynamics(trailer: Trailer, damping_ratio: float = DEFAULT_DAMPING_RATIO) -> RollDynamics:
    """Build the roll model of ``trailer`` (see the module docstring).

    Raises
    ------
    ValueError
        For hung cargo (not simulated dynamically), a statically unstable trailer or a
        negative damping ratio.
    """
    if trailer.hung_cargos:
        raise ValueError(
            "hung cargo is not simulated dynamically (the cord is a second "
            "degree of freedom); use the steady model for such trailers"
        )
    if not damping_ratio >= 0:
        raise ValueError(f"damping_ratio must be >= 0, got {damping_ratio}")
    tr = trailer
    L, d = tr.kingpin_to_roll_centre_m, tr.fifth_wheel_over_roll_centre_m
    n = np.array(tr.roll_axis)
    ap = math.hypot(L, d)
    r = np.array([-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m])
    i_a = tr.box_inertia_matrix() + tr.box_mass_kg * (r @ r * np.eye(3) - np.outer(r, r))
    j_n = float(n @ i_a @ n)
    psi0 = static_roll_rad(tr, 1)  # raises if statically unstable
    h = 1e-30
    k_net = -float(np.imag(residuals(tr, psi0 + 1j * h, 0.0, 0.0, 1).roll) / h) / ap
    if not k_net > 0:
        raise ValueError("trailer has no stable upright roll equilibrium")

    c = 2.0 * damping_ratio * math.sqrt(k_net * j_n)
    return RollDynamics(
        trailer=tr,
        axis=n,
        ap_length_m=ap,
        inertia_about_axis_kgm2=j_n,
        inertia_a_kgm2=i_a,
        stiffness_nm_per_rad=k_net,
        static_roll_rad=psi0,
        damping_ratio=damping_ratio,
        damping_nms_per_rad=c,
        roll_coefficients=reduce_model(tr, 1).coef[0].copy(),
    )


def _integrate_rk4(
    model: RollDynamics,
    coef_half: np.ndarray,
    dt: float,
    theta0: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-step RK4 of ``J_n theta_ddot = f_roll/|AP| - c theta_dot``.

    ``coef_half`` holds the roll coefficients on the half-step grid (``2 N + 1`` rows), so
    every RK4 stage uses the road and speed at its own time.  Pure-float inner loop.
    """
    scale = 1.0 / (model.ap_length_m * model.inertia_about_axis_kgm2)
    cd = model.damping_nms_per_rad / model.inertia_about_axis_kgm2
    rows = [tuple(r) for r in (coef_half * scale).tolist()]
    n = (len(rows) - 1) // 2
    theta = np.empty(n + 1)
    omega = np.empty(n + 1)
    th, om = float(theta0), 0.0
    theta[0], omega[0] = th, om
    cos, sin = math.cos, math.sin
    h2, h6 = 0.5 * dt, dt / 6.0

    def f(x: float, w: float, c: tuple[float, ...]) -> float:
        cs, sn = cos(x), sin(x)
        return (
            c[0]
            + c[1] * cs
            + c[2] * sn
            + c[3] * (cs * cs - sn * sn)
            + c[4] * 2.0 * sn * cs
            + c[5] * x
            - cd * w
        )

    for i in range(n):
        ca, cb, cc = rows[2 * i], rows[2 * i + 1], rows[2 * i + 2]
        a1 = f(th, om, ca)
        w2 = om + h2 * a1
        a2 = f(th + h2 * om, w2, cb)
        w3 = om + h2 * a2
        a3 = f(th + h2 * w2, w3, cb)
        w4 = om + dt * a3
        a4 = f(th + dt * w3, w4, cc)
        th += h6 * (om + 2.0 * w2 + 2.0 * w3 + w4)
        om += h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        theta[i + 1], omega[i + 1] = th, om
    return theta, omega


# ======================================================================================
# Steady references, vectorised over the drive
# ======================================================================================
def _by_direction(kappa_s: np.ndarray, fn: Callable[[np.ndarray, int], np.ndarray]) -> np.ndarray:
    """Apply ``fn(mask_indices, side)`` for left (incl. straight) and right samples."""
    out = np.full(kappa_s.shape, np.nan)
    for side, mask in ((1, kappa_s >= 0), (-1, kappa_s < 0)):
        if mask.any():
            out[mask] = fn(np.flatnonzero(mask), side)
    return out


def _steady_roll(tr: Trailer, accel_s: np.ndarray, kappa_s: np.ndarray) -> np.ndarray:
    def fn(idx: np.ndarray, side: int) -> np.ndarray:
        st = solve_steady(
            tr,
            lateral_accel_mps2=np.abs(accel_s[idx]),
            curvature_per_m=np.abs(kappa_s[idx]),
            direction=side,
        )
        ok = np.isin(st.status, (Status.CONVERGED, Status.LIFTED))
        return np.where(ok, side * st.roll_rad, np.nan)

    return _by_direction(kappa_s, fn)


def _liftoff_accel(tr: Trailer, kappa_s: np.ndarray) -> np.ndarray:
    def fn(idx: np.ndarray, side: int) -> np.ndarray:
        uniq, inv = np.unique(np.abs(kappa_s[idx]), return_inverse=True)
        sol = solve_liftoff(tr, curvature_per_m=uniq, direction=side)
        return np.where(sol.converged, sol.lateral_accel_mps2, np.inf)[inv]

    return _by_direction(kappa_s, fn)

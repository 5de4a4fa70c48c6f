"""Vectorised solvers for the steady-turn liftoff model of [Li2001].

* :func:`solve_liftoff` -- liftoff speed and roll for many curvatures at once, eqs. (3.19) and
  (3.20) (or (5.15)-(5.17) with hung cargo), by Newton's method on the roll angle with the
  lateral acceleration eliminated from the roll equation and complex-step derivatives.
* :func:`solve_steady` -- the sub-liftoff steady state: roll from (3.20) for a given speed and
  radius, and the inner-wheel load implied by (3.19).

Results are small frozen objects with a per-point :class:`Status`; nothing here raises for a
radius without a solution: it says so in ``status``.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .equations import Residuals, cargo_angles, inner_wheel_load_n, residuals
from .reduced import ReducedModel, reduce_model
from .road import Road
from .trailer import Trailer

Array = Any

_H = 1e-30  # complex step
_MAX_NEWTON = 60
_MAX_SECANT = 30
#: A Halley step on the exact reduced form below which the next one is below rounding (rad).
_CUBIC_STOP_RAD = 1e-6
_SCAN_STEP_RAD = math.radians(0.25)
_SCAN_SPAN_RAD = math.radians(60.0)


class Status(enum.IntEnum):
    """Outcome of a solve at one point."""

    CONVERGED = 0
    """Converged to machine precision on the physical branch."""
    NO_LIFTOFF = 1
    """The inner wheels never unload on the steady branch (speed grows without bound)."""
    RADIUS_TOO_SMALL = 2
    """``R < L / 2``: the geometry of eq. (3.29) does not exist."""
    NOT_CONVERGED = 3
    """The iteration did not converge (should not happen; reported, never hidden)."""
    LIFTED = 4
    """Steady state asked beyond liftoff: the inner wheels are off the ground."""
    STATICALLY_UNSTABLE = 5
    """The trailer has no upright equilibrium at rest (spring too soft or load off-centre)."""


def _direction_sign(direction: str | int) -> int:
    if direction in ("left", 1, +1):
        return 1
    if direction in ("right", -1):
        return -1
    raise ValueError(f"direction must be 'left' or 'right' (or +1/-1), got {direction!r}")


# --------------------------------------------------------------------------------------
# Branch helpers: lateral acceleration eliminated from the roll equation (3.20).
# --------------------------------------------------------------------------------------
def _accel_on_branch(
    trailer: Trailer, psi: Array, kappa: Array, side: int
) -> tuple[Array, Residuals]:
    """Lateral acceleration ``a(psi)`` solving (3.20) at roll ``psi``; exact and complex-safe.

    Without hung cargo (3.20) is affine in ``a`` (two evaluations give it exactly); with hung
    cargo the cord direction makes it mildly nonlinear and a secant iteration finishes it.
    """
    r0 = residuals(trailer, psi, 0.0, kappa, side)
    r1 = residuals(trailer, psi, 1.0, kappa, side)
    slope = r1.roll - r0.roll
    accel = -r0.roll / slope
    if not trailer.hung_cargos:
        lift = r0.lift + accel * (r1.lift - r0.lift)
        return accel, Residuals(roll=0.0 * accel, lift=lift, cargo=r0.cargo)
    a_prev, f_prev = 1.0 + 0.0 * accel, r1.roll
    res = residuals(trailer, psi, accel, kappa, side)
    # A converged point stops: its next secant would divide rounding noise by rounding noise
    # (with a complex step, ~1e-23 by ~1e-23), which destroys the derivative.
    done = np.zeros(np.shape(accel), dtype=bool)
    for _ in range(_MAX_SECANT):
        f = res.roll
        denom = f - f_prev
        live = ~done & (np.abs(denom) > 0)
        safe = np.where(live, denom, 1.0)
        step = np.where(live, f * (accel - a_prev) / safe, 0.0)
        a_prev, f_prev = accel, f
        accel = accel - step
        res = residuals(trailer, psi, accel, kappa, side)
        done = done | (np.abs(np.real(step)) <= 1e-15 * (1.0 + np.abs(np.real(accel))))
        if np.all(done):
            break
    return accel, res


def _lift_on_branch(trailer: Trailer, psi: Array, kappa: Array, side: int) -> tuple[Array, Array]:
    """(3.19) residual along the steady branch, and the branch's lateral acceleration.

    For fixed cargo on the exact reduced form (:mod:`liftoff_model.reduced`): the same
    numbers, without the full moment balances at every root-finder step.
    """
    if not trailer.hung_cargos:
        model = reduce_model(trailer, side)
        P = model.parts(side * np.asarray(psi))
        w2, lat = model.path(1.0, kappa)  # per unit lateral acceleration
        accel = -P[0, 0] / (P[0, 1] * w2 + P[0, 2] * lat)
        return P[1, 0] + accel * (P[1, 1] * w2 + P[1, 2] * lat), accel
    accel, res = _accel_on_branch(trailer, psi, kappa, side)
    return res.lift, accel


@functools.lru_cache(maxsize=256)
def static_roll_rad(trailer: Trailer, side: int = 1) -> float:
    """Outward roll at rest, ``a = 0`` in (3.20) (rad); nonzero only with lateral offsets.

    Raises
    ------
    ValueError
        If the trailer has no upright equilibrium within +-30 deg.
    """

    model = None if trailer.hung_cargos else reduce_model(trailer, side)

    def roll(psi: Array) -> Array:
        """(3.20) at rest; on the exact reduced form for fixed cargo."""
        if model is None:
            return residuals(trailer, psi, 0.0, 0.0, side).roll
        return model.parts(side * np.asarray(psi))[0, 0]

    def f(psi: float) -> float:
        return float(np.real(roll(psi)))

    lo, hi = -math.radians(30.0), math.radians(30.0)
    if f(lo) * f(hi) > 0:
        raise ValueError("no static equilibrium: roll stiffness too low for this load")
    psi0 = float(brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps))
    # Stable only if rolling further increases the restoring moment (side * slope < 0).
    slope = np.imag(roll(psi0 + 1j * _H)) / _H
    if not side * slope < 0:
        raise ValueError("static equilibrium unstable: roll stiffness too low for this load")
    return psi0


# --------------------------------------------------------------------------------------
# Liftoff
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CargoSwing:
    """Steady angles of one hung cargo at liftoff (section 5.2 in [Li2001])."""

    swing_rad: float
    """Angle between the cord and the cargo box's downward axis (rad)."""
    azimuth_rad: float
    """Swing direction in the floor plane from outboard toward the rear (rad); + = backward."""


@dataclass(frozen=True)
class LiftoffSolution:
    """Liftoff speed and roll at many curvatures for one turn direction.

    Attributes are arrays of the shape of ``curvature_per_m``; values are ``nan`` where
    ``status`` is not CONVERGED, except ``speed_mps = inf`` for NO_LIFTOFF.
    """

    curvature_per_m: np.ndarray
    direction: int
    """+1 left turn, -1 right turn (REP 103 sign of the yaw rate)."""
    speed_mps: np.ndarray
    """Liftoff speed ``v`` (m/s); ``inf`` on a straight road."""
    roll_rad: np.ndarray
    """Outward roll ``psi`` of the cargo box at liftoff (rad, >= 0 for an outward lean)."""
    lateral_accel_mps2: np.ndarray
    """Lateral acceleration ``v**2 / R`` at liftoff (m/s^2), finite on a straight road."""
    status: np.ndarray
    """:class:`Status` codes (int8)."""
    iterations: np.ndarray
    """Newton iterations used."""
    swing_rad: np.ndarray
    """Cord swing of each hung cargo, shape ``(n_cargo,) + curvature.shape`` (rad)."""
    azimuth_rad: np.ndarray
    """Cord azimuth of each hung cargo, same shape as ``swing_rad`` (rad)."""

    @property
    def converged(self) -> np.ndarray:
        """True where the solve converged on the physical branch."""
        return self.status == Status.CONVERGED

    @property
    def radius_m(self) -> np.ndarray:
        """Path radius ``1 / kappa`` (m, ``inf`` when straight)."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.curvature_per_m


@dataclass(frozen=True)
class LiftoffPoint:
    """Liftoff at one radius and direction (scalar view of :class:`LiftoffSolution`)."""

    radius_m: float
    direction: int
    speed_mps: float
    roll_rad: float
    lateral_accel_mps2: float
    status: Status
    cargos: tuple[CargoSwing, ...]

    @property
    def converged(self) -> bool:
        """True when the solve converged."""
        return self.status == Status.CONVERGED


@functools.lru_cache(maxsize=1024)
def _bracket_root(trailer: Trailer, kappa: float, side: int) -> tuple[Status, float]:
    """Robust scalar solve: scan the steady branch from rest for the first liftoff root."""
    try:
        psi0 = static_roll_rad(trailer, side)
    except ValueError:
        return Status.STATICALLY_UNSTABLE, math.nan
    grid = psi0 + np.arange(1, int(_SCAN_SPAN_RAD / _SCAN_STEP_RAD) + 1) * _SCAN_STEP_RAD
    grid = np.concatenate(([psi0], grid))
    lift, accel = _lift_on_branch(trailer, grid, np.full_like(grid, kappa), side)
    lift = np.real(lift)
    accel = np.real(accel)
    if not lift[0] * side < 0:  # inner wheels unloaded at rest
        return Status.STATICALLY_UNSTABLE, math.nan
    for i in range(1, grid.size):
        if not (np.isfinite(accel[i]) and accel[i] >= 0.0 and accel[i] >= accel[i - 1]):
            return Status.NO_LIFTOFF, math.nan  # branch turns back or blows up
        if lift[i] * side >= 0.0:

            def f(psi: float) -> float:
                return float(np.real(_lift_on_branch(trailer, psi, kappa, side)[0]))

            root = brentq(f, grid[i - 1], grid[i], xtol=1e-16, rtol=4 * np.finfo(float).eps)
            return Status.CONVERGED, float(root)
    return Status.NO_LIFTOFF, math.nan


def _newton_liftoff(
    trailer: Trailer, kappa: np.ndarray, side: int, psi_start: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton on ``psi`` for (3.19) along the (3.20) branch, vectorised over ``kappa``."""
    psi = psi_start.astype(float).copy()
    done = np.zeros(psi.shape, dtype=bool)
    iters = np.zeros(psi.shape, dtype=np.int32)
    tol = 8 * np.finfo(float).eps
    for _ in range(_MAX_NEWTON):
        active = ~done
        if not active.any():
            break
        pa = psi[active]
        lift, _ = _lift_on_branch(trailer, pa + 1j * _H, kappa[active], side)
        f = np.real(lift)
        df = np.imag(lift) / _H
        with np.errstate(divide="ignore", invalid="ignore"):
            step = f / df
        step = np.where(np.isfinite(step), step, 0.0)
        step = np.clip(step, -0.05, 0.05)
        psi[active] = pa - step
        iters[active] += 1
        small = np.abs(step) <= tol * np.maximum(1.0, np.abs(pa))
        idx = np.flatnonzero(active)
        done[idx[small]] = True
    return psi, done, iters


def _newton_liftoff_reduced(
    model: ReducedModel, kappa: np.ndarray, psi_start: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton on the exact reduced form of (3.19) with (3.20) eliminated (fixed cargo)."""
    side = model.side
    theta = side * psi_start.astype(float)
    w2, lat = model.path(1.0, kappa)  # per unit lateral acceleration
    done = np.zeros(theta.shape, dtype=bool)
    iters = np.zeros(theta.shape, dtype=np.int32)
    tol = 8 * np.finfo(float).eps
    for _ in range(_MAX_NEWTON):
        act = ~done
        if not act.any():
            break
        th = theta[act]
        P = model.parts(th)
        D = model.parts(th, derivative=True)
        wa, la = w2[act], lat[act]
        r0, r1 = P[0, 0], P[0, 1] * wa + P[0, 2] * la
        l0, l1 = P[1, 0], P[1, 1] * wa + P[1, 2] * la
        dr0, dr1 = D[0, 0], D[0, 1] * wa + D[0, 2] * la
        dl0, dl1 = D[1, 0], D[1, 1] * wa + D[1, 2] * la
        f = l0 * r1 - r0 * l1
        df = dl0 * r1 + l0 * dr1 - dr0 * l1 - r0 * dl1
        with np.errstate(divide="ignore", invalid="ignore"):
            step = f / df
        step = np.clip(np.where(np.isfinite(step), step, 0.0), -0.05, 0.05)
        theta[act] = th - step
        iters[act] += 1
        idx = np.flatnonzero(act)
        done[idx[np.abs(step) <= tol * np.maximum(1.0, np.abs(th))]] = True
    return side * theta, done, iters


def _reduced_accel(model: ReducedModel, psi: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """Lateral acceleration solving (3.20) at roll ``psi``, from the reduced form."""
    P = model.parts(model.side * psi)
    w2, lat = model.path(1.0, kappa)
    return -P[0, 0] / (P[0, 1] * w2 + P[0, 2] * lat)


def _curvature(radius_m: Array | None, curvature_per_m: Array | None) -> np.ndarray:
    """Curvature ``1 / R`` (1/m) from exactly one of a radius and a curvature, checked."""
    if (radius_m is None) == (curvature_per_m is None):
        raise ValueError("give exactly one of radius_m and curvature_per_m")
    if radius_m is not None:
        r = np.asarray(radius_m, dtype=float)
        if np.any(r <= 0) or np.any(np.isnan(r)):
            raise ValueError("radius_m must be positive")
        with np.errstate(divide="ignore"):
            return np.asarray(1.0 / r, dtype=float)
    k = np.asarray(curvature_per_m, dtype=float)
    if np.any(k < 0) or np.any(np.isnan(k)):
        raise ValueError("curvature_per_m must be >= 0 (use direction for the sign)")
    return k


def _residual_scale(trailer: Trailer) -> float:
    """Size of the terms of (3.19)-(3.20) (N m^2), for convergence checks."""
    return (
        trailer.total_weight_n * trailer.kingpin_to_roll_centre_m * trailer.track_width_m
        + trailer.roll_stiffness_nm_per_rad * trailer.kingpin_to_roll_centre_m
    )


def solve_liftoff(
    trailer: Trailer,
    *,
    radius_m: Array | None = None,
    curvature_per_m: Array | None = None,
    direction: str | int = "left",
    road: Road | None = None,
) -> LiftoffSolution:
    """Liftoff speed and roll angle, eqs. (3.19)-(3.33) in [Li2001], for many radii at once.

    A trailer beyond the thesis's idealisation (compliant tyres, lash, liquid tanks) or a
    banked road is solved by :func:`liftoff_model.extended.solve_liftoff_extended`; then
    ``roll_rad`` is then the box roll relative to gravity (what an IMU reads: tyre roll +
    suspension roll - bank) and the hung-cargo angles are nan.

    Parameters
    ----------
    trailer
        The trailer (with or without hung cargos, chapter 5).
    radius_m, curvature_per_m
        Path radius of the undercarriage (m) or its curvature ``1/R`` (1/m, 0 = straight);
        give exactly one.  Any shape; negative values are not allowed (use ``direction``).
    direction
        ``"left"`` (+1) or ``"right"`` (-1); both are computed, never mirrored.
    road
        Bank and grade (:class:`~liftoff_model.road.Road`); ``None`` = flat, the thesis.
        Giving a road (even a flat one) selects the extended model.

    Returns
    -------
    LiftoffSolution
    """
    side = _direction_sign(direction)
    if not trailer.idealised or road is not None:
        return _extended_solution(trailer, radius_m, curvature_per_m, side, road)
    kappa = _curvature(radius_m, curvature_per_m)
    shape = kappa.shape
    k = kappa.reshape(-1)
    n = k.size
    status = np.full(n, Status.NOT_CONVERGED, dtype=np.int8)
    psi = np.full(n, np.nan)
    iters = np.zeros(n, dtype=np.int32)

    valid = k <= 2.0 / trailer.kingpin_to_roll_centre_m
    status[~valid] = Status.RADIUS_TOO_SMALL

    # Start every curvature from the straight-road root (liftoff roll barely depends on R).
    st0, psi_straight = _bracket_root(trailer, 0.0, side)
    if st0 in (Status.STATICALLY_UNSTABLE,):
        status[valid] = st0
    elif valid.any():
        start = np.full(int(valid.sum()), psi_straight if st0 == Status.CONVERGED else 0.0)
        if st0 == Status.CONVERGED and not trailer.hung_cargos:
            p, ok, it = _newton_liftoff_reduced(reduce_model(trailer, side), k[valid], start)
        elif st0 == Status.CONVERGED:
            p, ok, it = _newton_liftoff(trailer, k[valid], side, start)
        else:
            p, ok, it = start, np.zeros(start.shape, dtype=bool), np.zeros(start.shape, np.int32)
        vi = np.flatnonzero(valid)
        psi[vi] = p
        iters[vi] = it
        status[vi[ok]] = Status.CONVERGED
        # Anything Newton could not settle is solved by the robust scalar bracket.
        for i in vi[~ok]:
            st, root = _bracket_root(trailer, float(k[i]), side)
            status[i] = st
            psi[i] = root

    conv = status == Status.CONVERGED
    accel = np.full(n, np.nan)
    n_cargo = len(trailer.hung_cargos)
    swing = np.full((n_cargo, n), np.nan)
    azimuth = np.full((n_cargo, n), np.nan)
    if conv.any():
        if trailer.hung_cargos:
            a, _ = _accel_on_branch(trailer, psi[conv], k[conv], side)
        else:
            a = _reduced_accel(reduce_model(trailer, side), psi[conv], k[conv])
        accel[conv] = np.real(a)
        # Check the solution on the full equations, never on the reduced form alone.
        res = residuals(trailer, psi[conv], accel[conv], k[conv], side)
        for j, e in enumerate(res.cargo.direction):
            sw, az = cargo_angles(trailer, psi[conv], side, e)
            swing[j, conv] = sw
            azimuth[j, conv] = az
        tol = 1e-9 * _residual_scale(trailer)
        good = (accel[conv] > 0) & (np.abs(res.roll) <= tol) & (np.abs(res.lift) <= tol)
        status[np.flatnonzero(conv)[~good]] = Status.NOT_CONVERGED
        conv = status == Status.CONVERGED
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(k > 0, np.sqrt(accel / np.where(k > 0, k, 1.0)), np.inf)
    speed = np.where(conv, speed, np.where(status == Status.NO_LIFTOFF, np.inf, np.nan))
    psi = np.where(conv, psi, np.nan)
    accel = np.where(conv, accel, np.nan)
    return LiftoffSolution(
        curvature_per_m=kappa,
        direction=side,
        speed_mps=speed.reshape(shape),
        roll_rad=psi.reshape(shape),
        lateral_accel_mps2=accel.reshape(shape),
        status=status.reshape(shape),
        iterations=iters.reshape(shape),
        swing_rad=swing.reshape((n_cargo, *shape)),
        azimuth_rad=azimuth.reshape((n_cargo, *shape)),
    )


def _extended_solution(
    trailer: Trailer, radius_m: Array, curvature_per_m: Array, side: int, road: Road | None
) -> LiftoffSolution:
    from .extended import solve_liftoff_extended

    ext = solve_liftoff_extended(
        trailer,
        radius_m=radius_m,
        curvature_per_m=curvature_per_m,
        direction=side,
        road=road if road is not None else Road(),
    )
    nan = np.full((len(trailer.hung_cargos), *ext.curvature_per_m.shape), np.nan)
    return LiftoffSolution(
        curvature_per_m=ext.curvature_per_m,
        direction=side,
        speed_mps=ext.speed_mps,
        roll_rad=ext.box_roll_gravity_rad,
        lateral_accel_mps2=ext.lateral_accel_mps2,
        status=ext.status,
        iterations=ext.iterations,
        swing_rad=nan,
        azimuth_rad=nan.copy(),
    )


def liftoff(trailer: Trailer, radius_m: float, direction: str | int = "left") -> LiftoffPoint:
    """Liftoff speed and roll at one radius (see :func:`solve_liftoff`)."""
    sol = solve_liftoff(trailer, radius_m=np.array([radius_m]), direction=direction)
    cargos = tuple(
        CargoSwing(float(sol.swing_rad[j, 0]), float(sol.azimuth_rad[j, 0]))
        for j in range(sol.swing_rad.shape[0])
    )
    return LiftoffPoint(
        radius_m=float(radius_m),
        direction=sol.direction,
        speed_mps=float(sol.speed_mps[0]),
        roll_rad=float(sol.roll_rad[0]),
        lateral_accel_mps2=float(sol.lateral_accel_mps2[0]),
        status=Status(int(sol.status[0])),
        cargos=cargos,
    )


# --------------------------------------------------------------------------------------
# Sub-liftoff steady state
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SteadyState:
    """Steady turn below liftoff: roll from (3.20), inner-wheel load from (3.19)."""

    roll_rad: np.ndarray
    """Outward roll of the cargo box (rad): ``psi`` of (3.20) for the thesis's idealisation;
    relative to gravity (tyre + suspension roll - bank, the IMU's) in the extended model."""
    inner_wheel_load_n: np.ndarray
    """Vertical load on the inner wheels (N); zero at liftoff, negative beyond it."""
    status: np.ndarray
    """:class:`Status` codes; LIFTED where the inner-wheel load is negative."""
    tyre_roll_rad: np.ndarray | None = None
    """Tyre roll of the whole trailer (rad); ``None`` for the thesis's rigid tyres (zero)."""
    box_roll_road_rad: np.ndarray | None = None
    """Outward box roll relative to the road (rad); set by the extended model."""
    box_roll_gravity_rad: np.ndarray | None = None
    """Outward box roll relative to gravity, what an IMU reads (rad); extended model."""

    @property
    def converged(self) -> np.ndarray:
        """True where the roll equation converged and the wheels are on the ground."""
        return self.status == Status.CONVERGED


def solve_steady(
    trailer: Trailer,
    *,
    lateral_accel_mps2: Array,
    curvature_per_m: Array,
    direction: str | int = "left",
    roll_guess_rad: Array | None = None,
    road: Road | None = None,
) -> SteadyState:
    """Steady roll ``psi(a, kappa)`` from (3.20) and the inner-wheel load from (3.19).

    The thesis leaves the sub-liftoff roll "beyond the scope" (section 4.1.1); it is the same
    moment balance (3.20) solved for ``psi`` with the speed given.

    Parameters
    ----------
    lateral_accel_mps2
        ``v**2 / R`` (m/s^2), >= 0.
    curvature_per_m
        ``1 / R`` (1/m), >= 0.
    direction
        ``"left"`` or ``"right"``.
    roll_guess_rad
        Optional starting roll for Newton's method (rad).
    road
        Bank and grade; ``None`` = flat.  With a road (even a flat one), or with a trailer
        beyond the thesis's idealisation, the extended model solves (tyre roll and both box
        rolls filled in, ``roll_rad`` relative to gravity).
    """
    side = _direction_sign(direction)
    if not trailer.idealised or road is not None:
        from .extended import solve_steady_extended

        ext = solve_steady_extended(
            trailer,
            lateral_accel_mps2=lateral_accel_mps2,
            curvature_per_m=curvature_per_m,
            direction=side,
            road=road if road is not None else Road(),
            roll_guess_rad=roll_guess_rad,
        )
        return SteadyState(
            ext.box_roll_gravity_rad,
            ext.inner_wheel_load_n,
            ext.status,
            ext.tyre_roll_rad,
            ext.box_roll_road_rad,
            ext.box_roll_gravity_rad,
        )
    a, k = np.broadcast_arrays(
        np.asarray(lateral_accel_mps2, dtype=float), np.asarray(curvature_per_m, dtype=float)
    )
    shape = a.shape
    a = a.reshape(-1)
    k = k.reshape(-1)
    try:
        psi0 = static_roll_rad(trailer, side)
    except ValueError:
        nan = np.full(shape, np.nan)
        return SteadyState(nan, nan, np.full(shape, Status.STATICALLY_UNSTABLE, np.int8))
    if roll_guess_rad is None:
        psi = np.full(a.shape, psi0)
    else:
        psi = np.broadcast_to(np.asarray(roll_guess_rad, float), shape).reshape(-1).copy()
    model = None if trailer.hung_cargos else reduce_model(trailer, side)
    psi, done = _newton_steady(trailer, model, psi, a, k, side)
    res = residuals(trailer, psi, a, k, side)
    load = np.real(inner_wheel_load_n(trailer, res.lift, side))
    status = np.where(done, Status.CONVERGED, Status.NOT_CONVERGED).astype(np.int8)
    status[done & (load < 0)] = Status.LIFTED
    status[k > 2.0 / trailer.kingpin_to_roll_centre_m] = Status.RADIUS_TOO_SMALL
    return SteadyState(psi.reshape(shape), load.reshape(shape), status.reshape(shape))


def _newton_steady(
    trailer: Trailer,
    model: ReducedModel | None,
    psi: np.ndarray,
    a: np.ndarray,
    k: np.ndarray,
    side: int,
    coef: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Newton on the roll equation (3.20) for ``psi`` at given ``(a, kappa)``, vectorised.

    On the exact reduced form when ``model`` is given (fixed cargo; its road is the model's;
    ``coef`` its per-point coefficients if already at hand), else on the full residuals with
    a complex-step derivative (hung cargo, flat road).  On the reduced form the second
    derivative is at hand too: Halley's steps, and a point stops after a step below
    ``_CUBIC_STOP_RAD`` (the error after it is ~ step^3 ~ 1e-18, below rounding); on the full
    residuals after a step at rounding level.
    """
    psi = psi.copy()
    done = np.zeros(a.shape, dtype=bool)
    tol = 8 * np.finfo(float).eps
    if model is not None and coef is None:
        coef = model.coefficients(a, k)[0]
    for _ in range(_MAX_NEWTON):
        act = ~done
        if not act.any():
            break
        every = bool(act.all())
        p_act = psi if every else psi[act]
        if model is None:
            r = residuals(trailer, p_act + 1j * _H, a[act], k[act], side).roll
            step = np.real(r) / (np.imag(r) / _H)
            stop = tol * np.maximum(1.0, np.abs(p_act))
        else:  # exact reduced form of (3.20): P0 + a (kappa Pw + c_kappa Pl); Halley's step
            assert coef is not None
            f, df, d2f = model.equation_d2(coef if every else coef[:, act], side * p_act)
            with np.errstate(divide="ignore", invalid="ignore"):
                newton = f / df
                step = side * newton / (1.0 - 0.5 * newton * d2f / df)
            stop = _CUBIC_STOP_RAD
        step = np.clip(np.where(np.isfinite(step), step, 0.0), -0.05, 0.05)
        small = np.abs(step) <= stop
        if every:
            psi -= step
            done = small
        else:
            psi[act] = p_act - step
            done[np.flatnonzero(act)[small]] = True
    return psi, done


def steady_roll(
    trailer: Trailer, speed_mps: float, radius_m: float, direction: str | int = "left"
) -> SteadyState:
    """Steady roll and inner-wheel load at a speed and radius (scalar convenience)."""
    kappa = 0.0 if math.isinf(radius_m) else 1.0 / radius_m
    accel = speed_mps**2 * kappa
    return solve_steady(
        trailer, lateral_accel_mps2=accel, curvature_per_m=kappa, direction=direction
    )

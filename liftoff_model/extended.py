"""Solvers for the extended model (:mod:`liftoff_model.compliance`): liftoff and steady roll.

Unknowns of a liftoff point: suspension roll ``psi``, tyre roll ``phi_t``, axle shift ``y_t``
and lateral acceleration ``a``; equations: extended (3.20), tyre compatibility, lateral tyre
deflection and ``N_i = 0`` (extended (3.19)).  Newton's method, vectorised over curvature,
with complex-step Jacobians reused while they contract (chord steps), started from the
thesis's rigid solution of the same trailer on a flat road (liquid frozen at its rest
position) with the tyre deflections of its loads.  A rigid direction's unknown (``k_t`` or
``k_y`` infinite) is exactly zero and not iterated.  The thesis's idealisation with fixed
cargo on a banked road keeps the exact trigonometric form of [Li2001]'s equations
(:mod:`liftoff_model.reduced`, fitted for that road): Newton in ``psi`` alone.  Sub-liftoff
steady state: the first three equations with ``a`` given.  Every liftoff point is checked on
the full equations before it is CONVERGED; a steady point too, except on the exact reduced
form (as :func:`~liftoff_model.solve.solve_steady` on a flat road).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .compliance import box_roll_angles, extended_residuals, roll_angles
from .reduced import reduce_model
from .road import FLAT, Road, rigid_bank_ratio, vertical_in_road
from .solve import (
    LiftoffSolution,
    Status,
    _curvature,
    _direction_sign,
    _newton_liftoff_reduced,
    _newton_steady,
    _reduced_accel,
    _residual_scale,
    solve_liftoff,
    solve_steady,
    static_roll_rad,
)
from .trailer import HungCargo, Trailer

Array = Any

_H = 1e-30
_MAX_NEWTON = 60
#: A reused Jacobian is kept while each step is at most this fraction of the previous one.
_CHORD_CONTRACTION = 0.1
#: Steady state: points (sorted by lateral acceleration) sharing one first Jacobian.
_SHARED_JACOBIAN = 32
#: Largest curvature grid whose flat rigid start is cached (a table's is 257 nodes).
_CACHED_START_MAX = 4096


def rigid_counterpart(trailer: Trailer) -> Trailer:
    """The thesis idealisation of ``trailer``: rigid tyres, no lash, liquid frozen at rest.

    Each tank compartment becomes a point mass at the liquid's rest centre of gravity (a hung
    cargo with a zero cord, chapter 5 of [Li2001]).
    """
    frozen = tuple(
        HungCargo(
            weight_n=k.liquid_weight_n / k.compartments,
            long_pos_m=x,
            lat_pos_m=k.lat_pos_m,
            cord_length_m=0.0,
            height_m=k.axis_height_m - k.rest_cg_depth_m,
        )
        for k in trailer.tanks
        for x in k.compartment_long_pos_m()
    )
    return replace(
        trailer,
        tyre_vertical_stiffness_npm=math.inf,
        tyre_lateral_stiffness_npm=math.inf,
        suspension_lash_rad=0.0,
        fifth_wheel_lash_rad=0.0,
        tanks=(),
        hung_cargos=trailer.hung_cargos + frozen,
    )


@functools.lru_cache(maxsize=32)
def _rigid_liftoff(rigid: Trailer, side: int, kappa: bytes) -> LiftoffSolution:
    """The thesis's liftoff on a flat road, the extended solve's start: the same for every
    road, so a table over curvature x bank solves it once per direction (read-only arrays)."""
    sol = solve_liftoff(rigid, curvature_per_m=np.frombuffer(kappa), direction=side)
    for v in vars(sol).values():
        if isinstance(v, np.ndarray):
            v.flags.writeable = False
    return sol


@dataclass(frozen=True)
class ExtendedLiftoff:
    """Liftoff of the extended model at many curvatures, one direction and one road."""

    curvature_per_m: np.ndarray
    direction: int
    road: Road
    speed_mps: np.ndarray
    """Liftoff speed (m/s); inf on a straight road or with NO_LIFTOFF."""
    lateral_accel_mps2: np.ndarray
    """``v^2 / R`` at liftoff (m/s^2)."""
    suspension_roll_rad: np.ndarray
    """Suspension roll ``psi`` of the box about the A-P axis at liftoff (rad), the thesis's."""
    tyre_roll_rad: np.ndarray
    """Tyre roll ``phi_t`` of the whole trailer at liftoff (rad)."""
    shift_m: np.ndarray
    """Lateral tyre deflection of the axle along ``U2`` (m)."""
    box_roll_road_rad: np.ndarray
    """Outward roll of the box relative to the road (rad)."""
    box_roll_gravity_rad: np.ndarray
    """Outward roll of the box relative to gravity (what an IMU reads) (rad)."""
    status: np.ndarray
    iterations: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        """True where the solve converged."""
        return self.status == Status.CONVERGED


@dataclass(frozen=True)
class ExtendedSteady:
    """Steady turn below liftoff in the extended model."""

    suspension_roll_rad: np.ndarray
    """Suspension roll ``psi`` about the A-P axis (rad)."""
    tyre_roll_rad: np.ndarray
    """Tyre roll ``phi_t`` (rad)."""
    box_roll_road_rad: np.ndarray
    """Outward box roll relative to the road (rad)."""
    box_roll_gravity_rad: np.ndarray
    """Outward box roll relative to gravity = road-relative roll minus bank (rad)."""
    inner_wheel_load_n: np.ndarray
    """Inner tyre load (N); negative beyond liftoff (LIFTED)."""
    status: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        """True where converged with the wheels on the ground."""
        return self.status == Status.CONVERGED


def _equations(
    tr: Trailer, x: list[Array], kappa: Array, side: int, road: Road, accel: Array | None
) -> tuple[list[Array], Any]:
    scale = _residual_scale(tr)
    w = tr.total_weight_n
    a = x[3] if accel is None else accel
    # A rigid direction's unknown is exactly zero: passed as None, the rotation is skipped.
    phi = x[1] if not math.isinf(tr.tyre_vertical_stiffness_npm) else None
    shift = x[2] if not math.isinf(tr.tyre_lateral_stiffness_npm) else None
    res = extended_residuals(tr, x[0], phi, shift, a, kappa, side, road)
    eqs = [res.roll / scale, res.compatibility, res.lateral]
    if accel is None:
        eqs.append(res.inner_load_n / w)
    return eqs, res


def _free_unknowns(tr: Trailer, with_accel: bool) -> tuple[int, ...]:
    """The unknowns Newton solves for; a rigid direction's unknown is exactly zero.

    With ``k_t = inf`` the compatibility equation is ``T sin(phi_t) = 0``, with ``k_y = inf``
    the lateral one ``y_t = 0``: those stay at zero and their equations hold exactly.
    """
    free = [0]
    if not math.isinf(tr.tyre_vertical_stiffness_npm):
        free.append(1)
    if not math.isinf(tr.tyre_lateral_stiffness_npm):
        free.append(2)
    if with_accel:
        free.append(3)
    return tuple(free)


def _reducible(tr: Trailer) -> bool:
    """The thesis's idealisation with fixed cargo: exact trigonometric form on any road."""
    return tr.idealised and not tr.hung_cargos


def _newton(
    tr: Trailer, x0: list[np.ndarray], kappa: np.ndarray, side: int, road: Road, accel: Any
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Newton's method with complex-step Jacobians, reused while they contract (chord steps).

    A point's Jacobian is evaluated at its first iteration and again only when its step did
    not shrink by ``_CHORD_CONTRACTION``; in between each iteration costs one real evaluation
    instead of one complex evaluation per unknown.  With ``accel`` given (steady state) the
    first Jacobians are evaluated at one point in ``_SHARED_JACOBIAN`` of nearly equal lateral
    acceleration and shared (a point whose steps then do not contract gets its own).  The root
    does not depend on the Jacobian (only the convergence rate does): every point still stops
    on a step at rounding level.
    """
    x = [np.array(v, dtype=float) for v in x0]
    free = _free_unknowns(tr, accel is None)
    n_u = len(free)
    n = x[0].shape[0]
    done = np.zeros(n, dtype=bool)
    iters = np.zeros(n, dtype=np.int32)
    inv = np.zeros((n, n_u, n_u))  # inverse Jacobian per point
    fresh = np.ones(n, dtype=bool)  # needs a new Jacobian at its next iteration
    last = np.full(n, np.inf)  # size of the previous step (scaled)
    limits = (0.05, 0.05, 0.05, None)
    share = None  # steady state: the first Jacobian shared by points of nearly equal a
    if accel is not None and n >= 4 * _SHARED_JACOBIAN:
        order = np.argsort(accel, kind="stable")
        pick = np.minimum((np.arange(n) // _SHARED_JACOBIAN) * _SHARED_JACOBIAN, n - 1)
        pick = np.minimum(pick + _SHARED_JACOBIAN // 2, n - 1)
        share = np.empty(n, dtype=np.intp)
        share[order] = order[pick]
        fresh[:] = False
        fresh[share] = True
    for _ in range(_MAX_NEWTON):
        act = ~done
        if not act.any():
            break
        xa = [v[act] for v in x]
        k = kappa[act]
        acc_a = None if accel is None else accel[act]
        f0 = np.empty((int(act.sum()), n_u))
        jac_pts = fresh[act]
        if jac_pts.any():
            jac = np.empty((int(jac_pts.sum()), n_u, n_u))
            xj = [v[jac_pts] for v in xa]
            kj = k[jac_pts]
            acc_j = None if acc_a is None else acc_a[jac_pts]
            for j, uj in enumerate(free):
                xc = [v + (1j * _H if i == uj else 0.0) for i, v in enumerate(xj)]
                eqs, _ = _equations(tr, xc, kj, side, road, acc_j)
                for i, ui in enumerate(free):
                    jac[:, i, j] = np.imag(eqs[ui]) / _H
                    f0[jac_pts, i] = np.real(eqs[ui])
            with np.errstate(all="ignore"):
                try:
                    ij = np.linalg.inv(jac)
                except np.linalg.LinAlgError:
                    ij = np.stack([_safe_inv(m) for m in jac])
            idx_j = np.flatnonzero(act)[jac_pts]
            inv[idx_j] = ij
            fresh[idx_j] = False
            if share is not None:  # first iteration: the others take their group's
                inv[:] = inv[share]
                share = None
        if not jac_pts.all():
            rest = ~jac_pts
            xr = [v[rest] for v in xa]
            eqs, _ = _equations(tr, xr, k[rest], side, road, None if acc_a is None else acc_a[rest])
            for i, ui in enumerate(free):
                f0[rest, i] = np.real(eqs[ui])
        with np.errstate(all="ignore"):
            step = np.einsum("nij,nj->ni", inv[act], f0)
        step = np.where(np.isfinite(step), step, 0.0)
        for i, ui in enumerate(free):
            lim = limits[ui]
            s = np.clip(step[:, i], -lim, lim) if lim else step[:, i]
            if lim is None:  # acceleration: at most 20 % per step
                s = np.clip(s, -0.2 * np.abs(xa[ui]) - 1e-3, 0.2 * np.abs(xa[ui]) + 1e-3)
            x[ui][act] = xa[ui] - s
            step[:, i] = s
        iters[act] += 1
        scale = np.maximum(1.0, np.abs(np.stack([xa[u] for u in free], axis=1)))
        size = np.max(np.abs(step) / scale, axis=1)
        idx = np.flatnonzero(act)
        # Converged: a step at rounding level, or a contracting one whose remaining error
        # (at most rate / (1 - rate) of this step, the rate measured on the last two) is.
        with np.errstate(invalid="ignore", divide="ignore"):
            rate = size / last[act]
            left = np.where(
                np.isfinite(last[act]) & (rate <= 0.5), size * rate / (1 - rate), np.inf
            )
        done[idx[(size <= 1e-14) | (left <= 1e-16)]] = True
        fresh[idx[size > _CHORD_CONTRACTION * last[act]]] = True
        last[idx] = size
    return x, done, iters


def _tyre_start(
    tr: Trailer, x: list[np.ndarray], kappa: np.ndarray, side: int, road: Road, accel: Any = None
) -> list[np.ndarray]:
    """Newton's start with the tyre deflections of the start's own tyre forces.

    From rigid tyres (``phi_t = y_t = 0``): ``sin(phi_t) = (N_o - N_i) / (k_t T)`` and
    ``y_t = -F_y / (2 k_y)`` with the loads of the moment balances there (one evaluation).
    """
    free = _free_unknowns(tr, accel is None)
    if 1 not in free and 2 not in free:
        return x
    _, res = _equations(tr, x, kappa, side, road, accel)
    out = list(x)
    if 1 in free:
        sin_t = (res.outer_load_n - res.inner_load_n) / (
            tr.tyre_vertical_stiffness_npm * tr.track_width_m
        )
        out[1] = np.where(np.isfinite(sin_t), np.arcsin(np.clip(sin_t, -0.5, 0.5)), 0.0)
    if 2 in free:
        y_t = -res.lateral_force_n / (2.0 * tr.tyre_lateral_stiffness_npm)
        out[2] = np.where(np.isfinite(y_t), y_t, 0.0)
    return out


def _safe_inv(m: np.ndarray) -> np.ndarray:
    try:
        return np.asarray(np.linalg.inv(m))
    except np.linalg.LinAlgError:
        return np.zeros_like(m)


def solve_liftoff_extended(
    trailer: Trailer,
    *,
    radius_m: Array | None = None,
    curvature_per_m: Array | None = None,
    direction: str | int = "left",
    road: Road = FLAT,
) -> ExtendedLiftoff:
    """Liftoff with tyre compliance, lash, liquid cargo and road bank/grade, many radii at once.

    Exact in its limits: for the thesis idealisation on a flat road it returns the thesis's
    liftoff (tests/model/test_compliance.py, 1e-9 relative).
    """
    side = _direction_sign(direction)
    kappa = _curvature(radius_m, curvature_per_m)
    shape = kappa.shape
    k = kappa.reshape(-1)
    if k.size <= _CACHED_START_MAX:  # a table's grid: the same start for every road
        rigid = _rigid_liftoff(rigid_counterpart(trailer), side, k.tobytes())
    else:
        rigid = solve_liftoff(rigid_counterpart(trailer), curvature_per_m=k, direction=side)
    status = rigid.status.astype(np.int8).copy()
    ok = rigid.converged
    g = trailer.gravity_mps2
    s_thr = rigid.lateral_accel_mps2 / g
    with np.errstate(invalid="ignore"):
        a0 = g * np.where(ok, rigid_bank_ratio(np.where(ok, s_thr, 0.3), road.bank_rad), np.nan)
    psi0 = rigid.roll_rad + trailer.lash_rad
    n = k.size
    out = {key: np.full(n, np.nan) for key in ("psi", "phi", "y", "a", "road", "grav")}
    iters = np.zeros(n, dtype=np.int32)
    if ok.any():
        zeros = np.zeros(int(ok.sum()))
        if _reducible(trailer):  # Newton in psi alone on the exact reduced form of the road
            model = reduce_model(trailer, side, road)
            p, done, it = _newton_liftoff_reduced(model, k[ok], psi0[ok])
            x = [p, zeros, zeros.copy(), _reduced_accel(model, p, k[ok])]
        else:
            start = _tyre_start(trailer, [psi0[ok], zeros, zeros.copy(), a0[ok]], k[ok], side, road)
            x, done, it = _newton(trailer, start, k[ok], side, road, None)
        eqs, res = _equations(trailer, x, k[ok], side, road, None)
        good = done & (x[3] > 0) & np.all([np.abs(e) <= 1e-9 for e in eqs], axis=0)
        idx = np.flatnonzero(ok)
        status[idx[~good]] = Status.NOT_CONVERGED
        rr, rg = box_roll_angles(res, side)
        for key, val in zip(("psi", "phi", "y", "a", "road", "grav"), (*x, rr, rg), strict=True):
            out[key][idx] = np.where(good, val, np.nan)
        iters[idx] = it
    conv = status == Status.CONVERGED
    a = out["a"]
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(k > 0, np.sqrt(a / np.where(k > 0, k, 1.0)), np.inf)
    speed = np.where(conv, speed, np.where(status == Status.NO_LIFTOFF, np.inf, np.nan))
    return ExtendedLiftoff(
        curvature_per_m=kappa,
        direction=side,
        road=road,
        speed_mps=speed.reshape(shape),
        lateral_accel_mps2=a.reshape(shape),
        suspension_roll_rad=out["psi"].reshape(shape),
        tyre_roll_rad=out["phi"].reshape(shape),
        shift_m=out["y"].reshape(shape),
        box_roll_road_rad=out["road"].reshape(shape),
        box_roll_gravity_rad=out["grav"].reshape(shape),
        status=status.reshape(shape),
        iterations=iters.reshape(shape),
    )


def solve_steady_extended(
    trailer: Trailer,
    *,
    lateral_accel_mps2: Array,
    curvature_per_m: Array,
    direction: str | int = "left",
    road: Road = FLAT,
    roll_guess_rad: Array | None = None,
) -> ExtendedSteady:
    """Steady roll below liftoff with tyre roll: suspension, tyre and total box roll.

    The box roll relative to gravity (the IMU's) is tyre roll + suspension roll - bank
    (exactly: measured from the rolled box axis, see :func:`~.compliance.box_roll_angles`).
    """
    side = _direction_sign(direction)
    a, k = np.broadcast_arrays(
        np.asarray(lateral_accel_mps2, dtype=float), np.asarray(curvature_per_m, dtype=float)
    )
    shape = a.shape
    a = a.reshape(-1).copy()
    k = k.reshape(-1).copy()
    zeros = np.zeros(a.shape)
    if _reducible(trailer):
        return _steady_reduced(trailer, a, k, side, road, roll_guess_rad, shape)
    rigid = solve_steady(
        rigid_counterpart(trailer),
        lateral_accel_mps2=a,
        curvature_per_m=k,
        direction=side,
        roll_guess_rad=None if roll_guess_rad is None else np.ravel(roll_guess_rad),
    )
    status = rigid.status.astype(np.int8).copy()
    usable = (status == Status.CONVERGED) | (status == Status.LIFTED)
    base = np.where(usable, rigid.roll_rad, 0.0)
    # With lash the box rests on the outward stop in a turn (psi > lash); where that branch
    # does not exist yet (an inboard offset holds the box on the inward stop), retry there.
    start = [base + trailer.lash_rad * (a > 0), zeros, zeros.copy()]
    x, done, _ = _newton(trailer, _tyre_start(trailer, start, k, side, road, a), k, side, road, a)
    eqs, res = _equations(trailer, x, k, side, road, a)
    good = done & np.all([np.abs(e) <= 1e-9 for e in eqs], axis=0)
    if trailer.lash_rad > 0 and not good.all():
        bad = ~good
        xb, db, _ = _newton(
            trailer,
            [base[bad] - trailer.lash_rad, zeros[bad], zeros[bad].copy()],
            k[bad],
            side,
            road,
            a[bad],
        )
        for i in range(3):
            x[i][bad] = xb[i]
        done[bad] = db
        eqs, res = _equations(trailer, x, k, side, road, a)
        good = done & np.all([np.abs(e) <= 1e-9 for e in eqs], axis=0)
    load = np.real(res.inner_load_n)
    new = np.where(good, Status.CONVERGED, Status.NOT_CONVERGED).astype(np.int8)
    new[good & (load < 0)] = Status.LIFTED
    status = np.where(usable, new, status).astype(np.int8)
    rr, rg = box_roll_angles(res, side)
    return _steady_result(x, rr, rg, load, status, shape)


def _steady_result(
    x: list[np.ndarray],
    rr: np.ndarray,
    rg: np.ndarray,
    load: np.ndarray,
    status: np.ndarray,
    shape: tuple[int, ...],
) -> ExtendedSteady:
    nan = (status != Status.CONVERGED) & (status != Status.LIFTED)

    def out(v: np.ndarray) -> np.ndarray:
        return np.where(nan, np.nan, v).reshape(shape)

    return ExtendedSteady(
        suspension_roll_rad=out(x[0]),
        tyre_roll_rad=out(x[1]),
        box_roll_road_rad=out(rr),
        box_roll_gravity_rad=out(rg),
        inner_wheel_load_n=out(load),
        status=status.reshape(shape),
    )


def _steady_reduced(
    trailer: Trailer,
    a: np.ndarray,
    k: np.ndarray,
    side: int,
    road: Road,
    roll_guess_rad: Array | None,
    shape: tuple[int, ...],
) -> ExtendedSteady:
    """Steady roll of the thesis's idealisation (fixed cargo) on a road, on the reduced form.

    Newton in ``psi`` on the exact trigonometric form of (3.20) for that road; the inner-wheel
    load from the same form of (3.19), as :func:`~liftoff_model.solve.solve_steady` does on a
    flat road with the thesis's equations.  The form is exact (checked when it is fitted,
    :func:`~liftoff_model.reduced.reduce_model`); tests/model/test_banked_table.py compares it
    with the full equations at sampled grid points.
    """
    n = a.size
    try:
        psi0 = static_roll_rad(trailer, side)
    except ValueError:
        nan = np.full(shape, np.nan)
        status = np.full(shape, Status.STATICALLY_UNSTABLE, np.int8)
        return ExtendedSteady(nan, nan, nan, nan, nan, status)
    if roll_guess_rad is None:
        start = np.full(n, psi0)
    else:
        start = np.broadcast_to(np.asarray(roll_guess_rad, float), shape).reshape(-1).copy()
    model = reduce_model(trailer, side, road)
    coef = model.coefficients(a, k)
    psi, done = _newton_steady(trailer, model, start, a, k, side, coef[0])
    theta = side * psi
    cos, sin = np.cos(theta), np.sin(theta)
    roll, lift = model.values(coef, theta, cos, sin)
    good = done & (np.abs(roll) <= 1e-9 * _residual_scale(trailer))
    load = -lift / (side * trailer.kingpin_to_roll_centre_m * trailer.track_width_m)
    status = np.where(good, Status.CONVERGED, Status.NOT_CONVERGED).astype(np.int8)
    status[good & (load < 0)] = Status.LIFTED
    status[k > 2.0 / trailer.kingpin_to_roll_centre_m] = Status.RADIUS_TOO_SMALL
    # The box's up axis R_susp U3, eq. (3.26) (the third column of the Rodrigues matrix).
    n0, n1, n2 = trailer.roll_axis
    one_c = 1.0 - cos
    u3 = (one_c * (n0 * n2) + sin * n1, one_c * (n1 * n2) - sin * n0, cos + one_c * (n2 * n2))
    rr, rg = roll_angles(u3, vertical_in_road(road, side), side)
    zeros = np.zeros(n)
    return _steady_result([psi, zeros], rr, rg, load, status, shape)

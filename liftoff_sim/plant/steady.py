"""Quasi-static liftoff on a constant-radius circle: the plant's counterpart of (3.19)-(3.20).

The tractor drives A on a circle chosen so that the undercarriage's roll centre P runs, in
the zero-slip pose, on the requested radius ``R`` (the thesis's path radius of the
undercarriage): ``R_A = sqrt((R - h_A sin b)^2 + L^2)`` with ``h_A = q + d`` (``b`` = bank).
The tyres then choose P's actual path (slip, off-tracking); the reported radius is P's
measured distance from the circle's centre at liftoff (``v / yaw rate`` is biased while the
slip angle still grows during a ramp), the speed P's horizontal speed.

The lateral acceleration of P is ramped: a cosine rise to ``a1``, a hold, then a slow linear
ramp until a wheel side lifts off.  A coarse pass (0.3 m/s^3 from 1 m/s^2) finds the
neighbourhood; two fine passes start at 90 % of it and 95 % of the first's result and ramp
at ``ramp_rate_mps3`` and half that (a pass that lifts off before its ramp begins, in the
rise's transient, is rerun from 10 % lower).  A ramp's liftoff lags the steady one in
proportion to the rate: the roll mode's lag is ``2 zeta / omega_n`` (0.15 s, loaded
preset), but the trailer's yaw (swing) mode behind the fifth wheel, which must build up the
axle's slip angle, lags ~1 s at 60 m/s (R = 1000 m: +2 % in liftoff lateral acceleration at
0.05 m/s^3, measured).  The reported speed is therefore the Richardson extrapolation
``2 v(r/2) - v(r)`` to a zero rate; both ramp speeds are kept in the result.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from liftoff_model import Trailer

from .config import DriveInput, PlantConfig
from .run import fifth_wheel_height_m, simulate_plant
from .truth import PlantResult, PlantStatus


@dataclass(frozen=True)
class QuasiStaticResult:
    """Liftoff found by slow speed ramps on a circle.

    ``speed_mps`` is P's horizontal speed (forward and slip) at liftoff and
    ``measured_radius_m`` P's distance from the circle's centre, both extrapolated to a zero
    ramp rate from two ramps; ``lateral_accel_mps2 = speed^2 / radius`` (all ``nan``
    without liftoff).  Roll angles are those of the slower ramp at its liftoff.
    """

    radius_m: float
    direction: int
    speed_mps: float
    lateral_accel_mps2: float
    measured_radius_m: float
    ramp_speeds_mps: tuple[float, float] | float
    """Liftoff speeds of the two fine ramps (m/s) that were extrapolated."""
    ramp_rates_mps3: tuple[float, float] | float
    """Their ramp rates (m/s^3)."""
    roll_rad: float
    """Cargo-box roll relative to gravity at liftoff (REP 103, rad)."""
    axis_roll_rad: float
    """Box roll relative to the undercarriage about A-P at liftoff (> 0 right, rad)."""
    liftoff_side: int
    status: PlantStatus
    fine_run: PlantResult | None


#: Cosine rise and hold before a fine ramp (s).
_RISE_S = 8.0
_HOLD_S = 4.0


def _direction_sign(direction: str | int) -> int:
    if direction in ("left", 1):
        return 1
    if direction in ("right", -1):
        return -1
    raise ValueError(f"direction must be 'left' or 'right', got {direction!r}")


def _schedule(
    a1: float, rise_s: float, hold_s: float, rate: float, a_max: float
) -> tuple[Callable[[np.ndarray], np.ndarray], float]:
    """Lateral acceleration of P against time: cosine rise, hold, linear ramp."""

    def accel(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        rise = 0.5 * a1 * (1.0 - np.cos(np.pi * np.clip(t / rise_s, 0.0, 1.0)))
        ramp = rate * np.clip(t - rise_s - hold_s, 0.0, None)
        return np.minimum(rise + ramp, a_max)

    duration = rise_s + hold_s + max(0.0, a_max - a1) / rate
    return accel, duration


def _run_circle(
    trailer: Trailer,
    radius_m: float,
    side: int,
    cfg: PlantConfig,
    a1: float,
    rise_s: float,
    hold_s: float,
    rate: float,
    a_max: float,
) -> PlantResult:
    """One ramp on the circle that puts P (zero-slip) on ``radius_m``."""
    r_a = _a_radius(trailer, radius_m, cfg.bank_rad)
    accel, duration = _schedule(a1, rise_s, hold_s, rate, a_max)

    def speed(t: np.ndarray) -> np.ndarray:
        return r_a * np.sqrt(accel(t) / radius_m)  # omega = sqrt(a / R), v_A = omega R_A

    def kappa(s: np.ndarray) -> np.ndarray:
        return np.full(np.shape(s), side / r_a)

    return simulate_plant(trailer, DriveInput(kappa, speed, duration, settle_s=1.5), cfg)


def _a_radius(trailer: Trailer, radius_m: float, bank_rad: float) -> float:
    """Horizontal radius of A's circle for P on ``radius_m`` in the zero-slip pose (m).

    Inverse of :func:`~liftoff_sim.plant.run.banked_circle`.
    """
    h_a = fifth_wheel_height_m(trailer)
    return math.hypot(radius_m - h_a * math.sin(bank_rad), trailer.kingpin_to_roll_centre_m)


def _at(res: PlantResult, t: float, arr: np.ndarray) -> float:
    return float(np.interp(t, res.t_s, arr))


def quasi_static_liftoff_speed(
    trailer: Trailer,
    radius_m: float,
    direction: str | int = "left",
    plant_config: PlantConfig | None = None,
    *,
    ramp_rate_mps3: float = 0.02,
    max_lateral_accel_mps2: float = 9.0,
) -> QuasiStaticResult:
    """Speed of P at which the inner wheels lift off on a circle of radius ``radius_m``.

    Parameters
    ----------
    trailer, radius_m, direction
        The trailer, P's path radius (m) and ``"left"``/``"right"`` (or +1/-1).
    plant_config
        Plant settings (tyres, bank, time step); default :class:`PlantConfig`.
    ramp_rate_mps3
        Rate of the fine lateral-acceleration ramp (m/s^3).
    max_lateral_accel_mps2
        Give up (``NO_LIFTOFF``) above this lateral acceleration (m/s^2).
    """
    side = _direction_sign(direction)
    cfg = PlantConfig() if plant_config is None else plant_config
    nan = math.nan
    centre = np.array([0.0, side * _a_radius(trailer, radius_m, cfg.bank_rad)])

    def failed(run: PlantResult) -> QuasiStaticResult:
        status = (
            PlantStatus.DIVERGED if run.status == PlantStatus.DIVERGED else (PlantStatus.NO_LIFTOFF)
        )
        return QuasiStaticResult(radius_m, side, nan, nan, nan, nan, nan, nan, nan, 0, status, run)

    coarse = _run_circle(trailer, radius_m, side, cfg, 1.0, 4.0, 1.0, 0.3, max_lateral_accel_mps2)
    if coarse.liftoff_time_s is None:
        return failed(coarse)
    v_c, r_c = _liftoff_point(coarse, centre)
    a_c = v_c * v_c / r_c
    a_top = min(1.1 * a_c, max_lateral_accel_mps2)
    rate = ramp_rate_mps3

    def ramp(a_start: float, rate: float) -> PlantResult:
        # A liftoff before the ramp starts (rise/hold transient) is retried lower.
        for _ in range(3):
            run = _run_circle(trailer, radius_m, side, cfg, a_start, _RISE_S, _HOLD_S, rate, a_top)
            t = run.liftoff_time_s
            if t is None or t >= _RISE_S + _HOLD_S:
                return run
            a_start *= 0.9
        return run

    fine1 = ramp(0.90 * a_c, rate)
    if fine1.liftoff_time_s is None:
        return failed(fine1)
    v1, r1 = _liftoff_point(fine1, centre)
    fine2 = ramp(0.95 * v1 * v1 / r1, rate / 2)
    t = fine2.liftoff_time_s
    if t is None:
        return failed(fine2)
    v2, r2 = _liftoff_point(fine2, centre)
    # Lag ~ rate: Richardson extrapolation of (v, R) to a zero ramp rate.
    v0, r0 = 2.0 * v2 - v1, 2.0 * r2 - r1
    return QuasiStaticResult(
        radius_m=radius_m,
        direction=side,
        speed_mps=v0,
        lateral_accel_mps2=v0 * v0 / r0,
        measured_radius_m=r0,
        ramp_speeds_mps=(v1, v2),
        ramp_rates_mps3=(rate, rate / 2),
        roll_rad=_at(fine2, t, fine2.roll_rad),
        axis_roll_rad=_at(fine2, t, fine2.axis_roll_rad),
        liftoff_side=fine2.liftoff_side,
        status=PlantStatus.LIFTOFF,
        fine_run=fine2,
    )


@dataclass(frozen=True)
class SettledRoll:
    """The plant held on a circle below liftoff: P's settled state, averaged over a window.

    ``speed_mps`` is P's horizontal speed, ``radius_m`` its distance from the circle's
    centre, ``lateral_accel_mps2 = speed^2 / radius``; ``roll_rad`` the outward box roll
    relative to gravity (the IMU's), ``axis_roll_rad`` the outward suspension roll about
    A-P (the thesis's ``psi``), ``roll_spread_rad`` the box roll's max - min over the window
    (small = settled), ``min_inner_load_n`` the inner wheels' least load in it.  ``status``
    is ``OK``, or ``LIFTOFF``/``DIVERGED`` (then the figures are those of the failed run).
    """

    radius_request_m: float
    direction: int
    speed_mps: float
    radius_m: float
    lateral_accel_mps2: float
    roll_rad: float
    axis_roll_rad: float
    roll_spread_rad: float
    min_inner_load_n: float
    status: PlantStatus


def settled_roll(
    trailer: Trailer,
    radius_m: float,
    direction: str | int,
    lateral_accel_mps2: float,
    plant_config: PlantConfig | None = None,
    *,
    rise_s: float = 8.0,
    hold_s: float = 12.0,
    window_s: float = 4.0,
) -> SettledRoll:
    """Hold P's lateral acceleration at ``lateral_accel_mps2`` on the circle of
    :func:`quasi_static_liftoff_speed` (cosine rise over ``rise_s``, hold ``hold_s``) and
    average the last ``window_s`` seconds: the plant's counterpart of the steady roll
    ``psi(v, R)`` of eq. (3.20) [Li2001] (with tyre roll and bank in the extended model).
    """
    side = _direction_sign(direction)
    cfg = PlantConfig() if plant_config is None else plant_config
    centre = np.array([0.0, side * _a_radius(trailer, radius_m, cfg.bank_rad)])
    a = float(lateral_accel_mps2)
    run = _run_circle(trailer, radius_m, side, cfg, a, rise_s, hold_s, 1.0, a)
    w = run.t_s >= run.t_s[-1] - window_s
    v = np.hypot(run.speed_mps, run.lateral_speed_mps)[w]
    pxy = run.roll_centre_xyz_m[w, :2] - centre
    r = np.hypot(pxy[:, 0], pxy[:, 1])
    roll = side * run.roll_rad[w]
    inner = run.left_wheel_load_n if side > 0 else run.right_wheel_load_n
    vm, rm = float(np.mean(v)), float(np.mean(r))
    return SettledRoll(
        radius_request_m=radius_m,
        direction=side,
        speed_mps=vm,
        radius_m=rm,
        lateral_accel_mps2=vm * vm / rm,
        roll_rad=float(np.mean(roll)),
        axis_roll_rad=float(np.mean(side * run.axis_roll_rad[w])),
        roll_spread_rad=float(np.ptp(roll)),
        min_inner_load_n=float(np.min(inner[w])),
        status=run.status,  # OK, LIFTOFF or DIVERGED (simulate_plant's own)
    )


def _liftoff_point(run: PlantResult, centre: np.ndarray) -> tuple[float, float]:
    """P's horizontal speed and distance from the circle's centre at liftoff (m/s, m)."""
    t = run.liftoff_time_s
    assert t is not None
    v = _at(run, t, np.hypot(run.speed_mps, run.lateral_speed_mps))
    pxy = run.roll_centre_xyz_m[:, :2] - centre
    return v, _at(run, t, np.hypot(pxy[:, 0], pxy[:, 1]))

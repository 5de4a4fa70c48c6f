"""Quasi-static liftoff on a constant-radius circle: the plant's counterpart of (3.19)-(3.20).

The tractor drives A on a circle chosen so that the undercarriage's roll centre P runs, in
the zero-slip pose, on the requested radius ``R`` (the thesis's path radius of the
undercarriage): ``R_A = sqrt((R - h_A sin b)^2 + L^2)`` with ``h_A = q + d`` (``b`` = bank).
The tyres then choose P's actual path (slip, off-tracking); the reported radius is the
measured ``v / yaw rate`` of P at liftoff.

The lateral acceleration of P is ramped: a cosine rise to ``a1``, a hold, then a slow linear
ramp until a wheel side lifts off.  A coarse pass (fast ramp from a low ``a1``) finds the
neighbourhood; the fine pass starts at 94 % of it and ramps at ``ramp_rate_mps3``.  The
roll lag of a ramp is about ``2 zeta / omega_n`` (0.15 s for the loaded preset), so
0.02 m/s^3 overestimates the liftoff lateral acceleration by ~0.003 m/s^2 (< 0.1 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from liftoff_model import Trailer

from .build import BankRing
from .config import DriveInput, PlantConfig
from .run import Plant, finish, path_arrays, static_wheel_loads
from .truth import PlantResult, PlantStatus


@dataclass(frozen=True)
class QuasiStaticResult:
    """Liftoff found by a slow speed ramp on a circle.

    ``speed_mps`` is P's horizontal speed at the liftoff time (forward and slip),
    ``lateral_accel_mps2`` = speed x yaw rate there, ``measured_radius_m`` = speed / yaw
    rate (all ``nan`` without liftoff).
    """

    radius_m: float
    direction: int
    speed_mps: float
    lateral_accel_mps2: float
    measured_radius_m: float
    roll_rad: float
    """Cargo-box roll relative to gravity at liftoff (REP 103, rad)."""
    axis_roll_rad: float
    """Box roll relative to the undercarriage about A-P at liftoff (> 0 right, rad)."""
    liftoff_side: int
    status: PlantStatus
    fine_run: PlantResult | None


def _direction_sign(direction: str | int) -> int:
    if direction in ("left", 1):
        return 1
    if direction in ("right", -1):
        return -1
    raise ValueError(f"direction must be 'left' or 'right', got {direction!r}")


def _schedule(a1: float, rise_s: float, hold_s: float, rate: float, a_max: float):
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
    L = trailer.kingpin_to_roll_centre_m
    h_a = trailer.roll_centre_height_m + trailer.fifth_wheel_over_roll_centre_m
    b = cfg.bank_rad
    r_a = math.hypot(radius_m - h_a * math.sin(b), L)
    accel, duration = _schedule(a1, rise_s, hold_s, rate, a_max)

    def speed(t: np.ndarray) -> np.ndarray:
        return r_a * np.sqrt(accel(t) / radius_m)  # omega = sqrt(a / R), v_A = omega R_A

    def kappa(s: np.ndarray) -> np.ndarray:
        return np.full(np.shape(s), side / r_a)

    drive = DriveInput(kappa, speed, duration, settle_s=1.5)
    ring = BankRing((0.0, side * r_a), radius_m, b) if b != 0.0 else None
    plant = Plant(trailer, cfg, ring)
    path = path_arrays(drive, cfg.timestep_s)
    yaw0 = -side * math.asin(L / r_a)
    plant.place(0.0, 0.0, h_a * math.cos(b), yaw0, -side * b)
    plant.hold(drive.settle_s)
    return finish(plant, path, static_wheel_loads(trailer, cfg))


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
    coarse = _run_circle(trailer, radius_m, side, cfg, 1.0, 4.0, 1.0, 0.3, max_lateral_accel_mps2)
    if coarse.liftoff_time_s is None:
        status = (
            PlantStatus.DIVERGED
            if coarse.status == PlantStatus.DIVERGED
            else (PlantStatus.NO_LIFTOFF)
        )
        return QuasiStaticResult(radius_m, side, nan, nan, nan, nan, nan, 0, status, coarse)
    a_c = _at(coarse, coarse.liftoff_time_s, coarse.lateral_accel_mps2) * side
    a1 = 0.94 * a_c
    fine = _run_circle(
        trailer,
        radius_m,
        side,
        cfg,
        a1,
        8.0,
        4.0,
        ramp_rate_mps3,
        min(1.1 * a_c, max_lateral_accel_mps2),
    )
    t = fine.liftoff_time_s
    if t is None:
        return QuasiStaticResult(radius_m, side, nan, nan, nan, nan, nan, 0, fine.status, fine)
    v = _at(fine, t, np.hypot(fine.speed_mps, fine.lateral_speed_mps))
    r = _at(fine, t, fine.yaw_rate_rps)
    return QuasiStaticResult(
        radius_m=radius_m,
        direction=side,
        speed_mps=v,
        lateral_accel_mps2=abs(v * r),
        measured_radius_m=abs(v / r),
        roll_rad=_at(fine, t, fine.roll_rad),
        axis_roll_rad=_at(fine, t, fine.axis_roll_rad),
        liftoff_side=fine.liftoff_side,
        status=PlantStatus.LIFTOFF,
        fine_run=fine,
    )

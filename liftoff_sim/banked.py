"""Quasi-static drives on a banked road: the IMU roll is road roll + box roll, consistently.

The dynamic synthesiser (:func:`liftoff_sim.simulate`) integrates the thesis's flat-road roll
equation (3.13) and has no bank.  This one is quasi-static: at every sample the box is in the
steady state of the extended model on the road's bank (``liftoff_model.solve_steady`` with
``road=Road(bank)``: eq. (3.20) with gravity in the road frame, the box roll relative to
gravity); what an IMU on the box then reads is, REP 103 throughout:

* roll (orientation, relative to gravity) ``phi = phi_road + phi_box``, with the road's roll
  ``phi_road = -side * bank`` (the bank, + = the road falls toward the curve centre, as in
  :mod:`liftoff_model.road`; a left turn, ``side = +1``, falls to the left: REP 103 roll < 0)
  and the model's gravity-relative box roll ``side * psi_g``;
* lateral specific force ``a_y = a_c cos(phi) + g sin(phi)``, ``a_c = v^2 kappa`` the
  horizontal centripetal acceleration (+ = left), gravity's reaction ``g`` up, both
  projected on the rolled y axis;
* yaw rate ``v kappa`` (about the vertical).

Good for slowly varying roads (ramps entered at a steady pace), not for roll transients.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from liftoff_model import solve_steady
from liftoff_model.road import Road
from liftoff_model.trailer import Trailer

__all__ = ["BankedDrive", "quasi_static_drive", "ramp_profile"]

#: Stamp of ``t = 0`` (ns since the epoch), as the dynamic synthesiser's.
START_TIME_NS = 1_700_000_000 * 1_000_000_000
_BANK_STEP_RAD = 5e-4  # banks are grouped to this resolution (0.03 deg) for vectorised solves


@dataclass(frozen=True)
class BankedDrive:
    """Samples of a quasi-static banked drive (arrays of one length; SI, REP 103)."""

    stamp_ns: np.ndarray
    time_s: np.ndarray
    speed_mps: np.ndarray
    curvature_per_m: np.ndarray
    yaw_rate_rps: np.ndarray
    superelevation_rad: np.ndarray
    """Bank of the road for this turn, + = falls toward the curve centre (rad)."""
    road_roll_rad: np.ndarray
    """REP 103 roll of the road surface, + = right side down (rad)."""
    box_roll_road_rad: np.ndarray
    """Box roll relative to the road, REP 103 sign (rad)."""
    imu_roll_rad: np.ndarray
    """IMU roll relative to gravity = road roll + box roll (rad)."""
    lateral_specific_force_mps2: np.ndarray
    """IMU ``linear_acceleration.y`` (m/s^2, + = left)."""


def ramp_profile(
    *,
    entry_s: float,
    transition_s: float,
    radius_m: float,
    bank_rad: float,
    side: int = 1,
) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]:
    """Curvature and superelevation of a ramp: straight and flat until ``entry_s``, then both
    growing linearly for ``transition_s`` (a clothoid with its superelevation run-off) to an
    arc of ``radius_m`` banked by ``bank_rad`` (+ = toward the centre)."""

    def frac(t: np.ndarray) -> np.ndarray:
        return np.clip((np.asarray(t, dtype=float) - entry_s) / transition_s, 0.0, 1.0)

    return (lambda t: side * frac(t) / radius_m), (lambda t: bank_rad * frac(t))


def quasi_static_drive(
    trailer: Trailer,
    *,
    duration_s: float,
    speed_mps: Callable[[np.ndarray], np.ndarray],
    curvature_per_m: Callable[[np.ndarray], np.ndarray],
    superelevation_rad: Callable[[np.ndarray], np.ndarray],
    rate_hz: float = 50.0,
) -> BankedDrive:
    """Sample a drive given speed, signed curvature and superelevation as functions of time.

    Where the curvature is 0 the superelevation must be 0 too (no curve centre to fall
    toward); a crossfall on a straight is not modelled.
    """
    n = round(duration_s * rate_hz) + 1
    t = np.arange(n) / rate_hz
    v = np.asarray(speed_mps(t), dtype=float) * np.ones(n)
    k = np.asarray(curvature_per_m(t), dtype=float) * np.ones(n)
    b = np.asarray(superelevation_rad(t), dtype=float) * np.ones(n)
    if np.any((k == 0.0) & (b != 0.0)):
        raise ValueError("superelevation on a straight (curvature 0): not modelled")
    side = np.where(k >= 0.0, 1, -1)
    a = v * v * np.abs(k)
    psi_g = np.full(n, np.nan)  # outward box roll relative to gravity
    psi_r = np.full(n, np.nan)  # outward box roll relative to the road
    key = np.round(b / _BANK_STEP_RAD).astype(np.int64)
    for sd in (1, -1):
        for kb in np.unique(key[side == sd]):
            m = (side == sd) & (key == kb)
            st = solve_steady(
                trailer,
                lateral_accel_mps2=a[m],
                curvature_per_m=np.abs(k[m]),
                direction=int(sd),
                road=Road(bank_rad=float(kb * _BANK_STEP_RAD)),
            )
            psi_g[m] = st.roll_rad
            psi_r[m] = st.roll_rad + kb * _BANK_STEP_RAD
    bq = key * _BANK_STEP_RAD
    road_roll = -side * bq
    imu_roll = side * psi_g
    a_c = v * v * k
    g = trailer.gravity_mps2
    ay = a_c * np.cos(imu_roll) + g * np.sin(imu_roll)
    frozen = []
    for x in (t, v, k, v * k, bq, road_roll, side * psi_r, imu_roll, ay):
        x = np.ascontiguousarray(x, dtype=float)
        x.flags.writeable = False
        frozen.append(x)
    stamps = START_TIME_NS + np.round(t * 1e9).astype(np.int64)
    stamps.flags.writeable = False
    return BankedDrive(stamps, *frozen)

"""Issue 11's open question: can the roll response tell the box weight from the CG height?

Run: ``.venv/bin/python -m benchmarks.roll_frequency`` (~90 s, four 5-minute plant drives)

The steady roll fixes only the roll moment (weight x CG height over the roll axis): the
calibration, given the configured weight, fits the 60 % / 120 % boxes with a wrong height
(liftoff speed +16.6 % / -6.0 %, benchmarks/calibration.py).  Here each of the two load cases
and its *look-alike* (the configured weight at the height that gives the same steady roll,
eq. (3.20) [Li2001] at 2 m/s^2, R = 100 m) drives the ordinary mixed drive of
:func:`benchmarks.calibration.mixed_drive` on the plant (realistic tyres); a second-order
roll response ``phi'' + 2 zeta w phi' + w^2 phi = w^2 G a_y + bias`` (``a_y = v * yaw rate``
from the sensors, the IMU roll) is least-squares fitted to the whole drive.  If the fitted
frequencies of a case and its look-alike differ by many standard errors, the roll dynamics
carry the weight and an estimator can use them (it then needs a dynamic model of the
compliant trailer that predicts the *fitted* frequency: the thesis model's rigid-tyre roll
mode, ``liftoff_model.dynamics.roll_dynamics``, is printed beside it and does not match).

Measured 2026-12-18::

    weight60%  true        model 0.766 Hz  fitted 0.944 +- 0.016 Hz  zeta 0.93
    weight60%  look-alike  model 0.676 Hz  fitted 0.626 +- 0.003 Hz  zeta 0.73
    weight120% true        model 0.492 Hz  fitted 0.438 +- 0.001 Hz  zeta 0.59
    weight120% look-alike  model 0.501 Hz  fitted 0.462 +- 0.001 Hz  zeta 0.60

Separation: 19 and 18 standard errors (-33.7 % and +5.5 %).  The least-squares errors assume
white residuals; other drives (``mixed_drive`` seeds 1, 2) repeat the 120 % pair at
0.441/0.462 and 0.438/0.461 Hz (+4.6, +5.3 %): the spread between drives is < 1 %, the
separation 5 %.  The fitted damping is the plant's, not a known constant.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import brentq, least_squares
from scipy.signal import lsim

import liftoff_model as lm
from benchmarks.calibration import CASES, CONFIGURED, mixed_drive
from liftoff_model.dynamics import roll_dynamics
from liftoff_sim.plant import PlantConfig, plant_sensor_samples, simulate_plant
from liftoff_sim.sensors import roll_from_quaternion
from liftoff_warning.calibration import trailer_with

GRID_S = 0.01


def steady_roll_rad(tr: lm.Trailer) -> float:
    """Steady roll at 2 m/s^2 on R = 100 m (eq. (3.20) [Li2001])."""
    st = lm.solve_steady(tr, lateral_accel_mps2=np.array([2.0]), curvature_per_m=np.array([0.01]))
    return float(st.roll_rad[0])


def look_alike(true: lm.Trailer, base: lm.Trailer) -> lm.Trailer:
    """The configured box weight at the CG height with ``true``'s steady roll."""
    target = steady_roll_rad(true)

    def gap(h: float) -> float:
        return steady_roll_rad(trailer_with(base, h, 0.0, base.box_weight_n)) - target

    return trailer_with(base, brentq(gap, 0.0, 3.0), 0.0, base.box_weight_n)


def plant_roll_drive(
    tr: lm.Trailer, cfg: PlantConfig, source: str = "yaw", seed: int = 0, grid_s: float = GRID_S
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mixed drive on the plant: ``(grid s, lateral acceleration, IMU roll)`` on the grid.

    ``source`` ``yaw``: ``v * yaw rate`` from the sensors; ``accel``: the box's lateral
    acceleration, the IMU's specific force plus gravity's share ``g sin(roll)`` (REP 103).
    """
    res = simulate_plant(tr, mixed_drive(tr, 10, seed), cfg)
    sp, imu = plant_sensor_samples(res, seed=seed)
    t = (imu.stamp_ns - imu.stamp_ns[0]) * 1e-9
    roll = roll_from_quaternion(np.asarray(imu.orientation_xyzw))
    if source == "yaw":
        speed = np.interp(imu.stamp_ns, sp.stamp_ns, sp.linear_x_mps)
        accel = speed * np.asarray(imu.angular_velocity_rps)[:, 2]  # REP 103: + = left
    else:
        accel = np.asarray(imu.linear_acceleration_mps2)[:, 1] - tr.gravity_mps2 * np.sin(roll)
    grid = np.arange(0.0, t[-1], grid_s)
    return grid, np.interp(grid, t, accel), np.interp(grid, t, roll)


def fitted_roll_mode(tr: lm.Trailer, seed: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """(frequency Hz, damping ratio, gain rad/(m/s^2), bias rad), their standard errors, rms."""
    grid, a, r = plant_roll_drive(tr, PlantConfig.realistic(), "yaw", seed)

    def residual(p: np.ndarray) -> np.ndarray:
        f, zeta, gain, bias = p
        wn = 2.0 * math.pi * f
        _, y, _ = lsim(([gain * wn * wn], [1.0, 2.0 * zeta * wn, wn * wn]), a, grid)
        return np.asarray(y) + bias - r

    sol = least_squares(
        residual, [0.6, 0.3, 0.02, 0.0], bounds=([0.2, 0.02, -1.0, -0.1], [3.0, 2.0, 1.0, 0.1])
    )
    cov = np.linalg.inv(sol.jac.T @ sol.jac) * float(np.mean(sol.fun**2))
    return sol.x, np.sqrt(np.diag(cov)), float(np.sqrt(np.mean(sol.fun**2)))


def main() -> int:
    base = lm.load_trailer(CONFIGURED)
    for case in (c for c in CASES if c.weight_factor != 1.0):
        true = case.trailer(base)
        fits = {}
        for label, tr in (("true", true), ("look-alike", look_alike(true, base))):
            t0 = time.perf_counter()
            p, se, rms = fitted_roll_mode(tr)
            fits[label] = (p[0], se[0])
            print(
                f"{case.name:<11} {label:<10} h {tr.cg_height_m:.3f} m  model "
                f"{roll_dynamics(tr).natural_frequency_hz:.3f} Hz  fitted {p[0]:.3f} +- "
                f"{se[0]:.3f} Hz  zeta {p[1]:.2f}  gain {p[2]:.4f} rad/(m/s^2)  rms "
                f"{math.degrees(rms):.3f} deg  ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
        (f1, s1), (f2, s2) = fits["true"], fits["look-alike"]
        print(
            f"{case.name:<11} separation {abs(f1 - f2) / math.hypot(s1, s2):.0f} standard "
            f"errors ({100 * (f2 / f1 - 1):+.1f} %)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

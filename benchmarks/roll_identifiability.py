"""Issue 11's last question: does the roll response carry the box weight?

Run: ``.venv/bin/python -m benchmarks.roll_identifiability [--input accel|yaw]`` (~5 min:
four 5-minute plant drives and 56 output-error fits)

The steady roll fixes the roll moment (weight x CG height), not the weight; the calibration
needs the weight to about 10 % for the liftoff speed to be within 5 % (the 60 % box is
+16.6 % with the configured weight).  ``benchmarks/roll_frequency.py`` showed that a one-mode
fit's frequency differs between a load and its look-alike (the configured weight at the CG
height with the same steady roll), but no one-mode model predicts that frequency.  Here a
physical model does: :func:`liftoff_model.roll_modes.linear_roll_model` (box on its hinge,
trailer on its tyres; steady gain within 0.5 % of the extended model and of the plant).  For
each weight factor ``f`` on a grid, the CG height, the hinge and tyre dampings (unknown to a
user: the plant's hinge damping scales with the load) and a roll bias are fitted to the whole
drive's IMU roll.  The input is the box's lateral acceleration, ``--input accel`` (default):
the IMU's lateral specific force plus gravity's share ``g sin(roll)``; or ``--input yaw``:
``v * yaw rate``, which misses the trailer's sideslip rate in curve entries (with the
plant's own dampings the model's residual on the 120 % drive is 0.36 deg from ``yaw``,
0.13 deg from ``accel``).

Two data sets per load: the **plant** drive (MuJoCo, realistic tyres, the sensors' noise),
and a **model** drive: the linear model itself at the true load and the plant's dampings,
driven by the same input, plus white roll noise of the IMU's 0.002 rad (no model error: the
best case).  ``chi2`` is the white-noise profile statistic ``N (rms_f^2 - rms_min^2) /
rms_min^2`` (3.84 = 95 %); ``dv`` the liftoff speed at R = 100 m (rigid model) of the
profile's trailer against the true one's.

Measured 2026-12-18 (``mixed_drive`` seed 0; f at the profile's minimum, its dv, and the f
range with chi2 < 3.84):

    ===================== ========================== ========================== ===========
    load (true f)         model drive (accel)        plant drive (accel)        plant (yaw)
    ===================== ========================== ========================== ===========
    60 % (0.6)            0.7 (+4.9 %), 0.6-0.7      0.7 (+4.9 %), 0.5-0.7      0.6
    60 % look-alike (1)   1.0 (0 %), 1.0             1.2 (+5.2 %), 1.2          1.2
    120 % (1.2)           1.2 (0 %), 0.85-1.2        1.0 (-6.4 %), 1.0          0.5
    120 % look-alike (1)  1.0 (0 %), 0.85-1.0        1.0 (+0.1 %), 1.0          0.5
    ===================== ========================== ========================== ===========

So the information is there: on the model's own drives the weight comes out within the 5 %
in speed.  On the plant, with the ``accel`` input, the light box comes to +4.9 % (the
configured weight gives +16.6 %), but the 120 % box to -6.4 % (configured: -6.0 %) and a
correctly weighted box with a higher CG (the 60 % look-alike) to +5.2 % (configured: 0):
the fitted weight is biased by up to 20 % by what the linear model leaves out (the residual
at the true load is 0.118 deg against 0.114 on the model drive; the white-noise chi2 says
the plant's true weight is excluded).  Tried and worse: moving the box's roll-induced
lateral acceleration at the IMU out of the input (``a_frame = a_imu - l . q''``) drives every
fit to f >= 1.2.  Not adopted in the calibration: a 20 % weight bias is what the configured
weight already gives for the worst case.  Until a better model, the weight needs a
measurement (the axle-load input, ``CalibrationService.on_axle_load``).

Tried beyond this file (scratch experiments of 2026-12-18, on the 120 % drive; the numbers
for the next attempt): (1) the trailer's yaw ``beta`` about A as a fourth coordinate with the
plant's tyre slip, ``F = C [beta - G . q' / v + L omega / v]``, ``C = c_alpha N_rear``
(``c_alpha = 8 /rad``, ``liftoff_sim/plant/tyre.py``), ``G = (d + q, 0, 0, -L)`` the contacts'
lever in ``(alpha, gamma, theta, beta)``: a speed-dependent roll damping ``C (d + q)^2 / v``
(1.3e5 N m s/rad at 20 m/s, the hinge's size) and, where the contacts stick, a roll about the
line from A to the ground under P that yaws the trailer by 0.1 rad per rad (its yaw inertia
about A is 48 times its roll inertia); simulated per 0.25 m/s speed bin, input the tractor
path's yaw rate and its derivative; (2) on top, the extended model's steady roll as a static
input nonlinearity.  Fitted to the plant's *noise-free* box roll ((1)+(2), grid as above),
the best f is 0.5 for the 60 % box, 1.0 for its look-alike, 1.0 for the 120 % box and 0.85
for its look-alike: 0-17 % low (liftoff speed 0 to -6.4 %, on the safe side), the residual
0.003-0.011 deg rms, e.g. 0.004 deg at f = 1.0 against 0.014 deg at the true 1.2: the model
error left is small, but it lies along the weight's direction.  (The tractor's yaw rate is
not one of the node's inputs; a trailer-only estimator would have less.)  The roll response
does not give the weight to the 10 % the liftoff speed needs without a model of the trailer
exact to thousandths of a degree; a real trailer's suspension (leaf springs, friction, bushings) is
far from that, so the axle-load reading is the way (as trailer EBS units do).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import lsim

import liftoff_model as lm
from benchmarks.calibration import CASES, CONFIGURED
from benchmarks.roll_frequency import look_alike, plant_roll_drive
from liftoff_model.roll_modes import linear_roll_model
from liftoff_sim.plant import PlantConfig
from liftoff_sim.plant.build import roll_damping
from liftoff_sim.sensors import SensorSpec
from liftoff_warning.calibration import trailer_with

GRID_S = 0.04
WEIGHT_FACTORS = (0.5, 0.6, 0.7, 0.85, 1.0, 1.2, 1.4)
RADIUS_M = 100.0


@dataclass(frozen=True)
class Drive:
    """A drive on the fit grid: input lateral acceleration and the measured roll."""

    t_s: np.ndarray
    accel_mps2: np.ndarray
    roll_rad: np.ndarray


@dataclass(frozen=True)
class ProfilePoint:
    weight_factor: float
    cg_height_m: float
    rms_rad: float
    liftoff_speed_mps: float


def plant_drive(tr: lm.Trailer, cfg: PlantConfig, source: str, seed: int = 0) -> Drive:
    return Drive(*plant_roll_drive(tr, cfg, source, seed, GRID_S))


def response(
    base: lm.Trailer, f: float, h: float, c_hinge: float, c_tyre: float, drive: Drive, k_t: float
) -> np.ndarray:
    tr = trailer_with(base, h, 0.0, f * base.box_weight_n)
    m = linear_roll_model(
        tr,
        tyre_stiffness_n_per_m=k_t,
        tyre_damping_ns_per_m=c_tyre,
        hinge_damping_nms_per_rad=c_hinge,
    )
    _, y, _ = lsim(m.state_space(), drive.accel_mps2, drive.t_s)
    return np.asarray(y)


def profile(base: lm.Trailer, drive: Drive, k_t: float) -> list[ProfilePoint]:
    """Best fit of (h, hinge damping, tyre damping, bias) at each weight factor."""
    out = []
    for f in WEIGHT_FACTORS:

        def residual(p: np.ndarray, f: float = f) -> np.ndarray:
            h, ch, ct, bias = p
            y = response(base, f, h, ch * 1e4, ct * 1e4, drive, k_t)
            return y + bias - drive.roll_rad

        sol = least_squares(
            residual,
            [0.5, 10.0, 3.0, 0.0],
            bounds=([0.0, 0.1, 0.1, -0.05], [3.0, 100.0, 100.0, 0.05]),
            x_scale=[0.1, 1.0, 1.0, 0.001],
        )
        tr = trailer_with(base, sol.x[0], 0.0, f * base.box_weight_n)
        out.append(
            ProfilePoint(
                f,
                float(sol.x[0]),
                float(np.sqrt(np.mean(sol.fun**2))),
                lm.liftoff(tr, RADIUS_M, "left").speed_mps,
            )
        )
    return out


def report(label: str, true: lm.Trailer, base: lm.Trailer, prof: list[ProfilePoint], n: int):
    v_true = lm.liftoff(true, RADIUS_M, "left").speed_mps
    best = min(p.rms_rad for p in prof)
    print(f"{label}  (true f {true.box_weight_n / base.box_weight_n:.2f}, N {n})")
    for p in prof:
        chi2 = n * (p.rms_rad**2 - best**2) / best**2
        print(
            f"    f {p.weight_factor:4.2f}  h {p.cg_height_m:5.2f} m  rms "
            f"{math.degrees(p.rms_rad):.5f} deg  chi2 {chi2:7.1f}  dv "
            f"{100 * (p.liftoff_speed_mps / v_true - 1):+6.1f} %",
            flush=True,
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="roll_identifiability", description=__doc__.split("\n")[0])
    ap.add_argument("--input", choices=("accel", "yaw"), default="accel")
    args = ap.parse_args(argv)
    base = lm.load_trailer(CONFIGURED)
    cfg = PlantConfig.realistic()
    k_t = float(cfg.tyre_vertical_stiffness_n_per_m or 0.0)
    noise = SensorSpec().orientation_noise_rad
    rng = np.random.default_rng(0)
    for case in (c for c in CASES if c.weight_factor != 1.0):
        true = case.trailer(base)
        for label, tr in ((case.name, true), (f"{case.name} look-alike", look_alike(true, base))):
            t0 = time.perf_counter()
            drive = plant_drive(tr, cfg, args.input)
            report(f"plant {label}", tr, base, profile(base, drive, k_t), drive.t_s.size)
            f = tr.box_weight_n / base.box_weight_n
            y = response(
                base,
                f,
                tr.cg_height_m,
                roll_damping(tr, cfg),
                cfg.tyre_damping_ns_per_m,
                drive,
                k_t,
            )
            model = Drive(drive.t_s, drive.accel_mps2, y + rng.normal(0.0, noise, y.size))
            report(f"model {label}", tr, base, profile(base, model, k_t), drive.t_s.size)
            print(f"    ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

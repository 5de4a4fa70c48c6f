"""Proof of the online calibration (issue 11) on MuJoCo plant drives.

Run: ``.venv/bin/python -m benchmarks.calibration [--quick]``

Each load case is a trailer the configuration (``thesis-loaded``) does not know; the plant
(:func:`liftoff_sim.plant.simulate_plant`, realistic tyres) drives ~5 minutes of ordinary
mixed driving (alternating left and right curves of 150-600 m at 0.45-0.65 of the true
liftoff lateral acceleration, straights with speed changes between them, a stop at the
start); its speed and IMU samples go through the monitor and the calibration exactly as
in the node.  The truth is the plant's quasi-static liftoff speed at R = 100 m
(:func:`quasi_static_liftoff_speed`, realistic tyres): the rigid model of the true trailer
is 1-8 % off it (tyre compliance), so the model is not used as the truth.

Measured (2026-12-17, one case per run, 90-180 s each on the shared 2-core machine), error of
the calibrated liftoff speed at R = 100 m against the plant truth, advise mode::

    case            truth (m/s)   uncalibrated   4 curves (~130 s)   10 curves (~290 s)
    cg+0.3m             15.852        +21.31 %          +0.86 %             +0.82 %
    cg+0.8m             12.002        +60.22 %          +1.26 %             +1.20 %
    offset+0.1m L/R  20.68/16.60   -7.00/+15.83 %   +1.62/-3.10 %       +1.62/-3.10 %
    weight60%           20.190         -4.76 %         +16.6 %             +16.59 %
    weight120%          18.103         +6.23 %          -6.0 %              -5.95 %
    --known-weight:
    weight60%                                           +0.3 %              +0.29 %
    weight120%                                          +0.5 %              +0.47 %
    --axle-load (the plant's static wheel loads, 3 % noise, 10 Hz):
    weight60%                                           +0.52 %             +0.50 %
    weight120%                                          +0.72 %             +0.62 %

Confident (half-width <= 5 %) from the 4th curve in every case (0.5-2.1 % half-width).
Without a measured weight only W_C x h is learned (see liftoff_warning.calibration.estimator).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

import liftoff_model as lm
from liftoff_model.trailer import Trailer
from liftoff_sim.plant import (
    DriveInput,
    PlantConfig,
    PlantResult,
    plant_sensor_samples,
    quasi_static_liftoff_speed,
    simulate_plant,
    static_wheel_loads,
)
from liftoff_sim.sensors import roll_from_quaternion
from liftoff_warning.calibration import CalibrationParams, CalibrationState, trailer_with
from liftoff_warning.monitor import Evaluation, LiftoffMonitor
from liftoff_warning.service import CalibrationMode, CalibrationService

CONFIGURED = "thesis-loaded"


@dataclass(frozen=True)
class LoadCase:
    name: str
    dh_m: float = 0.0
    weight_factor: float = 1.0
    cg_lat_m: float = 0.0

    def trailer(self, base: Trailer) -> Trailer:
        w = base.box_weight_n * self.weight_factor
        tr = trailer_with(base, base.cg_height_m + self.dh_m, self.cg_lat_m, w)
        return lm.config.with_values(tr, name=f"true {self.name}")


CASES = (
    LoadCase("cg+0.3m", dh_m=0.3),
    LoadCase("cg+0.8m", dh_m=0.8),
    LoadCase("weight60%", weight_factor=0.6),
    LoadCase("weight120%", weight_factor=1.2),
    LoadCase("offset+0.1m", cg_lat_m=0.1),
)


def mixed_drive(
    true: Trailer,
    n_curves: int = 10,
    seed: int = 0,
    accel_ratio: tuple[float, float] = (0.45, 0.65),
) -> DriveInput:
    """Alternating curves and straights at ordinary severity for ``true``."""
    rng = np.random.default_rng(seed)
    ds = 1.0
    kap: list[float] = []
    vel: list[float] = []
    v_prev = 0.0
    clo = 40.0
    for i in range(n_curves):
        radius = float(rng.uniform(150.0, 600.0))
        side = 1 if i % 2 == 0 else -1
        a_lift = lm.liftoff(true, radius, "left" if side > 0 else "right").lateral_accel_mps2
        ratio = float(rng.uniform(*accel_ratio))
        v = min(math.sqrt(ratio * a_lift * radius), 27.0)
        straight = max(150.0, abs(v * v - v_prev * v_prev) / (2 * 0.8) + 80.0)
        ns = int(straight / ds)
        ramp = np.sqrt(
            np.clip(np.linspace(v_prev**2, v * v, max(1, int((straight - 60.0) / ds))), 0, None)
        )
        vs = np.concatenate([ramp, np.full(ns - ramp.size, v)])
        kap += [0.0] * ns
        vel += vs.tolist()
        arc_len = float(rng.uniform(10.0, 16.0)) * v  # 10-16 s in the curve
        nc = int(clo / ds)
        kap += list(np.linspace(0, side / radius, nc))
        kap += [side / radius] * int(arc_len / ds)
        kap += list(np.linspace(side / radius, 0, nc))
        vel += [v] * (2 * nc + int(arc_len / ds))
        v_prev = v
    nend = 200
    kap += [0.0] * nend
    vel += list(np.linspace(v_prev, v_prev * 0.9, nend))
    s = np.arange(len(kap)) * ds
    k_arr, v_arr = np.array(kap), np.maximum(np.array(vel), 0.5)
    t_of_s = np.concatenate([[0.0], np.cumsum(ds / v_arr[:-1])])

    def curvature(x: np.ndarray) -> np.ndarray:
        return np.interp(x, s, k_arr)

    def speed(t: np.ndarray) -> np.ndarray:
        return np.interp(t, t_of_s, v_arr)

    return DriveInput(curvature, speed, float(t_of_s[-1]))


@dataclass(frozen=True)
class PlantDrive:
    """A plant run and its sensor samples as the monitor takes them, in stamp order."""

    result: PlantResult
    samples: tuple[tuple[float, int, float, float], ...]
    """``(stamp s, 0 = speed / 1 = IMU, speed or yaw rate, roll)``."""


def plant_drive(true: Trailer, drive: DriveInput, seed: int = 0) -> PlantDrive:
    """Run ``drive`` on the plant (realistic tyres) and order its speed and IMU samples."""
    res = simulate_plant(true, drive, PlantConfig.realistic())
    sp, imu = plant_sensor_samples(res, seed=seed)
    roll = roll_from_quaternion(np.asarray(imu.orientation_xyzw)).tolist()
    out = [
        (t * 1e-9, 0, v, math.nan)
        for t, v in zip(sp.stamp_ns.tolist(), sp.linear_x_mps.tolist(), strict=True)
    ]
    w = np.asarray(imu.angular_velocity_rps)[:, 2].tolist()
    out += [(t * 1e-9, 1, wz, r) for t, wz, r in zip(imu.stamp_ns.tolist(), w, roll, strict=True)]
    out.sort(key=lambda s: (s[0], s[1]))
    return PlantDrive(res, tuple(out))


def feed(monitor: LiftoffMonitor, drive: PlantDrive) -> Iterator[Evaluation]:
    """``drive``'s samples through ``monitor``, in stamp order."""
    for t, kind, value, roll in drive.samples:
        yield monitor.on_speed(t, value) if kind == 0 else monitor.on_imu(t, value, roll)


def evaluations(
    true: Trailer, drive: DriveInput, monitor: LiftoffMonitor, seed: int = 0
) -> Iterator[Evaluation]:
    """The plant's sensor samples through ``monitor``, in stamp order."""
    yield from feed(monitor, plant_drive(true, drive, seed))


def run_case(
    case: LoadCase,
    n_curves: int,
    seed: int = 0,
    known_weight: bool = False,
    axle_load: bool = False,
    mode: CalibrationMode = CalibrationMode.ADVISE,
) -> dict[str, object]:
    """Drive and calibrate; ``history`` holds every estimate, ``applied`` the last table the
    service swapped in (``apply`` mode: into the monitor as well, as the node does) or None.

    ``axle_load``: the axle-load input (``CalibrationService.on_axle_load``) at 10 Hz, the
    plant's own static rear wheel loads (both sides, at rest on a level road) with 3 % noise
    (bumps, braking), as a trailer EBS would report them.
    """
    base = lm.load_trailer(CONFIGURED)
    true = case.trailer(base)
    drive = mixed_drive(true, n_curves, seed)
    mon = LiftoffMonitor(lm.build_table(base))
    svc = CalibrationService(
        base,
        mode,
        params=CalibrationParams(
            roll_bias_rad=ROLL_BIAS_RAD,
            known_box_weight_n=true.box_weight_n if known_weight else None,
        ),
    )
    history = []
    t_start = None
    n_axle = sum(static_wheel_loads(true, PlantConfig.realistic())) if axle_load else math.nan
    rng = np.random.default_rng(seed + 17)
    next_axle = -math.inf
    applied = None
    for ev in evaluations(true, drive, mon, seed):
        if t_start is None:
            t_start = ev.stamp_s
        if axle_load and ev.stamp_s >= next_axle:
            next_axle = ev.stamp_s + 0.1
            est = svc.on_axle_load(ev.stamp_s, n_axle * (1 + 0.03 * rng.standard_normal()))
            if est is not None:
                history.append((ev.stamp_s - t_start, est))
        est = svc.on_evaluation(ev)
        if est is not None:
            history.append((ev.stamp_s - t_start, est))
        table = svc.take_table()
        if table is not None:
            applied = table
            mon.set_table(table)
    return {
        "case": case,
        "true": true,
        "drive_s": drive.duration_s,
        "history": history,
        "applied": applied,
    }


#: The plant's IMU orientation bias on roll (SensorSpec default), known from commissioning.
ROLL_BIAS_RAD = 0.0017


def truth_speeds(true: Trailer, dirs: tuple[str, ...]) -> dict[str, float]:
    cfg = PlantConfig.realistic()
    return {d: quasi_static_liftoff_speed(true, 100.0, d, cfg).speed_mps for d in dirs}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="two cases, 6 curves")
    ap.add_argument("--case", action="append", default=[])
    ap.add_argument("--known-weight", action="store_true", help="give the true box weight")
    ap.add_argument(
        "--axle-load", action="store_true", help="the axle-load input (the plant's static load)"
    )
    args = ap.parse_args()
    base = lm.load_trailer(CONFIGURED)
    cases = [c for c in CASES if not args.case or c.name in args.case]
    if args.quick:
        cases = cases[:1] + cases[-1:]
    n_curves = 6 if args.quick else 12
    for case in cases:
        t0 = time.perf_counter()
        out = run_case(case, n_curves, known_weight=args.known_weight, axle_load=args.axle_load)
        true = out["true"]
        assert isinstance(true, Trailer)
        dirs = ("left", "right") if case.cg_lat_m else ("left",)
        truth = truth_speeds(true, dirs)
        model_true = {d: lm.liftoff(true, 100.0, d).speed_mps for d in dirs}
        cfg_v = {d: lm.liftoff(base, 100.0, d).speed_mps for d in dirs}
        print(f"== {case.name}: drive {out['drive_s']:.0f} s, run {time.perf_counter() - t0:.0f} s")
        for d in dirs:
            print(
                f"   {d}: plant truth {truth[d]:.3f} m/s, model of the true trailer "
                f"{model_true[d]:.3f} ({100 * (model_true[d] / truth[d] - 1):+.2f} %), "
                f"uncalibrated {cfg_v[d]:.3f} ({100 * (cfg_v[d] / truth[d] - 1):+.2f} %)"
            )
        first5 = None
        hist = out["history"]
        assert isinstance(hist, list)
        for t, est in hist:
            errs = [
                est.figure(100.0, 1 if d == "left" else -1).speed_mps / truth[d] - 1 for d in dirs
            ]
            ok = all(abs(e) <= 0.05 for e in errs)
            if ok and first5 is None and est.state != CalibrationState.LEARNING:
                first5 = (t, est.curves_used)
            print(
                f"   t {t:6.1f} s  curves {est.curves_used:2d} segs {est.segments_used:2d} "
                f"{est.state.name:9s} h {est.cg_height_m:.3f} t {est.cg_lat_m:+.3f} "
                f"hw {100 * est.max_half_width_ratio:5.2f} %  err "
                + " ".join(f"{100 * e:+.2f} %" for e in errs)
            )
        print(f"   within 5 % and not learning from: {first5}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Fidelity beyond the rigid idealisation: rigid vs extended model, and the independent checks.

Run: ``python -m benchmarks.fidelity`` (``--json`` for machine-readable output).  Prints

1. the rigid limit: extended model with rigid tyres, no lash, flat road vs the thesis solver
   (max relative error in liftoff speed and roll; all presets, both directions, R 15 m..5 km);
2. the single-roll-plane limit: 3-D model vs an independent nonlinear single-plane compliant
   static-roll model and its linearised textbook form (Gillespie ch. 9; fidelity notes);
3. the free-surface geometry: closed form vs the naval correction ``w^3 / (12 A)``;
4. the table: rigid vs extended liftoff speed on compliant trailers, bank -2 %..+8 %, both
   directions.

:func:`plant_comparison` is the hook for the MuJoCo plant (added elsewhere): it takes a callable
returning the plant's liftoff speed; nothing here imports mujoco.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.optimize import fsolve

from liftoff_model import load_trailer, solve_liftoff
from liftoff_model.extended import rigid_counterpart, solve_liftoff_extended
from liftoff_model.liquid import Tank, free_surface_rise_m, liquid_cg_offset
from liftoff_model.road import Road, parse_angle
from liftoff_model.trailer import Trailer

G = 9.80665
THESIS_PRESETS = ("thesis-loaded", "thesis-unloaded", "thesis-partial", "thesis-hung-cargo")
BANKS = ("-2%", "0%", "2%", "4%", "6%", "8%")
RADII = (30.0, 100.0, 400.0)


# -- independent single-roll-plane model -----
def single_plane_liftoff_g(
    track: float,
    cg_height: float,
    roll_centre_height: float,
    weight: float,
    k_tyre_side: float,
    k_roll: float,
    k_lat_side: float = math.inf,
    lash: float = 0.0,
    crown: float = 0.0,
) -> float:
    """Independent single-roll-plane static-roll model at inner-wheel liftoff (a_y / g).

    Plane (y outward, z up).  Tyre roll phi_t about the ground point under the axle centre:
    at liftoff the outer tyres carry W, T sin(phi_t) = W / k_t.  The roll centre P is at
    R(phi_t) (0, h_r); the CG at P + R(phi_t + phi_s) (0, h - h_r), shifted outward by the
    lateral tyre deflection W (a/g) / (2 k_y).  Suspension: K_s (phi_s - lash) = moment of
    gravity and the outward inertial force about P.  Liftoff: moment about the outer contact,
    which for a round tread of radius ``crown`` sits under the crown's centre: the wheel-plane
    point ``R(phi_t) (T/2, 0)`` moved outward by ``crown sin(phi_t)``.
    """
    phi_t = math.asin(weight / (k_tyre_side * track)) if math.isfinite(k_tyre_side) else 0.0
    hc = cg_height - roll_centre_height

    def rot(phi: float, y: float, z: float) -> tuple[float, float]:
        return y * math.cos(phi) + z * math.sin(phi), -y * math.sin(phi) + z * math.cos(phi)

    def eqs(x: np.ndarray) -> list[float]:
        ay, phi_s = float(x[0]), float(x[1])
        py, pz = rot(phi_t, 0.0, roll_centre_height)
        cy, cz = rot(phi_t + phi_s, 0.0, hc)
        shift = 0.0 if math.isinf(k_lat_side) else weight * ay / (2.0 * k_lat_side)
        spring = k_roll * (phi_s - lash) - weight * (cy + ay * cz)
        contact_y = 0.5 * track * math.cos(phi_t) + crown * math.sin(phi_t)
        lift = weight * (contact_y - (py + cy + shift)) - weight * ay * (pz + cz)
        return [spring / (weight * track), lift / (weight * track)]

    sol = fsolve(eqs, [0.5 * track / cg_height, 0.05], xtol=1e-12)
    return float(sol[0])


def textbook_linear_g(
    track: float,
    h: float,
    h_r: float,
    r_t: float,
    r_s: float,
    weight: float = 1.0,
    k_lat_side: float = math.inf,
    lash: float = 0.0,
) -> float:
    """a_y/g = [T/2h - lash (1 - h_r/h)] / [1 + R_t + R_s (1 - h_r/h) + W/(k_y h)] (notes)."""
    lat = 0.0 if math.isinf(k_lat_side) else weight / (2.0 * k_lat_side * h)
    num = track / (2 * h) - lash * (1 - h_r / h)
    return num / (1 + r_t + r_s * (1 - h_r / h) + lat)


def plane_trailer(
    track: float,
    h: float,
    h_r: float,
    weight: float,
    k_tyre: float,
    k_roll: float,
    k_lat: float = math.inf,
    lash: float = 0.0,
    crown: float = 0.0,
) -> Trailer:
    """The 3-D model in its single-plane limit: d = 0, L = 2 km, box CG over the axle."""
    big = 2000.0
    return Trailer(
        kingpin_to_roll_centre_m=big,
        cg_long_m=big,
        track_width_m=track,
        cg_lat_m=0.0,
        fifth_wheel_over_roll_centre_m=0.0,
        roll_centre_over_undercarriage_cg_m=0.3,
        cg_height_m=h - h_r,
        roll_centre_height_m=h_r,
        roll_stiffness_nm_per_rad=k_roll,
        box_weight_n=weight,
        undercarriage_weight_n=0.0,
        box_inertia_kgm2=((1e4, 0.0, 0.0), (0.0, 1e5, 0.0), (0.0, 0.0, 1e5)),
        undercarriage_inertia_kgm2=(1.0, 1.0, 1.0, 0.0),
        tyre_vertical_stiffness_npm=k_tyre,
        tyre_lateral_stiffness_npm=k_lat,
        suspension_lash_rad=lash,
        tyre_crown_radius_m=crown,
    )


# The notes' worked example: T = 1.83 m, h = 2.0 m, h_r = 0.75 m, R_t 0.063, R_s 0.067 rad/g.
T_, H_, HR_, W_ = 1.83, 2.0, 0.75, 150e3
K_T = 2 * (W_ * H_ / 0.063) / T_**2  # R_t = W h / K_t, K_t = k_t T^2 / 2
K_S = W_ * (H_ - HR_) * (1 + 0.067) / 0.067  # R_s = W (h - h_r) / (K_s - W (h - h_r))
PLANE_CASES = (
    ("rigid", math.inf, 1e9, math.inf, 0.0, 0.0),
    ("tyres+suspension", K_T, K_S, math.inf, 0.0, 0.0),
    ("+1 deg lash", K_T, K_S, math.inf, math.radians(1.0), 0.0),
    ("+lateral tyre 1 MN/m", K_T, K_S, 1.0e6, 0.0, 0.0),
    ("+round tread r_c 0.5 m", K_T, K_S, math.inf, 0.0, 0.5),
    ("rigid + r_c 0.5 m", math.inf, 1e9, math.inf, 0.0, 0.5),
)


def plane_comparison() -> list[dict[str, Any]]:
    """3-D model vs the single-plane models on :data:`PLANE_CASES`."""
    rows = []
    for label, k_t, k_s, k_y, lash, crown in PLANE_CASES:
        tr = plane_trailer(T_, H_, HR_, W_, k_t, k_s, k_y, lash, crown)
        ext = solve_liftoff_extended(tr, curvature_per_m=np.array([0.0]))
        a3d = float(ext.lateral_accel_mps2[0]) / G
        plane = single_plane_liftoff_g(T_, H_, HR_, W_, k_t, k_s, k_y, lash, crown)
        r_t = 0.0 if math.isinf(k_t) else W_ * H_ / (0.5 * k_t * T_**2)
        r_s = W_ * (H_ - HR_) / (k_s - W_ * (H_ - HR_))
        lin = textbook_linear_g(T_, H_, HR_, r_t, r_s, W_, k_y, lash)
        rows.append(
            {
                "case": label,
                "model_3d_g": a3d,
                "single_plane_g": plane,
                "textbook_linear_g": lin,
                "err_vs_plane": a3d / plane - 1,
                "err_vs_linear": a3d / lin - 1,
            }
        )
    return rows


# -- rigid limit -----
def rigid_limit_error(radii: np.ndarray | None = None) -> dict[str, float]:
    """Max relative difference extended(rigid, flat) vs thesis solver, all thesis presets."""
    r = np.geomspace(15.0, 5000.0, 60) if radii is None else radii
    worst_v = worst_psi = 0.0
    for p in THESIS_PRESETS:
        tr = load_trailer(p)
        for side in (1, -1):
            ref = solve_liftoff(tr, radius_m=r, direction=side)
            ext = solve_liftoff_extended(tr, radius_m=r, direction=side)
            worst_v = max(worst_v, float(np.max(np.abs(ext.speed_mps / ref.speed_mps - 1))))
            worst_psi = max(
                worst_psi, float(np.max(np.abs(ext.suspension_roll_rad / ref.roll_rad - 1)))
            )
    return {"speed": worst_v, "roll": worst_psi}


# -- free surface -----
def free_surface_check() -> list[dict[str, Any]]:
    """Closed-form small-tilt CG shift vs the naval correction I_fs/A = w^3/(12 A)."""
    rows = []
    for a, b in ((1.0, 1.0), (1.25, 0.8)):
        for fill in (0.3, 0.5, 0.7, 0.9):
            tank = Tank(5.0, 0.0, 1.0, a, b, 8.0, fill, 1e5)
            eps = 1e-6
            y, _ = liquid_cg_offset(tank, math.sin(eps), -math.cos(eps))
            naval = free_surface_rise_m(tank)
            rows.append(
                {"a": a, "b": b, "fill": fill, "dy_dtilt": y / eps, "naval": naval,
                 "rel_err": y / eps / naval - 1}
            )  # fmt: skip
    return rows


# -- rigid vs extended table -----
def fidelity_trailers() -> dict[str, Trailer]:
    """Compliant trailers: the two new presets and two thesis trailers on real tyres."""
    tyres = {"tyre_vertical_stiffness_npm": 3.6e6, "tyre_lateral_stiffness_npm": 2.0e6}
    return {
        "van-loaded-real-tyres": load_trailer("van-loaded-real-tyres"),
        "tanker-partial": load_trailer("tanker-partial"),
        "unloaded+tyres": replace(load_trailer("thesis-unloaded"), **tyres),
        "partial+tyres+0.5deg lash": replace(
            load_trailer("thesis-partial"), **tyres, suspension_lash_rad=math.radians(0.5)
        ),
    }


def fidelity_table(
    trailers: dict[str, Trailer] | None = None,
    banks: Iterable[str] = BANKS,
    radii: Sequence[float] = RADII,
) -> list[dict[str, Any]]:
    """Rows: trailer, bank, direction, radius; rigid flat, rigid banked and extended speeds."""
    rows = []
    r = np.asarray(radii, dtype=float)
    for name, tr in (trailers or fidelity_trailers()).items():
        rigid_tr = rigid_counterpart(tr)
        for side in (1, -1):
            flat = solve_liftoff(rigid_tr, radius_m=r, direction=side)
            for text in banks:
                road = Road(parse_angle(text))
                rigid = solve_liftoff_extended(rigid_tr, radius_m=r, direction=side, road=road)
                ext = solve_liftoff_extended(tr, radius_m=r, direction=side, road=road)
                for i, radius in enumerate(r):
                    rows.append(
                        {
                            "trailer": name,
                            "bank": text,
                            "direction": "left" if side > 0 else "right",
                            "radius_m": float(radius),
                            "rigid_flat_mps": float(flat.speed_mps[i]),
                            "rigid_mps": float(rigid.speed_mps[i]),
                            "extended_mps": float(ext.speed_mps[i]),
                            "extended_g": float(ext.lateral_accel_mps2[i]) / G,
                            "tyre_roll_deg": math.degrees(float(ext.tyre_roll_rad[i])),
                            "change_pct": 100 * (ext.speed_mps[i] / rigid.speed_mps[i] - 1),
                        }
                    )
    return rows


# -- hook for the plant -----
PlantSpeed = Callable[[Trailer, float, int, Road], float]
"""``plant_speed(trailer, radius_m, direction, road) -> liftoff speed (m/s)`` of a plant."""


def plant_comparison(
    plant_speed: PlantSpeed,
    trailers: dict[str, Trailer] | None = None,
    banks: Iterable[str] = ("0%", "6%"),
    radii: Sequence[float] = RADII,
) -> list[dict[str, Any]]:
    """Rigid and extended model vs a plant's liftoff speed (hook for the MuJoCo plant).

    The plant is any callable; this function never imports a simulator.
    """
    rows = []
    for row in fidelity_table(trailers, banks, radii):
        tr = (trailers or fidelity_trailers())[row["trailer"]]
        side = 1 if row["direction"] == "left" else -1
        v = float(plant_speed(tr, row["radius_m"], side, Road(parse_angle(row["bank"]))))
        rows.append(
            {
                **row,
                "plant_mps": v,
                "rigid_err_pct": 100 * (row["rigid_mps"] / v - 1),
                "extended_err_pct": 100 * (row["extended_mps"] / v - 1),
            }
        )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Print the fidelity report."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    args = ap.parse_args(argv)
    report = {
        "rigid_limit_max_rel_err": rigid_limit_error(),
        "single_plane": plane_comparison(),
        "free_surface": free_surface_check(),
        "table": fidelity_table(),
    }
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    rl = report["rigid_limit_max_rel_err"]
    print(f"rigid limit vs thesis: max rel err speed {rl['speed']:.1e}, roll {rl['roll']:.1e}")
    print("\nsingle roll plane (liftoff a_y/g): case, 3-D, plane, linear, err vs plane, linear")
    for r in report["single_plane"]:
        print(
            f"  {r['case']:<22} {r['model_3d_g']:.4f} {r['single_plane_g']:.4f} "
            f"{r['textbook_linear_g']:.4f} {100 * r['err_vs_plane']:+.3f}% "
            f"{100 * r['err_vs_linear']:+.2f}%"
        )
    worst = max(abs(r["rel_err"]) for r in report["free_surface"])
    print(f"\nfree surface: closed form vs naval w^3/(12A), max rel err {worst:.1e}")
    print("\nrigid vs extended liftoff speed (m/s); change = extended / rigid on the same bank")
    print(f"  {'trailer':<26} {'bank':>5} {'dir':>5} {'R_m':>6} {'rigid0':>7} {'rigid':>7} "
          f"{'ext':>7} {'ext_g':>6} {'tyre_deg':>8} {'change':>7}")  # fmt: skip
    for r in report["table"]:
        print(
            f"  {r['trailer']:<26} {r['bank']:>5} {r['direction']:>5} {r['radius_m']:6.0f} "
            f"{r['rigid_flat_mps']:7.2f} {r['rigid_mps']:7.2f} {r['extended_mps']:7.2f} "
            f"{r['extended_g']:6.3f} {r['tyre_roll_deg']:8.2f} {r['change_pct']:+6.1f}%"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

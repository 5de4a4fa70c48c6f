"""The extended model (tyre compliance, road bank) against the MuJoCo plant it was not derived from.

Run: ``.venv/bin/python -m benchmarks.fidelity_plant [--trailers 20] [--quick]``

Twenty random trailers (seeded) around ``van-loaded-real-tyres``: box weight 60-120 % of the
loaded van, cargo-box CG height ``h`` 12-32 in (the thesis's sweep), lateral CG offset
``t`` -0.1..+0.1 m, roll stiffness ``k0`` 90,000-190,000 in lbf/deg, vertical tyre stiffness
per side 0.6-1.2 x 3.6 MN/m; path radius 60-300 m; road bank -2 %..+8 %; both directions.
For each, the plant's quasi-static liftoff speed (:func:`quasi_static_liftoff_speed`: very
slow ramps on a banked circle, the inner-wheel load measured from the contact forces)
against the extended model (:func:`liftoff_model.solve_liftoff` with the trailer's tyres and
the road) and against the rigid flat-road thesis model the user would otherwise have, both
evaluated at the radius the plant's roll centre P ran on.  Target: the extended model within
1 % on every case.

Below liftoff, the same case held at :data:`SETTLE_FRACTION` of the plant's liftoff lateral
acceleration (:func:`settled_roll`): the extended model's steady roll (``solve_steady_extended``
at the plant's settled ``v^2/R`` and ``1/R``) against the plant's settled suspension roll
``psi`` and box roll relative to the road.  Target: within 3 %.

The plant's wheels are spheres of radius ``PlantConfig.wheel_radius_m``: their contacts stay
under the sphere centres, so the compared trailers carry ``tyre_crown_radius`` = that radius
(the model's round-tread term); the model with a flat contact (``r_c`` = 0) is reported beside.

What the plant does not have, and so is left out of the compared trailers: lateral tyre
compliance (the plant's lateral tyre force has no deflection; ``tyre_lateral_stiffness`` is
rigid here), lash and liquid cargo.  Banked runs use the plant's 0.5 ms step (its
documented requirement for banked roads).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import dataclass, replace

import numpy as np

from liftoff_model import Trailer, load_trailer, solve_liftoff, solve_steady_extended
from liftoff_model.extended import rigid_counterpart
from liftoff_model.road import Road
from liftoff_sim.plant import PlantConfig, PlantStatus, quasi_static_liftoff_speed, settled_roll

IN = 0.0254
IN_LBF_PER_DEG = 0.1129848290276167 * 180.0 / math.pi  # N m/rad per in lbf/deg


@dataclass(frozen=True)
class Case:
    """One comparison: a trailer, a radius, a bank and a direction."""

    trailer: Trailer
    radius_m: float
    bank_rad: float
    side: int


def random_cases(n: int, seed: int = 2026) -> list[Case]:
    """``n`` random trailers, each driven left and right (seeded, deterministic)."""
    rng = np.random.default_rng(seed)
    base = replace(load_trailer("van-loaded-real-tyres"), tyre_lateral_stiffness_npm=math.inf)
    cases = []
    for i in range(n):
        tr = replace(
            base,
            box_weight_n=base.box_weight_n * rng.uniform(0.6, 1.2),
            cg_height_m=rng.uniform(12.0, 32.0) * IN,
            cg_lat_m=rng.uniform(-0.1, 0.1),
            roll_stiffness_nm_per_rad=rng.uniform(90e3, 190e3) * IN_LBF_PER_DEG,
            tyre_vertical_stiffness_npm=3.6e6 * rng.uniform(0.6, 1.2),
            name=f"random-{i:02d}",
        )
        radius = float(rng.uniform(60.0, 300.0))
        bank = math.atan(float(rng.uniform(-0.02, 0.08)))
        cases += [Case(tr, radius, bank, side) for side in (1, -1)]
    return cases


#: Lateral acceleration of the settled-roll check, as a fraction of the plant's liftoff one.
SETTLE_FRACTION = 0.8


def compare(case: Case) -> dict[str, float]:
    """Plant, extended and rigid flat-road liftoff speeds for one case."""
    tr = case.trailer
    cfg = PlantConfig(
        tyre_vertical_stiffness_n_per_m=tr.tyre_vertical_stiffness_npm,
        bank_rad=case.bank_rad,
        timestep_s=0.0005 if case.bank_rad else 0.001,
    )
    t0 = time.perf_counter()
    res = quasi_static_liftoff_speed(tr, case.radius_m, case.side, cfg)
    r = np.array([res.measured_radius_m])
    road = Road(case.bank_rad)
    round_tread = replace(tr, tyre_crown_radius_m=cfg.wheel_radius_m)
    ext = float(solve_liftoff(round_tread, radius_m=r, direction=case.side, road=road).speed_mps[0])
    flat = float(solve_liftoff(tr, radius_m=r, direction=case.side, road=road).speed_mps[0])
    rigid = float(
        solve_liftoff(rigid_counterpart(tr), radius_m=r, direction=case.side).speed_mps[0]
    )
    psi_err = roll_err = math.nan
    if res.status == PlantStatus.LIFTOFF:
        st = settled_roll(
            tr, case.radius_m, case.side, SETTLE_FRACTION * res.lateral_accel_mps2, cfg
        )
        model = solve_steady_extended(
            round_tread,
            lateral_accel_mps2=np.array([st.lateral_accel_mps2]),
            curvature_per_m=np.array([1.0 / st.radius_m]),
            direction=case.side,
            road=road,
        )
        if st.status == PlantStatus.OK:
            psi_err = 100.0 * (float(model.suspension_roll_rad[0]) / st.axis_roll_rad - 1.0)
            plant_road_roll = st.roll_rad + case.bank_rad  # relative to the road's normal
            roll_err = 100.0 * (float(model.box_roll_road_rad[0]) / plant_road_roll - 1.0)
    return {
        "psi_err_pct": psi_err,
        "road_roll_err_pct": roll_err,
        "plant_mps": res.speed_mps,
        "extended_mps": ext,
        "rigid_flat_mps": rigid,
        "extended_err_pct": 100.0 * (ext / res.speed_mps - 1.0),
        "flat_contact_err_pct": 100.0 * (flat / res.speed_mps - 1.0),
        "rigid_err_pct": 100.0 * (rigid / res.speed_mps - 1.0),
        "radius_p_m": res.measured_radius_m,
        "wall_s": time.perf_counter() - t0,
    }


def main(argv: list[str] | None = None) -> int:
    """Print the table; exit 1 if the extended model misses 1 % anywhere."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trailers", type=int, default=20)
    ap.add_argument("--quick", action="store_true", help="3 trailers")
    args = ap.parse_args(argv)
    cases = random_cases(3 if args.quick else args.trailers)
    print(
        f"{'trailer':<10} {'dir':>5} {'R_P m':>7} {'bank %':>7} {'plant':>8} {'extended':>9} "
        f"{'err %':>6} {'r_c=0 %':>7} {'rigid flat':>10} {'err %':>6} {'psi %':>6} "
        f"{'roll %':>6} {'wall s':>6}"
    )
    ext_err, rig_err, flat_err, roll_err = [], [], [], []
    for c in cases:
        row = compare(c)
        ext_err.append(row["extended_err_pct"])
        rig_err.append(row["rigid_err_pct"])
        flat_err.append(row["flat_contact_err_pct"])
        roll_err += [row["psi_err_pct"], row["road_roll_err_pct"]]
        print(
            f"{c.trailer.name:<10} {'left' if c.side > 0 else 'right':>5} "
            f"{row['radius_p_m']:7.1f} {100 * math.tan(c.bank_rad):7.2f} {row['plant_mps']:8.3f} "
            f"{row['extended_mps']:9.3f} {row['extended_err_pct']:+6.2f} "
            f"{row['flat_contact_err_pct']:+7.2f} "
            f"{row['rigid_flat_mps']:10.3f} {row['rigid_err_pct']:+6.2f} "
            f"{row['psi_err_pct']:+6.2f} "
            f"{row['road_roll_err_pct']:+6.2f} {row['wall_s']:6.0f}",
            flush=True,
        )
    worst = max(abs(e) for e in ext_err)
    print(
        f"\nextended model vs plant: worst {worst:.2f} %, median |err| "
        f"{statistics.median(abs(e) for e in ext_err):.2f} % over {len(cases)} cases "
        f"(target <= 1 %); rigid flat-road model: worst {max(abs(e) for e in rig_err):.2f} %, "
        f"median |err| {statistics.median(abs(e) for e in rig_err):.2f} %; with a flat tyre "
        f"contact (r_c = 0): worst {max(abs(e) for e in flat_err):.2f} %, median |err| "
        f"{statistics.median(abs(e) for e in flat_err):.2f} %, "
        f"{sum(abs(e) <= 1.0 for e in flat_err)} of {len(cases)} within 1 %"
    )
    print(f"extended model within 1 %: {sum(abs(e) <= 1.0 for e in ext_err)} of {len(cases)}")
    worst_roll = max((abs(e) for e in roll_err), default=math.nan)  # nan: a case not settled
    print(
        f"settled roll at {SETTLE_FRACTION:g} of the plant's liftoff a_y (psi and box roll to "
        f"the road): worst {worst_roll:.2f} %, median |err| "
        f"{statistics.median(abs(e) for e in roll_err):.2f} % (target <= 3 %)"
    )
    return 0 if worst <= 1.0 and worst_roll <= 3.0 else 1


if __name__ == "__main__":
    raise SystemExit(main())

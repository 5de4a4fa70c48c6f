"""Issue 10, one case in make test: the extended model (compliant tyres, road bank) against the
MuJoCo plant it was not derived from, on the loaded van on real tyres at R = 100 m, +6 % bank.
The full set (20 random trailers, bank -2..+8 %, both directions) is benchmarks/fidelity_plant.py.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from liftoff_model import load_trailer, solve_liftoff
from liftoff_model.extended import rigid_counterpart
from liftoff_model.road import Road

plant = pytest.importorskip("liftoff_sim.plant")


def test_extended_model_within_1_percent_of_the_plant_on_a_banked_curve() -> None:
    # the plant has no lateral tyre deflection: compare with it rigid (benchmarks doc)
    tr = replace(load_trailer("van-loaded-real-tyres"), tyre_lateral_stiffness_npm=math.inf)
    bank = math.atan(0.06)
    cfg = plant.PlantConfig(
        tyre_vertical_stiffness_n_per_m=tr.tyre_vertical_stiffness_npm,
        bank_rad=bank,
        timestep_s=0.0005,  # the plant's step for banked roads
    )
    res = plant.quasi_static_liftoff_speed(tr, 100.0, "left", cfg)
    r = np.array([res.measured_radius_m])
    # the plant's wheels are spheres: their contacts move outward with the tyre roll
    round_tread = replace(tr, tyre_crown_radius_m=cfg.wheel_radius_m)
    ext = solve_liftoff(round_tread, radius_m=r, direction=1, road=Road(bank)).speed_mps[0]
    rigid = solve_liftoff(rigid_counterpart(tr), radius_m=r, direction=1).speed_mps[0]
    # measured 2026-12-17: plant 20.432 m/s at R_P 100.53 m; extended 20.446 (+0.07 %; with a
    # flat contact, r_c = 0: 20.306, -0.62 %); rigid flat road 19.281 (-5.6 %)
    np.testing.assert_allclose(ext, res.speed_mps, rtol=0.005)
    assert abs(rigid / res.speed_mps - 1.0) > 0.03  # the rigid flat model is off: the test can fail


@pytest.mark.parametrize("bank_pct", [0.0, 6.0])
def test_settled_roll_below_liftoff_within_3_percent_of_the_plant(bank_pct: float) -> None:
    """The extended model's steady roll psi(v, R) against the plant held on the circle at
    3.0 m/s^2 (~0.8 of its liftoff a_y on the +6 % bank): the suspension roll psi and the box
    roll relative to the road, both within 3 % (benchmarks/fidelity_plant.py: all 40 cases)."""
    from liftoff_model import solve_steady_extended

    tr = replace(
        load_trailer("van-loaded-real-tyres"),
        tyre_lateral_stiffness_npm=math.inf,
        tyre_crown_radius_m=plant.PlantConfig().wheel_radius_m,
    )
    bank = math.atan(bank_pct / 100.0)
    cfg = plant.PlantConfig(
        tyre_vertical_stiffness_n_per_m=tr.tyre_vertical_stiffness_npm,
        bank_rad=bank,
        timestep_s=0.0005 if bank else 0.001,
    )
    st = plant.settled_roll(tr, 100.0, "left", 3.0, cfg)
    assert st.status == plant.PlantStatus.OK and st.min_inner_load_n > 0.0
    assert st.roll_spread_rad < 1e-4  # settled over the averaging window
    model = solve_steady_extended(
        tr,
        lateral_accel_mps2=np.array([st.lateral_accel_mps2]),
        curvature_per_m=np.array([1.0 / st.radius_m]),
        direction=1,
        road=Road(bank),
    )
    # measured 2026-12-17 (flat / +6 %): psi -0.13 / -0.18 %, road-relative roll -0.47 / -0.56 %
    np.testing.assert_allclose(model.suspension_roll_rad[0], st.axis_roll_rad, rtol=0.03)
    np.testing.assert_allclose(model.box_roll_road_rad[0], st.roll_rad + bank, rtol=0.03)
    # the rigid thesis model's psi misses the tyre roll's share of the box roll: > 3 % off
    assert abs(model.box_roll_road_rad[0] / model.suspension_roll_rad[0] - 1.0) > 0.03

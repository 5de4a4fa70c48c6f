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
    ext = solve_liftoff(tr, radius_m=r, direction=1, road=Road(bank)).speed_mps[0]
    rigid = solve_liftoff(rigid_counterpart(tr), radius_m=r, direction=1).speed_mps[0]
    # measured 2026-12-17: plant 20.432, extended 20.306 (-0.62 %), rigid flat 19.281 (-5.6 %)
    np.testing.assert_allclose(ext, res.speed_mps, rtol=0.01)
    assert abs(rigid / res.speed_mps - 1.0) > 0.03  # the rigid flat model is off: the test can fail

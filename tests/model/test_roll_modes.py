"""The linearised two-body roll model against the thesis model and the extended steady model.

References: the rigid-tyre roll mode of eq. (3.13) (``liftoff_model.dynamics``), the slope of
eq. (3.20)'s steady roll [Li2001], and the compliant steady roll of section 7.2
(``solve_steady_extended``), each computed independently of the Hessian built here.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from liftoff_model import load_trailer, solve_steady, solve_steady_extended
from liftoff_model.dynamics import roll_dynamics
from liftoff_model.roll_modes import linear_roll_model

RIGID_N_PER_M = 1.0e11
A_MPS2 = np.array([0.05, 0.10])
KAPPA = np.full(2, 1.0e-5)  # a near-straight curve: the model leaves out omega^2 terms


def _cases():
    for preset in ("thesis-loaded", "thesis-unloaded"):
        base = load_trailer(preset)
        yield preset, base
        light = replace(
            base,
            cg_height_m=base.cg_height_m + 0.5,
            cg_lat_m=0.05,
            box_weight_n=0.7 * base.box_weight_n,
            box_inertia_kgm2=tuple(tuple(0.7 * x for x in r) for r in base.box_inertia_kgm2),
        )
        yield f"{preset} light high offset", light


CASES = list(_cases())


@pytest.mark.parametrize(("name", "tr"), CASES, ids=[c[0] for c in CASES])
def test_rigid_tyres_give_the_thesis_roll_mode_and_steady_slope(name, tr):
    rd = roll_dynamics(tr, 0.2)
    m = linear_roll_model(
        tr, tyre_stiffness_n_per_m=RIGID_N_PER_M, hinge_damping_nms_per_rad=rd.damping_nms_per_rad
    )
    freq, zeta = m.modes()[0]
    assert_allclose(freq, rd.natural_frequency_hz, rtol=2e-3)  # eq. (3.13)
    assert_allclose(zeta, 0.2, rtol=2e-3)
    st = solve_steady(tr, lateral_accel_mps2=A_MPS2, curvature_per_m=KAPPA)
    slope = (st.roll_rad[1] - st.roll_rad[0]) / (A_MPS2[1] - A_MPS2[0])  # eq. (3.20)
    assert_allclose(m.steady_gain_rad_per_mps2, slope, rtol=5e-3)


@pytest.mark.parametrize("k_side", [3.6e6, 1.5e6])
@pytest.mark.parametrize(("name", "tr"), CASES, ids=[c[0] for c in CASES])
def test_compliant_steady_gain_equals_the_extended_model(name, tr, k_side):
    m = linear_roll_model(tr, tyre_stiffness_n_per_m=k_side)
    st = solve_steady_extended(
        replace(tr, tyre_vertical_stiffness_npm=k_side),
        lateral_accel_mps2=A_MPS2,
        curvature_per_m=KAPPA,
    )
    slope = (st.box_roll_gravity_rad[1] - st.box_roll_gravity_rad[0]) / (A_MPS2[1] - A_MPS2[0])
    assert_allclose(m.steady_gain_rad_per_mps2, slope, rtol=5e-3)
    rigid = linear_roll_model(tr, tyre_stiffness_n_per_m=RIGID_N_PER_M)
    assert m.steady_gain_rad_per_mps2 > 1.1 * rigid.steady_gain_rad_per_mps2  # tyres add roll
    assert m.modes()[0][0] < rigid.modes()[0][0]  # and lower the roll mode


def test_damping_and_bad_input():
    tr = load_trailer("thesis-loaded")
    free = linear_roll_model(tr, tyre_stiffness_n_per_m=3.6e6)
    assert all(abs(z) < 1e-9 for _, z in free.modes())
    damped = linear_roll_model(
        tr, tyre_stiffness_n_per_m=3.6e6, tyre_damping_ns_per_m=3e4, hinge_damping_nms_per_rad=8e4
    )
    assert all(z > 0.05 for _, z in damped.modes())
    assert_allclose(damped.steady_gain_rad_per_mps2, free.steady_gain_rad_per_mps2, rtol=1e-12)
    with pytest.raises(ValueError, match="tyre_stiffness_n_per_m"):
        linear_roll_model(tr, tyre_stiffness_n_per_m=0.0)

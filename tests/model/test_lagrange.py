"""Section 4.2 of [Li2001]: Lagrange's equation against the Newtonian liftoff equations.

The thesis reports a 0.089 % difference in liftoff roll (Figs 4.20, 4.22).  It comes from an
inconsistent spring: the Newtonian model's suspension moment ``k0 psi U1`` acts about the
horizontal axis and enters the roll balance (3.20) projected on the inclined A-P axis, while
the Lagrangian potential ``k0 psi**2 / 2`` is a torsion spring about A-P itself.  With the
potential taken consistently the two formulations agree to rounding error.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from liftoff_model import liftoff, load_trailer
from liftoff_model.lagrange import lagrange_residual, lagrange_roll_rad

IN = 0.0254


@pytest.mark.parametrize("radius", [100.0, 300.0, 1000.0])
def test_thesis_lagrangian_differs_by_0_089_percent(radius):
    """Fig 4.20: "the difference ... is just 0.089 %" (unloaded trailer, R = 100..1000 m)."""
    tr = load_trailer("thesis-unloaded")
    p = liftoff(tr, radius)
    psi_l = lagrange_roll_rad(tr, p.speed_mps, radius, spring="thesis")
    diff_pct = abs(psi_l - p.roll_rad) / p.roll_rad * 100
    assert_allclose(diff_pct, 0.089, atol=0.0005)


def test_difference_is_the_spring_projection():
    """The explanation, quantified: the A-P axis inclination epsilon = atan(d/L) gives a
    stiffness ratio cos(epsilon); the roll responds to k0 minus the gravity term."""
    tr = load_trailer("thesis-unloaded")
    eps = tr.roll_axis_inclination_rad
    stiff_pct = (1 / math.cos(eps) - 1) * 100
    assert_allclose(stiff_pct, 0.0845, atol=0.0005)
    p = liftoff(tr, 500.0)
    psi_l = lagrange_roll_rad(tr, p.speed_mps, 500.0, spring="thesis")
    # With the d = 0 (horizontal roll axis) the two spring models coincide exactly.
    flat = replace(tr, fifth_wheel_over_roll_centre_m=0.0)
    pf = liftoff(flat, 500.0)
    assert_allclose(
        lagrange_roll_rad(flat, pf.speed_mps, 500.0, spring="thesis"), pf.roll_rad, rtol=1e-12
    )
    assert abs(psi_l - p.roll_rad) / p.roll_rad * 100 > stiff_pct  # amplified by gravity


@pytest.mark.parametrize("h_in", [12.0, 17.0, 22.0, 27.0, 32.0])
def test_h_sweep_difference_about_0_089_percent(h_in):
    """Figs 4.21-4.22: over h = 12..32 in the difference stays "about 0.089 %"."""
    tr = replace(load_trailer("thesis-unloaded"), cg_height_m=h_in * IN)
    p = liftoff(tr, 500.0)
    diff = abs(lagrange_roll_rad(tr, p.speed_mps, 500.0, spring="thesis") - p.roll_rad)
    assert_allclose(diff / p.roll_rad * 100, 0.089, atol=0.003)


@pytest.mark.parametrize("preset", ["thesis-unloaded", "thesis-loaded", "thesis-partial"])
@pytest.mark.parametrize("side", [1, -1])
def test_consistent_formulations_agree_to_machine_precision(preset, side):
    tr = load_trailer(preset)
    if side < 0:
        tr = replace(tr, cg_lat_m=-3 * IN)  # offset: right turn is not a mirror of left
    for radius in (15.0, 100.0, 1000.0, 5000.0):
        p = liftoff(tr, radius, side)
        psi_l = lagrange_roll_rad(tr, p.speed_mps, radius, side=side)
        assert_allclose(psi_l, p.roll_rad, rtol=1e-12)


def test_lagrange_residual_vanishes_at_newton_solution_below_liftoff():
    """Also off the liftoff point: the steady roll of (3.20) zeroes Lagrange's (4.6)."""
    from liftoff_model import solve_steady

    tr = load_trailer("thesis-loaded")
    radius = 60.0
    for frac in (0.2, 0.5, 0.9):
        a = frac * liftoff(tr, radius).lateral_accel_mps2
        psi = float(solve_steady(tr, lateral_accel_mps2=a, curvature_per_m=1 / radius).roll_rad)
        v = math.sqrt(a * radius)
        scale = tr.roll_stiffness_nm_per_rad * abs(psi)
        assert abs(lagrange_residual(tr, psi, v, radius)) < 1e-11 * scale
        assert abs(lagrange_residual(tr, psi, v, radius, spring="thesis")) > 1e-4 * scale
    assert np.isfinite(scale)

"""The extended model (tyres, lash, bank) against its limits and independent physics.

* Rigid limit: rigid tyres, no lash, flat road -> the thesis's liftoff of [Li2001] to 1e-9.
* Single roll plane: with d = 0 (A-P horizontal), L large and the box over the axle the 3-D
  model reduces to the textbook compliant static-roll model (Gillespie, Fundamentals of Vehicle
  Dynamics, ch. 9; fidelity notes): an independent nonlinear plane model written here, and
  its linearised textbook form, within 1 % in the liftoff lateral acceleration.
* Bank: the rigid single-plane reference v^2/(gR) = (S + tan b)/(1 - S tan b).
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from liftoff_model import Status, load_trailer, solve_liftoff, solve_steady
from liftoff_model.compliance import extended_residuals
from liftoff_model.equations import residuals
from liftoff_model.extended import solve_liftoff_extended, solve_steady_extended
from liftoff_model.road import Road, parse_angle, rigid_bank_ratio

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

# The independent single-plane models live with the fidelity benchmark (one copy).
from benchmarks.fidelity import (  # noqa: E402
    H_,
    HR_,
    PLANE_CASES,
    T_,
    W_,
    plane_trailer,
    single_plane_liftoff_g,
    textbook_linear_g,
)

G = 9.80665
THESIS = ("thesis-loaded", "thesis-unloaded", "thesis-partial", "thesis-hung-cargo")
RADII = np.geomspace(15.0, 5000.0, 40)


# -- rigid limit ------------------------------------------------------------------------------
@pytest.mark.parametrize("preset", THESIS)
@pytest.mark.parametrize("side", [1, -1])
def test_rigid_limit_equals_thesis(preset, side):
    """Source: [Li2001] eqs. (3.19)/(3.20), (5.15)-(5.17); tolerance 1e-9 relative (brief)."""
    tr = load_trailer(preset)
    ref = solve_liftoff(tr, radius_m=RADII, direction=side)
    ext = solve_liftoff_extended(tr, radius_m=RADII, direction=side)
    assert np.all(ext.status == Status.CONVERGED)
    assert_allclose(ext.speed_mps, ref.speed_mps, rtol=1e-9)
    assert_allclose(ext.suspension_roll_rad, ref.roll_rad, rtol=1e-9)
    assert_allclose(ext.box_roll_road_rad, ext.box_roll_gravity_rad, rtol=0, atol=1e-15)
    assert_allclose(ext.lateral_accel_mps2, ref.lateral_accel_mps2, rtol=1e-9)
    assert np.all(ext.tyre_roll_rad == 0.0) and np.all(ext.shift_m == 0.0)


@pytest.mark.parametrize("preset", THESIS)
def test_rigid_limit_residuals_and_steady(preset):
    tr = load_trailer(preset)
    psi, a, k = np.array([0.0, 0.03, 0.1]), np.array([0.0, 2.0, 3.5]), np.array([0.0, 0.01, 0.05])
    for side in (1, -1):
        r0 = residuals(tr, psi, a, k, side)
        r1 = extended_residuals(tr, psi, 0.0, 0.0, a, k, side)
        scale = tr.total_weight_n * tr.kingpin_to_roll_centre_m * tr.track_width_m
        assert_allclose(r1.roll, r0.roll, rtol=0, atol=1e-12 * scale)
        assert_allclose(r1.lift, r0.lift, rtol=0, atol=1e-12 * scale)
        s0 = solve_steady(tr, lateral_accel_mps2=a, curvature_per_m=k, direction=side)
        s1 = solve_steady_extended(tr, lateral_accel_mps2=a, curvature_per_m=k, direction=side)
        assert_allclose(s1.suspension_roll_rad, s0.roll_rad, rtol=1e-9, atol=1e-12)
        assert_allclose(s1.inner_wheel_load_n, s0.inner_wheel_load_n, rtol=1e-9)


# -- single roll plane ---------------------------------------------------------------------------
CASES = PLANE_CASES


@pytest.mark.parametrize(("label", "k_t", "k_s", "k_y", "lash", "crown"), CASES)
def test_single_plane_limit(label, k_t, k_s, k_y, lash, crown):
    """Source: single-plane compliant static roll (notes, Gillespie ch. 9); tol 1 % in a_y."""
    tr = plane_trailer(T_, H_, HR_, W_, k_t, k_s, k_y, lash, crown)
    ext = solve_liftoff_extended(tr, curvature_per_m=np.array([0.0]), direction=1)
    assert ext.status[0] == Status.CONVERGED
    a3d = ext.lateral_accel_mps2[0] / G
    plane = single_plane_liftoff_g(T_, H_, HR_, W_, k_t, k_s, k_y, lash, crown)
    assert_allclose(a3d, plane, rtol=0.01)
    if crown:  # the round tread's outward contact: the textbook form has no such term
        flat = single_plane_liftoff_g(T_, H_, HR_, W_, k_t, k_s, k_y, lash)
        if math.isfinite(k_t):
            assert a3d > flat * 1.002  # the term is there (r_c phi_t / (T/2) ~ 1 % of the lever)
        else:
            assert_allclose(a3d, flat, rtol=1e-12)  # rigid tyres do not roll: no effect
        return
    r_t = 0.0 if math.isinf(k_t) else W_ * H_ / (0.5 * k_t * T_**2)
    r_s = W_ * (H_ - HR_) / (k_s - W_ * (H_ - HR_))
    lin = textbook_linear_g(T_, H_, HR_, r_t, r_s, W_, k_y, lash)
    assert_allclose(a3d, lin, rtol=0.03)  # linearised form: small-angle error ~1-2 %


def test_worked_example_figures():
    """Notes: rigid 0.458 g; with roll gradients 0.414 g (-9.5 %) (linearised figures)."""
    rigid = textbook_linear_g(T_, H_, HR_, 0.0, 0.0)
    comp = textbook_linear_g(T_, H_, HR_, 0.063, 0.067)
    assert_allclose([rigid, comp], [0.458, 0.414], atol=0.0005)


# -- bank ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", [1, -1])
def test_bank_follows_rigid_single_plane_trend(side):
    """Source: v^2/(gR) = (S + tan b)/(1 - S tan b) (notes [D]); 3-D within 1 % in speed."""
    tr = load_trailer("thesis-loaded")
    radii = np.array([40.0, 150.0, 600.0])
    flat = solve_liftoff_extended(tr, radius_m=radii, direction=side)
    s = flat.lateral_accel_mps2 / G
    for text in ("-2%", "2%", "6%", "8%"):
        b = parse_angle(text)
        banked = solve_liftoff_extended(tr, radius_m=radii, direction=side, road=Road(b))
        ratio = banked.speed_mps / flat.speed_mps
        ref = np.sqrt([rigid_bank_ratio(x, b) / x for x in s])
        assert_allclose(ratio, ref, rtol=0.01)
        assert np.all(np.sign(ratio - 1) == np.sign(b))


def test_six_percent_bank_raises_speed_about_nine_percent():
    tr = replace(load_trailer("thesis-loaded"), tyre_vertical_stiffness_npm=3.6e6)
    flat = solve_liftoff_extended(tr, radius_m=np.array([100.0]))
    six = solve_liftoff_extended(tr, radius_m=np.array([100.0]), road=Road(parse_angle("6%")))
    gain = six.speed_mps[0] / flat.speed_mps[0] - 1
    assert 0.085 < gain < 0.10


def test_parse_angle():
    assert_allclose(parse_angle("6%"), math.atan(0.06))
    assert_allclose(parse_angle("3.4"), math.radians(3.4))
    assert_allclose(parse_angle("-2 deg"), math.radians(-2))


# -- compliance trends and the steady roll -------------------------------------------------------
@pytest.mark.parametrize("side", [1, -1])
def test_compliance_lowers_liftoff_and_adds_tyre_roll(side):
    tr0 = load_trailer("thesis-loaded")
    tr = replace(tr0, tyre_vertical_stiffness_npm=3.6e6, tyre_lateral_stiffness_npm=2.0e6)
    rigid = solve_liftoff_extended(tr0, radius_m=RADII, direction=side)
    soft = solve_liftoff_extended(tr, radius_m=RADII, direction=side)
    assert np.all(soft.converged)
    assert np.all(soft.speed_mps < rigid.speed_mps)
    assert np.all(soft.tyre_roll_rad > 0)
    assert np.all(side * soft.shift_m < 0)  # axle pushed outward
    # At liftoff the outer tyres carry the whole rear load N: T sin(phi_t) = N / k_t.
    res = extended_residuals(
        tr,
        soft.suspension_roll_rad,
        soft.tyre_roll_rad,
        soft.shift_m,
        soft.lateral_accel_mps2,
        soft.curvature_per_m,
        side,
    )
    assert_allclose(res.inner_load_n, 0.0, atol=1e-6 * tr.total_weight_n)
    assert_allclose(tr.track_width_m * np.sin(soft.tyre_roll_rad), res.outer_load_n / 3.6e6)


def test_steady_roll_includes_tyre_roll_and_bank():
    tr = replace(load_trailer("thesis-loaded"), tyre_vertical_stiffness_npm=3.6e6)
    a = np.array([0.0, 1.0, 2.5])
    k = np.full(3, 0.01)
    b = parse_angle("6%")
    st = solve_steady_extended(tr, lateral_accel_mps2=a, curvature_per_m=k, road=Road(b))
    assert np.all(st.converged)
    assert_allclose(st.box_roll_gravity_rad, st.box_roll_road_rad - b, atol=1e-12)
    # Box roll relative to the road ~ suspension roll + tyre roll (axes inclined: a few %).
    assert_allclose(
        st.box_roll_road_rad, st.suspension_roll_rad + st.tyre_roll_rad, rtol=0.05, atol=2e-4
    )
    flat = solve_steady_extended(tr, lateral_accel_mps2=a, curvature_per_m=k)
    assert np.all(st.inner_wheel_load_n[1:] > flat.inner_wheel_load_n[1:])  # bank helps


@given(
    k_t=st.floats(5e5, 1e8),
    k_y=st.floats(3e5, 1e8),
    lash_deg=st.floats(0.0, 1.5),
    bank_pct=st.floats(-4.0, 10.0),
    radius=st.floats(20.0, 3000.0),
    side=st.sampled_from([1, -1]),
)
@settings(max_examples=40)
def test_property_compliance_only_lowers_liftoff(k_t, k_y, lash_deg, bank_pct, radius, side):
    """Any tyre stiffness or lash converges and lies below the rigid trailer on the same road;
    the inner tyre load is zero and the tyre roll matches the outer load."""
    tr0 = load_trailer("thesis-partial")
    tr = replace(
        tr0,
        tyre_vertical_stiffness_npm=k_t,
        tyre_lateral_stiffness_npm=k_y,
        suspension_lash_rad=math.radians(lash_deg),
    )
    road = Road(math.atan(bank_pct / 100))
    r = np.array([radius])
    soft = solve_liftoff_extended(tr, radius_m=r, direction=side, road=road)
    rigid = solve_liftoff_extended(tr0, radius_m=r, direction=side, road=road)
    assert soft.status[0] == Status.CONVERGED
    assert soft.speed_mps[0] < rigid.speed_mps[0] * (1 + 1e-12)
    res = extended_residuals(
        tr, soft.suspension_roll_rad, soft.tyre_roll_rad, soft.shift_m, soft.lateral_accel_mps2,
        soft.curvature_per_m, side, road,
    )  # fmt: skip
    assert abs(res.inner_load_n[0]) < 1e-6 * tr.total_weight_n
    assert_allclose(tr.track_width_m * np.sin(soft.tyre_roll_rad), res.outer_load_n / k_t)


def test_mirror_symmetry_with_offsets_bank_and_tyres():
    """A right turn = the mirror image's left turn (asymmetric load, tank offset, bank)."""
    from liftoff_model.liquid import Tank

    tr = replace(
        load_trailer("van-loaded-real-tyres"),
        cg_lat_m=0.05,
        tanks=(Tank(6.0, 0.1, 1.0, 1.0, 0.8, 6.0, 0.5, 4e4, 2),),
    )
    road = Road(parse_angle("5%"), parse_angle("3%"))
    r = np.array([40.0, 400.0])
    a = solve_liftoff_extended(tr, radius_m=r, direction=-1, road=road)
    b = solve_liftoff_extended(tr.mirrored(), radius_m=r, direction=1, road=road)
    assert_allclose(a.speed_mps, b.speed_mps, rtol=1e-12)
    assert_allclose(a.tyre_roll_rad, b.tyre_roll_rad, rtol=1e-12)
    assert_allclose(a.shift_m, -b.shift_m, rtol=1e-12)


def test_grade_is_a_small_symmetric_effect():
    tr = load_trailer("van-loaded-real-tyres")
    r = np.array([100.0])
    flat = solve_liftoff_extended(tr, radius_m=r)
    up = [
        solve_liftoff_extended(tr, radius_m=r, direction=s, road=Road(0.0, 0.06)) for s in (1, -1)
    ]
    assert_allclose(up[0].speed_mps, up[1].speed_mps, rtol=1e-12)
    assert abs(up[0].speed_mps[0] / flat.speed_mps[0] - 1) < 0.01


def test_lash_with_offset_snaps_to_the_outward_stop():
    """Lash and a left CG offset: at rest the box leans on the left stop; in a left turn it
    snaps across the dead band to the outward stop; every point converges."""
    tr = load_trailer("thesis-loaded", ["suspension_lash=1 deg", "t=3 in", "k_t=3.6e6 N/m"])
    a = np.linspace(0.0, 3.0, 7)
    st = solve_steady(tr, lateral_accel_mps2=a, curvature_per_m=0.01, direction="left")
    assert np.all(st.status == Status.CONVERGED)
    assert st.roll_rad[0] < 0 < st.roll_rad[-1]
    assert np.all(np.diff(st.roll_rad) > 0)

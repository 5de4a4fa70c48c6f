"""The liftoff model against [Li2001]: reference values, limit cases, properties, trends.

References: J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis, Univ. of
Tennessee, 2001 -- section 4.1.1 (path radius sweep), Figs 4.1-4.4, Table 4.1, chapter 5.
Tolerances are half a unit of the last digit the thesis prints.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.optimize import fsolve

from liftoff_model import HungCargo, Status, liftoff, load_trailer, solve_liftoff, solve_steady
from liftoff_model.equations import inner_wheel_load_n, residuals

IN = 0.0254
LBF = 4.4482216152605


@pytest.fixture(scope="module")
def unloaded():
    return load_trailer("thesis-unloaded")


@pytest.fixture(scope="module")
def loaded():
    return load_trailer("thesis-loaded")


@pytest.fixture(scope="module")
def partial():
    return load_trailer("thesis-partial")


# -- section 4.1.1 reference values ---------------------------------------------------------
# (preset, radius m, liftoff speed m/s or None, speed tol, roll deg, roll tol), from the text
# of section 4.1.1 of [Li2001]: "When the steering path radius is 1000 m, the liftoff speeds
# are 72.988 m/s ... and 60.77 m/s ... for unloaded and loaded trailer"; "The roll angle change
# is just from 1.5082 deg to 1.5085 deg when the steering radius changes from 100 meters to
# 1000 meters"; Fig 4.3 partial load "remain unchanged at 2.073 deg"; Fig 4.4 loaded "from
# 7.0071 deg to 7.0051 deg".
REFERENCE = [
    ("thesis-unloaded", 1000.0, 72.988, 0.0005, 1.5085, 0.00005),
    ("thesis-unloaded", 100.0, None, None, 1.5082, 0.00005),
    ("thesis-loaded", 1000.0, 60.77, 0.005, 7.0051, 0.00005),
    ("thesis-loaded", 100.0, None, None, 7.0071, 0.00005),
    ("thesis-partial", 100.0, None, None, 2.073, 0.0005),
    ("thesis-partial", 1000.0, None, None, 2.073, 0.0005),
]


@pytest.mark.parametrize(("preset", "radius", "speed", "speed_tol", "roll", "roll_tol"), REFERENCE)
def test_section_4_1_1_reference_values(preset, radius, speed, speed_tol, roll, roll_tol):
    p = liftoff(load_trailer(preset), radius, "left")
    assert p.converged
    if speed is not None:
        assert_allclose(p.speed_mps, speed, rtol=0, atol=speed_tol)
    assert_allclose(math.degrees(p.roll_rad), roll, rtol=0, atol=roll_tol)


def test_roll_change_percentages_of_section_4_1_1(unloaded, partial, loaded):
    """ "the differences are only 0.020 %, 0.00 % and 0.029 %" (100 m -> 1000 m), sect. 4.1.1."""
    for tr, pct, tol in ((unloaded, 0.020, 0.002), (partial, 0.00, 0.005), (loaded, 0.029, 0.002)):
        sol = solve_liftoff(tr, radius_m=[100.0, 1000.0])
        change = abs(sol.roll_rad[1] - sol.roll_rad[0]) / sol.roll_rad[0] * 100
        assert_allclose(change, pct, atol=tol)
    # Trend reversal noted in the thesis: unloaded increases, loaded decreases with R.
    su = solve_liftoff(unloaded, radius_m=[100.0, 1000.0]).roll_rad
    sl = solve_liftoff(loaded, radius_m=[100.0, 1000.0]).roll_rad
    assert su[1] > su[0] and sl[1] < sl[0]


def test_matches_independent_fsolve_on_raw_equations(loaded):
    """Reference-problem check: scipy fsolve on (3.19), (3.20) in (v, psi) directly."""
    for radius in (15.0, 60.0, 400.0, 3000.0):
        for side in (1, -1):

            def eqs(x, radius=radius, side=side):
                v, psi = x
                res = residuals(loaded, psi, v * v / radius, 1.0 / radius, side)
                return [res.roll / 1e6, res.lift / 1e6]

            v0 = math.sqrt(3.7 * radius)
            v, psi = fsolve(eqs, [v0, 0.12], xtol=1e-14)
            p = liftoff(loaded, radius, side)
            assert_allclose([p.speed_mps, p.roll_rad], [v, psi], rtol=1e-9)


def test_liftoff_residuals_vanish_and_inner_load_is_zero(loaded):
    sol = solve_liftoff(loaded, radius_m=np.geomspace(12, 8000, 50), direction="right")
    assert sol.converged.all()
    res = residuals(loaded, sol.roll_rad, sol.lateral_accel_mps2, sol.curvature_per_m, -1)
    load = inner_wheel_load_n(loaded, res.lift, -1)
    assert_allclose(res.roll, 0.0, atol=1e-6)  # N m * m, against terms of ~1e6
    assert_allclose(load, 0.0, atol=1e-6)


# -- limit cases --------------------------------------------------------------------------
def test_straight_road_limit(loaded):
    sol = solve_liftoff(loaded, curvature_per_m=np.array([0.0, 1e-9]))
    assert np.isinf(sol.speed_mps[0]) and sol.converged.all()
    assert_allclose(sol.lateral_accel_mps2[0], sol.lateral_accel_mps2[1], rtol=1e-9)
    assert_allclose(sol.roll_rad[0], sol.roll_rad[1], rtol=1e-9)


def test_radius_below_half_chord_is_reported(loaded):
    p = liftoff(loaded, 0.49 * loaded.kingpin_to_roll_centre_m)
    assert p.status == Status.RADIUS_TOO_SMALL and not p.converged and math.isnan(p.speed_mps)


def test_static_inner_wheel_load_is_the_axle_share(loaded):
    """At rest the inner side carries half of W_C a / L plus half of W_U (from (3.19))."""
    st0 = solve_steady(loaded, lateral_accel_mps2=0.0, curvature_per_m=0.0)
    expected = (
        0.5 * loaded.box_weight_n * loaded.cg_long_m / loaded.kingpin_to_roll_centre_m
        + 0.5 * loaded.undercarriage_weight_n
    )
    assert_allclose(st0.inner_wheel_load_n, expected, rtol=1e-12)
    assert_allclose(st0.roll_rad, 0.0, atol=1e-12)  # rounding of the reduced form


def test_steady_state_reaches_liftoff_continuously(loaded):
    radius = 80.0
    p = liftoff(loaded, radius)
    a = np.linspace(0.0, 1.0, 41) * p.lateral_accel_mps2
    st_ = solve_steady(loaded, lateral_accel_mps2=a, curvature_per_m=1 / radius)
    assert np.all(np.diff(st_.roll_rad) > 0) and np.all(np.diff(st_.inner_wheel_load_n) < 0)
    assert_allclose(st_.roll_rad[-1], p.roll_rad, rtol=1e-9)
    assert_allclose(st_.inner_wheel_load_n[-1], 0.0, atol=1e-5)
    beyond = solve_steady(
        loaded, lateral_accel_mps2=1.1 * p.lateral_accel_mps2, curvature_per_m=1 / radius
    )
    assert int(beyond.status) == Status.LIFTED


def test_zero_weight_hung_cargo_gives_chapter_3(unloaded):
    hung = replace(unloaded, hung_cargos=(HungCargo(0.0, 300 * IN, 0.1, 40 * IN, 144 * IN),))
    r = np.array([20.0, 100.0, 1000.0])
    a, b = solve_liftoff(unloaded, radius_m=r), solve_liftoff(hung, radius_m=r)
    assert_allclose(b.speed_mps, a.speed_mps, rtol=1e-13)
    assert_allclose(b.roll_rad, a.roll_rad, rtol=1e-12)


def test_zero_length_cord_equals_cargo_fixed_at_s(unloaded):
    """l = 0: the hung cargo is a point mass fixed at S; merge it into the box (parallel axes)."""
    w_e, b, f, height = 500 * LBF, 300 * IN, 4 * IN, 144 * IN
    hung = replace(unloaded, hung_cargos=(HungCargo(w_e, b, f, 0.0, height),))
    g = unloaded.gravity_mps2
    m_c, m_e = unloaded.box_mass_kg, w_e / g
    c = np.array([-unloaded.cg_long_m, unloaded.cg_lat_m, unloaded.cg_height_m])
    s = np.array([-b, f, height])
    cg = (m_c * c + m_e * s) / (m_c + m_e)

    def shift(m, r):
        return m * (r @ r * np.eye(3) - np.outer(r, r))

    inertia = unloaded.box_inertia_matrix() + shift(m_c, c - cg) + shift(m_e, s - cg)
    merged = replace(
        unloaded,
        box_weight_n=unloaded.box_weight_n + w_e,
        cg_long_m=-cg[0],
        cg_lat_m=cg[1],
        cg_height_m=cg[2],
        box_inertia_kgm2=tuple(tuple(float(x) for x in row) for row in inertia),
    )
    r = np.array([15.0, 100.0, 1000.0])
    for side in ("left", "right"):
        a = solve_liftoff(merged, radius_m=r, direction=side)
        h = solve_liftoff(hung, radius_m=r, direction=side)
        assert_allclose(h.speed_mps, a.speed_mps, rtol=1e-11)
        assert_allclose(h.roll_rad, a.roll_rad, rtol=1e-10)


def test_hung_cargo_preset_cord_is_in_equilibrium():
    tr = load_trailer("thesis-hung-cargo")
    p = liftoff(tr, 300.0)
    assert p.converged and len(p.cargos) == 1
    # The cord leans outward by about atan(a/g) from the true vertical, while the box's own
    # downward axis leans inward by psi (the box top rolls outward): swing = sum of the two.
    swing = p.cargos[0].swing_rad
    assert_allclose(
        swing,
        math.atan(p.lateral_accel_mps2 / tr.gravity_mps2) + p.roll_rad,
        atol=math.radians(0.2),
    )
    assert 0 < math.degrees(p.cargos[0].azimuth_rad) < 2


# -- both directions ----------------------------------------------------------------------
@given(t=st.floats(-0.3, 0.3), f=st.floats(-0.3, 0.3), radius=st.floats(15.0, 5000.0))
def test_right_turn_is_left_turn_of_mirror_image(t, f, radius):
    base = load_trailer("thesis-hung-cargo")
    tr = replace(base, cg_lat_m=t, hung_cargos=(replace(base.hung_cargos[0], lat_pos_m=f),))
    right = liftoff(tr, radius, "right")
    mirror_left = liftoff(tr.mirrored(), radius, "left")
    assert right.converged and mirror_left.converged
    assert_allclose(right.speed_mps, mirror_left.speed_mps, rtol=1e-12)
    assert_allclose(right.roll_rad, mirror_left.roll_rad, rtol=1e-11, atol=1e-15)


def test_left_equals_right_without_lateral_offsets(loaded):
    r = np.geomspace(10, 5000, 64)
    a = solve_liftoff(loaded, radius_m=r, direction="left")
    b = solve_liftoff(loaded, radius_m=r, direction="right")
    assert_allclose(a.speed_mps, b.speed_mps, rtol=1e-14)
    assert_allclose(a.roll_rad, b.roll_rad, rtol=1e-13)


def test_lateral_offset_makes_directions_differ(loaded):
    """Section 4.1.3.3: CG toward the path centre raises liftoff speed (t > 0, left turn)."""
    tr = replace(loaded, cg_lat_m=5 * IN)
    left, right = liftoff(tr, 500.0, "left"), liftoff(tr, 500.0, "right")
    assert left.speed_mps > liftoff(loaded, 500.0).speed_mps > right.speed_mps
    assert left.roll_rad < right.roll_rad


# -- trends of sections 4.1.2-4.1.3 and Table 4.1 ------------------------------------------
def _sweep(tr, change):
    lo, hi = (liftoff(change(tr, x), 500.0) for x in (0, 1))
    return hi.speed_mps - lo.speed_mps, hi.roll_rad - lo.roll_rad, lo.speed_mps


SWEEPS = {
    # name: (function of (trailer, 0|1) over the Appendix range, dv sign unloaded, loaded,
    #        dpsi sign unloaded, loaded) -- from the text of 4.1.2.1 .. 4.1.3.3
    "T": (lambda t, x: replace(t, track_width_m=(62 + 20 * x) * IN), +1, +1, +1, +1),
    "q": (
        lambda t, x: replace(
            t,
            roll_centre_height_m=(19 + 20 * x) * IN,
            fifth_wheel_over_roll_centre_m=(30 - 20 * x) * IN,
        ),
        -1,
        +1,
        -1,
        -1,
    ),
    "d": (
        lambda t, x: replace(
            t, fifth_wheel_over_roll_centre_m=(10 + 20 * x) * IN, cg_height_m=(32 - 20 * x) * IN
        ),
        +1,
        +1,
        -1,
        -1,
    ),
    "k0": (
        lambda t, x: replace(
            t, roll_stiffness_nm_per_rad=(90000 + 100000 * x) * IN * LBF * 180 / math.pi
        ),
        +1,
        +1,
        -1,
        -1,
    ),
    "h": (lambda t, x: replace(t, cg_height_m=(12 + 20 * x) * IN), -1, -1, +1, +1),
    "a": (lambda t, x: replace(t, cg_long_m=(143 + 200 * x) * IN), +1, +1, +1, +1),
    "t": (lambda t, x: replace(t, cg_lat_m=(-10 + 20 * x) * IN), +1, +1, -1, -1),
}


@pytest.mark.parametrize("name", list(SWEEPS))
def test_parameter_trends_of_chapter_4(name, unloaded, loaded):
    change, dv_u, dv_l, dp_u, dp_l = SWEEPS[name]
    for tr, dv, dp in ((unloaded, dv_u, dp_u), (loaded, dv_l, dp_l)):
        d_speed, d_roll, _ = _sweep(tr, change)
        assert np.sign(d_speed) == dv and np.sign(d_roll) == dp


def test_table_4_1_importance_on_liftoff_speed(unloaded, loaded):
    """Table 4.1: weight, track width, CG height, lateral CG 'High'; fifth wheel, fore-aft 'Low'.

    Measured on the unloaded trailer's liftoff speed over the Appendix ranges (for the loaded
    trailer the thesis itself notes the fore-aft curves are "less flat").
    """
    rel = {
        k: abs(_sweep(unloaded, SWEEPS[k][0])[0]) / _sweep(unloaded, SWEEPS[k][0])[2]
        for k in SWEEPS
    }
    for high in ("T", "h", "t"):
        for low in ("d", "a"):
            assert rel[high] > rel[low]
    assert liftoff(loaded, 500.0).speed_mps < liftoff(unloaded, 500.0).speed_mps  # weight
    sol = solve_liftoff(loaded, radius_m=np.geomspace(20, 2000, 20))  # path radius
    assert np.all(np.diff(sol.speed_mps) > 0)
    roll_change = abs(_sweep(loaded, SWEEPS["T"][0])[1]) > abs(_sweep(unloaded, SWEEPS["T"][0])[1])
    assert roll_change  # 4.1.2.1: track width matters more when loaded


HUNG_TRENDS = {
    # field, low, high, R, dv, dpsi, dswing, dazimuth (section 5.2 text); 0 = not checked
    "W_E": ("weight_n", 100 * LBF, 1000 * LBF, 1000.0, -1, +1, -1, +1),
    "H": ("height_m", 44 * IN, 244 * IN, 1000.0, -1, +1, -1, 0),
    "b": ("long_pos_m", 143 * IN, 343 * IN, 1000.0, +1, +1, +1, +1),
    "f": ("lat_pos_m", -10 * IN, 10 * IN, 1000.0, +1, -1, +1, -1),
    "l": ("cord_length_m", 20 * IN, 60 * IN, 1000.0, -1, 0, +1, 0),
}


@pytest.mark.parametrize("name", list(HUNG_TRENDS))
def test_hung_cargo_trends_of_chapter_5(name):
    base = load_trailer("thesis-hung-cargo")
    fld, lo, hi, radius, dv, dp, ds, da = HUNG_TRENDS[name]
    pts = [
        liftoff(replace(base, hung_cargos=(replace(base.hung_cargos[0], **{fld: x}),)), radius)
        for x in (lo, hi)
    ]
    diffs = (
        pts[1].speed_mps - pts[0].speed_mps,
        pts[1].roll_rad - pts[0].roll_rad,
        pts[1].cargos[0].swing_rad - pts[0].cargos[0].swing_rad,
        pts[1].cargos[0].azimuth_rad - pts[0].cargos[0].azimuth_rad,
    )
    for want, got in zip((dv, dp, ds, da), diffs, strict=True):
        if want:
            assert np.sign(got) == want


def test_cargo_hung_at_the_front_swings_forward():
    """5.2.3: "when the cargo is hung at the front ... the azimuthal angle may even become
    negative, which means it swings to the forward direction"."""
    base = load_trailer("thesis-hung-cargo")
    front = replace(base, hung_cargos=(replace(base.hung_cargos[0], long_pos_m=143 * IN),))
    assert liftoff(front, 1000.0).cargos[0].azimuth_rad < 0
    r = solve_liftoff(base, radius_m=[100.0, 1000.0])  # 5.2.2: larger circle, smaller motion
    assert r.swing_rad[0, 1] < r.swing_rad[0, 0] and r.azimuth_rad[0, 1] < r.azimuth_rad[0, 0]


def test_several_hung_cargos_superpose_consistently():
    """Section 7.1: n hung cargos; two identical half-weight cargos at one point = one."""
    base = load_trailer("thesis-hung-cargo")
    c = base.hung_cargos[0]
    half = replace(c, weight_n=c.weight_n / 2)
    two = replace(base, hung_cargos=(half, half))
    r = [50.0, 500.0]
    a, b = solve_liftoff(base, radius_m=r), solve_liftoff(two, radius_m=r)
    assert_allclose(b.speed_mps, a.speed_mps, rtol=1e-12)
    assert_allclose(b.swing_rad[0], a.swing_rad[0], rtol=1e-12)
    assert_allclose(b.swing_rad[1], a.swing_rad[0], rtol=1e-12)


@given(
    k0_scale=st.floats(0.6, 3.0),
    h=st.floats(-0.3, 1.2),
    weight_scale=st.floats(0.2, 1.5),
    radius=st.floats(12.0, 5000.0),
    side=st.sampled_from(["left", "right"]),
)
def test_solver_converges_over_a_wide_family(k0_scale, h, weight_scale, radius, side):
    base = load_trailer("thesis-loaded")
    tr = replace(
        base,
        roll_stiffness_nm_per_rad=base.roll_stiffness_nm_per_rad * k0_scale,
        cg_height_m=h,
        box_weight_n=base.box_weight_n * weight_scale,
    )
    p = liftoff(tr, radius, side)
    assert p.converged, p
    res = residuals(tr, p.roll_rad, p.lateral_accel_mps2, 1 / radius, 1 if side == "left" else -1)
    load = inner_wheel_load_n(tr, res.lift, 1 if side == "left" else -1)
    assert abs(load) < 1e-6 * tr.total_weight_n


@given(
    psi=st.floats(-0.6, 0.6),
    accel=st.floats(0.0, 12.0),
    radius=st.floats(6.2, 1e5),
    side=st.sampled_from([1, -1]),
    t=st.floats(-0.4, 0.4),
)
def test_trigonometric_reduction_is_exact(psi, accel, radius, side, t):
    """liftoff_model.reduced: the fitted polynomials reproduce (3.19)-(3.20) to rounding."""
    from liftoff_model.reduced import reduce_model

    tr = replace(
        load_trailer("thesis-loaded"),
        cg_lat_m=t,
        box_inertia_kgm2=(
            (34789.0, 120.0, -800.0),
            (120.0, 547120.0, 300.0),
            (-800.0, 300.0, 547120.0),
        ),
    )
    model = reduce_model(tr, side)
    w2, lat = model.path(accel, 1 / radius)
    parts = model.parts(side * psi)
    direct = residuals(tr, psi, accel, 1 / radius, side)
    scale = 1e-12 * (
        tr.total_weight_n * tr.kingpin_to_roll_centre_m * tr.track_width_m
        + tr.roll_stiffness_nm_per_rad * tr.kingpin_to_roll_centre_m
    )
    for e, value in enumerate((direct.roll, direct.lift)):
        reduced = parts[e, 0] + parts[e, 1] * w2 + parts[e, 2] * lat
        assert abs(reduced - value) <= scale

"""Liquid cargo: the closed-form free-surface geometry against independent constructions.

* Circle: d = 4 R sin^3(alpha/2) / (3 (alpha - sin alpha)), f = (alpha - sin alpha)/(2 pi); the
  notes' figures d = 0.60/0.42/0.26/0.09 R at 30/50/70/90 % fill (fidelity notes [D]).
* Ellipse (affine image of the circle): against a polygon clip of the section by the free
  surface (bisection on the surface offset), any tilt and fill.
* Naval free-surface correction: for small tilts the liquid CG shifts sideways by
  (I_fs / A) * tilt with I_fs / A = w^3 / (12 A) (w the free-surface width).
* In the 3-D model: a full tank equals the frozen liquid; a partial one lowers liftoff.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from liftoff_model import Status, load_trailer
from liftoff_model.extended import rigid_counterpart, solve_liftoff_extended
from liftoff_model.liquid import (
    Tank,
    circle_cg_distance,
    free_surface_rise_m,
    liquid_cg_offset,
    segment_angle,
)


def tank(a: float, b: float, fill: float) -> Tank:
    return Tank(5.0, 0.0, 1.0, a, b, 8.0, fill, 1e5)


def polygon_clip_centroid(a: float, b: float, fill: float, down: tuple[float, float]):
    """Centroid of the part of the ellipse polygon with n . x >= c holding ``fill`` of the area."""
    th = np.linspace(0.0, 2 * np.pi, 20001)[:-1]
    pts = np.stack([a * np.cos(th), b * np.sin(th)], axis=1)
    n = np.asarray(down) / np.hypot(*down)

    def clip(c: float) -> np.ndarray:
        """Sutherland-Hodgman against one half-plane, vectorised over the edges."""
        q = np.roll(pts, -1, axis=0)
        sp, sq = pts @ n - c, q @ n - c
        with np.errstate(divide="ignore", invalid="ignore"):
            cut = pts + (q - pts) * (sp / (sp - sq))[:, None]
        both = np.stack([pts, cut], axis=1).reshape(-1, 2)
        keep = np.stack([sp >= 0, (sp >= 0) != (sq >= 0)], axis=1).reshape(-1)
        return both[keep]

    def area_centroid(poly: np.ndarray) -> tuple[float, np.ndarray]:
        x, y = poly[:, 0], poly[:, 1]
        xs, ys = np.roll(x, -1), np.roll(y, -1)
        cr = x * ys - xs * y
        area = 0.5 * cr.sum()
        return area, np.array([((x + xs) * cr).sum(), ((y + ys) * cr).sum()]) / (6 * area)

    total = area_centroid(pts)[0]
    lo, hi = -max(a, b), max(a, b)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if area_centroid(clip(mid))[0] > fill * total:
            lo = mid
        else:
            hi = mid
    return area_centroid(clip(0.5 * (lo + hi)))[1]


def test_segment_angle_inverts_fill():
    for f in (0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.999):
        al = segment_angle(f)
        assert_allclose((al - math.sin(al)) / (2 * math.pi), f, rtol=1e-12)


def test_circle_pendulum_lengths_from_notes():
    """Notes: d = 0.60R, 0.42R, 0.26R, 0.09R at 30/50/70/90 % fill (2 digits)."""
    d = [circle_cg_distance(1.0, f) for f in (0.3, 0.5, 0.7, 0.9)]
    assert_allclose(d, [0.60, 0.42, 0.26, 0.09], atol=0.006)
    assert_allclose(circle_cg_distance(1.0, 0.5), 4 / (3 * math.pi), rtol=1e-14)  # half disc


@pytest.mark.parametrize(("a", "b"), [(1.0, 1.0), (1.25, 0.8), (0.9, 1.1)])
@pytest.mark.parametrize("fill", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("tilt_deg", [0.0, 7.0, 25.0])
def test_closed_form_matches_polygon_clip(a, b, fill, tilt_deg):
    """Independent construction: clip a 20000-gon; tolerance 1e-5 of the semi-axis."""
    t = math.radians(tilt_deg)
    down = (math.sin(t), -math.cos(t))
    ref = polygon_clip_centroid(a, b, fill, down)
    got = liquid_cg_offset(tank(a, b, fill), down[0], down[1])
    assert_allclose(got, ref, atol=1e-5 * max(a, b))


@pytest.mark.parametrize(("a", "b"), [(1.0, 1.0), (1.25, 0.8), (0.9, 1.1)])
@pytest.mark.parametrize("fill", [0.2, 0.5, 0.8, 0.95])
def test_small_tilt_equals_naval_free_surface_correction(a, b, fill):
    """dy/dtilt at upright = I_fs / A = w^3 / (12 A) (naval free-surface effect)."""
    tk = tank(a, b, fill)
    eps = 1e-6
    y, _ = liquid_cg_offset(tk, math.sin(eps), -math.cos(eps))
    assert_allclose(y / eps, free_surface_rise_m(tk), rtol=1e-6)
    if a == b:  # a circle: the pendulum length itself
        assert_allclose(free_surface_rise_m(tk), circle_cg_distance(a, fill), rtol=1e-12)


def test_circle_cg_moves_on_circle():
    tk = tank(1.2, 1.2, 0.4)
    for t in np.linspace(-1.0, 1.0, 9):
        y, z = liquid_cg_offset(tk, math.sin(t), -math.cos(t))
        assert_allclose(math.hypot(y, z), circle_cg_distance(1.2, 0.4), rtol=1e-13)
        assert_allclose(math.atan2(y, -z), t, atol=1e-13)


def _tanker(fill: float):
    base = load_trailer("thesis-unloaded")
    tk = Tank(6.5, 0.0, 1.2, 1.0, 1.0, 10.0, fill, 150e3, compartments=3)
    return replace(base, tanks=(tk,))


def test_full_tank_equals_frozen_liquid():
    tr = _tanker(1.0)
    radii = np.array([30.0, 300.0])
    for side in (1, -1):
        liquid = solve_liftoff_extended(tr, radius_m=radii, direction=side)
        frozen = solve_liftoff_extended(rigid_counterpart(tr), radius_m=radii, direction=side)
        assert_allclose(liquid.speed_mps, frozen.speed_mps, rtol=1e-9)


@pytest.mark.parametrize("fill", [0.5, 0.7, 0.9])
def test_partial_fill_lowers_liftoff(fill):
    tr = _tanker(fill)
    radii = np.array([30.0, 300.0])
    for side in (1, -1):
        liquid = solve_liftoff_extended(tr, radius_m=radii, direction=side)
        frozen = solve_liftoff_extended(rigid_counterpart(tr), radius_m=radii, direction=side)
        assert np.all(liquid.status == Status.CONVERGED)
        assert np.all(liquid.speed_mps < frozen.speed_mps)


@pytest.mark.parametrize(("fill", "notes_change"), [(0.5, -0.21), (0.7, -0.13), (0.9, -0.045)])
def test_single_plane_liquid_acts_at_the_tank_axis(fill, notes_change):
    """Metacentre of a circular tank: in a rigid single plane the liquid acts at the axis.

    Liftoff a/g = T / (2 h_axis) (the CG shift d sin(beta) exactly cancels the drop d cos(beta)
    for tan(beta) = a/g); frozen: T / (2 (h_axis - d)).  Notes: R = 1 m, axis 2.0 m up:
    -21 % / -13 % / -4.5 % at 50/70/90 % fill.  Tolerance 1e-4 relative on the ratio (L = 2 km).
    """
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from benchmarks.fidelity import plane_trailer

    track, h_axis = 1.83, 2.0
    tr = plane_trailer(track, h_axis, 0.75, 1.0, math.inf, 1e12)  # stiff suspension, no box
    w = 1000.0 * 9.80665 * fill * math.pi * 10.0
    tr = replace(tr, tanks=(Tank(2000.0, 0.0, h_axis - 0.75, 1.0, 1.0, 10.0, fill, w),))
    k0 = np.array([0.0])
    liquid = solve_liftoff_extended(tr, curvature_per_m=k0).lateral_accel_mps2[0]
    frozen = solve_liftoff_extended(rigid_counterpart(tr), curvature_per_m=k0).lateral_accel_mps2[0]
    assert_allclose(liquid / 9.80665, track / (2 * h_axis), rtol=1e-4)
    change = liquid / frozen - 1
    assert_allclose(change, -circle_cg_distance(1.0, fill) / h_axis, rtol=1e-3)
    assert_allclose(change, notes_change, atol=0.005)

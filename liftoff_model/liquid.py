"""Liquid cargo in partly filled tanks: quasi-static free surface (section 7.1 of [Li2001]).

In a steady turn the free surface of the liquid stays normal to the apparent gravity
``g - a`` (quasi-static: no sloshing).  For a tank of **circular** section of radius ``R`` with a
wetted central angle ``alpha`` (fill ratio ``f = (alpha - sin alpha) / (2 pi)``) the liquid's
centre of gravity lies at the distance

    d = 4 R sin^3(alpha/2) / (3 (alpha - sin alpha))

from the tank axis, on the line through the axis along the apparent gravity: the liquid is a
pendulum of length ``d`` pivoted on the axis, swinging in the tank's cross-section.

An **elliptical** section (semi-axes ``a`` lateral, ``b`` vertical) is the image of the unit
circle under the affine map ``M = diag(a, b)``.  Affine maps carry lines to lines, keep ratios
of areas and carry centroids to centroids, so the liquid segment for the apparent-gravity
direction ``n`` is the image of the circular segment of the same fill whose "down" direction is
``n' = M n / |M n|``; its centroid is ``d_1 M n'`` with ``d_1`` the unit-circle distance.  That
is the closed-form liquid-CG path of the ellipse (tests/model/test_liquid.py checks it against
a polygon clip and against the naval free-surface correction ``I_fs / A = w^3 / (12 A)``).

All functions use plain arithmetic (complex-step safe).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

Array = Any


@dataclass(frozen=True)
class Tank:
    """A tank of elliptical (or circular) section fixed to the cargo box, partly filled.

    Positions are in the thesis's cargo-box frame, like a hung cargo's hanging point S
    (chapter 5 in [Li2001]).

    Parameters
    ----------
    long_pos_m
        Distance from the fifth wheel A back to the middle of the tank (m).
    lat_pos_m
        Lateral position of the tank axis, + = left (m).
    axis_height_m
        Height of the tank axis over the fifth wheel A (m), like the thesis's ``H``.
    semi_axis_lat_m, semi_axis_vert_m
        Lateral and vertical semi-axes of the section (m); equal for a circular tank.
    length_m
        Length of the liquid-filled tank (m), all compartments together.
    fill_ratio
        Liquid volume over tank volume, 0 < f <= 1 (the same in every compartment).
    liquid_weight_n
        Weight of all the liquid (N).
    compartments
        Number of equal compartments along the length; each is a separate pendulum at its
        own middle.  The quasi-static cross-section model neglects the longitudinal surface tilt
        (bulkheads and baffles hold it), so compartments only distribute the mass.
    """

    long_pos_m: float
    lat_pos_m: float
    axis_height_m: float
    semi_axis_lat_m: float
    semi_axis_vert_m: float
    length_m: float
    fill_ratio: float
    liquid_weight_n: float
    compartments: int = 1

    def compartment_long_pos_m(self) -> tuple[float, ...]:
        """Distance from A back to the middle of each compartment (m)."""
        n = self.compartments
        return tuple(self.long_pos_m + self.length_m * ((i + 0.5) / n - 0.5) for i in range(n))

    @property
    def section_area_m2(self) -> float:
        """Area of the full section ``pi a b`` (m^2)."""
        return math.pi * self.semi_axis_lat_m * self.semi_axis_vert_m

    @property
    def liquid_area_m2(self) -> float:
        """Wetted area of the section ``f pi a b`` (m^2)."""
        return self.fill_ratio * self.section_area_m2

    @property
    def rest_cg_depth_m(self) -> float:
        """Depth of the liquid's centre of gravity under the axis at rest (m)."""
        return self.semi_axis_vert_m * unit_cg_distance(self.fill_ratio)

    def density_kgpm3(self, gravity_mps2: float) -> float:
        """Liquid density implied by weight, fill and size (kg/m^3)."""
        return self.liquid_weight_n / (gravity_mps2 * self.liquid_area_m2 * self.length_m)


def segment_angle(fill_ratio: float) -> float:
    """Wetted central angle ``alpha`` of a circular section with fill ``f`` (rad).

    Solves ``alpha - sin alpha = 2 pi f`` by Newton's method (monotone, converges from pi).
    """
    if not 0.0 < fill_ratio <= 1.0:
        raise ValueError(f"fill ratio must lie in (0, 1], got {fill_ratio!r}")
    target = 2.0 * math.pi * fill_ratio
    # Start from the small-fill asymptote alpha^3/6 = target for low fills, else pi.
    alpha = (6.0 * target) ** (1.0 / 3.0) if fill_ratio < 0.05 else math.pi
    for _ in range(100):
        step = (alpha - math.sin(alpha) - target) / (1.0 - math.cos(alpha) + 1e-300)
        alpha = min(max(alpha - step, 1e-12), 2.0 * math.pi)
        if abs(step) < 1e-15:
            break
    return alpha


def unit_cg_distance(fill_ratio: float) -> float:
    """Distance of the liquid's CG from the axis of a unit circle, ``d / R``.

    ``d = 4 R sin^3(alpha/2) / (3 (alpha - sin alpha))``; zero for a full tank.
    """
    if fill_ratio >= 1.0:
        return 0.0
    alpha = segment_angle(fill_ratio)
    return 4.0 * math.sin(0.5 * alpha) ** 3 / (3.0 * (alpha - math.sin(alpha)))


def circle_cg_distance(radius_m: float, fill_ratio: float) -> float:
    """Pendulum length ``d`` of the liquid in a circular tank of radius ``R`` (m)."""
    return radius_m * unit_cg_distance(fill_ratio)


def liquid_cg_offset(tank: Tank, down_lat: Array, down_vert: Array) -> tuple[Array, Array]:
    """Liquid CG relative to the tank axis for an apparent gravity in the section plane.

    Parameters
    ----------
    tank
        The tank.
    down_lat, down_vert
        Components of the apparent gravity ``g - a`` along the tank's lateral and vertical
        axes (any scale; ``(0, -1)`` is upright at rest).

    Returns
    -------
    (lateral, vertical) offset of the liquid's centre of gravity from the axis (m).
    """
    a, b = tank.semi_axis_lat_m, tank.semi_axis_vert_m
    d1 = unit_cg_distance(tank.fill_ratio)
    m_lat, m_vert = a * down_lat, b * down_vert  # M n, then normalised: n'
    norm = np.sqrt(m_lat * m_lat + m_vert * m_vert)
    return d1 * a * m_lat / norm, d1 * b * m_vert / norm


def free_surface_width_m(tank: Tank) -> float:
    """Width of the free surface when upright, ``w = 2 a sin(alpha / 2)`` (m)."""
    return 2.0 * tank.semi_axis_lat_m * math.sin(0.5 * segment_angle(tank.fill_ratio))


def free_surface_rise_m(tank: Tank) -> float:
    """Naval free-surface correction ``I_fs / A = w^3 / (12 A)`` (m), small tilts."""
    w = free_surface_width_m(tank)
    return w**3 / (12.0 * tank.liquid_area_m2)

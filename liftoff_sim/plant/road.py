"""Banked road surfaces, represented under the axle by a moving (mocap) tangent plane.

MuJoCo needs one smooth surface under the wheels: a static ring of box facets was tried
and rejected (at each seam a wheel touched two boxes at the same penetration, the two soft
contacts doubled the force and the wheel bounced).  Instead the road is a plane that
:class:`~liftoff_sim.plant.run.Plant` re-poses every step, tangent to the real surface along
the road's cross-section through the undercarriage's roll centre P, where both wheels sit.
The road is static physically: the plane only slides within the surface, and the tyre
forces use the wheels' own velocities.

* :class:`ConeRoad` -- a constant-radius turn banked by ``b`` toward its centre: the cone
  ``z = (r - R) tan b``; its tangent plane along the radial line through P.  The wheels are
  within ~1e-3 rad of that line: the plane deviates from the cone by < 1e-6 m under them.
* :class:`BankedPathRoad` -- a road whose centreline is A's path (height 0) and whose
  cross-section at distance ``s`` is a straight line tilted by ``bank(s)`` (positive lowers
  the left edge); the plane through the centreline point nearest P, tilted by the bank
  there.  For constant curvature and bank this is the cone above; with a varying bank the
  wheels' stations differ from P's by ~0.1 m, an error of (db/ds) 0.1 m x T/2 in height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _plane_quat(heading: float, bank: float) -> tuple[float, float, float, float]:
    """``q_z(heading) * q_x(-bank)`` (w, x, y, z): x along the road, left edge down by bank."""
    cz, sz = math.cos(0.5 * heading), math.sin(0.5 * heading)
    cb, sb = math.cos(-0.5 * bank), math.sin(-0.5 * bank)
    return (cz * cb, cz * sb, sz * sb, sz * cb)


@dataclass(frozen=True)
class ConeRoad:
    """A turn banked toward ``centre_xy``: the cone, height 0 on the circle ``radius_m``."""

    centre_xy: tuple[float, float]
    radius_m: float
    bank_rad: float

    def plane(
        self, px: float, py: float, key: int = 0
    ) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """Position and quaternion (w, x, y, z) of the tangent plane at point (px, py)."""
        del key
        cx, cy = self.centre_xy
        theta = math.atan2(py - cy, px - cx)
        r = self.radius_m
        pos = (cx + r * math.cos(theta), cy + r * math.sin(theta), 0.0)
        # Tangent direction (counter-clockwise) is the plane's x; rising outward.
        return pos, _plane_quat(theta + 0.5 * math.pi, self.bank_rad)


class BankedPathRoad:
    """A road along sampled centreline points with a bank per point (see module docstring).

    Parameters
    ----------
    x, y, heading, bank
        Centreline samples (m, m, rad, rad), ordered along the road and dense (the path's
        step grid); ``bank > 0`` lowers the road's left edge.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, heading: np.ndarray, bank: np.ndarray):
        self.x, self.y = x.tolist(), y.tolist()
        self.heading, self.bank = heading.tolist(), bank.tolist()
        self._j: dict[int, int] = {}

    def _nearest(self, px: float, py: float, key: int) -> int:
        """Index of the centreline point nearest (px, py), searched on from ``key``'s last."""
        x, y, j = self.x, self.y, self._j.get(key, 0)
        n = len(x)

        def d2(k: int) -> float:
            return (x[k] - px) ** 2 + (y[k] - py) ** 2

        best = d2(j)
        while j + 1 < n and d2(j + 1) <= best:
            j += 1
            best = d2(j)
        while j > 0 and d2(j - 1) < best:
            j -= 1
            best = d2(j)
        self._j[key] = j
        return j

    def plane(
        self, px: float, py: float, key: int = 0
    ) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """Position and quaternion (w, x, y, z) of the road's plane under (px, py).

        ``key`` identifies the wheel, so that each keeps its own search position.
        """
        j = self._nearest(px, py, key)
        return (self.x[j], self.y[j], 0.0), _plane_quat(self.heading[j], self.bank[j])


Road = ConeRoad | BankedPathRoad

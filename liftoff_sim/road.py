"""Roads: curvature against arc length (straights, arcs, clothoids, spirals, lane changes)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

SegmentKind = Literal["straight", "arc", "clothoid", "spiral", "lane-change"]


# ======================================================================================
# Road: curvature as a function of arc length
# ======================================================================================
@dataclass(frozen=True)
class Segment:
    """One piece of road, curvature ``kappa(u)`` over ``0 <= u <= length_m``.

    Curvatures are signed, REP 103: ``> 0`` turns left.  Build segments with
    :func:`straight`, :func:`arc`, :func:`clothoid`, :func:`spiral`, :func:`lane_change`.

    Parameters
    ----------
    kind
        ``"straight"``, ``"arc"`` (constant), ``"clothoid"`` (curvature linear in arc length),
        ``"spiral"`` (radius linear in arc length) or ``"lane-change"`` (one sine period of
        curvature, heading back to its start at the end).
    length_m
        Arc length of the segment (m).
    start_curvature_per_m, end_curvature_per_m
        Curvature at the start and end (1/m, signed).
    lateral_offset_m
        Lateral displacement of a lane change (m, + = to the left).
    """

    kind: SegmentKind
    length_m: float
    start_curvature_per_m: float = 0.0
    end_curvature_per_m: float = 0.0
    lateral_offset_m: float = 0.0

    def __post_init__(self) -> None:
        if not self.length_m > 0:
            raise ValueError(f"segment length must be > 0, got {self.length_m}")
        if self.kind == "spiral" and not (
            self.start_curvature_per_m * self.end_curvature_per_m > 0
        ):
            raise ValueError("a spiral needs nonzero start and end curvatures of one sign")

    @property
    def _lane_change_amplitude(self) -> float:
        # kappa = A sin(2 pi u / Ls) => offset = A Ls^2 / (2 pi) (small heading angles).
        return 2.0 * math.pi * self.lateral_offset_m / self.length_m**2

    def curvature(self, u: np.ndarray) -> np.ndarray:
        """Curvature at ``u`` metres into the segment (1/m)."""
        k0, k1, ls = self.start_curvature_per_m, self.end_curvature_per_m, self.length_m
        if self.kind in ("straight", "arc"):
            return np.full_like(u, k0)
        if self.kind == "clothoid":
            return k0 + (k1 - k0) * u / ls
        if self.kind == "spiral":
            return 1.0 / (1.0 / k0 + (1.0 / k1 - 1.0 / k0) * u / ls)
        return self._lane_change_amplitude * np.sin(2.0 * math.pi * u / ls)

    def heading(self, u: np.ndarray) -> np.ndarray:
        """Heading change ``integral_0^u kappa`` (rad), analytic."""
        k0, k1, ls = self.start_curvature_per_m, self.end_curvature_per_m, self.length_m
        if self.kind in ("straight", "arc"):
            return k0 * u
        if self.kind == "clothoid":
            return k0 * u + 0.5 * (k1 - k0) * u * u / ls
        if self.kind == "spiral":
            r0, r1 = 1.0 / k0, 1.0 / k1
            if r1 == r0:
                return k0 * u
            b = (r1 - r0) / ls
            return np.log((r0 + b * u) / r0) / b
        amp = self._lane_change_amplitude
        return amp * ls / (2.0 * math.pi) * (1.0 - np.cos(2.0 * math.pi * u / ls))

    def mirrored(self) -> Segment:
        """The same segment turning the other way."""
        return Segment(
            self.kind,
            self.length_m,
            -self.start_curvature_per_m,
            -self.end_curvature_per_m,
            -self.lateral_offset_m,
        )


def straight(length_m: float) -> Segment:
    """A straight of ``length_m`` (m)."""
    return Segment("straight", length_m)


def arc(radius_m: float, length_m: float) -> Segment:
    """A circular arc of signed radius ``radius_m`` (m, > 0 left) and length ``length_m``."""
    return Segment("arc", length_m, 1.0 / radius_m, 1.0 / radius_m)


def clothoid(length_m: float, start_curvature_per_m: float, end_curvature_per_m: float) -> Segment:
    """A clothoid (Euler spiral): curvature linear in arc length (1/m, signed)."""
    return Segment("clothoid", length_m, start_curvature_per_m, end_curvature_per_m)


def spiral(length_m: float, start_radius_m: float, end_radius_m: float) -> Segment:
    """A decreasing- (or increasing-) radius spiral: radius linear in arc length (m, signed)."""
    return Segment("spiral", length_m, 1.0 / start_radius_m, 1.0 / end_radius_m)


def lane_change(length_m: float, offset_m: float) -> Segment:
    """A sinusoidal-curvature lane change of lateral offset ``offset_m`` (m, + = left)."""
    return Segment("lane-change", length_m, lateral_offset_m=offset_m)


@dataclass(frozen=True)
class Road:
    """A sequence of segments; beyond its end the last curvature continues."""

    segments: tuple[Segment, ...]

    @property
    def length_m(self) -> float:
        """Total arc length (m)."""
        return float(sum(s.length_m for s in self.segments))

    def _locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        lengths = np.array([seg.length_m for seg in self.segments])
        starts = np.concatenate(([0.0], np.cumsum(lengths)[:-1]))
        idx = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(lengths) - 1)
        return idx, s - starts[idx], starts

    def curvature(self, s: np.ndarray) -> np.ndarray:
        """Signed curvature at arc length ``s`` (1/m)."""
        s = np.asarray(s, dtype=float)
        idx, u, _ = self._locate(s)
        out = np.empty_like(s)
        for i, seg in enumerate(self.segments):
            m = idx == i
            out[m] = seg.curvature(np.minimum(u[m], seg.length_m))
        last = self.segments[-1]
        beyond = s > self.length_m
        out[beyond] = last.curvature(np.array([last.length_m]))[0]
        return out

    def heading(self, s: np.ndarray) -> np.ndarray:
        """Heading at arc length ``s`` relative to the start (rad, REP 103 yaw)."""
        s = np.asarray(s, dtype=float)
        idx, u, _ = self._locate(s)
        ends = np.array([float(seg.heading(np.array([seg.length_m]))[0]) for seg in self.segments])
        offsets = np.concatenate(([0.0], np.cumsum(ends)[:-1]))
        out = np.empty_like(s)
        for i, seg in enumerate(self.segments):
            m = idx == i
            uu = u[m]
            inside = np.minimum(uu, seg.length_m)
            out[m] = offsets[i] + seg.heading(inside)
            if i == len(self.segments) - 1:  # continue beyond the end at the last curvature
                k_end = seg.curvature(np.array([seg.length_m]))[0]
                out[m] += k_end * np.maximum(uu - seg.length_m, 0.0)
        return out

    def mirrored(self) -> Road:
        """The mirror-image road (every curvature sign flipped)."""
        return Road(tuple(s.mirrored() for s in self.segments))

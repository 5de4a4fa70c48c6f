"""Exact reduction of (3.19)-(3.20) to trigonometric polynomials in the roll angle.

For a cargo box with fixed cargo, every term of (3.19) and (3.20) in [Li2001] is a polynomial
of degree two in ``cos(theta)``, ``sin(theta)`` (``r_AC = R_(U-u)^T r_AC^0`` is linear in
them, eq. (3.32), and each term is at most bilinear in ``r_AC`` or ``R_(U-u)``, eq. (3.26)),
plus the spring term ``k0 theta`` of (3.24); and it is linear in the two path quantities
``omega**2`` and ``omega**2 sqrt(R**2 - (L/2)**2)``.  So for each turn direction

    residual = P0(theta) + omega**2 Pw(theta) + omega**2 sqrt(R**2 - (L/2)**2) Pl(theta)

with each ``P`` a combination of ``1, cos, sin, cos 2theta, sin 2theta, theta``.  The
coefficients are obtained once per trailer by sampling the moment balances on a uniform
grid of ``theta`` (where this basis is orthogonal up to the linear term) and solving the
least-squares system, which is exact up to rounding because the basis is complete; the fit
error is checked.  Newton's method on the reduced form then costs a few array operations.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from .equations import moment_balances
from .road import Road
from .trailer import Trailer

Array = Any
_N_SAMPLES = 24
_FIT_TOL = 1e-11


def basis(theta: Array) -> tuple[Array, ...]:
    """``(1, cos, sin, cos 2theta, sin 2theta, theta)``: the functions of the reduction."""
    return (
        np.ones_like(theta),
        np.cos(theta),
        np.sin(theta),
        np.cos(2 * theta),
        np.sin(2 * theta),
        theta,
    )


def _dbasis(theta: Array) -> tuple[Array, ...]:
    return (
        np.zeros_like(theta),
        -np.sin(theta),
        np.cos(theta),
        -2 * np.sin(2 * theta),
        2 * np.cos(2 * theta),
        np.ones_like(theta),
    )


@dataclass(frozen=True)
class ReducedModel:
    """Coefficients of the reduced roll and liftoff equations for one turn direction.

    ``coef[e, part, k]``: equation ``e`` (0 = roll (3.20), 1 = lift (3.19)), ``part`` (0 =
    static, 1 = per ``omega**2``, 2 = per lateral term), basis function ``k``.
    """

    side: int
    coef: np.ndarray
    half_chord_m: float

    def parts(self, theta: Array, derivative: bool = False) -> np.ndarray:
        """Values (or theta-derivatives) of the six polynomials, shape (2, 3, ...)."""
        b = np.asarray(_dbasis(theta) if derivative else basis(theta))
        flat = self.coef.reshape(6, 6) @ b.reshape(6, -1)
        return flat.reshape((2, 3, *b.shape[1:]))

    def coefficients(self, accel: np.ndarray, kappa: np.ndarray) -> np.ndarray:
        """Per-point basis coefficients of both equations at ``(a, kappa)``, shape (2, 6, n).

        ``P0 + omega**2 Pw + omega**2 sqrt(R^2 - (L/2)^2) Pl`` combined once per point;
        index 0 = roll (3.20), 1 = lift (3.19).
        """
        w2, lat = self.path(accel, kappa)
        path = np.stack((np.ones_like(w2), w2, lat)).reshape(3, -1)
        per_point = self.coef.transpose(0, 2, 1).reshape(12, 3) @ path
        return per_point.reshape((2, 6, *np.shape(w2)))

    @staticmethod
    def equation(c: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """An equation and its theta-derivative from per-point coefficients ``c`` (6, n)."""
        f, df, _ = ReducedModel.equation_d2(c, theta)
        return f, df

    @staticmethod
    def equation_d2(c: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """An equation and its first and second theta-derivatives (coefficients ``c`` (6, n))."""
        cos, sin = np.cos(theta), np.sin(theta)
        cos2, sin2 = cos * cos - sin * sin, 2.0 * sin * cos
        a1, a2 = c[1] * cos + c[2] * sin, c[3] * cos2 + c[4] * sin2
        f = c[0] + a1 + a2 + c[5] * theta
        df = c[2] * cos - c[1] * sin + 2.0 * (c[4] * cos2 - c[3] * sin2) + c[5]
        return f, df, -a1 - 4.0 * a2

    @staticmethod
    def values(c: np.ndarray, theta: np.ndarray, cos: np.ndarray, sin: np.ndarray) -> np.ndarray:
        """The equations of per-point coefficients ``c`` (m, 6, n) at ``theta``, shape (m, n)
        (``cos``, ``sin``: of ``theta``)."""
        b = np.stack((np.ones_like(theta), cos, sin, cos * cos - sin * sin, 2.0 * sin * cos, theta))
        return np.asarray(np.einsum("mkn,kn->mn", c, b))

    def path(self, accel: Array, kappa: Array) -> tuple[Array, Array]:
        """``(omega**2, omega**2 sqrt(R^2 - (L/2)^2))`` from lateral accel and curvature."""
        return accel * kappa, accel * np.sqrt(1.0 - (kappa * self.half_chord_m) ** 2)


@functools.lru_cache(maxsize=256)
def reduce_model(trailer: Trailer, side: int, road: Road | None = None) -> ReducedModel:
    """Fit the exact trigonometric-polynomial form of (3.19)-(3.20) for ``side`` (+1/-1).

    With a ``road`` (bank, grade) the thesis's rigid trailer keeps the same form: gravity and
    the yaw axis only change direction, every term stays at most bilinear in the rotated
    vectors (:func:`~liftoff_model.equations.moment_balances`).

    Raises
    ------
    ValueError
        If the trailer has hung cargo (not polynomial) or the fit is not exact.
    """
    if trailer.hung_cargos:
        raise ValueError("the reduction holds for fixed cargo only")
    theta = np.linspace(-np.pi, np.pi, _N_SAMPLES, endpoint=False)
    design = np.stack(basis(theta), axis=1)
    # One evaluation at the three path points (0, 0), (1, 0), (0, 1) side by side.
    th3 = np.tile(side * theta, 3)
    w2 = np.repeat([0.0, 1.0, 0.0], theta.size)
    lat = np.repeat([0.0, 0.0, 1.0], theta.size)
    res = moment_balances(trailer, th3, w2, lat, side, road=road)
    values = np.empty((theta.size, 6))  # columns: (equation, part)
    refs = np.zeros(6)
    for e, full in enumerate((res.roll, res.lift)):
        y = np.broadcast_to(full, th3.shape).reshape(3, theta.size)
        values[:, 3 * e] = y[0]
        # Rounding of the differences is relative to the full residual, not to y.
        values[:, 3 * e + 1] = y[1] - y[0]
        values[:, 3 * e + 2] = y[2] - y[0]
        refs[3 * e + 1 : 3 * e + 3] = np.max(np.abs(y[0]))
    c, *_ = np.linalg.lstsq(design, values, rcond=None)
    err = np.max(np.abs(design @ c - values), axis=0)
    scale = np.maximum(np.maximum(np.max(np.abs(values), axis=0), refs), 1.0)
    if np.any(err > _FIT_TOL * scale):
        worst = float(np.max(err / scale))
        raise ValueError(f"trigonometric reduction not exact (error {worst:.1e})")
    coef = c.T.reshape(2, 3, 6)
    return ReducedModel(side, coef, 0.5 * trailer.kingpin_to_roll_centre_m)

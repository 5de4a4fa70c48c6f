"""Online calibration of the trailer from its own steady roll response (pure, no ROS).

The model's steady roll ``psi(a, kappa)`` of eq. (3.20) [Li2001] is fitted to the measured
roll of quasi-steady segments (:mod:`.segments`) by weighted, regularised Gauss-Newton in two
unknowns: the cargo box's CG height over the fifth wheel ``h`` and its lateral offset ``t``.

What the steady roll can and cannot tell
----------------------------------------
The roll moment about the A-P axis, the box weight times the CG height over that axis, is
what the steady roll pins down: gravity's overturning moment and the lateral force's moment
are both proportional to it, so every ``(W_C, h)`` with the same product gives (nearly) the
same ``psi(a)``.  The weight therefore comes from ``known_box_weight_n`` (an axle-load or
air-bellows reading, when one is given) or else the configured box weight; ``h`` is fitted at
that weight.  The remaining error when only the product is known is a *bias* not covered by
the interval (measured with the model, loaded thesis trailer, R = 100 m, see README):
a box really at 60 % of the configured weight is estimated 15-18 % too fast, at 120 % 6-7 %
too slow.  A constant lean (the roll at zero lateral acceleration, from straight, rest and
both curve directions, after the commissioned ``roll_bias``) is the lateral offset ``t``.

Uncertainty: the covariance of ``(h, t)`` (the Gauss-Newton normal matrix with the prior,
scaled by the residual chi-square when that exceeds one) is propagated through the liftoff
speed by finite differences; the interval is Student-t 95 % on ``max(1, n - 2)`` degrees of
freedom.  Outliers (a banked curve or a transient that slipped through: a roll off the fit
by more than ``outlier_rad`` and 4 sigma) are rejected one at a time.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats

from liftoff_model import liftoff, solve_steady
from liftoff_model.config import validate_trailer
from liftoff_model.errors import LiftoffError
from liftoff_model.trailer import Trailer

from .segments import Segment, SegmentKind

__all__ = [
    "CalibrationError",
    "CalibrationEstimate",
    "CalibrationParams",
    "CalibrationState",
    "LiftoffFigure",
    "estimate",
    "trailer_with",
]

FIGURE_RADII_M = (100.0, 300.0)
DIRECTIONS = ("left", "right")


class CalibrationError(LiftoffError, ValueError):
    """A bad calibration input or parameter (the message names the field)."""


class CalibrationState(enum.IntEnum):
    """As ``liftoff_msgs/LiftoffCalibration.state``."""

    LEARNING = 0
    CONFIDENT = 1
    MISMATCH = 2


@dataclass(frozen=True)
class CalibrationParams:
    """Settings of the fit (SI)."""

    roll_bias_rad: float = 0.0
    """Roll-sensor bias from commissioning, subtracted from every measured roll."""
    known_box_weight_n: float | None = None
    """Measured box weight (axle load minus undercarriage) or None: the configured one."""
    min_curves: int = 3
    confident_ratio: float = 0.05
    """Interval half-width / liftoff speed at or below which the estimate is confident."""
    mismatch_ratio: float = 0.05
    """Configured liftoff speed off the estimate by more than this (and outside the interval)."""
    curve_sigma_rad: float = math.radians(0.08)
    """Per-segment roll error floor of a curve (sensor, model, residual transient)."""
    straight_sigma_rad: float = math.radians(0.3)
    """Per-segment roll error of straight road / rest (road crown, parking slope)."""
    prior_cg_height_sigma_m: float = 1.0
    prior_cg_lat_sigma_m: float = 0.3
    outlier_rad: float = math.radians(0.5)
    tyre_stiffness_n_per_m: float = 3.6e6
    """Vertical stiffness of one side's tyres (N/m; 4 x 0.9 MN/m, tandem duals) for the
    undercarriage's roll on its tyres, which the rigid model lacks; 0 = rigid."""

    def validate(self) -> None:
        checks = (
            ("roll_bias", self.roll_bias_rad, -0.2, 0.2),
            ("min_curves", self.min_curves, 1, 1000),
            ("confident_ratio", self.confident_ratio, 1e-4, 1.0),
            ("mismatch_ratio", self.mismatch_ratio, 0.0, 1.0),
            ("tyre_stiffness", self.tyre_stiffness_n_per_m, 0.0, 1e9),
        )
        for name, v, lo, hi in checks:
            if isinstance(v, bool) or not (math.isfinite(v) and lo <= v <= hi):
                raise CalibrationError(f"{name} = {v!r}: allowed range [{lo:g}, {hi:g}]")
        w = self.known_box_weight_n
        if w is not None and not (math.isfinite(w) and 1.0 <= w <= 1e7):
            raise CalibrationError(f"known_box_weight = {w!r} N: allowed range [1, 1e7] N")


@dataclass(frozen=True)
class LiftoffFigure:
    """Liftoff speed of the estimated trailer at one radius and direction."""

    radius_m: float
    direction: int
    """+1 left, -1 right."""
    speed_mps: float
    low_mps: float
    high_mps: float
    """95 % interval (m/s)."""
    configured_mps: float
    """The configured trailer's liftoff speed (m/s)."""

    @property
    def half_width_ratio(self) -> float:
        return 0.5 * (self.high_mps - self.low_mps) / self.speed_mps


@dataclass(frozen=True)
class CalibrationEstimate:
    """What the calibration knows about the trailer."""

    state: CalibrationState
    trailer: Trailer
    """The estimated trailer (the configured one while nothing is known)."""
    cg_height_m: float
    cg_height_sigma_m: float
    cg_lat_m: float
    cg_lat_sigma_m: float
    box_weight_n: float
    weight_measured: bool
    """True: ``known_box_weight_n``; False: the configured weight (only W h is learned)."""
    figures: tuple[LiftoffFigure, ...]
    curves_used: int
    segments_used: int
    segments_rejected: int
    roll_rms_rad: float
    """RMS residual of the fit (rad)."""
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def max_half_width_ratio(self) -> float:
        return max((f.half_width_ratio for f in self.figures), default=math.inf)

    def figure(self, radius_m: float, direction: int) -> LiftoffFigure:
        for f in self.figures:
            if f.radius_m == radius_m and f.direction == direction:
                return f
        raise KeyError((radius_m, direction))

    def summary(self) -> str:
        f = {(x.radius_m, x.direction): x for x in self.figures}
        parts = [
            f"{self.state.name.lower()}: h = {self.cg_height_m:.3f} +- "
            f"{1.96 * self.cg_height_sigma_m:.3f} m, t = {self.cg_lat_m:+.3f} +- "
            f"{1.96 * self.cg_lat_sigma_m:.3f} m, W_C = {self.box_weight_n / 1e3:.1f} kN "
            f"({'measured' if self.weight_measured else 'configured'}), "
            f"{self.curves_used} curves / {self.segments_used} segments"
        ]
        for (r, d), x in sorted(f.items()):
            parts.append(
                f"v_lift({r:g} m, {'left' if d > 0 else 'right'}) = {x.speed_mps:.2f} "
                f"[{x.low_mps:.2f}, {x.high_mps:.2f}] m/s (configured {x.configured_mps:.2f})"
            )
        return "; ".join(parts)


def trailer_with(base: Trailer, h: float, t: float, weight_n: float | None = None) -> Trailer:
    """``base`` with the box CG height, lateral offset and (optionally) weight replaced.

    A new weight scales the box inertia with it (same radius of gyration).
    """
    changes: dict[str, object] = {"cg_height_m": float(h), "cg_lat_m": float(t)}
    if weight_n is not None and weight_n != base.box_weight_n:
        f = weight_n / base.box_weight_n
        changes["box_weight_n"] = float(weight_n)
        changes["box_inertia_kgm2"] = tuple(tuple(x * f for x in r) for r in base.box_inertia_kgm2)
    return replace(base, **changes)  # type: ignore[arg-type]


def _predict(tr: Trailer, segs: Sequence[Segment], tyre_k: float = 0.0) -> np.ndarray:
    """Signed (REP 103) steady roll of ``tr`` for each segment (rad).

    The model's box roll about the A-P axis plus, with ``tyre_k`` (vertical stiffness of
    one side's tyres, N/m), the undercarriage's roll on its tyres
    ``2 (N_in(0) - N_in(a)) / (k T)`` from the model's inner-wheel load transfer.
    """
    out = np.empty(len(segs))
    for side, name in ((1, "left"), (-1, "right")):
        idx = [i for i, s in enumerate(segs) if (s.direction or 1) == side]
        if not idx:
            continue
        a = np.array([abs(segs[i].lateral_accel_mps2) if segs[i].direction else 0.0 for i in idx])
        k = np.array([abs(segs[i].curvature_per_m) if segs[i].direction else 0.0 for i in idx])
        st = solve_steady(tr, lateral_accel_mps2=a, curvature_per_m=k, direction=name)
        roll = st.roll_rad
        if tyre_k > 0:
            st0 = solve_steady(tr, lateral_accel_mps2=0.0 * a, curvature_per_m=k, direction=name)
            transfer = st0.inner_wheel_load_n - st.inner_wheel_load_n
            roll = roll + 2.0 * transfer / (tyre_k * tr.track_width_m)
        out[idx] = side * roll
    return out


def _sigmas(segs: Sequence[Segment], p: CalibrationParams) -> np.ndarray:
    out = np.empty(len(segs))
    for i, s in enumerate(segs):
        if s.kind == SegmentKind.CURVE:
            # bins are correlated over ~1 s (roll filter, roll mode): n_eff = duration / 1 s
            n_eff = max(1.0, s.duration_s)
            out[i] = math.hypot(p.curve_sigma_rad, s.roll_std_rad / math.sqrt(n_eff))
        else:
            out[i] = p.straight_sigma_rad
    return out


_STEP = (1e-4, 1e-4)


def _fit(
    base: Trailer,
    segs: Sequence[Segment],
    y: np.ndarray,
    sig: np.ndarray,
    p: CalibrationParams,
    weight: float,
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """``(theta, cov, chi2_data, residuals)`` of the regularised fit of (h, t)."""
    prior = np.array([base.cg_height_m, base.cg_lat_m])
    psig = np.array([p.prior_cg_height_sigma_m, p.prior_cg_lat_sigma_m])
    half_t = 0.5 * base.track_width_m * 0.95
    lo, hi = np.array([-1.0, -half_t]), np.array([5.0, half_t])
    theta = prior.copy()

    def model(th: np.ndarray) -> np.ndarray:
        return _predict(trailer_with(base, th[0], th[1], weight), segs, p.tyre_stiffness_n_per_m)

    jac = np.zeros((len(segs), 2))
    r = (y - model(theta)) / sig
    for _ in range(25):
        f0 = model(theta)
        for j in range(2):
            d = np.zeros(2)
            d[j] = _STEP[j]
            jac[:, j] = (model(theta + d) - f0) / _STEP[j]
        jw = jac / sig[:, None]
        r = (y - f0) / sig
        bad = ~np.isfinite(r) | ~np.isfinite(jw).all(axis=1)
        if bad.any():  # beyond the static stability of the candidate: back off
            theta = 0.5 * (theta + prior)
            continue
        a = jw.T @ jw + np.diag(1.0 / psig**2)
        g = jw.T @ r - (theta - prior) / psig**2
        step = np.linalg.solve(a, g)
        step = np.clip(step, -0.3, 0.3)
        theta = np.clip(theta + step, lo, hi)
        if np.all(np.abs(step) < 1e-6):
            break
    f0 = model(theta)
    jw = jac / sig[:, None]
    a = jw.T @ jw + np.diag(1.0 / psig**2)
    res = y - f0
    chi2 = float(np.sum((res / sig) ** 2))
    return theta, np.linalg.inv(a), chi2, res


def _figures(
    tr: Trailer, cfg: Trailer, cov: np.ndarray, dof: int, weight: float
) -> tuple[LiftoffFigure, ...]:
    q = float(stats.t.ppf(0.975, dof)) if dof < 200 else 1.96
    out = []
    for r in FIGURE_RADII_M:
        for side, name in ((1, "left"), (-1, "right")):
            v = liftoff(tr, r, name).speed_mps
            grad = np.zeros(2)
            for j, attr in enumerate(("cg_height_m", "cg_lat_m")):
                d = 1e-4
                th = [tr.cg_height_m, tr.cg_lat_m]
                th[j] += d
                grad[j] = (
                    liftoff(trailer_with(tr, th[0], th[1], weight), r, name).speed_mps - v
                ) / d
                del attr
            sd = math.sqrt(max(0.0, float(grad @ cov @ grad)))
            out.append(
                LiftoffFigure(r, side, v, v - q * sd, v + q * sd, liftoff(cfg, r, name).speed_mps)
            )
    return tuple(out)


def estimate(
    configured: Trailer, segments: Sequence[Segment], params: CalibrationParams | None = None
) -> CalibrationEstimate:
    """Fit the configured trailer's ``h`` and ``t`` to ``segments`` (see the module doc)."""
    p = params or CalibrationParams()
    p.validate()
    weight = p.known_box_weight_n if p.known_box_weight_n is not None else configured.box_weight_n
    segs = [s for s in segments if math.isfinite(s.roll_rad)]
    notes: list[str] = []
    n_curves = sum(1 for s in segs if s.kind == SegmentKind.CURVE)
    if n_curves == 0:
        tr = trailer_with(configured, configured.cg_height_m, configured.cg_lat_m, weight)
        cov = np.diag([p.prior_cg_height_sigma_m**2, p.prior_cg_lat_sigma_m**2])
        return CalibrationEstimate(
            CalibrationState.LEARNING,
            tr,
            tr.cg_height_m,
            p.prior_cg_height_sigma_m,
            tr.cg_lat_m,
            p.prior_cg_lat_sigma_m,
            weight,
            p.known_box_weight_n is not None,
            _figures(tr, configured, cov, 1, weight),
            0,
            len(segs),
            0,
            math.nan,
            ("no curve segment yet",),
        )
    y = np.array([s.roll_rad - p.roll_bias_rad for s in segs])
    sig = _sigmas(segs, p)
    keep = np.ones(len(segs), dtype=bool)
    rejected = 0
    while True:
        ks = [s for s, k in zip(segs, keep, strict=True) if k]
        theta, cov, chi2, res = _fit(configured, ks, y[keep], sig[keep], p, weight)
        n_used = len(ks)
        if sum(1 for s in ks if s.kind == SegmentKind.CURVE) < 4:
            break
        z = np.abs(res) / sig[keep]
        worst = int(np.argmax(z))
        if abs(res[worst]) > p.outlier_rad and z[worst] > 4.0 and rejected < n_used // 4:
            keep[np.flatnonzero(keep)[worst]] = False
            rejected += 1
            continue
        break
    if rejected:
        notes.append(f"{rejected} segment(s) off the fit rejected (banked road or transient?)")
    dof = max(1, n_used - 2)
    if n_used > 2:
        cov = cov * max(1.0, chi2 / dof)
    tr = trailer_with(configured, theta[0], theta[1], weight)
    try:
        validate_trailer(tr)
    except LiftoffError as exc:
        notes.append(f"estimate outside the model's ranges: {exc}")
    figs = _figures(tr, configured, cov, dof, weight)
    curves = sum(1 for s in ks if s.kind == SegmentKind.CURVE)
    hw = max(f.half_width_ratio for f in figs)
    if curves < p.min_curves or not hw <= p.confident_ratio:
        state = CalibrationState.LEARNING
    elif any(
        not (f.low_mps <= f.configured_mps <= f.high_mps)
        and abs(f.configured_mps / f.speed_mps - 1.0) > p.mismatch_ratio
        for f in figs
    ):
        state = CalibrationState.MISMATCH
    else:
        state = CalibrationState.CONFIDENT
    if not weight_is_measured(p):
        notes.append("weight: configured (only W_C x CG height is learned)")
    return CalibrationEstimate(
        state=state,
        trailer=tr,
        cg_height_m=float(theta[0]),
        cg_height_sigma_m=math.sqrt(cov[0, 0]),
        cg_lat_m=float(theta[1]),
        cg_lat_sigma_m=math.sqrt(cov[1, 1]),
        box_weight_n=float(weight),
        weight_measured=weight_is_measured(p),
        figures=figs,
        curves_used=curves,
        segments_used=n_used,
        segments_rejected=rejected,
        roll_rms_rad=float(np.sqrt(np.mean(res**2))),
        notes=tuple(notes),
    )


def weight_is_measured(p: CalibrationParams) -> bool:
    return p.known_box_weight_n is not None

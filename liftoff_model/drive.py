"""Deterministic drive synthesiser: path, speed, roll dynamics, wheel-load truth and sensors.

A *scenario* is a road (curvature as a function of arc length: straights, clothoids, arcs,
decreasing-radius spirals, sinusoidal lane changes) plus a speed profile over time (cruise,
braking or accelerating from a given arc length or time).  :func:`simulate` drives a trailer
through it, integrates the cargo-box roll about the A-P axis from the thesis's second motion
equation (3.13), computes the inner-wheel load truth from the first motion equation (3.11),
and samples noisy sensors.  Everything is pure numpy/scipy and deterministic: the seed only
drives the sensor noise.

Roll dynamics
-------------
Let ``n`` be the unit A-P axis (:attr:`Trailer.roll_axis`), ``theta`` the rotation of the box
about it (REP 103: ``theta > 0`` leans the box to the right, outward in a left turn; the
thesis's ``psi`` is ``side * theta``) and ``r_AP = -|AP| n`` with ``|AP| = hypot(L, d)``.
With the motion of A and P prescribed by the path, the box's relative angular acceleration is
``theta_ddot n`` and A, on the axis, does not move with it, so the ``alpha_C`` terms of (3.13),
``I_C alpha_C + r_AC x m_C (alpha_C x r_AC)``, add up to ``I_A n theta_ddot`` with the
parallel-axis tensor ``I_A = I_C + m_C (|r_AC|^2 1 - r_AC r_AC^T)``.  Adding a viscous roll
damper ``c theta_dot n`` at P beside the spring ``k`` of (3.12), (3.13) reads

    ``r_AP . I_A n theta_ddot + f_roll + r_AP . c theta_dot n = 0``
    ``=>  J_n theta_ddot = f_roll(theta, a, kappa) / |AP| - c theta_dot``,

where ``f_roll`` is the steady (3.20) residual :func:`~liftoff_model.equations.residuals`
``.roll`` at the instantaneous lateral acceleration ``a = v^2 kappa`` and curvature ``kappa``
and ``J_n = n . I_A n``.  ``J_n`` does not depend on ``theta``: ``I_A(theta) = R I_A^0 R^T``
with ``R^T n = n``, so it is evaluated once, upright.  Sign check: at rest ``f_roll =
-L (k0 - W_C (n_z a + n_x h)) theta + O(theta^2)`` is negative for ``theta > 0``: the spring is
restoring (tested).

Signed road quantities: with the signed curvature ``kappa_s`` (> 0 left) and signed lateral
acceleration ``a_s = v^2 kappa_s``, ``residuals(theta, a_s, kappa_s, +1)`` equals
``residuals(side*theta, |a_s|, |kappa_s|, side)`` for ``side = sign(kappa_s)`` in its roll
component (``omega^2 = a_s kappa_s`` and the lateral term flips with ``a_s``), so one smooth
expression covers left turns, right turns and straights, where the roll equation written in
``theta`` is side-independent.  The same trick with ``side = -sign(kappa_s)`` gives the load on
the *outer* wheels from (3.19) taken about the inner contact line.

The damping ``c = 2 zeta sqrt(k_net J_n)`` (N m s/rad) comes from a damping ratio ``zeta``
(default 0.2; trailer roll modes with dampers are typically 0.1-0.3) and the linearised net
roll stiffness about the axis at rest, ``k_net = -d(f_roll/|AP|)/d theta`` (spring minus the
box's gravity destabilisation).  Thesis presets: loaded ``k_net = 6.8e5 N m/rad``, ``J_n =
5.6e4 kg m^2`` (0.56 Hz, ``c = 7.8e4 N m s/rad``); unloaded 1.3 Hz.

The road's arc length ``s``, curvature and speed belong to the trailer as a whole, as in the
thesis's single-circle kinematics (A, P and Q on one circle of radius ``1/kappa``, (3.29),
(3.31)); read ``s`` as the road point abreast of the box's centre of gravity, so that the
dominant mass sees ``v^2 kappa`` to first order in the curvature gradient.

Neglected terms (rigid bodies, A and P on the path, kinematics (3.8)), with their size in the
scenarios here:

* rate-dependent gyroscopic/Coriolis terms ``Omega theta_dot`` (``Omega`` = yaw rate): about
  ``n`` they vanish at ``theta = 0`` for a box symmetric in its ``u1-u3`` plane and are
  ``O(Omega theta_dot theta) ~ 2e5 kg m^2 * 0.25 * 0.05 * 0.12 ~ 300 N m`` near liftoff in a
  loop ramp, <0.5 % of the spring moment; ``theta_dot^2`` terms vanish exactly about a fixed
  axis.  In the wheel loads the ``theta_dot^2 r_AB . (n x I_A n)`` and ``Omega theta_dot``
  terms are < 100 N (0.1 % of the static load) at the largest roll rate (0.07 rad/s);
* tangential acceleration / pitch: a longitudinal inertial force has no moment about ``n`` at
  ``theta = 0`` (``O(n_z theta)`` otherwise); on the wheel loads it shifts load to the kingpin,
  about 600 N per wheel side per m/s^2 of braking for the loaded preset (<1 % of the static
  load); braking forces at the inner tyres are not modelled;
* yaw acceleration ``Omega_dot``: its rotational part ``(I_C + I_Q) U3 Omega_dot`` in (3.11)
  and (3.13) (``Omega_dot <= 0.09 rad/s^2`` in the loop ramp, 0.16 in the roundabout) is about
  1.5 % of the lateral-acceleration roll moment in the ramp's spiral; including it delays the
  loaded ``ramp-too-fast`` liftoff by 0.15 s (checked with an independent ``solve_ivp``
  integration); its translational part is the curvature gradient along the trailer, absorbed
  to first order by the choice of reference point above.

Hung cargo (chapter 5) is not simulated dynamically: the cord would be a second degree of
freedom; :func:`simulate` raises :class:`ValueError` for such a trailer.

Inner-wheel load truth
----------------------
The first motion equation (3.11) about the outer contact line B (r_AB of (3.27), first
component ``-L``) with the inner-wheel normal force ``N`` at ``B + side T U2`` gives

    ``N = -(f_lift + theta_ddot r_AB . (I_A n)) / (side L T)``,

``f_lift`` being the (3.19) residual; at ``theta_ddot = 0`` this is exactly
:func:`~liftoff_model.equations.inner_wheel_load_n`.  (With ``theta`` the rotation angle about
``n`` no extra ``side`` factor multiplies ``theta_ddot``: ``side * psi_ddot = theta_ddot``.)
An outward roll acceleration lowers the box's inward acceleration and *raises* ``N`` (checked
for both turn directions).  Liftoff truth is the first time either wheel side's load reaches 0;
afterwards the rigid model keeps integrating but is no longer physical.

References
----------
[Li2001] J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis,
    University of Tennessee, Knoxville, 2001.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .config import load_trailer
from .equations import residuals
from .reduced import basis, reduce_model
from .solve import Status, solve_liftoff, solve_steady, static_roll_rad
from .trailer import Trailer

#: Epoch of every drive's ``t = 0`` (ns since 1970): realistic yet deterministic stamps.
START_TIME_NS = 1_700_000_000 * 10**9
#: Rate of the truth stream (Hz).
TRUTH_RATE_HZ = 100.0
#: Default fixed RK4 step (s); must divide the truth and sensor sample periods.
DEFAULT_DT_S = 0.005
#: Default roll damping ratio ``zeta`` (-).
DEFAULT_DAMPING_RATIO = 0.2

Hand = Literal["left", "right"]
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


# ======================================================================================
# Speed: a profile over time with triggered speed changes
# ======================================================================================
@dataclass(frozen=True)
class SpeedChange:
    """Change speed at a constant acceleration from a trigger until a target speed.

    Parameters
    ----------
    accel_mps2
        Longitudinal acceleration (m/s^2); negative brakes.
    target_mps
        Speed at which the change ends and cruising resumes (m/s).
    at_arc_length_m
        Trigger: arc length travelled (m); or
    at_time_s
        Trigger: time from the start (s).  Give exactly one trigger.
    """

    accel_mps2: float
    target_mps: float
    at_arc_length_m: float | None = None
    at_time_s: float | None = None

    def __post_init__(self) -> None:
        if (self.at_arc_length_m is None) == (self.at_time_s is None):
            raise ValueError("give exactly one of at_arc_length_m and at_time_s")
        if self.accel_mps2 == 0 or self.target_mps < 0:
            raise ValueError("a speed change needs accel != 0 and target >= 0")

    def triggered(self, t: float, s: float) -> bool:
        """True once the trigger is reached at time ``t`` (s) and arc length ``s`` (m)."""
        if self.at_time_s is not None:
            return t >= self.at_time_s
        assert self.at_arc_length_m is not None
        return s >= self.at_arc_length_m


@dataclass(frozen=True)
class SpeedProfile:
    """Initial speed and an ordered sequence of speed changes.

    Parameters
    ----------
    initial_mps
        Speed at ``t = 0`` (m/s).
    changes
        Speed changes, applied in order as their triggers are reached; a later one overrides
        an unfinished earlier one.
    jerk_mps3
        Rate limit on the longitudinal acceleration (m/s^3): brake onset takes
        ``|accel| / jerk`` seconds, as with a real pedal and brake pressure build-up.
    """

    initial_mps: float
    changes: tuple[SpeedChange, ...] = ()
    jerk_mps3: float = 4.0


def _poly_root(coeffs: tuple[float, ...], limit: float) -> float:
    """Smallest real root in ``(0, limit]`` of a polynomial (highest power first), or inf."""
    c = np.trim_zeros(np.array(coeffs, dtype=float), "f")
    if c.size < 2:
        return math.inf
    roots = np.roots(c)
    scale = max(1.0, float(np.max(np.abs(roots)))) if roots.size else 1.0
    real = roots[np.abs(roots.imag) <= 1e-9 * scale].real
    real = real[(real > 1e-12) & (real <= limit)]
    return float(real.min()) if real.size else math.inf


@dataclass(frozen=True)
class Kinematics:
    """Exact piecewise-constant-jerk motion along the road (knots of :func:`kinematics`)."""

    t_s: np.ndarray
    """Knot times (s)."""
    s_m: np.ndarray
    """Arc length at the knots (m)."""
    v_mps: np.ndarray
    """Speed at the knots (m/s)."""
    a_mps2: np.ndarray
    """Longitudinal acceleration just after the knots (m/s^2)."""
    j_mps3: np.ndarray
    """Jerk from each knot to the next (m/s^3)."""

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length (m), speed (m/s) and acceleration (m/s^2) at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.t_s, t, side="right") - 1, 0, self.t_s.size - 1)
        tau = t - self.t_s[i]
        a0, j = self.a_mps2[i], self.j_mps3[i]
        v = self.v_mps[i] + a0 * tau + 0.5 * j * tau**2
        s = self.s_m[i] + self.v_mps[i] * tau + 0.5 * a0 * tau**2 + j * tau**3 / 6.0
        return s, v, a0 + j * tau


def kinematics(profile: SpeedProfile, duration_s: float) -> Kinematics:
    """Integrate a speed profile exactly: jerk-limited acceleration, event-located triggers.

    Each speed change ramps its acceleration at ``profile.jerk_mps3``, holds it, and stops
    (acceleration back to zero at once) the instant the target speed is reached.  Triggers
    on arc length are located exactly (cubic roots), so the motion does not depend on any
    time step.
    """
    jerk = profile.jerk_mps3
    if not jerk > 0:
        raise ValueError("jerk_mps3 must be > 0")
    t, s, v, a = 0.0, 0.0, float(profile.initial_mps), 0.0
    pending = list(profile.changes)
    active: SpeedChange | None = None
    knots: list[tuple[float, float, float, float, float]] = []
    while True:
        while pending and pending[0].triggered(t, s):
            active = pending.pop(0)
        if active is not None and v == active.target_mps and a == 0.0:
            active = None
        a_cmd = 0.0
        if active is not None and (active.target_mps - v) * active.accel_mps2 > 0:
            a_cmd = active.accel_mps2
        j = 0.0 if a == a_cmd else math.copysign(jerk, a_cmd - a)
        horizon = duration_s + 1.0 - t
        events = [(horizon, "end")]
        if j:
            events.append(((a_cmd - a) / j, "ramp"))
        if pending:
            nxt = pending[0]
            if nxt.at_time_s is not None:
                events.append((max(nxt.at_time_s - t, 0.0), "trigger"))
            else:
                assert nxt.at_arc_length_m is not None
                cubic = (j / 6.0, 0.5 * a, v, s - nxt.at_arc_length_m)
                events.append((_poly_root(cubic, horizon), "trigger"))
        if active is not None and (a or j):
            events.append((_poly_root((0.5 * j, a, v - active.target_mps), horizon), "target"))
        if a < 0 or j < 0:
            events.append((_poly_root((0.5 * j, a, v), horizon), "stop"))
        tau, kind = min(events)
        knots.append((t, s, v, a, j))
        if kind == "end":
            break
        s += v * tau + 0.5 * a * tau**2 + j * tau**3 / 6.0
        v += a * tau + 0.5 * j * tau**2
        a += j * tau
        t += tau
        if kind == "ramp":
            a = a_cmd
        elif kind == "trigger":  # land exactly on it, so rounding cannot skip it
            nxt = pending[0]
            if nxt.at_arc_length_m is not None:
                s = max(s, nxt.at_arc_length_m)
            else:
                assert nxt.at_time_s is not None
                t = max(t, nxt.at_time_s)
        elif kind == "target":
            assert active is not None
            v, a, active = active.target_mps, 0.0, None
        elif kind == "stop":
            v, a = 0.0, 0.0
    cols = np.array(knots).T
    return Kinematics(*(np.ascontiguousarray(c) for c in cols))


# ======================================================================================
# Scenarios
# ======================================================================================
@dataclass(frozen=True)
class ScenarioSpec:
    """A named drive: road, speed profile, duration and what a fleet engineer expects.

    Parameters
    ----------
    name
        Scenario (and bag) name.
    title
        One-line summary.
    road
        The road for the left-hand version (mirrored for ``hand="right"``).
    speed
        Speed profile.
    duration_s
        Length of the drive (s).
    handed
        Whether a right-hand version differs (mirrored curvature).
    benign_ratio_limit
        Upper bound on the peak lateral-acceleration ratio (lateral acceleration over the
        steady liftoff lateral acceleration at the same radius) for every trailer and hand,
        or ``None`` for a scenario meant to lift the loaded trailer's inner wheels.
    """

    name: str
    title: str
    road: Road
    speed: SpeedProfile
    duration_s: float
    handed: bool = True
    benign_ratio_limit: float | None = None


def _kmh(v: float) -> float:
    return v / 3.6


def _ramp_road() -> Road:
    # Cloverleaf loop ramp turning 270 deg: deceleration lane, entry clothoid, decreasing-
    # radius spiral 250 m -> 50 m, tight arc, exit clothoid (ends at 577 m), merge lane.
    # Heading: 0.16 + ln(5) * 150 / 200 + 137 / 50 + 0.6 = 4.71 rad.
    return Road(
        (
            straight(150.0),
            clothoid(80.0, 0.0, 1.0 / 250.0),
            spiral(150.0, 250.0, 50.0),
            arc(50.0, 137.0),
            clothoid(60.0, 1.0 / 50.0, 0.0),
            straight(300.0),
        )
    )


def _build_scenarios() -> dict[str, ScenarioSpec]:
    ramp = _ramp_road()
    specs = [
        ScenarioSpec(
            name="highway-curve",
            title="Motorway curve, R = 550 m with 150 m clothoids, at a legal 88 km/h",
            road=Road(
                (
                    straight(250.0),
                    clothoid(150.0, 0.0, 1 / 550.0),
                    arc(550.0, 600.0),
                    clothoid(150.0, 1 / 550.0, 0.0),
                    straight(300.0),
                )
            ),
            speed=SpeedProfile(_kmh(88.0)),
            duration_s=58.0,
            benign_ratio_limit=0.35,
        ),
        ScenarioSpec(
            name="ramp-too-fast",
            title=(
                "Cloverleaf exit ramp entered at 80 km/h; the driver brakes late (30 m into "
                "the 250 -> 50 m spiral) and too weakly (1.2 m/s^2)"
            ),
            road=ramp,
            speed=SpeedProfile(
                _kmh(80.0),
                (
                    SpeedChange(-1.2, _kmh(40.0), at_arc_length_m=260.0),
                    SpeedChange(0.8, _kmh(70.0), at_arc_length_m=577.0),
                ),
            ),
            duration_s=45.0,
            benign_ratio_limit=None,
        ),
        ScenarioSpec(
            name="ramp-correct",
            title=(
                "The same loop ramp, braked early at 2 m/s^2 on the deceleration lane to "
                "30 km/h, accelerating again on the merge"
            ),
            road=ramp,
            speed=SpeedProfile(
                _kmh(80.0),
                (
                    SpeedChange(-2.0, _kmh(30.0), at_arc_length_m=0.0),
                    SpeedChange(1.0, _kmh(70.0), at_arc_length_m=577.0),
                ),
            ),
            duration_s=75.0,
            benign_ratio_limit=0.5,
        ),
        ScenarioSpec(
            name="roundabout",
            title=(
                "Roundabout: braking approach, right-hand entry deflection (R 30 m), "
                "half a turn round the R 22 m circle at 20 km/h, exit, accelerate"
            ),
            road=Road(
                (
                    straight(120.0),
                    clothoid(10.0, 0.0, -1 / 30.0),
                    arc(-30.0, 12.0),
                    clothoid(15.0, -1 / 30.0, 1 / 22.0),
                    arc(22.0, 69.0),
                    clothoid(15.0, 1 / 22.0, -1 / 30.0),
                    arc(-30.0, 12.0),
                    clothoid(10.0, -1 / 30.0, 0.0),
                    straight(200.0),
                )
            ),
            speed=SpeedProfile(
                _kmh(50.0),
                (
                    SpeedChange(-1.5, _kmh(20.0), at_arc_length_m=60.0),
                    SpeedChange(1.0, _kmh(50.0), at_arc_length_m=263.0),
                ),
            ),
            duration_s=48.0,
            benign_ratio_limit=0.5,
        ),
        ScenarioSpec(
            name="double-lane-change",
            title=("Double lane change (obstacle avoidance), 3.5 m each way over 100 m at 80 km/h"),
            road=Road(
                (
                    straight(150.0),
                    lane_change(100.0, 3.5),
                    straight(50.0),
                    lane_change(100.0, -3.5),
                    straight(250.0),
                )
            ),
            speed=SpeedProfile(_kmh(80.0)),
            duration_s=26.0,
            benign_ratio_limit=0.35,
        ),
        ScenarioSpec(
            name="straight-noise",
            title="Long straight at 90 km/h: sensor noise, bias and jitter only",
            road=Road((straight(1600.0),)),
            speed=SpeedProfile(_kmh(90.0)),
            duration_s=60.0,
            handed=False,
            benign_ratio_limit=0.01,
        ),
    ]
    return {s.name: s for s in specs}


#: The registered scenarios by name (names are also bag names).
SCENARIOS: dict[str, ScenarioSpec] = _build_scenarios()


# ======================================================================================
# Sensors
# ======================================================================================
Vec3 = tuple[float, float, float]
Windows = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class SensorSpec:
    """Sensor rates, noise, biases, stamp jitter and dropouts (all SI).

    Noise is white Gaussian with the given standard deviation per sample, drawn from the
    drive's seed; biases are constant.  Measurements are taken at the nominal sample instants
    and stamped with a uniform jitter in ``[-stamp_jitter_s, +stamp_jitter_s]`` (less than half
    a period, so stamps stay strictly increasing).  Defaults are a typical automotive MEMS
    IMU with an attitude filter and a wheel-speed based speed signal.

    Parameters
    ----------
    speed_rate_hz
        Speed (TwistStamped) rate (Hz), 50.
    imu_rate_hz
        Trailer IMU rate (Hz), 100.
    speed_noise_mps
        Speed noise (m/s), 0.05.
    speed_bias_mps
        Speed bias (m/s), 0.03.
    gyro_noise_rps
        Angular-velocity noise per axis (rad/s), 0.003 (0.17 deg/s).
    gyro_bias_rps
        Angular-velocity bias ``(x, y, z)`` (rad/s), about 0.1 deg/s.
    accel_noise_mps2
        Specific-force noise per axis (m/s^2), 0.03.
    accel_bias_mps2
        Specific-force bias ``(x, y, z)`` (m/s^2).
    orientation_noise_rad
        Orientation noise, a small rotation per axis (rad), 0.002 (0.11 deg).
    orientation_bias_rad
        Constant orientation error (mounting misalignment) as a rotation vector in the box
        frame (rad), ``(0.0017, -0.0017, 0)`` (0.1 deg roll and pitch).
    stamp_jitter_s
        Half-width of the uniform stamp jitter (s), 0.0015.
    speed_dropouts_s, imu_dropouts_s
        Windows ``(start, end)`` (s from the start) with no samples on that stream.
    imu_position_m
        IMU position relative to the fifth wheel A in the box frame (m); ``None`` = at the
        box's centre of gravity ``r_AC^0 = (-a, t, h)``.
    """

    speed_rate_hz: float = 50.0
    imu_rate_hz: float = 100.0
    speed_noise_mps: float = 0.05
    speed_bias_mps: float = 0.03
    gyro_noise_rps: float = 0.003
    gyro_bias_rps: Vec3 = (0.0015, -0.001, 0.002)
    accel_noise_mps2: float = 0.03
    accel_bias_mps2: Vec3 = (0.02, -0.03, 0.02)
    orientation_noise_rad: float = 0.002
    orientation_bias_rad: Vec3 = (0.0017, -0.0017, 0.0)
    stamp_jitter_s: float = 0.0015
    speed_dropouts_s: Windows = ()
    imu_dropouts_s: Windows = ()
    imu_position_m: Vec3 | None = None

    @classmethod
    def ideal(cls, **changes: object) -> SensorSpec:
        """Noise-, bias- and jitter-free sensors (truth sampled at the sensor rates)."""
        zero = (0.0, 0.0, 0.0)
        base: dict[str, object] = dict(
            speed_noise_mps=0.0,
            speed_bias_mps=0.0,
            gyro_noise_rps=0.0,
            gyro_bias_rps=zero,
            accel_noise_mps2=0.0,
            accel_bias_mps2=zero,
            orientation_noise_rad=0.0,
            orientation_bias_rad=zero,
            stamp_jitter_s=0.0,
        )
        base.update(changes)
        return cls(**base)  # type: ignore[arg-type]


# ======================================================================================
# Result
# ======================================================================================
def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class SpeedSamples:
    """Speed stream (TwistStamped-like); arrays are read-only."""

    stamp_ns: np.ndarray
    """Header stamps (int64 ns since the epoch)."""
    linear_x_mps: np.ndarray
    """``twist.linear.x``: forward speed of the undercarriage (m/s)."""


@dataclass(frozen=True)
class ImuSamples:
    """Trailer IMU stream (sensor_msgs/Imu-like, on the cargo box); arrays are read-only."""

    stamp_ns: np.ndarray
    """Header stamps (int64 ns since the epoch)."""
    angular_velocity_rps: np.ndarray
    """``(N, 3)`` body-frame angular velocity (rad/s): x ~ roll rate, z ~ yaw rate."""
    orientation_xyzw: np.ndarray
    """``(N, 4)`` unit quaternion ``yaw(heading) * rotation(n, theta)`` (x, y, z, w)."""
    linear_acceleration_mps2: np.ndarray
    """``(N, 3)`` body-frame specific force incl. gravity (m/s^2), +g on z at rest."""


@dataclass(frozen=True)
class TruthSamples:
    """Ground truth at :data:`TRUTH_RATE_HZ`; arrays are read-only, signs REP 103."""

    stamp_ns: np.ndarray
    """Exact stamps (int64 ns since the epoch)."""
    time_s: np.ndarray
    """Time from the start (s)."""
    arc_length_m: np.ndarray
    """Distance travelled (m)."""
    speed_mps: np.ndarray
    """Undercarriage speed ``v`` (m/s)."""
    longitudinal_accel_mps2: np.ndarray
    """``dv/dt`` (m/s^2)."""
    curvature_per_m: np.ndarray
    """Signed path curvature ``kappa`` (1/m, > 0 left)."""
    yaw_rate_rps: np.ndarray
    """``v kappa`` (rad/s)."""
    heading_rad: np.ndarray
    """Heading (rad, yaw from the start direction)."""
    lateral_accel_mps2: np.ndarray
    """Signed lateral acceleration ``v^2 kappa`` (m/s^2, > 0 toward the left)."""
    roll_rad: np.ndarray
    """Box rotation ``theta`` about the A-P axis (rad, > 0 leaning right)."""
    roll_rate_rps: np.ndarray
    """``theta_dot`` (rad/s)."""
    roll_accel_rps2: np.ndarray
    """``theta_ddot`` (rad/s^2)."""
    steady_roll_rad: np.ndarray
    """Steady (3.20) roll at the current speed and radius, same convention as ``roll_rad``."""
    inner_wheel_load_n: np.ndarray
    """Load on the inner wheels of the current turn (N); on a straight the lighter side."""
    left_wheel_load_n: np.ndarray
    """Load on the left wheels (N), from (3.11)."""
    right_wheel_load_n: np.ndarray
    """Load on the right wheels (N), from (3.11)."""
    lifted: np.ndarray
    """True where a wheel side carries no load (``min(left, right) <= 0``)."""
    liftoff_lateral_accel_mps2: np.ndarray
    """Steady liftoff lateral acceleration at the current radius and direction (m/s^2)."""
    lateral_accel_ratio: np.ndarray
    """``|v^2 kappa|`` over ``liftoff_lateral_accel_mps2`` (-)."""


@dataclass(frozen=True)
class DriveResult:
    """One synthesised drive: sensor streams, truth and metadata."""

    scenario: str
    """Scenario name."""
    trailer_name: str
    """Trailer label (preset name)."""
    hand: Hand
    """``"left"`` or ``"right"`` (mirror image of the road)."""
    seed: int
    """Noise seed."""
    duration_s: float
    """Length of the drive (s)."""
    start_time_ns: int
    """Stamp of ``t = 0`` (ns since the epoch)."""
    dt_s: float
    """RK4 step (s)."""
    damping_ratio: float
    """Roll damping ratio ``zeta`` at rest (-)."""
    damping_nms_per_rad: float
    """Viscous roll damping ``c`` about the A-P axis (N m s/rad)."""
    liftoff_time_s: float | None
    """First time a wheel side's load reaches zero (s, linear interpolation between RK4
    steps), or ``None``."""
    peak_lateral_accel_ratio: float
    """Peak of ``|a| / a_liftoff(R)`` over the drive (-)."""
    description: str
    """Human-readable summary for a README."""
    speed: SpeedSamples
    imu: ImuSamples
    truth: TruthSamples
    sensors: SensorSpec = field(default_factory=SensorSpec)
    """Sensor configuration used."""


# ======================================================================================
# Roll dynamics
# ======================================================================================
def _rotate(n: np.ndarray, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of vectors ``v`` (3, ...) about unit ``n`` by ``theta``."""
    c = np.cos(theta)
    s = np.sin(theta)
    nxv = np.cross(n, v, axis=0)
    ndv = np.tensordot(n, v, axes=(0, 0))
    return v * c + nxv * s + n.reshape((3,) + (1,) * (v.ndim - 1)) * ndv * (1.0 - c)


@dataclass(frozen=True)
class RollDynamics:
    """Roll-about-the-A-P-axis model of one trailer (see the module docstring).

    Attributes are SI; build with :func:`roll_dynamics`.
    """

    trailer: Trailer
    axis: np.ndarray
    """Unit A-P axis ``n`` in ``(U1, U2, U3)``."""
    ap_length_m: float
    """``|AP| = hypot(L, d)`` (m)."""
    inertia_about_axis_kgm2: float
    """``J_n = n . I_A n`` (kg m^2), independent of ``theta``."""
    inertia_a_kgm2: np.ndarray
    """``I_A^0``: box inertia about A, upright, parallel-axis theorem (kg m^2)."""
    stiffness_nm_per_rad: float
    """``k_net = -d(f_roll/|AP|)/d theta`` at rest (N m/rad)."""
    static_roll_rad: float
    """Equilibrium ``theta`` at rest (rad)."""
    damping_ratio: float
    """``zeta`` (-)."""
    damping_nms_per_rad: float
    """``c = 2 zeta sqrt(k_net J_n)`` (N m s/rad)."""
    roll_coefficients: np.ndarray
    """(3.20) as ``(static, per omega^2, per lateral term) x basis`` (3, 6), from
    :func:`~liftoff_model.reduced.reduce_model` for ``side = +1``."""

    @property
    def natural_frequency_hz(self) -> float:
        """Undamped roll natural frequency at rest (Hz)."""
        return math.sqrt(self.stiffness_nm_per_rad / self.inertia_about_axis_kgm2) / (2 * math.pi)

    def roll_moment(
        self, theta: np.ndarray, accel_s: np.ndarray, kappa_s: np.ndarray
    ) -> np.ndarray:
        """``f_roll`` (the (3.20) residual, N m^2) for signed ``a_s``, ``kappa_s``; exact."""
        return np.real(residuals(self.trailer, theta, accel_s, kappa_s, 1).roll)

    def coefficients(self, accel_s: np.ndarray, kappa_s: np.ndarray) -> np.ndarray:
        """``C`` (..., 6) with ``f_roll = C . (1, cos, sin, cos 2theta, sin 2theta, theta)``.

        (3.20) is exactly such a trigonometric polynomial, affine in ``omega^2 = a kappa`` and
        the lateral term ``a sqrt(1 - (kappa L/2)^2)`` (:mod:`liftoff_model.reduced`); with
        signed ``a_s``, ``kappa_s`` and ``side = +1`` one set covers both turn directions.
        """
        accel_s = np.asarray(accel_s, float)
        kappa_s = np.asarray(kappa_s, float)
        half = 0.5 * self.trailer.kingpin_to_roll_centre_m
        w2 = accel_s * kappa_s
        lat = accel_s * np.sqrt(1.0 - (kappa_s * half) ** 2)
        c = self.roll_coefficients
        return c[0] + w2[..., None] * c[1] + lat[..., None] * c[2]

    def roll_moment_fast(self, theta: np.ndarray, coef: np.ndarray) -> np.ndarray:
        """``f_roll`` from :meth:`coefficients` (N m^2), as integrated by RK4."""
        return np.sum(coef * np.stack(basis(np.asarray(theta, float)), axis=-1), axis=-1)

    def roll_accel(
        self, theta: np.ndarray, theta_dot: np.ndarray, accel_s: np.ndarray, kappa_s: np.ndarray
    ) -> np.ndarray:
        """``theta_ddot = (f_roll/|AP| - c theta_dot) / J_n`` (rad/s^2), exact residuals."""
        m = self.roll_moment(theta, accel_s, kappa_s) / self.ap_length_m
        return (m - self.damping_nms_per_rad * theta_dot) / self.inertia_about_axis_kgm2

    def wheel_loads(
        self, theta: np.ndarray, theta_ddot: np.ndarray, accel_s: np.ndarray, kappa_s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Loads on the left and right wheels from (3.11) (N).

        For wheel side ``w`` (+1 left) the moment balance about the opposite contact line is
        ``residuals(w theta, w a_s, w kappa_s, w).lift + theta_ddot r_AB(w) . I_A n
        = -w L T N_w``.
        """
        tr = self.trailer
        L, T = tr.kingpin_to_roll_centre_m, tr.track_width_m
        theta = np.asarray(theta, float)
        ian = _rotate(
            self.axis,
            theta,
            (self.inertia_a_kgm2 @ self.axis).reshape((3,) + (1,) * theta.ndim)
            * np.ones_like(theta),
        )
        loads = []
        for w in (1, -1):
            lift = np.real(
                residuals(tr, w * theta, w * np.asarray(accel_s), w * np.asarray(kappa_s), w).lift
            )
            r_ab = np.array(
                [-L, -w * 0.5 * T, -tr.roll_centre_height_m - tr.fifth_wheel_over_roll_centre_m]
            )
            dyn = theta_ddot * np.tensordot(r_ab, ian, axes=(0, 0))
            loads.append(-(lift + dyn) / (w * L * T))
        return loads[0], loads[1]


def roll_dynamics(trailer: Trailer, damping_ratio: float = DEFAULT_DAMPING_RATIO) -> RollDynamics:
    """Build the roll model of ``trailer`` (see the module docstring).

    Raises
    ------
    ValueError
        For hung cargo (not simulated dynamically), a statically unstable trailer or a
        negative damping ratio.
    """
    if trailer.hung_cargos:
        raise ValueError(
            "hung cargo is not simulated dynamically (the cord is a second "
            "degree of freedom); use the steady model for such trailers"
        )
    if not damping_ratio >= 0:
        raise ValueError(f"damping_ratio must be >= 0, got {damping_ratio}")
    tr = trailer
    L, d = tr.kingpin_to_roll_centre_m, tr.fifth_wheel_over_roll_centre_m
    n = np.array(tr.roll_axis)
    ap = math.hypot(L, d)
    r = np.array([-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m])
    i_a = tr.box_inertia_matrix() + tr.box_mass_kg * (r @ r * np.eye(3) - np.outer(r, r))
    j_n = float(n @ i_a @ n)
    psi0 = static_roll_rad(tr, 1)  # raises if statically unstable
    h = 1e-30
    k_net = -float(np.imag(residuals(tr, psi0 + 1j * h, 0.0, 0.0, 1).roll) / h) / ap
    if not k_net > 0:
        raise ValueError("trailer has no stable upright roll equilibrium")

    c = 2.0 * damping_ratio * math.sqrt(k_net * j_n)
    return RollDynamics(
        trailer=tr,
        axis=n,
        ap_length_m=ap,
        inertia_about_axis_kgm2=j_n,
        inertia_a_kgm2=i_a,
        stiffness_nm_per_rad=k_net,
        static_roll_rad=psi0,
        damping_ratio=damping_ratio,
        damping_nms_per_rad=c,
        roll_coefficients=reduce_model(tr, 1).coef[0].copy(),
    )


def _integrate_rk4(
    model: RollDynamics,
    coef_half: np.ndarray,
    dt: float,
    theta0: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-step RK4 of ``J_n theta_ddot = f_roll/|AP| - c theta_dot``.

    ``coef_half`` holds the roll coefficients on the half-step grid (``2 N + 1`` rows), so
    every RK4 stage uses the road and speed at its own time.  Pure-float inner loop.
    """
    scale = 1.0 / (model.ap_length_m * model.inertia_about_axis_kgm2)
    cd = model.damping_nms_per_rad / model.inertia_about_axis_kgm2
    rows = [tuple(r) for r in (coef_half * scale).tolist()]
    n = (len(rows) - 1) // 2
    theta = np.empty(n + 1)
    omega = np.empty(n + 1)
    th, om = float(theta0), 0.0
    theta[0], omega[0] = th, om
    cos, sin = math.cos, math.sin
    h2, h6 = 0.5 * dt, dt / 6.0

    def f(x: float, w: float, c: tuple[float, ...]) -> float:
        cs, sn = cos(x), sin(x)
        return (
            c[0]
            + c[1] * cs
            + c[2] * sn
            + c[3] * (cs * cs - sn * sn)
            + c[4] * 2.0 * sn * cs
            + c[5] * x
            - cd * w
        )

    for i in range(n):
        ca, cb, cc = rows[2 * i], rows[2 * i + 1], rows[2 * i + 2]
        a1 = f(th, om, ca)
        w2 = om + h2 * a1
        a2 = f(th + h2 * om, w2, cb)
        w3 = om + h2 * a2
        a3 = f(th + h2 * w2, w3, cb)
        w4 = om + dt * a3
        a4 = f(th + dt * w3, w4, cc)
        th += h6 * (om + 2.0 * w2 + 2.0 * w3 + w4)
        om += h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        theta[i + 1], omega[i + 1] = th, om
    return theta, omega


# ======================================================================================
# Steady references, vectorised over the drive
# ======================================================================================
def _by_direction(kappa_s: np.ndarray, fn: Callable[[np.ndarray, int], np.ndarray]) -> np.ndarray:
    """Apply ``fn(mask_indices, side)`` for left (incl. straight) and right samples."""
    out = np.full(kappa_s.shape, np.nan)
    for side, mask in ((1, kappa_s >= 0), (-1, kappa_s < 0)):
        if mask.any():
            out[mask] = fn(np.flatnonzero(mask), side)
    return out


def _steady_roll(tr: Trailer, accel_s: np.ndarray, kappa_s: np.ndarray) -> np.ndarray:
    def fn(idx: np.ndarray, side: int) -> np.ndarray:
        st = solve_steady(
            tr,
            lateral_accel_mps2=np.abs(accel_s[idx]),
            curvature_per_m=np.abs(kappa_s[idx]),
            direction=side,
        )
        ok = np.isin(st.status, (Status.CONVERGED, Status.LIFTED))
        return np.where(ok, side * st.roll_rad, np.nan)

    return _by_direction(kappa_s, fn)


def _liftoff_accel(tr: Trailer, kappa_s: np.ndarray) -> np.ndarray:
    def fn(idx: np.ndarray, side: int) -> np.ndarray:
        uniq, inv = np.unique(np.abs(kappa_s[idx]), return_inverse=True)
        sol = solve_liftoff(tr, curvature_per_m=uniq, direction=side)
        return np.where(sol.converged, sol.lateral_accel_mps2, np.inf)[inv]

    return _by_direction(kappa_s, fn)


# ======================================================================================
# Sensors
# ======================================================================================
def _quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product of ``(..., 4)`` quaternions (x, y, z, w)."""
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz,
        ],
        axis=-1,
    )


def _quat_rotvec(v: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) of rotation vectors ``(..., 3)`` (rad)."""
    angle = np.linalg.norm(v, axis=-1)
    half = 0.5 * angle
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 0, angle, 1.0), 0.5)
    return np.concatenate([v * k[..., None], np.cos(half)[..., None]], axis=-1)


def roll_from_quaternion(q_xyzw: np.ndarray) -> np.ndarray:
    """REP 103 roll (rad, ZYX Euler) of ``(..., 4)`` quaternions (x, y, z, w)."""
    x, y, z, w = np.moveaxis(np.asarray(q_xyzw, float), -1, 0)
    return np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def _keep(t: np.ndarray, windows: Windows) -> np.ndarray:
    keep = np.ones(t.shape, dtype=bool)
    for lo, hi in windows:
        keep &= ~((t >= lo) & (t < hi))
    return keep


def _stamps(t: np.ndarray, jitter: float, period: float, rng: np.random.Generator) -> np.ndarray:
    if not 0 <= jitter < 0.5 * period:
        raise ValueError(f"stamp jitter {jitter} s must be in [0, half the period {period} s)")
    j = rng.uniform(-jitter, jitter, t.shape) if jitter > 0 else np.zeros(t.shape)
    return START_TIME_NS + np.round((t + j) * 1e9).astype(np.int64)


def _stride(rate_hz: float, dt: float) -> int:
    k = round(1.0 / (rate_hz * dt))
    if k < 1 or abs(k * dt * rate_hz - 1.0) > 1e-9:
        raise ValueError(f"{rate_hz} Hz needs a period that is a multiple of dt = {dt} s")
    return int(k)


# ======================================================================================
# Simulation
# ======================================================================================
def _hand(hand: str) -> Hand:
    if hand == "left":
        return "left"
    if hand == "right":
        return "right"
    raise ValueError(f"hand must be 'left' or 'right', got {hand!r}")


def simulate(
    scenario: str | ScenarioSpec,
    trailer: Trailer | str,
    *,
    hand: str = "left",
    seed: int = 0,
    dt: float = DEFAULT_DT_S,
    sensors: SensorSpec | None = None,
    damping_ratio: float = DEFAULT_DAMPING_RATIO,
) -> DriveResult:
    """Drive ``trailer`` through ``scenario``: roll dynamics, wheel-load truth, sensors.

    Parameters
    ----------
    scenario
        A name in :data:`SCENARIOS` or a :class:`ScenarioSpec`.
    trailer
        A :class:`Trailer` or a preset name; trailers with hung cargo are refused.
    hand
        ``"left"`` (the scenario as defined) or ``"right"`` (curvature mirrored; the trailer
        itself is not mirrored).
    seed
        Seed of the sensor noise and stamp jitter (nothing else is random).
    dt
        Fixed RK4 step (s); must divide the truth and sensor periods (e.g. 2 or 5 ms).
    sensors
        Sensor configuration; default :class:`SensorSpec`.
    damping_ratio
        Roll damping ratio ``zeta`` at rest (-).

    Returns
    -------
    DriveResult

    Raises
    ------
    ValueError
        Unknown scenario or hand, hung cargo, a step that does not divide the sample periods,
        or a road tighter than the model's minimum radius ``L/2``.
    """
    spec = scenario if isinstance(scenario, ScenarioSpec) else _lookup_scenario(scenario)
    tr = load_trailer(trailer) if isinstance(trailer, str) else trailer
    hand_ = _hand(hand)
    sensors = SensorSpec() if sensors is None else sensors
    model = roll_dynamics(tr, damping_ratio)
    road = spec.road if hand_ == "left" else spec.road.mirrored()

    n = round(spec.duration_s / dt)
    if not (dt > 0 and abs(n * dt - spec.duration_s) < 1e-9):
        raise ValueError(f"dt = {dt} s must divide the duration {spec.duration_s} s")
    truth_stride = _stride(TRUTH_RATE_HZ, dt)

    # Prescribed motion on the half-step grid (RK4 stages), exact piecewise kinematics.
    s_half, v_half, ax_half = kinematics(spec.speed, spec.duration_s)(
        np.arange(2 * n + 1) * (0.5 * dt)
    )
    k_half = road.curvature(s_half)
    if np.any(np.abs(k_half) > 2.0 / tr.kingpin_to_roll_centre_m):
        raise ValueError("road radius below L/2: eq. (3.29) has no geometry")
    a_half = v_half**2 * k_half

    # Start in the steady state of the initial speed and curvature.
    theta0 = float(_steady_roll(tr, a_half[:1], k_half[:1])[0])
    theta, omega = _integrate_rk4(model, model.coefficients(a_half, k_half), dt, theta0)

    # Full-grid quantities (every RK4 node), exact residuals.
    s, v, ax, kap, acc = s_half[::2], v_half[::2], ax_half[::2], k_half[::2], a_half[::2]
    t = np.arange(n + 1) * dt
    alpha = model.roll_accel(theta, omega, acc, kap)
    left, right = model.wheel_loads(theta, alpha, acc, kap)
    lightest = np.minimum(left, right)
    lifted_full = lightest <= 0.0
    liftoff_time: float | None = None
    if lifted_full.any():
        i = int(np.argmax(lifted_full))
        if i == 0:
            liftoff_time = 0.0
        else:
            y0, y1 = lightest[i - 1], lightest[i]
            liftoff_time = float(t[i - 1] + dt * y0 / (y0 - y1))

    # Truth at 100 Hz.
    sl = slice(None, None, truth_stride)
    tt, kt, at = t[sl], kap[sl], acc[sl]
    inner = np.where(kt > 0, left[sl], np.where(kt < 0, right[sl], lightest[sl]))
    a_lift = _liftoff_accel(tr, kt)
    ratio = np.abs(at) / a_lift
    heading = road.heading(s)
    truth = TruthSamples(
        stamp_ns=_frozen(START_TIME_NS + np.round(tt * 1e9).astype(np.int64)),
        time_s=_frozen(tt),
        arc_length_m=_frozen(s[sl]),
        speed_mps=_frozen(v[sl]),
        longitudinal_accel_mps2=_frozen(ax[sl]),
        curvature_per_m=_frozen(kt),
        yaw_rate_rps=_frozen(v[sl] * kt),
        heading_rad=_frozen(heading[sl]),
        lateral_accel_mps2=_frozen(at),
        roll_rad=_frozen(theta[sl]),
        roll_rate_rps=_frozen(omega[sl]),
        roll_accel_rps2=_frozen(alpha[sl]),
        steady_roll_rad=_frozen(_steady_roll(tr, at, kt)),
        inner_wheel_load_n=_frozen(inner),
        left_wheel_load_n=_frozen(left[sl]),
        right_wheel_load_n=_frozen(right[sl]),
        lifted=_frozen(lifted_full[sl]),
        liftoff_lateral_accel_mps2=_frozen(a_lift),
        lateral_accel_ratio=_frozen(ratio),
    )

    # Sensors.
    salt = zlib.crc32(f"{spec.name}|{tr.name}|{hand_}".encode())
    rngs = [np.random.default_rng(c) for c in np.random.SeedSequence([seed, salt]).spawn(2)]
    speed = _speed_samples(sensors, t, v, dt, rngs[0])
    imu = _imu_samples(
        model, sensors, t, theta, omega, alpha, v, ax, kap, acc, heading, dt, rngs[1]
    )

    peak = float(np.max(ratio))
    lift_txt = (
        f"inner wheels lift off at t = {liftoff_time:.2f} s"
        if liftoff_time is not None
        else "no liftoff"
    )
    description = (
        f"{spec.name} ({hand_}-hand), trailer {tr.name}: {spec.title}. {spec.duration_s:g} s; "
        f"peak lateral acceleration {np.max(np.abs(acc)):.2f} m/s^2 = {peak:.2f} of the steady "
        f"liftoff value at the same radius; peak roll {math.degrees(np.max(np.abs(theta))):.2f}"
        f" deg; {lift_txt} (truth: rigid two-body model of Li 2001, roll damping ratio "
        f"{damping_ratio:g})."
    )
    return DriveResult(
        scenario=spec.name,
        trailer_name=tr.name,
        hand=hand_,
        seed=seed,
        duration_s=spec.duration_s,
        start_time_ns=START_TIME_NS,
        dt_s=dt,
        damping_ratio=damping_ratio,
        damping_nms_per_rad=model.damping_nms_per_rad,
        liftoff_time_s=liftoff_time,
        peak_lateral_accel_ratio=peak,
        description=description,
        speed=speed,
        imu=imu,
        truth=truth,
        sensors=sensors,
    )


def _lookup_scenario(name: str) -> ScenarioSpec:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None


def _speed_samples(
    sp: SensorSpec, t: np.ndarray, v: np.ndarray, dt: float, rng: np.random.Generator
) -> SpeedSamples:
    k = _stride(sp.speed_rate_hz, dt)
    ts, vs = t[::k], v[::k]
    stamps = _stamps(ts, sp.stamp_jitter_s, 1.0 / sp.speed_rate_hz, rng)
    meas = vs + sp.speed_bias_mps + sp.speed_noise_mps * rng.standard_normal(ts.shape)
    keep = _keep(ts, sp.speed_dropouts_s)
    return SpeedSamples(_frozen(stamps[keep]), _frozen(meas[keep]))


def _imu_samples(
    model: RollDynamics,
    sp: SensorSpec,
    t: np.ndarray,
    theta: np.ndarray,
    omega: np.ndarray,
    alpha: np.ndarray,
    v: np.ndarray,
    ax: np.ndarray,
    kap: np.ndarray,
    acc: np.ndarray,
    heading: np.ndarray,
    dt: float,
    rng: np.random.Generator,
) -> ImuSamples:
    """Body-frame gyro, orientation and specific force of the cargo box."""
    k = _stride(sp.imu_rate_hz, dt)
    tr = model.trailer
    n = model.axis
    ti, th, om, al = t[::k], theta[::k], omega[::k], alpha[::k]
    vi, axi, ki, ai, hi = v[::k], ax[::k], kap[::k], acc[::k], heading[::k]
    m = ti.size
    stamps = _stamps(ti, sp.stamp_jitter_s, 1.0 / sp.imu_rate_hz, rng)

    # Angular velocity: omega_U = yaw_rate U3 + theta_dot n, in the box frame R^T omega_U.
    yaw = vi * ki
    e3 = np.zeros((3, m))
    e3[2] = 1.0
    w_body = _rotate(n, -th, e3) * yaw + n[:, None] * om
    gyro = w_body.T + np.array(sp.gyro_bias_rps) + sp.gyro_noise_rps * rng.standard_normal((m, 3))

    # Orientation: yaw(heading) * rotation(n, theta), then mount bias and noise (body frame).
    q_yaw = np.stack([np.zeros(m), np.zeros(m), np.sin(0.5 * hi), np.cos(0.5 * hi)], axis=-1)
    q_roll = np.concatenate(
        [n[None, :] * np.sin(0.5 * th)[:, None], np.cos(0.5 * th)[:, None]], axis=-1
    )
    q = _quat_mul(q_yaw, q_roll)
    err = np.array(sp.orientation_bias_rad) + sp.orientation_noise_rad * rng.standard_normal((m, 3))
    q = _quat_mul(q, _quat_rotvec(err))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q *= np.where(q[:, 3:] < 0, -1.0, 1.0)  # w >= 0

    # Specific force at the IMU point, thesis kinematics (3.8) plus dv/dt and the roll terms.
    pos0 = (
        np.array([-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m])
        if sp.imu_position_m is None
        else np.array(sp.imu_position_m)
    )
    r = _rotate(n, th, pos0[:, None] * np.ones(m))
    half = 0.5 * tr.kingpin_to_roll_centre_m
    w2 = ai * ki
    lat = ai * np.sqrt(1.0 - (ki * half) ** 2)
    a_u = np.stack([-w2 * (half + r[0]) + axi, lat - w2 * r[1], np.zeros(m)])
    nxr = np.cross(n, r, axis=0)
    a_u += al * nxr + om**2 * np.cross(n, nxr, axis=0)
    a_u[2] += tr.gravity_mps2
    f_body = _rotate(n, -th, a_u).T
    f_body += np.array(sp.accel_bias_mps2) + sp.accel_noise_mps2 * rng.standard_normal((m, 3))

    keep = _keep(ti, sp.imu_dropouts_s)
    return ImuSamples(
        _frozen(stamps[keep]), _frozen(gyro[keep]), _frozen(q[keep]), _frozen(f_body[keep])
    )

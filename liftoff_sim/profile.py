"""Speed: a profile over time with triggered speed changes, and its kinematics."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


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

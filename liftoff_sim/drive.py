"""Deterministic drive synthesiser: path, speed, roll dynamics, wheel-load truth and sensors.

A *scenario* is a road (curvature as a function of arc length: straights, clothoids, arcs,
decreasing-radius spirals, sinusoidal lane changes) plus a speed profile over time (cruise,
braking or accelerating from a given arc length or time).  :func:`simulate` drives a trailer
through it, integrates the cargo-box roll about the A-P axis from the thesis's second motion
equation (3.13), computes the inner-wheel load truth from the first motion equation (3.11),
and samples noisy sensors.  Everything is pure numpy/scipy and deterministic: the seed only
drives the sensor noise.

Hung cargo (chapter 5) is not simulated dynamically: the cord would be a second degree of
freedom; :func:`simulate` raises :class:`ValueError` for such a trailer.

The roll dynamics and the wheel-load truth are the model's: :mod:`liftoff_model.dynamics`.

References
----------
[Li2001] J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis,
    University of Tennessee, Knoxville, 2001.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from liftoff_model.config import load_trailer
from liftoff_model.dynamics import (
    DEFAULT_DAMPING_RATIO,
    _integrate_rk4,
    _liftoff_accel,
    _steady_roll,
    roll_dynamics,
)
from liftoff_model.trailer import Trailer

from .profile import kinematics
from .scenarios import Hand, ScenarioSpec, _lookup_scenario
from .sensors import (
    START_TIME_NS,
    ImuSamples,
    SensorSpec,
    SpeedSamples,
    _frozen,
    _imu_samples,
    _speed_samples,
    _stride,
)

#: Rate of the truth stream (Hz).
TRUTH_RATE_HZ = 100.0
#: Default fixed RK4 step (s); must divide the truth and sensor sample periods.
DEFAULT_DT_S = 0.005


# ======================================================================================
# Result
# ======================================================================================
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

"""Sensors: the speed and trailer-IMU models (rates, noise, bias, jitter, dropouts) and samples."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from liftoff_model.dynamics import RollDynamics, _rotate

#: Epoch of every drive's ``t = 0`` (ns since 1970): realistic yet deterministic stamps.
START_TIME_NS = 1_700_000_000 * 10**9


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

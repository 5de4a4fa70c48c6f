"""Sensor streams from a plant run, in the form the drive synthesiser writes to bags.

The plant's recorded truth (speed of P, the box IMU's gyro, orientation and specific force
from MuJoCo's ``gyro``/``accelerometer`` sensors at the IMU site) is sampled at the
:class:`~liftoff_sim.sensors.SensorSpec` rates with its noise, biases, stamp jitter and
dropouts, using the synthesiser's own helpers and sample types (imported, not copied).
"""

from __future__ import annotations

import numpy as np

from liftoff_sim.sensors import (
    ImuSamples,
    SensorSpec,
    SpeedSamples,
    _frozen,
    _keep,
    _quat_mul,
    _quat_rotvec,
    _stamps,
    _stride,
)

from .truth import PlantResult


def _record_dt(result: PlantResult) -> float:
    t = result.t_s
    if t.size < 2:
        raise ValueError("a plant result needs at least two records")
    return float(t[1] - t[0])


def plant_sensor_samples(
    result: PlantResult, sensors: SensorSpec | None = None, seed: int = 0
) -> tuple[SpeedSamples, ImuSamples]:
    """Speed (50 Hz default) and trailer IMU (100 Hz default) samples of a plant run.

    Parameters
    ----------
    result
        A :class:`PlantResult`; its record rate must be a multiple of both sensor rates.
    sensors
        Rates, noise, biases, jitter and dropouts; default :class:`SensorSpec`.  Its
        ``imu_position_m`` must be ``None`` or equal the plant's IMU point (the specific
        force is recorded there; set :attr:`PlantConfig.imu_position_m` instead).
    seed
        Seed of the noise and stamp jitter (everything else is deterministic).

    Returns
    -------
    (SpeedSamples, ImuSamples)
        ``linear_x_mps`` = forward speed of P; ``angular_velocity_rps``, ``orientation_xyzw``
        (box in the road frame, x = A's initial heading) and ``linear_acceleration_mps2``
        (specific force, +g on z at rest) in the box frame.
    """
    sp = SensorSpec() if sensors is None else sensors
    if sp.imu_position_m is not None and not np.allclose(sp.imu_position_m, result.imu_position_m):
        raise ValueError(
            "SensorSpec.imu_position_m differs from the plant's IMU point; "
            "set PlantConfig.imu_position_m and rerun the plant"
        )
    dt = _record_dt(result)
    rng_speed, rng_imu = (
        np.random.default_rng(c) for c in np.random.SeedSequence([seed, 0x9A17]).spawn(2)
    )
    t = result.t_s

    k = _stride(sp.speed_rate_hz, dt)
    ts, vs = t[::k], result.speed_mps[::k]
    stamps = _stamps(ts, sp.stamp_jitter_s, 1.0 / sp.speed_rate_hz, rng_speed)
    meas = vs + sp.speed_bias_mps + sp.speed_noise_mps * rng_speed.standard_normal(ts.shape)
    keep = _keep(ts, sp.speed_dropouts_s)
    speed = SpeedSamples(_frozen(stamps[keep]), _frozen(meas[keep]))

    k = _stride(sp.imu_rate_hz, dt)
    ti = t[::k]
    m = ti.size
    stamps = _stamps(ti, sp.stamp_jitter_s, 1.0 / sp.imu_rate_hz, rng_imu)
    gyro = (
        result.imu_angular_velocity_rps[::k]
        + np.array(sp.gyro_bias_rps)
        + sp.gyro_noise_rps * rng_imu.standard_normal((m, 3))
    )
    q = result.box_quat_xyzw[::k]
    err = np.array(sp.orientation_bias_rad) + sp.orientation_noise_rad * rng_imu.standard_normal(
        (m, 3)
    )
    q = _quat_mul(q, _quat_rotvec(err))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q *= np.where(q[:, 3:] < 0, -1.0, 1.0)  # w >= 0
    accel = (
        result.imu_specific_force_mps2[::k]
        + np.array(sp.accel_bias_mps2)
        + sp.accel_noise_mps2 * rng_imu.standard_normal((m, 3))
    )
    keep = _keep(ti, sp.imu_dropouts_s)
    imu = ImuSamples(
        _frozen(stamps[keep]), _frozen(gyro[keep]), _frozen(q[keep]), _frozen(accel[keep])
    )
    return speed, imu

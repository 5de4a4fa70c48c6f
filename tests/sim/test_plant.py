"""The independent MuJoCo plant (liftoff_sim.plant) against the thesis model [Li2001].

Runtime ~20-35 s (three quasi-static liftoff searches on a 100 m circle, two short drives).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

pytest.importorskip("mujoco")

import liftoff_model as lm
from liftoff_sim.plant import (
    DriveInput,
    PlantConfig,
    PlantStatus,
    first_liftoff,
    plant_sensor_samples,
    quasi_static_liftoff_speed,
    simulate_plant,
    static_wheel_loads,
)
from liftoff_sim.sensors import SensorSpec, roll_from_quaternion


@pytest.fixture(scope="module")
def loaded() -> lm.Trailer:
    return lm.load_trailer("thesis-loaded")


@pytest.fixture(scope="module")
def flat_left(loaded: lm.Trailer):
    return quasi_static_liftoff_speed(loaded, 100.0, "left", PlantConfig())


def test_first_liftoff_needs_50_ms() -> None:
    t = np.arange(0.0, 1.0, 0.005)
    load = np.ones_like(t)
    load[(t >= 0.300) & (t < 0.340)] = -1.0  # 40 ms dip: not a liftoff
    assert first_liftoff(t, load) is None
    load[(t >= 0.6025)] = -1.0  # crosses zero between 0.600 and 0.605, stays off
    assert_allclose(first_liftoff(t, load), 0.6025, atol=1e-12)


@pytest.mark.parametrize("config", [PlantConfig(), PlantConfig.realistic()], ids=["stiff", "0.9MN"])
def test_static_loads_at_rest(loaded: lm.Trailer, config: PlantConfig) -> None:
    """At rest on a level road each side carries W_C a / (2 L) + W_U / 2.

    Source: eq. (3.19) [Li2001] at zero speed (the model's inner-wheel load at rest); the
    tolerance 1e-4 covers the wheels' 40 kg and the contact solver.
    """
    left, right = static_wheel_loads(loaded, config)
    tr = loaded
    expected = tr.box_weight_n * tr.cg_long_m / (2 * tr.kingpin_to_roll_centre_m)
    expected += 0.5 * tr.undercarriage_weight_n
    model = lm.solve_steady(tr, lateral_accel_mps2=0.0, curvature_per_m=0.0).inner_wheel_load_n
    assert_allclose(float(model), expected, rtol=1e-12)
    assert_allclose([left, right], [expected, expected], rtol=1e-4)


@pytest.mark.parametrize("direction", ["left", "right"])
def test_quasi_static_liftoff_matches_thesis_model(
    loaded: lm.Trailer, flat_left, direction: str
) -> None:
    """Stiff tyres, R = 100 m: the plant's liftoff speed within 1 % of the thesis model.

    Source: the liftoff speed of eqs. (3.19)-(3.20) [Li2001] (liftoff_model reproduces the
    thesis numbers to 5 digits), evaluated at the radius the plant's roll centre P ran on;
    1 % is the plant issue's acceptance tolerance.  Measured: -0.04 % (both directions).
    """
    res = (
        flat_left
        if direction == "left"
        else quasi_static_liftoff_speed(loaded, 100.0, direction, PlantConfig())
    )
    assert res.status == PlantStatus.LIFTOFF
    assert res.liftoff_side == (1 if direction == "left" else -1)  # the inner wheels
    assert_allclose(res.measured_radius_m, 100.0, rtol=0.02)  # off-tracking by tyre slip
    model = lm.liftoff(loaded, res.measured_radius_m, direction)
    assert_allclose(res.speed_mps, model.speed_mps, rtol=0.01)
    # Box roll relative to the undercarriage at liftoff: the thesis's psi, same 1 %.
    side = 1 if direction == "left" else -1
    assert_allclose(side * res.axis_roll_rad, model.roll_rad, rtol=0.01)


def test_positive_bank_raises_liftoff_speed(loaded: lm.Trailer, flat_left) -> None:
    """Bank toward the curve's centre raises the liftoff speed.

    Source: the rigid single roll plane on a bank b, v^2/(gR) = (S + tan b)/(1 - S tan b)
    (/work/shared/notes/fidelity-references.md, [D]); the plant is not that model, so only
    2 % agreement is asked (measured -0.25 % at b = 0.06 rad).  Banked roads run at 0.5 ms
    (PlantConfig.bank_rad).
    """
    bank = 0.06
    config = PlantConfig(bank_rad=bank, timestep_s=0.0005)
    res = quasi_static_liftoff_speed(loaded, 100.0, "left", config)
    assert res.status == PlantStatus.LIFTOFF
    assert res.speed_mps > flat_left.speed_mps * 1.05
    s = flat_left.lateral_accel_mps2 / loaded.gravity_mps2
    tb = math.tan(bank)
    formula = math.sqrt(loaded.gravity_mps2 * res.measured_radius_m * (s + tb) / (1 - s * tb))
    assert_allclose(res.speed_mps, formula, rtol=0.02)


def test_banked_straight_road(loaded: lm.Trailer) -> None:
    """DriveInput.bank_rad: on a straight road banked 0.06 rad (left edge down) at speed.

    Source: statics of the tilted trailer: the wheels' normal loads carry the normal
    component of the rear's static load, ``2 N_static cos b`` (the lateral tyre forces the
    rest), and the lower (left) side carries more.  Tolerance 1e-3 (contact solver, creep).
    """
    bank = 0.06

    def zero(s: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(s))

    def speed(t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), 15.0)

    def banked(s: np.ndarray) -> np.ndarray:
        return np.full(np.shape(s), bank)

    drive = DriveInput(zero, speed, 4.0, settle_s=1.0, bank_rad=banked)
    res = simulate_plant(loaded, drive, PlantConfig(timestep_s=0.0005))
    assert res.status == PlantStatus.OK
    late = res.t_s > 2.0
    left, right = res.left_wheel_load_n[late].mean(), res.right_wheel_load_n[late].mean()
    static = res.static_left_load_n + res.static_right_load_n
    assert_allclose(left + right, static * math.cos(bank), rtol=1e-3)
    assert left > 1.2 * right
    with pytest.raises(ValueError, match="not both"):
        simulate_plant(loaded, drive, PlantConfig(bank_rad=bank))


def test_sensor_streams(loaded: lm.Trailer) -> None:
    """Bag-like streams: rates, dropouts, ideal samples equal the plant's truth."""

    def kappa(s: np.ndarray) -> np.ndarray:
        return np.where(s > 30.0, 1.0 / 150.0, 0.0)

    def speed(t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), 15.0)

    res = simulate_plant(loaded, DriveInput(kappa, speed, 6.0, settle_s=0.5), PlantConfig())
    assert res.status == PlantStatus.OK
    assert res.liftoff_time_s is None
    assert 0.0 < res.min_load_fraction < 1.0
    assert res.yaw_rate_rps[-1] > 0  # left turn: REP 103
    assert res.roll_rad[-1] > 0  # leans right, outward

    sp, imu = plant_sensor_samples(res, SensorSpec.ideal(), seed=3)
    assert sp.stamp_ns.size == 301 and imu.stamp_ns.size == 601  # 50 Hz, 100 Hz over 6 s
    assert_allclose(sp.linear_x_mps, res.speed_mps[::4], rtol=0, atol=1e-12)
    assert_allclose(imu.linear_acceleration_mps2, res.imu_specific_force_mps2[::2], atol=1e-12)
    # Straight at constant speed before the curve: +g on z (specific force), about 1e-3.
    assert_allclose(imu.linear_acceleration_mps2[50], [0.0, 0.0, loaded.gravity_mps2], atol=0.02)
    roll = roll_from_quaternion(imu.orientation_xyzw)
    assert_allclose(roll, res.roll_rad[::2], atol=1e-9)

    noisy = SensorSpec(imu_dropouts_s=((2.0, 2.5),))
    sp_n, imu_n = plant_sensor_samples(res, noisy, seed=3)
    assert imu_n.stamp_ns.size == 601 - 50
    assert np.all(np.diff(imu_n.stamp_ns) > 0) and np.all(np.diff(sp_n.stamp_ns) > 0)
    assert np.std(sp_n.linear_x_mps[:25] - sp.linear_x_mps[:25]) > 0.02  # noise present
    with pytest.raises(ValueError, match="imu_position_m"):
        plant_sensor_samples(res, SensorSpec(imu_position_m=(0.0, 0.0, 0.0)))

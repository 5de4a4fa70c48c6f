"""The drive synthesiser (liftoff_sim) and roll dynamics (liftoff_model.dynamics): truth, sensors.

References for the expected values: the steady model of [Li2001] as implemented and verified
in liftoff_model (eqs. (3.19), (3.20): ``residuals``, ``solve_steady``, ``solve_liftoff``,
``inner_wheel_load_n``), the linear second-order step response (overshoot
``exp(-pi zeta / sqrt(1 - zeta^2))``) and an independent scipy ``solve_ivp`` integration.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from liftoff_model import load_trailer, solve_steady
from liftoff_model.dynamics import roll_dynamics
from liftoff_model.equations import inner_wheel_load_n, residuals
from liftoff_sim import (
    SCENARIOS,
    DriveResult,
    Road,
    ScenarioSpec,
    SensorSpec,
    SpeedChange,
    SpeedProfile,
    arc,
    clothoid,
    kinematics,
    lane_change,
    simulate,
    spiral,
    straight,
)
from liftoff_sim.sensors import roll_from_quaternion

IDEAL = SensorSpec.ideal()


@functools.cache
def trailer(preset: str):
    return load_trailer(preset)


@functools.cache
def run(name: str, preset: str, hand: str = "left", seed: int = 0) -> DriveResult:
    return simulate(name, trailer(preset), hand=hand, seed=seed)


def turn(radius: float, speed: float, *, step: bool = False, duration: float = 60.0, **kw):
    """Straight, (clothoid or curvature step), then a long constant-radius arc."""
    lead = (straight(30.0),) if step else (straight(30.0), clothoid(60.0, 0.0, 1 / radius))
    road = Road((*lead, arc(radius, 5000.0)))
    return ScenarioSpec("test-turn", "test turn", road, SpeedProfile(speed, **kw), duration)


# -- the roll equation --------------------------------------------------------------------
def test_reduced_roll_moment_matches_residuals():
    # Reference: residuals(...).roll, eq. (3.20) as implemented (verified against [Li2001]).
    tr = trailer("thesis-loaded")
    m = roll_dynamics(tr)
    rng = np.random.default_rng(7)
    th = rng.uniform(-0.4, 0.4, 500)
    a = rng.uniform(-6.0, 6.0, 500)
    k = np.sign(a) * rng.uniform(0.0, 0.1, 500)
    exact = m.roll_moment(th, a, k)
    assert_allclose(
        m.roll_moment_fast(th, m.coefficients(a, k)),
        exact,
        rtol=0,
        atol=1e-12 * np.max(np.abs(exact)),
    )


@pytest.mark.parametrize("preset", ["thesis-loaded", "thesis-unloaded"])
def test_signed_form_equals_the_sided_residuals(preset):
    # residuals(theta, a_s, kappa_s, +1).roll == residuals(side*theta, |a|, |kappa|, side).roll,
    # and on a straight the roll equation in theta does not depend on side.
    tr = trailer(preset)
    th = np.linspace(-0.2, 0.2, 41)
    a, k = 3.0, 0.02
    right = residuals(tr, -th, a, k, -1).roll
    assert_allclose(residuals(tr, th, -a, -k, 1).roll, right, rtol=1e-13)
    assert_allclose(
        residuals(tr, th, 0.0, 0.0, 1).roll, residuals(tr, -th, 0.0, 0.0, -1).roll, rtol=1e-13
    )


def test_spring_is_restoring_and_inertia_is_roll_invariant():
    # Derived sign: J_n theta_ddot = f_roll/|AP| - c theta_dot; at a = 0, theta > 0 must
    # decelerate.  J_n = n.I_A n is independent of theta (rotation about n keeps n).
    tr = trailer("thesis-loaded")
    m = roll_dynamics(tr)
    for th in (0.01, 0.1, 0.3):
        assert m.roll_accel(th, 0.0, 0.0, 0.0) < 0
        assert m.roll_accel(-th, 0.0, 0.0, 0.0) > 0
    assert m.stiffness_nm_per_rad > 0
    n = m.axis
    for th in (0.0, 0.2, -0.5):
        c, s = math.cos(th), math.sin(th)
        nx = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
        rot = c * np.eye(3) + s * nx + (1 - c) * np.outer(n, n)
        assert_allclose(
            n @ rot @ m.inertia_a_kgm2 @ rot.T @ n, m.inertia_about_axis_kgm2, rtol=1e-14
        )
    # Damping from the stated ratio: c = 2 zeta sqrt(k_net J_n).
    assert_allclose(
        m.damping_nms_per_rad,
        2 * 0.2 * math.sqrt(m.stiffness_nm_per_rad * m.inertia_about_axis_kgm2),
        rtol=1e-15,
    )
    assert 0.3 < m.natural_frequency_hz < 2.0  # a heavy trailer's roll mode


def test_hung_cargo_is_refused():
    with pytest.raises(ValueError, match="hung cargo"):
        simulate("highway-curve", load_trailer("thesis-hung-cargo"))


# -- inner-wheel load from (3.11) -----------------------------------------------------------
@pytest.mark.parametrize("side", [1, -1])
def test_wheel_load_reduces_to_steady_inner_wheel_load(side):
    # Reference: inner_wheel_load_n(residuals(...).lift), eq. (3.19); at theta_ddot = 0 the
    # (3.11) load must be exactly that.
    tr = trailer("thesis-loaded")
    m = roll_dynamics(tr)
    psi = np.linspace(0.0, 0.12, 13)
    a, k = 2.5, 1 / 80
    left, right = m.wheel_loads(side * psi, 0.0, side * a, side * k)
    inner = left if side == 1 else right
    ref = inner_wheel_load_n(tr, residuals(tr, psi, a, k, side).lift, side)
    assert_allclose(inner, ref, rtol=1e-12)


@pytest.mark.parametrize("side", [1, -1])
def test_outward_roll_acceleration_raises_the_inner_load(side):
    # An outward angular acceleration reduces the box's inward acceleration: less load
    # transfer, more load on the inner wheels (sign of the (3.11) term).
    tr = trailer("thesis-loaded")
    m = roll_dynamics(tr)
    theta, a, k = side * 0.05, side * 2.0, side / 100
    n0 = m.wheel_loads(theta, 0.0, a, k)[0 if side == 1 else 1]
    n1 = m.wheel_loads(theta, side * 1.0, a, k)[0 if side == 1 else 1]
    assert n1 > n0


# -- (a) steady turn, (b) straight, (c) step, (h) quasi-static -------------------------------
@pytest.mark.parametrize("preset", ["thesis-loaded", "thesis-unloaded"])
@pytest.mark.parametrize("hand", ["left", "right"])
def test_steady_turn_settles_on_the_steady_solution(preset, hand):
    # Reference: solve_steady (3.20) roll and inner_wheel_load_n (3.19).  After ~50 s on the
    # arc the transient (decay rate zeta*omega_n >= 0.7 1/s) is below 1e-12 rad.
    tr = trailer(preset)
    r = simulate(turn(120.0, 15.0), tr, hand=hand, sensors=IDEAL)
    side = 1 if hand == "left" else -1
    st = solve_steady(
        tr, lateral_accel_mps2=15.0**2 / 120.0, curvature_per_m=1 / 120.0, direction=hand
    )
    late = r.truth.time_s > 50.0
    assert_allclose(r.truth.roll_rad[late], side * float(st.roll_rad), rtol=0, atol=1e-9)
    assert_allclose(r.truth.inner_wheel_load_n[late], float(st.inner_wheel_load_n), rtol=1e-9)
    assert_allclose(r.truth.steady_roll_rad[late], side * float(st.roll_rad), rtol=1e-12)
    assert_allclose(r.truth.roll_rate_rps[late], 0.0, atol=1e-10)


def test_straight_keeps_the_symmetric_box_upright():
    # Reference: the static equilibrium of a symmetric trailer is theta = 0, both wheel sides
    # equal (steady (3.19) at a = 0).
    tr = trailer("thesis-loaded")
    r = run("straight-noise", "thesis-loaded")
    assert_allclose(r.truth.roll_rad, 0.0, atol=1e-12)
    ref = inner_wheel_load_n(tr, residuals(tr, 0.0, 0.0, 0.0, 1).lift, 1)
    assert_allclose(r.truth.left_wheel_load_n, ref, rtol=1e-9)
    assert_allclose(r.truth.right_wheel_load_n, ref, rtol=1e-9)
    assert r.liftoff_time_s is None
    assert r.peak_lateral_accel_ratio == 0.0


@pytest.mark.parametrize("zeta", [0.1, 0.2, 0.3])
def test_step_into_a_turn_lags_and_overshoots(zeta):
    # A curvature step at constant speed is a step in the roll moment; small amplitude keeps
    # it linear, so the peak overshoot is the second-order value exp(-pi z / sqrt(1 - z^2)).
    tr = trailer("thesis-loaded")
    v, radius = 10.0, 200.0  # a = 0.5 m/s^2
    r = simulate(turn(radius, v, step=True, duration=60.0), tr, sensors=IDEAL, damping_ratio=zeta)
    t_step = 30.0 / v
    th, ss, t = r.truth.roll_rad, r.truth.steady_roll_rad, r.truth.time_s
    final = ss[-1]
    after = t > t_step + 1e-9
    assert th[np.searchsorted(t, t_step + 0.1)] < 0.1 * final  # lag: not there yet at +0.1 s
    overshoot = np.max(th[after]) / final - 1.0
    assert_allclose(overshoot, math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rtol=2e-3)
    assert_allclose(th[-1], final, rtol=1e-6)  # settled


def test_quasi_static_limit_tracks_the_steady_roll():
    # Slowly rising speed on an arc: theta follows the steady roll with the first-order lag
    # (2 zeta / omega_n) d(theta_ss)/dt of a damped oscillator under a ramp input.
    tr = trailer("thesis-loaded")
    change = (SpeedChange(0.05, 25.0, at_time_s=20.0),)
    r = simulate(turn(200.0, 12.0, duration=90.0, changes=change), tr, sensors=IDEAL)
    m = roll_dynamics(tr)
    t, th, ss = r.truth.time_s, r.truth.roll_rad, r.truth.steady_roll_rad
    window = (t > 40.0) & (t < 85.0)
    lag = 2 * m.damping_ratio / (2 * math.pi * m.natural_frequency_hz)
    predicted = ss - lag * np.gradient(ss, t)
    assert np.max(np.abs(th - ss)[window]) < 1e-4  # rad: tracks
    assert_allclose(th[window], predicted[window], rtol=0, atol=3e-6)


def test_rk4_agrees_with_an_independent_integrator():
    # Reference: scipy solve_ivp (DOP853, rtol 1e-11) on the exact residuals, constant speed.
    from scipy.integrate import solve_ivp

    tr = trailer("thesis-loaded")
    spec = SCENARIOS["double-lane-change"]
    m = roll_dynamics(tr)
    r = run("double-lane-change", "thesis-loaded")
    v = spec.speed.initial_mps

    def rhs(t, y):
        k = spec.road.curvature(np.array([v * t]))[0]
        return [y[1], float(m.roll_accel(y[0], y[1], v * v * k, k))]

    sol = solve_ivp(
        rhs,
        (0.0, spec.duration_s),
        [0.0, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        t_eval=r.truth.time_s,
        max_step=0.05,
    )
    assert_allclose(r.truth.roll_rad, sol.y[0], rtol=0, atol=1e-9)


def test_step_size_convergence_of_the_liftoff_time():
    # Kinematics are exact (event-located triggers), so only RK4 and the interpolation of the
    # crossing depend on dt: 5 ms and 2 ms agree to well under a millisecond.
    tr = trailer("thesis-loaded")
    t5 = simulate("ramp-too-fast", tr, dt=0.005, sensors=IDEAL).liftoff_time_s
    t2 = simulate("ramp-too-fast", tr, dt=0.002, sensors=IDEAL).liftoff_time_s
    assert t5 is not None and t2 is not None
    assert abs(t5 - t2) < 1e-4


# -- (d) scenarios ------------------------------------------------------------------------
@pytest.mark.parametrize("hand", ["left", "right"])
def test_ramp_too_fast_lifts_the_loaded_trailer_while_curvature_grows(hand):
    r = run("ramp-too-fast", "thesis-loaded", hand)
    t_lift = r.liftoff_time_s
    assert t_lift is not None
    tr = r.truth
    i = int(np.searchsorted(tr.time_s, t_lift))
    k = np.abs(tr.curvature_per_m)
    assert k[i + 1] > k[i - 1]  # still tightening
    # Inside the decreasing-radius spiral (arc length 230-380 m), seconds after entering it,
    # with the curvature grown for several seconds before.
    assert 230.0 < tr.arc_length_m[i] < 380.0
    t_spiral = tr.time_s[np.searchsorted(tr.arc_length_m, 230.0)]
    assert t_lift - t_spiral > 3.0
    t_turn_in = tr.time_s[np.searchsorted(tr.arc_length_m, 150.0)]
    assert t_lift - t_turn_in > 5.0
    assert tr.lifted[i + 1] and not tr.lifted[: i - 1].any()
    assert r.peak_lateral_accel_ratio > 1.0
    assert 17.0 < t_lift < 18.0  # recorded value 17.487 s (dt = 5 ms)


def test_ramp_too_fast_leaves_the_unloaded_trailer_on_its_wheels():
    r = run("ramp-too-fast", "thesis-unloaded")
    assert r.liftoff_time_s is None
    assert 0.6 < r.peak_lateral_accel_ratio < 1.0


BENIGN = [name for name, spec in SCENARIOS.items() if spec.benign_ratio_limit is not None]


BENIGN_CASES = [
    (name, hand)
    for name in BENIGN
    for hand in (("left", "right") if SCENARIOS[name].handed else ("left",))
]


@pytest.mark.parametrize(("name", "hand"), BENIGN_CASES)
@pytest.mark.parametrize("preset", ["thesis-loaded", "thesis-unloaded", "thesis-partial"])
def test_benign_scenarios_stay_benign(name, preset, hand):
    spec = SCENARIOS[name]
    r = run(name, preset, hand)
    assert r.liftoff_time_s is None
    assert not r.truth.lifted.any()
    assert spec.benign_ratio_limit is not None
    assert r.peak_lateral_accel_ratio <= spec.benign_ratio_limit
    assert np.min(r.truth.inner_wheel_load_n) > 0.3 * r.truth.inner_wheel_load_n[0]
    assert 20.0 <= r.duration_s <= 90.0


def test_scenario_design_targets_for_the_loaded_trailer():
    # Brief: ramp-correct <= 0.5, double lane change <= 0.35 of the loaded liftoff accel.
    assert run("ramp-correct", "thesis-loaded").peak_lateral_accel_ratio <= 0.5
    assert run("double-lane-change", "thesis-loaded").peak_lateral_accel_ratio <= 0.35
    assert run("highway-curve", "thesis-loaded").peak_lateral_accel_ratio > 0.2  # not trivial


# -- (e) mirror ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["ramp-too-fast", "roundabout", "double-lane-change"])
def test_right_hand_is_the_mirror_image_for_a_symmetric_trailer(name):
    left = run(name, "thesis-loaded", "left").truth
    right = run(name, "thesis-loaded", "right").truth
    assert_allclose(right.roll_rad, -left.roll_rad, rtol=0, atol=1e-12)
    assert_allclose(right.yaw_rate_rps, -left.yaw_rate_rps, rtol=0, atol=1e-15)
    assert_allclose(right.left_wheel_load_n, left.right_wheel_load_n, rtol=1e-10)
    assert_allclose(right.inner_wheel_load_n, left.inner_wheel_load_n, rtol=1e-10)


def test_asymmetric_trailer_is_not_mirrored():
    # A centre of gravity 10 cm left of centre: the right-hand turn rolls further.
    tr = replace(trailer("thesis-loaded"), cg_lat_m=0.10, name="offset")
    left = simulate("highway-curve", tr, hand="left", sensors=IDEAL).truth
    right = simulate("highway-curve", tr, hand="right", sensors=IDEAL).truth
    assert np.max(-right.roll_rad) > np.max(left.roll_rad) * 1.01


# -- (f) determinism ----------------------------------------------------------------------
def _arrays(r: DriveResult) -> dict[str, np.ndarray]:
    out = {}
    for stream in ("speed", "imu", "truth"):
        obj = getattr(r, stream)
        for key, value in vars(obj).items():
            out[f"{stream}.{key}"] = value
    return out


def test_same_seed_same_drive_other_seed_other_noise():
    tr = trailer("thesis-loaded")
    a = simulate("roundabout", tr, seed=3)
    b = simulate("roundabout", tr, seed=3)
    c = simulate("roundabout", tr, seed=4)
    for key, value in _arrays(a).items():
        assert_array_equal(value, _arrays(b)[key], err_msg=key)
    assert a.description == b.description and a.liftoff_time_s == b.liftoff_time_s
    for key in ("speed.linear_x_mps", "imu.angular_velocity_rps", "imu.stamp_ns"):
        assert not np.array_equal(_arrays(a)[key], _arrays(c)[key]), key
    for key, value in vars(a.truth).items():  # truth does not depend on the seed
        assert_array_equal(value, getattr(c.truth, key), err_msg=key)


def test_arrays_are_read_only():
    r = run("highway-curve", "thesis-loaded")
    with pytest.raises(ValueError):
        r.truth.roll_rad[0] = 1.0


# -- (g) sensors --------------------------------------------------------------------------
def test_sensor_rates_and_stamps():
    r = run("double-lane-change", "thesis-loaded")
    dur = r.duration_s
    assert r.speed.stamp_ns.size == round(dur * 50) + 1
    assert r.imu.stamp_ns.size == round(dur * 100) + 1
    assert r.truth.stamp_ns.size == round(dur * 100) + 1
    assert r.truth.stamp_ns[0] == r.start_time_ns == 1_700_000_000 * 10**9
    for stamps, period in ((r.speed.stamp_ns, 0.02), (r.imu.stamp_ns, 0.01)):
        d = np.diff(stamps) * 1e-9
        assert np.all(d > 0)
        jitter = r.sensors.stamp_jitter_s
        assert np.all(np.abs(d - period) <= 2 * jitter + 1e-9)
        assert np.std(d) > 0  # jitter present
    assert_array_equal(np.diff(r.truth.stamp_ns), 10_000_000)
    assert r.imu.orientation_xyzw.shape == (r.imu.stamp_ns.size, 4)
    assert_allclose(np.linalg.norm(r.imu.orientation_xyzw, axis=1), 1.0, atol=1e-12)


def test_dropouts_and_jitter_limits():
    sensors = SensorSpec(imu_dropouts_s=((5.0, 6.0),), speed_dropouts_s=((1.0, 1.5),))
    r = simulate("double-lane-change", trailer("thesis-loaded"), sensors=sensors)
    t_imu = (r.imu.stamp_ns - r.start_time_ns) * 1e-9
    assert r.imu.stamp_ns.size == round(r.duration_s * 100) + 1 - 100
    assert not np.any((t_imu > 5.0 + 0.002) & (t_imu < 6.0 - 0.012))
    assert r.speed.stamp_ns.size == round(r.duration_s * 50) + 1 - 25
    with pytest.raises(ValueError, match="jitter"):
        simulate(
            "double-lane-change", trailer("thesis-loaded"), sensors=SensorSpec(stamp_jitter_s=0.006)
        )


def test_ideal_imu_matches_the_truth():
    r = simulate("ramp-correct", trailer("thesis-loaded"), sensors=IDEAL)
    tr, imu = r.truth, r.imu
    m = roll_dynamics(trailer("thesis-loaded"))
    n = m.axis
    # REP 103 roll of yaw(heading) * rotation(n, theta) is theta n_x + O(theta^2 n_z).
    assert_allclose(
        roll_from_quaternion(imu.orientation_xyzw),
        tr.roll_rad,
        rtol=0,
        atol=1e-3 * np.max(np.abs(tr.roll_rad)),
    )
    # Gyro: R(n, -theta) (yaw_rate U3) + theta_dot n, written out (Rodrigues, n_y = 0).
    c, s, w, om = np.cos(tr.roll_rad), np.sin(tr.roll_rad), tr.yaw_rate_rps, tr.roll_rate_rps
    expected = np.stack(
        [
            w * n[0] * n[2] * (1 - c) + om * n[0],
            w * n[0] * s,
            w * (c + n[2] ** 2 * (1 - c)) + om * n[2],
        ],
        axis=1,
    )
    assert_allclose(imu.angular_velocity_rps, expected, rtol=0, atol=1e-14)
    # Specific force: +g up at rest; in the turn the box-frame y reading is
    # a cos(theta) + g sin(theta) up to the thesis's lever-arm terms.
    f = imu.linear_acceleration_mps2
    g = trailer("thesis-loaded").gravity_mps2
    assert_allclose(f[0], [0.0, 0.0, g], atol=1e-12)
    lat = tr.lateral_accel_mps2 * np.cos(tr.roll_rad) + g * np.sin(tr.roll_rad)
    assert_allclose(f[:, 1], lat, rtol=0, atol=0.05)


def test_noisy_sensors_have_the_configured_statistics():
    r = run("straight-noise", "thesis-loaded", seed=1)
    sp = r.sensors
    v = r.speed.linear_x_mps - r.truth.speed_mps[0]
    assert_allclose(np.mean(v), sp.speed_bias_mps, atol=4 * sp.speed_noise_mps / np.sqrt(v.size))
    assert_allclose(np.std(v), sp.speed_noise_mps, rtol=0.05)
    gyro = r.imu.angular_velocity_rps
    se = sp.gyro_noise_rps / np.sqrt(gyro.shape[0])  # standard error of the mean
    assert_allclose(gyro.mean(axis=0), sp.gyro_bias_rps, atol=4 * se)
    assert_allclose(gyro.std(axis=0), sp.gyro_noise_rps, rtol=0.05)


# -- road and speed building blocks -----------------------------------------------------
def test_road_heading_is_the_integral_of_curvature():
    road = Road(
        (
            straight(50.0),
            clothoid(40.0, 0.0, 0.02),
            spiral(60.0, 50.0, 20.0),
            arc(20.0, 10.0),
            clothoid(20.0, 0.05, 0.0),
            lane_change(100.0, 3.5),
        )
    )
    s = np.linspace(0.0, road.length_m + 20.0, 20001)
    k = road.curvature(s)
    h = road.heading(s)
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))))
    assert_allclose(h, integral, rtol=0, atol=1e-6)
    # A lane change returns to its heading and is offset by its nominal amount.
    lc = Road((lane_change(100.0, 3.5),))
    s = np.linspace(0.0, 100.0, 100001)
    y = np.trapezoid(np.sin(lc.heading(s)), s)
    assert_allclose(lc.heading(np.array([100.0])), 0.0, atol=1e-15)
    assert_allclose(y, 3.5, rtol=1e-3)


def test_kinematics_hits_triggers_and_targets_exactly():
    # Brake at 2 m/s^2 from 100 m (= 5 s at 20 m/s) to 10 m/s, then accelerate at 1 m/s^2
    # from t = 20 s to 15 m/s; jerk limit 4 m/s^3.
    prof = SpeedProfile(
        20.0,
        (SpeedChange(-2.0, 10.0, at_arc_length_m=100.0), SpeedChange(1.0, 15.0, at_time_s=20.0)),
        jerk_mps3=4.0,
    )
    kin = kinematics(prof, 40.0)
    s, v, a = kin(np.array([5.0, 5.25, 19.0, 40.0]))
    assert_allclose(s[0], 100.0, rtol=1e-14)
    assert_allclose(a[:2], [0.0, -1.0], atol=1e-12)  # brake onset ramps at the jerk limit
    assert_allclose(v[2:], [10.0, 15.0], rtol=1e-14)  # targets hit exactly, then cruise
    t = np.linspace(0.0, 40.0, 400001)
    s, v, a = kin(t)
    dt = np.diff(t)
    assert_allclose(np.diff(s), 0.5 * (v[1:] + v[:-1]) * dt, rtol=0, atol=1e-9)
    assert_allclose(np.diff(v), 0.5 * (a[1:] + a[:-1]) * dt, rtol=0, atol=1.1e-4)
    assert v.min() >= 10.0 - 1e-12
    assert np.min(a) >= -2.0 - 1e-12 and np.max(a) <= 1.0 + 1e-12


def test_unknown_names_and_bad_steps_are_refused():
    tr = trailer("thesis-loaded")
    with pytest.raises(ValueError, match="unknown scenario"):
        simulate("nowhere", tr)
    with pytest.raises(ValueError, match="hand"):
        simulate("highway-curve", tr, hand="up")
    with pytest.raises(ValueError, match="dt"):
        simulate("highway-curve", tr, dt=0.003)


def test_registry_and_description():
    assert set(SCENARIOS) == {
        "highway-curve",
        "ramp-too-fast",
        "ramp-correct",
        "roundabout",
        "double-lane-change",
        "straight-noise",
    }
    r = run("ramp-too-fast", "thesis-loaded")
    assert "ramp-too-fast" in r.description and "lift off" in r.description
    assert r.trailer_name == "thesis-loaded" and r.hand == "left" and r.seed == 0

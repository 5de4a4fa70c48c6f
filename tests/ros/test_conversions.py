"""Tests of liftoff_warning.conversions: pure message <-> value functions (no node, no DDS)."""

from __future__ import annotations

import math
from typing import Any

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from hypothesis import given
from hypothesis import strategies as st
from liftoff_msgs.msg import LiftoffMargin, LiftoffWarning
from oracles import MARGIN_FIELDS
from rclpy.serialization import deserialize_message, serialize_message

from liftoff_model import build_table, load_trailer
from liftoff_warning import conversions as conv
from liftoff_warning import samples
from liftoff_warning.monitor import Evaluation, Level, LiftoffMonitor, MonitorStats
from liftoff_warning.reasons import InputFault, Reason

INF, NAN = math.inf, math.nan


# -- quaternions (REP 103) ------------------------------------------------------------------
def qmul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    """Hamilton product of (x, y, z, w) quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def axis_angle(axis: str, angle: float) -> tuple[float, float, float, float]:
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return {"x": (s, 0.0, 0.0, c), "y": (0.0, s, 0.0, c), "z": (0.0, 0.0, s, c)}[axis]


def rotate(q: tuple[float, ...], v: tuple[float, float, float]) -> tuple[float, ...]:
    """Vector v rotated by the unit quaternion q (body axis -> world)."""
    qc = (-q[0], -q[1], -q[2], q[3])
    return qmul(qmul(q, (*v, 0.0)), qc)[:3]


@pytest.mark.parametrize("deg", [0.0, 1.0, 5.0, 30.0, -30.0, 89.0, 135.0, -179.0])
def test_pure_roll(deg: float) -> None:
    q = axis_angle("x", math.radians(deg))
    assert conv.quaternion_to_roll(*q) == pytest.approx(math.radians(deg), abs=1e-12)
    assert conv.roll_to_quaternion(math.radians(deg)) == pytest.approx(q, abs=1e-15)


def test_identity_and_pure_yaw_or_pitch_have_no_roll() -> None:
    assert conv.quaternion_to_roll(0.0, 0.0, 0.0, 1.0) == 0.0
    assert conv.quaternion_to_roll(*axis_angle("z", 2.0)) == pytest.approx(0.0, abs=1e-15)
    assert conv.quaternion_to_roll(*axis_angle("y", 0.3)) == pytest.approx(0.0, abs=1e-15)


def test_rep103_sign_positive_roll_is_right_side_down() -> None:
    """REP 103: x forward, y left, z up; roll +: the left side rises, the right side drops."""
    q = axis_angle("x", math.radians(5.0))
    left = rotate(q, (0.0, 1.0, 0.0))
    right = rotate(q, (0.0, -1.0, 0.0))
    assert left[2] > 0 > right[2]
    assert conv.quaternion_to_roll(*q) > 0


@given(
    roll=st.floats(-3.1, 3.1),
    pitch=st.floats(-1.3, 1.3),
    yaw=st.floats(-3.1, 3.1),
    scale=st.floats(0.5, 2.0),
    flip=st.booleans(),
)
def test_roll_of_yaw_pitch_roll_rotation(
    roll: float, pitch: float, yaw: float, scale: float, flip: bool
) -> None:
    """Roll of R = Rz(yaw) Ry(pitch) Rx(roll), for any scale and sign of the quaternion."""
    q = qmul(qmul(axis_angle("z", yaw), axis_angle("y", pitch)), axis_angle("x", roll))
    k = -scale if flip else scale
    assert conv.quaternion_to_roll(*(k * c for c in q)) == pytest.approx(roll, abs=1e-9)


@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0, 0.0), (NAN, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, INF)])
def test_degenerate_quaternion_gives_nan(q: tuple[float, ...]) -> None:
    assert math.isnan(conv.quaternion_to_roll(*q))


# -- stamps --------------------------------------------------------------------------------


def _fed(msg, role: int) -> tuple[LiftoffMonitor, object]:
    """Feed one message through the node's own path: its CDR, decoded and fed."""
    mon = LiftoffMonitor(build_table(load_trailer("thesis-loaded")))
    stamp_ns, cols = conv.message_sample(msg)
    return mon, samples.feed(mon, role, stamp_ns, cols)


def test_stamped_inputs_use_the_header_stamp() -> None:
    tw = conv.speed_to_twist(12.25, 7.5)
    stamp_ns, cols = conv.message_sample(tw)
    assert (samples.stamp_ns_to_s(stamp_ns), cols[0]) == (12.25, 7.5)
    imu = conv.yaw_rate_roll_to_imu(12.5, -0.2, 0.05)
    mon, ev = _fed(imu, samples.IMU)
    st = mon.input_status()
    assert st["yaw_rate"].last_stamp_s == 12.5 and st["roll"].last_stamp_s == 12.5
    assert ev.yaw_rate_rps == -0.2 and ev.roll_rad == pytest.approx(0.05, abs=1e-15)


def test_zero_stamp_is_refused_with_its_own_code() -> None:
    """A zero stamp: refused (ZERO_STAMP), in the node and offline alike (no clock offline)."""
    for msg, role, names in (
        (conv.speed_to_twist(0.0, 3.0), samples.SPEED, ("speed",)),
        (conv.yaw_rate_roll_to_imu(0.0, 0.1, 0.0), samples.IMU, ("yaw_rate", "roll")),
    ):
        mon, ev = _fed(msg, role)
        assert ev.level == Level.UNAVAILABLE
        for n in names:
            assert mon.input_status()[n].fault_code == InputFault.ZERO_STAMP
            assert mon.input_status()[n].last_stamp_s == -math.inf
        assert mon.stats.rejected_by_kind()[names[0]] == {"zero stamp": 1}


def test_absent_imu_fields_are_not_provided() -> None:
    """REP 145: covariance[0] = -1 marks the field as not provided (defect 1 of issue 8)."""
    imu = conv.yaw_rate_roll_to_imu(1.0, 0.1, 0.2)
    imu.orientation_covariance[0] = -1.0
    mon, _ = _fed(imu, samples.IMU)
    st = mon.input_status()
    assert st["roll"].fault_code == InputFault.NOT_PROVIDED
    assert st["yaw_rate"].fault_code == InputFault.NONE
    assert st["roll"].last_stamp_s == 1.0  # a well-stamped message: its clock advances
    imu.angular_velocity_covariance[0] = -1.0
    mon, _ = _fed(imu, samples.YAW_RATE)
    assert mon.input_status()["yaw_rate"].fault_code == InputFault.NOT_PROVIDED
    unset = conv.yaw_rate_roll_to_imu(1.0, 0.1, 0.0)
    unset.orientation.w = 0.0  # all-zero quaternion (a driver that never fills it)
    mon, _ev = _fed(unset, samples.ROLL)
    assert mon.input_status()["roll"].fault_code == InputFault.VALUE_NOT_FINITE


@pytest.mark.parametrize(
    ("t", "sec", "nsec"),
    [
        (0.0, 0, 0),
        (1.5, 1, 500_000_000),
        (1_700_000_000.123456789, 1_700_000_000, 123456716),
        (2.9999999999, 3, 0),
        (-1.0, 0, 0),
        (NAN, 0, 0),
        (INF, 0, 0),
        (1e12, 2**31 - 1, 999_999_999),
    ],
)
def test_s_to_stamp(t: float, sec: int, nsec: int) -> None:
    stamp = conv.s_to_stamp(t)
    assert stamp.sec == sec
    assert abs(stamp.nanosec - nsec) <= 1 if 0 < t < 2**31 else stamp.nanosec == nsec


@given(st.floats(0.0, 2.0e9))
def test_stamp_round_trip(t: float) -> None:
    assert conv.stamp_to_s(conv.s_to_stamp(t)) == pytest.approx(t, abs=1e-6)
    assert conv.stamp_to_s(Time()) == 0.0


# -- evaluations -> messages ------------------------------------------------------------------
def sample_evaluation(**changes: object) -> Evaluation:
    base = Evaluation(
        stamp_s=100.25,
        valid=True,
        level=Level.WARNING,
        reason="speed 84% of liftoff speed",
        speed_mps=12.5,
        yaw_rate_rps=-0.2,
        curvature_per_m=-0.016,
        path_radius_m=-62.5,
        turn_direction=-1,
        liftoff_speed_mps=14.9,
        speed_margin_mps=2.4,
        speed_ratio=0.839,
        lateral_accel_mps2=-2.5,
        liftoff_lateral_accel_mps2=3.55,
        lateral_accel_ratio=0.704,
        roll_rad=-0.05,
        liftoff_roll_rad=-0.071,
        roll_ratio=0.70,
        expected_roll_rad=-0.049,
        roll_excess_rad=0.001,
        time_to_liftoff_s=INF,
        level_changed=True,
    )
    return base._replace(**changes)


def test_margin_message_carries_every_field() -> None:
    ev = sample_evaluation()
    msg = conv.evaluation_to_margin_msg(ev, "trailer_link")
    double_fields = {
        k for k, v in LiftoffMargin.get_fields_and_field_types().items() if v == "double"
    }
    assert double_fields == set(MARGIN_FIELDS)
    for f, e in MARGIN_FIELDS.items():
        assert getattr(msg, f) == getattr(ev, e), f
    assert msg.valid is True and msg.level == 2 and msg.turn_direction == -1
    assert msg.turn_direction == LiftoffMargin.TURN_RIGHT
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (100, 250_000_000)
    assert msg.header.frame_id == "trailer_link"
    back = conv.margin_msg_to_evaluation(msg, reason=ev.reason)
    assert back == sample_evaluation(level_changed=False)


def test_inf_and_nan_survive_serialisation() -> None:
    ev = sample_evaluation(
        path_radius_m=INF,
        liftoff_speed_mps=INF,
        speed_margin_mps=INF,
        time_to_liftoff_s=INF,
        roll_ratio=NAN,
        speed_ratio=0.0,
        turn_direction=0,
    )
    msg = deserialize_message(serialize_message(conv.evaluation_to_margin_msg(ev)), LiftoffMargin)
    assert msg.path_radius == msg.liftoff_speed == msg.time_to_liftoff == INF
    assert math.isnan(msg.roll_ratio) and msg.turn_direction == LiftoffMargin.TURN_STRAIGHT
    w = deserialize_message(serialize_message(conv.evaluation_to_warning_msg(ev)), LiftoffWarning)
    assert w.time_to_liftoff == INF and math.isnan(w.roll_ratio)


def test_unavailable_evaluation_is_fail_safe() -> None:
    table = build_table(load_trailer("thesis-loaded"))
    ev = LiftoffMonitor(table).on_speed(1.0, 10.0)  # waiting for yaw rate and roll
    msg = conv.evaluation_to_margin_msg(ev)
    assert not msg.valid and msg.level == LiftoffMargin().level == 255
    assert msg.speed == 10.0 and math.isnan(msg.liftoff_speed) and math.isnan(msg.yaw_rate)
    w = conv.evaluation_to_warning_msg(ev)
    assert w.level == LiftoffWarning.LEVEL_UNAVAILABLE and "yaw_rate, roll" in w.reason


def test_warning_message() -> None:
    ev = sample_evaluation()
    w = conv.evaluation_to_warning_msg(ev, "base_link")
    assert (w.level, w.reason, w.speed_ratio, w.roll_ratio, w.time_to_liftoff) == (
        LiftoffWarning.LEVEL_WARNING,
        ev.reason,
        ev.speed_ratio,
        ev.roll_ratio,
        INF,
    )
    assert w.header.frame_id == "base_link" and w.header.stamp.nanosec == 250_000_000


def test_levels_match_the_message_constants() -> None:
    for level in Level:
        assert getattr(LiftoffWarning, f"LEVEL_{level.name}") == int(level)


# -- diagnostics ------------------------------------------------------------------------------
def health(**changes: Any) -> conv.InputHealth:
    base: dict[str, Any] = dict(
        name="speed",
        topic="/speed",
        received=100,
        rejected=0,
        rejected_recent=0,
        rate_hz=50.0,
        age_s=0.01,
        fault="",
        fault_code=InputFault.NONE,
        stale_timeout_s=0.5,
        clock_offset_s=math.nan,
    )
    return conv.InputHealth(**{**base, **changes})


@pytest.mark.parametrize(
    ("changes", "level", "text"),
    [
        ({}, DiagnosticStatus.OK, "50.0 msg/s"),
        ({"received": 0, "age_s": INF}, DiagnosticStatus.STALE, "no message"),
        ({"fault": "value is nan"}, DiagnosticStatus.ERROR, "value is nan"),
        ({"age_s": 0.8}, DiagnosticStatus.ERROR, "no message for 0.80 s"),
        # O2: messages arrive, but stamped 2 s behind the clock
        ({"age_s": 2.0, "clock_offset_s": -2.0}, DiagnosticStatus.ERROR, "2.00 s behind"),
        ({"rejected": 3, "rejected_recent": 2}, DiagnosticStatus.WARN, "2 rejected"),
    ],
)
def test_input_diagnostic_levels(changes: dict[str, object], level: bytes, text: str) -> None:
    got, message = health(**changes).level()
    assert conv._DIAG[got] == level and text in message


def test_diagnostic_array() -> None:
    table = build_table(load_trailer("thesis-loaded"))
    solver = conv.SolverHealth(
        "thesis-loaded",
        "preset thesis-loaded",
        (),
        0.02,
        table.min_radius_m,
        0,
        "",
        table.lookup(1 / 60),
    )
    inputs = [health(name=n, topic=f"/{n}") for n in ("speed", "yaw_rate", "roll")]
    arr = conv.diagnostics(
        5.5,
        "/ns/liftoff_warning_node",
        inputs,
        solver,
        sample_evaluation(),
        MonitorStats(evaluations=7),
    )
    names = [s.name for s in arr.status]
    assert names == [
        f"/ns/liftoff_warning_node: {n}"
        for n in ("input speed", "input yaw_rate", "input roll", "liftoff table", "liftoff monitor")
    ]
    assert all(s.level == DiagnosticStatus.OK for s in arr.status)
    tab = {kv.key: kv.value for kv in arr.status[3].values}
    assert tab["trailer"] == "thesis-loaded" and tab["table_build_time_ms"] == "20"
    assert float(tab["path_radius_m"]) == pytest.approx(60.0)
    mon = {kv.key: kv.value for kv in arr.status[4].values}
    assert mon["level"] == "WARNING" and mon["evaluations"] == "7"
    assert arr.header.stamp.sec == 5

    # Beyond the table (radius below its minimum) -> WARN; UNAVAILABLE -> ERROR / STALE.
    tight = conv.SolverHealth(
        "t", "preset t", (), 0.02, table.min_radius_m, 0, "", table.lookup(-0.5)
    )
    assert conv.solver_diagnostic_level(tight)[0] == DiagnosticStatus.WARN
    bad = sample_evaluation(
        level=Level.UNAVAILABLE,
        valid=False,
        reason="speed stale: ...",
        reason_code=int(Reason.INPUT_STALE),
    )
    assert conv.monitor_diagnostic_level(bad)[0] == DiagnosticStatus.ERROR
    waiting = sample_evaluation(
        level=Level.UNAVAILABLE,
        reason="waiting for input: roll",
        reason_code=int(Reason.WAITING_FOR_INPUT),
    )
    assert conv.monitor_diagnostic_level(waiting)[0] == DiagnosticStatus.STALE
    assert conv.monitor_diagnostic_level(None)[0] == DiagnosticStatus.STALE


def test_evaluation_fields_are_all_mapped() -> None:
    """Every numeric Evaluation field reaches LiftoffMargin (guards against drift)."""
    numeric = set(Evaluation._fields) - {
        "stamp_s",
        "valid",
        "level",
        "reason",
        "turn_direction",
        "level_changed",
        "reason_code",  # in LiftoffWarning
    }
    assert numeric == set(MARGIN_FIELDS.values())

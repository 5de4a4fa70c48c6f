"""End-to-end tests of ``liftoff_warning_node`` over real DDS on loopback.

The node runs as a separate process started through its entry point; this process
publishes TwistStamped / Imu (and /clock: the module's node runs with ``use_sim_time``, so
filters settle and timeouts pass in simulated time, deterministically) and subscribes to the
node's outputs.  Every wait is a spin with a deadline.  DDS stays on loopback in the domain
chosen by tests/conftest.py.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import pytest
from liftoff_msgs.msg import LiftoffMargin, LiftoffWarning
from node_helpers import (
    LATCHED,
    Harness,
    NodeProcess,
    assert_start_up_errors,
    console_script,
    node_env,
)
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from liftoff_model import build_table, load_trailer, solve_liftoff
from liftoff_warning.monitor import Level
from liftoff_warning.node import SHUTDOWN_REASON
from liftoff_warning.reasons import Reason

pytestmark = pytest.mark.ros

NS = "/lw_test"
NODE = f"{NS}/liftoff_warning_node"
RADIUS = 60.0
DT = 0.02  # 50 Hz inputs, in simulated time
TRAILER = "thesis-loaded"
#: Table interpolation vs the direct solver: about 1e-7 relative (tests/test_table.py).
LIFTOFF_SPEED_RTOL = 1e-5

_TABLE = build_table(load_trailer(TRAILER))


def liftoff_speed(trailer: str, radius: float, side: int) -> float:
    """Direct model solution (no table) at a radius; side +1 left, -1 right."""
    sol = solve_liftoff(
        load_trailer(trailer), radius_m=radius, direction="left" if side > 0 else "right"
    )
    return float(sol.speed_mps)


def steady_turn(frac: float, side: int, radius: float = RADIUS) -> tuple[float, float, float]:
    """(speed, yaw rate, roll) of a steady turn at ``frac`` of the liftoff speed.

    The roll is the model's steady roll there (REP 103: a left turn rolls the box to the
    right, right side down, so roll > 0).
    """
    v = frac * liftoff_speed(TRAILER, radius, side)
    kappa = side / radius
    return v, v * kappa, _TABLE.expected_roll_rad(kappa, v * v / radius)


@pytest.fixture(scope="module")
def node() -> Iterator[NodeProcess]:
    proc = NodeProcess(
        ["-r", f"__ns:={NS}", "-p", "use_sim_time:=true", "-p", f"trailer:={TRAILER}"]
    )
    yield proc
    rc = proc.stop(signal.SIGTERM)
    assert rc == 0, proc.stderr


@pytest.fixture(scope="module")
def harness(node: NodeProcess) -> Iterator[Harness]:
    h = Harness(NS)
    try:
        assert h.wait_matched(20.0), f"node did not match in time; stderr:\n{node.stderr}"
        yield h
    finally:
        h.close()


@pytest.fixture(scope="module")
def params(harness: Harness) -> AsyncParameterClient:
    client = AsyncParameterClient(harness.node, NODE)
    assert harness.spin_until(client.services_are_ready, 10.0)
    return client


def margins_since(h: Harness, start: int) -> list[LiftoffMargin]:
    return h.margins[start:]


def settle(h: Harness, frac: float = 0.5, side: int = 1, duration: float = 4.0) -> None:
    """Drive a steady turn long enough for filters, trends and hold times to settle."""
    h.drive(duration, *steady_turn(frac, side), dt=DT)


def set_param(h: Harness, client: AsyncParameterClient, name: str, value: object) -> Any:
    return h.wait_future(client.set_parameters([Parameter(name, value=value)])).results[0]


def get_value(h: Harness, client: AsyncParameterClient, name: str) -> object:
    v = h.wait_future(client.get_parameters([name])).values[0]
    return {
        ParameterType.PARAMETER_DOUBLE: v.double_value,
        ParameterType.PARAMETER_STRING: v.string_value,
        ParameterType.PARAMETER_INTEGER: v.integer_value,
    }.get(v.type, v)


# -- margins and levels -----------------------------------------------------------------------
@pytest.mark.parametrize("side", [1, -1], ids=["left", "right"])
def test_margin_matches_direct_model_solution(harness: Harness, side: int) -> None:
    settle(harness, 0.5, side)
    m = harness.margins[-1]
    expected = liftoff_speed(TRAILER, RADIUS, side)
    assert m.valid and m.level == Level.OK
    assert m.liftoff_speed == pytest.approx(expected, rel=LIFTOFF_SPEED_RTOL)
    assert m.path_radius == pytest.approx(side * RADIUS, rel=1e-5)  # filters: e^-16
    assert m.speed_ratio == pytest.approx(0.5, rel=1e-6)
    assert m.speed_margin == pytest.approx(0.5 * expected, rel=1e-5)
    assert m.turn_direction == side
    assert math.copysign(1.0, m.lateral_accel) == side  # + = towards the left
    assert m.roll > 0 if side > 0 else m.roll < 0  # REP 103: outward roll
    assert m.header.frame_id == "base_link"
    # One margin per input message (speed, yaw_rate, roll at 50 Hz each, lock step).
    start, sent = len(harness.margins), harness.sent
    harness.drive(1.0, *steady_turn(0.5, side), dt=DT)
    assert harness.sent - sent == 150
    assert harness.spin_until(lambda: len(harness.margins) - start >= 150, 2.0)
    assert len(harness.margins) - start == 150


LEVEL_CASES = [
    (frac, level, side)
    for frac, level in [
        (0.5, Level.OK),
        (0.75, Level.ADVISORY),
        (0.835, Level.WARNING),
        (0.95, Level.CRITICAL),
    ]
    for side in (1, -1)
]


@pytest.mark.parametrize(
    ("frac", "level", "side"),
    LEVEL_CASES,
    ids=[f"{f}-{lv.name}-{'left' if s > 0 else 'right'}" for f, lv, s in LEVEL_CASES],
)
def test_level_for_steady_turn(harness: Harness, frac: float, level: Level, side: int) -> None:
    settle(harness, frac, side, duration=5.0)
    start = len(harness.margins)
    harness.drive(0.5, *steady_turn(frac, side), dt=DT)
    tail = margins_since(harness, start)
    assert tail and all(m.valid for m in tail)
    assert {Level(m.level) for m in tail} == {level}
    assert tail[-1].speed_ratio == pytest.approx(frac, rel=1e-6)
    assert tail[-1].turn_direction == side
    assert harness.spin_until(lambda: harness.warnings[-1].level == level, 2.0)


def test_latched_warning_reaches_a_late_subscriber(harness: Harness) -> None:
    settle(harness, 0.835, 1, duration=5.0)
    got: list[LiftoffWarning] = []
    # Neither /clock nor inputs from here on: only the latched sample can arrive.
    sub = harness.node.create_subscription(
        LiftoffWarning, f"{NS}/liftoff/warning", got.append, LATCHED
    )
    try:
        assert harness.spin_until(lambda: bool(got), 5.0), "no latched warning"
        assert got[0].level == Level.WARNING
        assert "of liftoff speed" in got[0].reason
        assert got[0].speed_ratio == pytest.approx(0.835, rel=1e-3)
    finally:
        harness.node.destroy_subscription(sub)


# -- faults -----------------------------------------------------------------------------------
def test_stale_input_gives_unavailable_naming_the_input(harness: Harness) -> None:
    settle(harness, 0.5, 1)
    _, w, roll = steady_turn(0.5, 1)
    start, wstart = len(harness.margins), len(harness.warnings)
    harness.drive(1.0, None, w, roll, dt=DT)  # speed falls silent
    tail = margins_since(harness, start)
    assert Level(tail[-1].level) == Level.UNAVAILABLE and not tail[-1].valid
    assert harness.spin_until(
        lambda: any(
            x.level == Level.UNAVAILABLE and "speed stale" in x.reason
            for x in harness.warnings[wstart:]
        ),
        2.0,
    )

    # Every input silent, only the clock runs: the heartbeat (monitor.check) must notice.
    wstart = len(harness.warnings)
    for _ in range(100):
        harness.step(None, None, None, dt=DT)

    def all_named() -> bool:
        return any(
            all(f"{n} stale" in w.reason for n in ("speed", "yaw_rate", "roll"))
            for w in harness.warnings[wstart:]
        )

    assert harness.spin_until(all_named, 5.0), [w.reason for w in harness.warnings[wstart:]]
    assert harness.warnings[-1].level == Level.UNAVAILABLE

    settle(harness, 0.5, 1)  # recovery
    assert harness.margins[-1].valid and harness.margins[-1].level == Level.OK


@pytest.mark.parametrize("bad", ["speed", "roll"])
def test_nan_input_gives_unavailable_then_recovers(harness: Harness, bad: str) -> None:
    settle(harness, 0.5, 1)
    v, w, roll = steady_turn(0.5, 1)
    start, wstart = len(harness.margins), len(harness.warnings)
    harness.step(math.nan if bad == "speed" else v, w, math.nan if bad == "roll" else roll, dt=DT)
    tail = margins_since(harness, start)
    assert any(Level(m.level) == Level.UNAVAILABLE and not m.valid for m in tail)
    assert harness.spin_until(
        lambda: any(
            x.level == Level.UNAVAILABLE and f"{bad}: value is nan" in x.reason
            for x in harness.warnings[wstart:]
        ),
        2.0,
    )
    harness.drive(0.2, v, w, roll, dt=DT)  # more than recovery_samples good ones
    assert harness.margins[-1].valid and harness.margins[-1].level == Level.OK
    assert harness.spin_until(lambda: harness.warnings[-1].level == Level.OK, 2.0)


# -- parameters -------------------------------------------------------------------------------
def test_bad_parameters_are_rejected_and_the_old_value_kept(
    harness: Harness, params: AsyncParameterClient
) -> None:
    r = set_param(harness, params, "warning_speed_ratio", 0.5)  # below advisory (0.70)
    assert not r.successful and "thresholds must increase" in r.reason
    assert get_value(harness, params, "warning_speed_ratio") == 0.8

    r = set_param(harness, params, "hold_time_s", 100.0)  # outside the descriptor's range
    assert not r.successful and "hold_time_s" in r.reason
    assert get_value(harness, params, "hold_time_s") == 1.0

    r = set_param(harness, params, "stale_timeout_s", "fast")  # wrong type
    assert not r.successful
    assert get_value(harness, params, "stale_timeout_s") == 0.5

    r = set_param(harness, params, "executor", "single_threaded")  # read-only
    assert not r.successful

    # A coupled change succeeds atomically, and takes effect on the levels.
    fut = params.set_parameters_atomically(
        [
            Parameter("advisory_speed_ratio", value=0.4),
            Parameter("warning_speed_ratio", value=0.45),
            Parameter("critical_speed_ratio", value=0.48),
        ]
    )
    assert harness.wait_future(fut).result.successful
    try:
        settle(harness, 0.5, 1)
        assert harness.margins[-1].level == Level.CRITICAL
    finally:
        fut = params.set_parameters_atomically(
            [
                Parameter("advisory_speed_ratio", value=0.70),
                Parameter("warning_speed_ratio", value=0.80),
                Parameter("critical_speed_ratio", value=0.866),
            ]
        )
        assert harness.wait_future(fut).result.successful
    settle(harness, 0.5, 1)
    assert harness.margins[-1].level == Level.OK


def test_heartbeat_period_change_at_run_time(
    harness: Harness, params: AsyncParameterClient
) -> None:
    settle(harness, 0.5, 1, duration=2.0)
    assert set_param(harness, params, "heartbeat_period_s", 0.1).successful
    try:
        start = len(harness.warnings)
        settle(harness, 0.5, 1, duration=2.0)  # steady level: every warning is a heartbeat
        assert harness.spin_until(lambda: len(harness.warnings) - start >= 19, 2.0)
        assert len(harness.warnings) - start <= 21
    finally:
        assert set_param(harness, params, "heartbeat_period_s", 1.0).successful
    start = len(harness.warnings)
    settle(harness, 0.5, 1, duration=2.0)
    assert 1 <= len(harness.warnings) - start <= 3


def test_trailer_change_at_run_time(harness: Harness, params: AsyncParameterClient) -> None:
    settle(harness, 0.5, 1)
    loaded = liftoff_speed(TRAILER, RADIUS, 1)
    assert harness.margins[-1].liftoff_speed == pytest.approx(loaded, rel=LIFTOFF_SPEED_RTOL)
    try:
        r = set_param(harness, params, "trailer", "thesis-unloaded")
        assert r.successful, r.reason
        harness.drive(0.1, *steady_turn(0.5, 1), dt=DT)
        unloaded = liftoff_speed("thesis-unloaded", RADIUS, 1)
        assert unloaded > loaded * 1.1
        assert harness.margins[-1].liftoff_speed == pytest.approx(unloaded, rel=LIFTOFF_SPEED_RTOL)

        r = set_param(harness, params, "trailer", "no-such-trailer")
        assert not r.successful and "not a preset" in r.reason
        assert get_value(harness, params, "trailer") == "thesis-unloaded"

        r = set_param(harness, params, "trailer_overrides", ["Tx=1m"])
        assert not r.successful and "unknown key 'Tx'" in r.reason
        harness.drive(0.1, *steady_turn(0.5, 1), dt=DT)
        assert harness.margins[-1].liftoff_speed == pytest.approx(unloaded, rel=LIFTOFF_SPEED_RTOL)
    finally:
        r = set_param(harness, params, "trailer", TRAILER)
        assert r.successful, r.reason
    harness.drive(0.1, *steady_turn(0.5, 1), dt=DT)
    assert harness.margins[-1].liftoff_speed == pytest.approx(loaded, rel=LIFTOFF_SPEED_RTOL)


def test_diagnostics(harness: Harness) -> None:
    start = len(harness.diagnostics)
    settle(harness, 0.5, 1, duration=3.0)

    def ours() -> dict[str, Any] | None:
        for arr in reversed(harness.diagnostics[start:]):
            st = {
                s.name.removeprefix(f"{NODE}: "): s
                for s in arr.status
                if s.name.startswith(f"{NODE}: ")
            }
            if st and st["input speed"].level == b"\x00":
                return st
        return None

    assert harness.spin_until(lambda: ours() is not None, 5.0)
    st = ours()
    assert st is not None
    assert set(st) == {
        "input speed",
        "input yaw_rate",
        "input roll",
        "liftoff table",
        "liftoff monitor",
    }
    for name in ("speed", "yaw_rate", "roll"):
        values = {kv.key: kv.value for kv in st[f"input {name}"].values}
        assert float(values["rate_hz"]) == pytest.approx(1 / DT, rel=0.01)  # on the stamps
        assert values["topic"] == f"{NS}/{name}"
    table = {kv.key: kv.value for kv in st["liftoff table"].values}
    assert table["table_loaded"] == "True" and table["trailer"] == TRAILER
    assert table["source"] == f"preset {TRAILER}" and float(table["table_build_time_ms"]) > 0
    assert table["liftoff_status"] == "converged"
    assert float(table["path_radius_m"]) == pytest.approx(RADIUS, rel=1e-6)
    assert st["liftoff monitor"].level == b"\x00" and "OK" in st["liftoff monitor"].message


# -- processes: shared IMU topic, zero stamps, console script, signals, start-up errors ---------
FLOODER = """
import sys, rclpy
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
rclpy.init()
node = rclpy.create_node("flooder")
ns = sys.argv[1]
twist, imu = TwistStamped(), Imu()
twist.twist.linear.x = 10.0
imu.orientation.w = 1.0
pubs = [  # zero stamps: each message the node takes is refused and answered UNAVAILABLE
    (node.create_publisher(TwistStamped, ns + "/speed", qos_profile_sensor_data), twist),
    (node.create_publisher(Imu, ns + "/yaw_rate", qos_profile_sensor_data), imu),
    (node.create_publisher(Imu, ns + "/roll", qos_profile_sensor_data), imu),
]
pubs = [(p, serialize_message(m)) for p, m in pubs]
while True:
    for p, raw in pubs:
        p.publish(raw)
"""


def test_heartbeat_goes_on_under_an_input_flood() -> None:
    """Two processes publish unstamped speed samples as fast as they can (more than the node
    handles): each one the node takes is refused (an invalid margin), and the warning's
    heartbeat still comes, with the zero-stamp reason, although the executor's queue holds
    the timer's events back: the node runs an overdue heartbeat from its input callback."""
    proc = NodeProcess(["-r", "__ns:=/lw_flood", "-p", "heartbeat_period_s:=0.5"])
    h = Harness("/lw_flood", name="harness_flood")
    flooders: list[subprocess.Popen[bytes]] = []
    try:
        assert h.wait_matched(20.0, clock=False), proc.stderr
        start = len(h.warnings)
        flooders = [
            subprocess.Popen(
                [sys.executable, "-c", FLOODER, "/lw_flood"],
                env=node_env(),
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            for _ in range(2)
        ]

        def heartbeats() -> bool:  # 0.5 s apart: >= 4 in 15 s even when the timer starves
            got = h.warnings[start:]
            return len(got) >= 4 and any("zero stamp" in x.reason for x in got)

        assert h.spin_until(heartbeats, 15.0), [(x.level, x.reason) for x in h.warnings]
        assert all(x.level == Level.UNAVAILABLE for x in h.warnings[start:])
        assert h.margins and not any(m.valid for m in h.margins)
        assert proc.proc.poll() is None, proc.stderr
    finally:
        for f in flooders:
            f.kill()
            f.wait(10.0)
        h.close()
        assert proc.stop(signal.SIGTERM) == 0, proc.stderr


def test_shared_imu_zero_stamps_and_clean_shutdown_on_signals() -> None:
    script = console_script() is not None
    a = NodeProcess(
        ["-r", "__ns:=/lw_sig_a", "-r", "yaw_rate:=imu", "-r", "roll:=imu"],
        use_console_script=script,
    )
    b = NodeProcess(["-r", "__ns:=/lw_sig_b", "-p", "executor:=single_threaded"])
    ha = Harness("/lw_sig_a", imu_topics=("imu",), name="harness_a")
    hb = Harness("/lw_sig_b", name="harness_b")
    try:
        for h, p in ((ha, a), (hb, b)):
            assert h.wait_matched(20.0, clock=False), p.stderr

        # One subscription for the shared IMU topic, none on the unremapped names.
        # (the node's name reaches the graph cache a little after the endpoint: wait for it)
        def one_named_sub() -> bool:
            subs = ha.node.get_subscriptions_info_by_topic("/lw_sig_a/imu")
            return [s.node_name for s in subs].count("liftoff_warning_node") == 1

        assert ha.spin_until(one_named_sub, 10.0)
        assert ha.node.count_subscribers("/lw_sig_a/yaw_rate") == 0
        assert ha.node.count_subscribers("/lw_sig_a/roll") == 0
        # Unstamped inputs (zero stamps): refused with their own code, as offline (issue 8),
        # never a stale OK: the node answers each with an invalid margin, UNAVAILABLE.
        v, w, roll = steady_turn(0.5, 1)
        for h in (ha, hb):
            last = [-math.inf]

            def refused(h: Harness = h, last: list[float] = last) -> bool:
                # at most 50 Hz: a tight publishing loop floods the node's executor and
                # starves its heartbeat timer (seen as only "waiting for input" warnings)
                if time.monotonic() - last[0] >= 0.02:
                    last[0] = time.monotonic()
                    h.publish_unstamped(v, w, roll)
                return len(h.margins) >= 3 and any(
                    x.level == Level.UNAVAILABLE and "zero stamp" in x.reason for x in h.warnings
                )

            assert h.spin_until(refused, 10.0), [(x.level, x.reason) for x in h.warnings]
            assert not any(m.valid for m in h.margins)
            zero = [x for x in h.warnings if "zero stamp" in x.reason][-1]
            assert zero.reason_code & int(Reason.INPUT_FAULT)
        a.send(signal.SIGTERM)
        b.send(signal.SIGINT)

        def exited() -> bool:  # keep both harnesses spinning while the nodes shut down
            hb.executor.spin_once(timeout_sec=0.0)
            return a.proc.poll() is not None and b.proc.poll() is not None

        assert ha.spin_until(exited, 10.0)
        assert a.wait(0.1) == 0, a.stderr
        assert b.wait(0.1) == 0, b.stderr
        for p in (a, b):
            assert "Traceback" not in p.stderr, p.stderr
        # Publishers flushed: the final UNAVAILABLE warning arrived before the exit.
        for h in (ha, hb):

            def final(h: Harness = h) -> bool:
                return bool(h.warnings) and h.warnings[-1].reason == SHUTDOWN_REASON

            assert h.spin_until(final, 5.0), [(w.level, w.reason) for w in h.warnings]
            assert h.warnings[-1].level == Level.UNAVAILABLE
    finally:
        for p in (a, b):
            p.stop(signal.SIGTERM)
        ha.close()
        hb.close()


def test_bad_start_up_parameters_exit_2_with_one_line() -> None:
    cases = {
        "-p trailer:=nonexistent": "nonexistent",
        "-p hold_time_s:=99.0": "hold_time_s",
        "-p warning_speed_ratio:=0.5": "thresholds must increase",
        "-p trailer_overrides:=[T=1in]": "track_width",
    }
    assert_start_up_errors(cases)


def test_console_script_entry_point() -> None:
    script = console_script()
    if script is None:
        pytest.skip(
            f"liftoff_warning_node is not installed in {sys.prefix} "
            "(pip install -e . after adding the [project.scripts] entry)"
        )
    p = subprocess.run(
        [script, "--ros-args", "-p", "trailer:=nonexistent"],
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert p.returncode == 2 and "nonexistent" in p.stderr

"""Node faults over real DDS on loopback: what the node does when its world misbehaves.

* the publisher of an input (a separate process) is SIGKILLed and comes back;
* inputs arrive in bursts at ten times the nominal rate (the node's own input QoS: sensor
  data, best effort, as deployed);
* malformed CDR on the input topics;
* SIGTERM mid-stream: outputs flushed (no margin missing before the last one received, the
  final UNAVAILABLE warning delivered), exit code 0;
* SIGKILL mid-stream: the node's Fast DDS shared memory is left behind and ``fastdds shm
  clean`` removes it; the next start in the same namespace works;
* a parameter set to a bad value while the node is warning: rejected, naming the field, and
  the node keeps warning with the old value, without a gap.

Each test starts its own node (``liftoff_warning_node`` in a subprocess, ``use_sim_time``)
in a namespace of its own; every wait is a spin with a deadline.  DDS stays on loopback in
the domain chosen by tests/conftest.py.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from node_helpers import Harness, NodeProcess, clean_shm, node_env
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from liftoff_model import build_table, load_trailer
from liftoff_warning.conversions import speed_to_twist, stamp_to_s, yaw_rate_roll_to_imu
from liftoff_warning.monitor import Level
from liftoff_warning.node import SHUTDOWN_REASON

pytestmark = pytest.mark.ros

TRAILER = "thesis-loaded"
RADIUS = 60.0
DT = 0.02
STALE_S = 0.5  # the node's default stale_timeout_s
_TABLE = build_table(load_trailer(TRAILER))


def steady_turn(frac: float, side: int = 1) -> tuple[float, float, float]:
    """(speed, yaw rate, roll) of a steady turn at ``frac`` of the liftoff speed."""
    kappa = side / RADIUS
    v = frac * _TABLE.lookup(kappa).speed_mps
    return v, v * kappa, _TABLE.expected_roll_rad(kappa, v * v / RADIUS)


def start(ns: str, *extra: str) -> NodeProcess:
    return NodeProcess(
        ["-r", f"__ns:={ns}", "-p", "use_sim_time:=true", "-p", f"trailer:={TRAILER}", *extra]
    )


def stop_checked(node: NodeProcess) -> None:
    rc = node.stop(signal.SIGTERM)
    assert rc == 0, node.stderr
    assert "Traceback" not in node.stderr, node.stderr


@pytest.fixture
def rig(request: pytest.FixtureRequest) -> Iterator[tuple[NodeProcess, Harness]]:
    """A fresh node in a namespace of the test's own (``request.param``: namespace, harness
    IMU topics, extra node arguments), and a harness matched to it."""
    ns, imu_topics, extra = request.param
    node = start(ns, *extra)
    h = Harness(ns, imu_topics=imu_topics, name=f"harness_{ns.strip('/')}")
    try:
        assert h.wait_matched(20.0), f"node did not match; stderr:\n{node.stderr}"
        yield node, h
    finally:
        h.close()
        if node.proc.poll() is None:
            stop_checked(node)


def rig_for(ns: str, imu_topics: tuple[str, ...] = ("yaw_rate", "roll"), *extra: str) -> Any:
    return pytest.mark.parametrize("rig", [(ns, imu_topics, extra)], indirect=True, ids=[ns])


# -- an input publisher that dies and comes back ------------------------------------------------
SPEED_PUBLISHER = textwrap.dedent(
    """
    import signal, sys
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    ns, speed = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    node = Node("fault_speed_publisher")
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(TwistStamped, ns + "/speed", qos)

    def on_clock(c):  # one speed sample per /clock tick, stamped with it (a wheel-speed ECU)
        m = TwistStamped()
        m.header.stamp = c.clock
        m.header.frame_id = "base_link"
        m.twist.linear.x = speed
        pub.publish(m)

    node.create_subscription(Clock, "/clock", on_clock, qos)
    stop = []
    signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()
    """
)


def speed_publisher(ns: str, speed: float) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-c", SPEED_PUBLISHER, ns, repr(speed)],
        env=node_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
    )


def imu_steps(h: Harness, n: int, w: float, roll: float, per_step: int) -> int:
    """``n`` steps of /clock + IMU (yaw_rate, roll); wait for ``per_step`` margins each.

    Returns how many steps got all their margins within 1 s.
    """
    full = 0
    for _ in range(n):
        target = len(h.margins) + per_step
        h.step(None, w, roll, dt=DT, wait=False)

        def answered(target: int = target) -> bool:
            return len(h.margins) >= target

        full += h.spin_until(answered, 1.0)
    return full


@rig_for("/lw_fault_pub")
def test_input_publisher_killed_and_restarted(rig: tuple[NodeProcess, Harness]) -> None:
    node, h = rig
    ns = "/lw_fault_pub"
    v, w, roll = steady_turn(0.5)
    pub = speed_publisher(ns, v)
    try:
        assert h.spin_until(lambda: h.node.count_publishers(f"{ns}/speed") >= 2, 20.0)
        # the child's speed needs /clock to flow: drive until it answers (3 margins a step)
        assert h.spin_until(lambda: imu_steps(h, 1, w, roll, 3) == 1, 20.0)
        # 3 s: speed, yaw_rate, roll each step (the speed is best effort: allow a drop or two)
        assert imu_steps(h, 150, w, roll, 3) >= 147
        assert h.margins[-1].valid and h.margins[-1].level == Level.OK
    finally:
        pub.kill()  # the publisher dies (no clean-up of its DDS state)
        pub.wait(10)
    clean_shm()
    t_dead = h.sim_time
    start_m, start_w = len(h.margins), len(h.warnings)
    imu_steps(h, round(1.5 / DT), w, roll, 2)
    stale = [m for m in h.margins[start_m:] if not m.valid]
    assert stale, "the node never noticed the silent speed input"
    # Detected within the stale timeout (+ one step), and nothing valid from then on.
    first = stamp_to_s(stale[0].header.stamp)
    assert first - t_dead <= STALE_S + 2 * DT, (first, t_dead)
    after = [m for m in h.margins[start_m:] if stamp_to_s(m.header.stamp) >= first]
    assert all(not m.valid and m.level == Level.UNAVAILABLE for m in after)
    assert h.spin_until(
        lambda: any("speed stale" in x.reason for x in h.warnings[start_w:]), 5.0
    ), [x.reason for x in h.warnings[start_w:]]
    assert node.proc.poll() is None, node.stderr

    # The publisher comes back (a new process, a new DDS participant): recovery.
    pub = speed_publisher(ns, v)
    try:
        t_back = h.sim_time

        def answered() -> bool:
            imu_steps(h, 1, w, roll, 3)
            return h.margins[-1].valid

        assert h.spin_until(answered, 20.0), [(m.level, m.valid) for m in h.margins[-5:]]
        recovered = stamp_to_s(h.margins[-1].header.stamp)
        assert imu_steps(h, 100, w, roll, 3) >= 98
        tail = h.margins[-300:]
        assert all(m.valid and m.level == Level.OK for m in tail)
        assert h.spin_until(lambda: h.warnings[-1].level == Level.OK, 5.0)
        # recovery_samples (3) good samples after the first one back
        print(f"\nspeed publisher back at sim {t_back:.2f} s, margins valid at {recovered:.2f} s")
    finally:
        pub.send_signal(signal.SIGTERM)
        pub.wait(10)


# -- bursts at ten times the nominal rate -------------------------------------------------------
@rig_for("/lw_fault_burst", ("imu",), "-r", "yaw_rate:=imu", "-r", "roll:=imu")
def test_bursts_at_ten_times_the_nominal_rate(rig: tuple[NodeProcess, Harness]) -> None:
    """Speed 50 Hz + IMU 100 Hz nominal (the bags' rates, 150 msg/s), with 1 s bursts at
    1500 msg/s: every input answered, the level held, no false UNAVAILABLE."""
    node, h = rig
    v, w, roll = steady_turn(0.835)  # WARNING
    h.drive(5.0, v, w, roll, dt=0.01)  # settle, lock step
    assert h.margins[-1].level == Level.WARNING
    # Pre-built messages: tick k = 10 ms of drive time (IMU every tick, speed every 2nd).
    t0 = h.sim_time
    msgs = []
    for k in range(1, 601):
        t = t0 + 0.01 * k
        speed = speed_to_twist(t, v) if k % 2 == 0 else None
        msgs.append((t, speed, yaw_rate_roll_to_imu(t + 0.001, w, roll)))
    sent = burst_sent = 0
    start = len(h.margins)
    w0 = time.monotonic()
    due = w0
    for k, (t, speed, imu) in enumerate(msgs):
        burst = (k // 100) % 2 == 1  # 1 s nominal, then 100 ticks (1 s of drive) in 0.1 s
        due += 0.01 / (10.0 if burst else 1.0)
        while (left := due - time.monotonic()) > 0:
            h.executor.spin_once(timeout_sec=left)  # receive while pacing
        h.publish_clock(t)
        n = 1 + (speed is not None)
        if speed is not None:
            h.speed_pub.publish(speed)
        h.imu_pubs[0].publish(imu)
        sent += n
        burst_sent += n * burst
    wall = time.monotonic() - w0
    h.sim_time = msgs[-1][0]
    assert h.spin_until(lambda: len(h.margins) - start >= sent, 10.0), (
        f"{sent - (len(h.margins) - start)} of {sent} inputs unanswered"
    )
    h.spin_until(lambda: False, 0.2)
    tail = h.margins[start:]
    assert len(tail) == sent  # one margin per input (no level change: no heartbeat one)
    assert all(m.valid and m.level == Level.WARNING for m in tail)
    assert node.proc.poll() is None, node.stderr
    print(
        f"\nbursts: {sent} inputs ({burst_sent} at 1500 msg/s), {len(tail)} margins, {wall:.1f} s"
    )


# -- malformed messages ------------------------------------------------------------------------
MALFORMED = [
    b"",
    b"\x00",
    b"\x00\x01\x00\x00",
    b"\x00\x01\x00\x00" + b"\xff" * 8,
    b"\x00\x01\x00\x00" + b"\x00" * 8 + b"\xff\xff\xff\x7f" + b"x" * 40,  # huge string
    b"\x00\x00\x00\x00" + b"\x01" * 60,  # big-endian header, garbage
    bytes(range(256)),
]


@rig_for("/lw_fault_cdr")
def test_malformed_cdr_on_inputs_is_dropped_and_the_node_keeps_working(
    rig: tuple[NodeProcess, Harness],
) -> None:
    """Raw bytes that are no TwistStamped / Imu: the node's decoding (the replay's, too)
    refuses them (a warning line on stderr, no margin), the node stays up and keeps
    warning."""
    node, h = rig
    v, w, roll = steady_turn(0.835)
    h.drive(4.0, v, w, roll, dt=DT)
    assert h.margins[-1].valid and h.margins[-1].level == Level.WARNING
    start = len(h.margins)
    for data in MALFORMED:
        h.speed_pub.publish(data)
        for pub in h.imu_pubs:
            pub.publish(data)
    h.spin_until(lambda: False, 0.5)  # nothing should come back
    assert len(h.margins) == start
    assert node.proc.poll() is None, node.stderr
    sent0 = h.sent
    h.drive(1.0, v, w, roll, dt=DT)
    tail = h.margins[start:]
    assert len(tail) == h.sent - sent0
    assert all(m.valid and m.level == Level.WARNING for m in tail)
    assert "dropped a message" in node.stderr  # the node says why it dropped them


# -- SIGTERM and SIGKILL mid-stream --------------------------------------------------------------
def stream_speed(h: Harness, n: int, v: float, window: int = 3) -> list[float]:
    """Publish ``n`` speed samples (unique stamps, no /clock: the heartbeat stays quiet, so
    every margin carries its input's stamp), at most ``window`` unanswered at a time."""
    stamps = []
    base = len(h.margins)
    for i in range(1, n + 1):
        h.sim_time += 0.005
        h.speed_pub.publish(speed_to_twist(h.sim_time, v))
        stamps.append(h.sim_time)

        def within_window(i: int = i) -> bool:
            return len(h.margins) >= base + i - window

        h.spin_until(within_window, 1.0)
    return stamps


@rig_for("/lw_fault_term")
def test_sigterm_mid_stream_flushes_outputs_and_exits_0(rig: tuple[NodeProcess, Harness]) -> None:
    node, h = rig
    v, w, roll = steady_turn(0.5)
    h.drive(2.0, v, w, roll, dt=DT)
    start = len(h.margins)
    sent = stream_speed(h, 400, v)
    node.send(signal.SIGTERM)
    # keep streaming while it shuts down: the node must not take them after its final word
    t_sig = time.monotonic()
    while node.proc.poll() is None and time.monotonic() - t_sig < 10.0:
        h.sim_time += 0.005
        h.speed_pub.publish(speed_to_twist(h.sim_time, v))
        sent.append(h.sim_time)
        h.executor.spin_once(timeout_sec=0.005)
    assert node.proc.poll() == 0, node.stderr
    exit_s = time.monotonic() - t_sig
    assert "Traceback" not in node.stderr, node.stderr
    assert "SIGTERM: shutting down" in node.stderr
    assert h.spin_until(
        lambda: bool(h.warnings) and h.warnings[-1].reason == SHUTDOWN_REASON, 5.0
    ), [x.reason for x in h.warnings[-3:]]
    assert h.warnings[-1].level == Level.UNAVAILABLE
    h.spin_until(lambda: False, 0.3)  # anything still in flight
    got = [round(stamp_to_s(m.header.stamp), 6) for m in h.margins[start:]]
    want = [round(t, 6) for t in sent]
    # Flushed: the margins are exactly the first len(got) inputs, none missing in between.
    assert len(got) >= 400 - 3 and got == want[: len(got)], (len(got), len(want))
    print(f"\nSIGTERM: exit 0 after {exit_s:.2f} s, {len(got)} margins for {len(sent)} inputs")


def _shm_owned(pid: int) -> set[str]:
    """Fast DDS shared-memory files a process owns: it holds their ``*_el`` lock files
    open (``fastdds shm clean`` removes those whose owner is gone)."""
    out = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        m = re.fullmatch(r"/dev/shm/(fastrtps_\S+)_el", target)
        if m:
            out.add(m.group(1))
    return out


@rig_for("/lw_fault_kill")
def test_sigkill_leaves_shm_that_clean_removes_and_the_next_start_works(
    rig: tuple[NodeProcess, Harness],
) -> None:
    node, h = rig
    ns = "/lw_fault_kill"
    v, w, roll = steady_turn(0.5)
    h.drive(2.0, v, w, roll, dt=DT)
    assert h.margins[-1].valid
    own = _shm_owned(node.proc.pid)
    assert any(not n.startswith("fastrtps_port") for n in own), own  # its segment
    stream_speed(h, 100, v)
    node.proc.kill()
    assert node.wait(10) == -signal.SIGKILL
    left = {n for n in own if Path("/dev/shm", n).exists()}
    segments = {n for n in left if not n.startswith("fastrtps_port")}
    # its data segment at least (ports may be shared with live participants)
    assert segments, f"SIGKILL left no segment behind: {sorted(own)}"
    clean_shm()
    still = {n for n in left if Path("/dev/shm", n).exists()}
    assert not (still & segments), f"fastdds shm clean left {sorted(still & segments)}"
    print(f"\nSIGKILL left {sorted(left)}; after fastdds shm clean: {sorted(still)}")

    # The next start in the same namespace works (and the surviving harness talks to it).
    t_start = time.monotonic()
    t_restart = h.sim_time  # margins of the new node carry later stamps
    again = start(ns)
    try:
        # The new node's endpoints are discovered anew (and the dead node's stay matched
        # until their lease ends): inputs of the first seconds are not all delivered.
        def answering() -> bool:
            h.step(v, w, roll, dt=DT)
            m = h.margins[-1]
            return m.valid and stamp_to_s(m.header.stamp) > t_restart + 0.001

        assert h.spin_until(answering, 20.0), again.stderr
        first_valid_s = time.monotonic() - t_start
        settle = time.monotonic() + 1.0
        while time.monotonic() < settle:
            h.step(v, w, roll, dt=DT)
        start_m, sent0 = len(h.margins), h.sent
        h.drive(3.0, v, w, roll, dt=DT)
        h.spin_until(lambda: len(h.margins) - start_m >= h.sent - sent0, 2.0)
        got = len(h.margins) - start_m
        assert got == h.sent - sent0 == 3 * round(3.0 / DT), (got, h.sent - sent0, first_valid_s)
        assert h.margins[-1].valid and h.margins[-1].level == Level.OK
        print(f"restart after SIGKILL: first valid margin {first_valid_s:.2f} s after the start")
    finally:
        stop_checked(again)


# -- a bad parameter while warning --------------------------------------------------------------
@rig_for("/lw_fault_param")
def test_bad_parameter_at_run_time_is_rejected_and_the_warning_goes_on(
    rig: tuple[NodeProcess, Harness],
) -> None:
    node, h = rig
    client = AsyncParameterClient(h.node, "/lw_fault_param/liftoff_warning_node")
    assert h.spin_until(client.services_are_ready, 10.0)
    v, w, roll = steady_turn(0.835)
    h.drive(5.0, v, w, roll, dt=DT)
    assert h.margins[-1].level == Level.WARNING
    v_lift = h.margins[-1].liftoff_speed
    bad: list[tuple[list[Parameter], str]] = [
        ([Parameter("warning_speed_ratio", value=0.5)], "warning_speed_ratio"),
        ([Parameter("warning_speed_ratio", value=math.nan)], "warning_speed_ratio"),
        ([Parameter("critical_speed_ratio", value=math.inf)], "critical_speed_ratio"),
        ([Parameter("stale_timeout_s", value=100.0)], "stale_timeout_s"),
        ([Parameter("stale_timeout_s", value="fast")], "stale_timeout_s"),
        ([Parameter("recovery_samples", value=0)], "recovery_samples"),
        ([Parameter("trailer", value="no-such-trailer")], "no-such-trailer"),
        ([Parameter("trailer_overrides", value=["T=0.1 m"])], "track_width"),
        ([Parameter("heartbeat_period_s", value=0.0)], "heartbeat_period_s"),
    ]
    for params, needle in bad:
        start = len(h.margins)
        sent0 = h.sent
        fut = client.set_parameters(params)
        # Drive while the request is handled: the node must keep answering every input.
        deadline = time.monotonic() + 10.0
        while not fut.done() and time.monotonic() < deadline:
            h.step(v, w, roll, dt=DT)
        assert fut.done(), f"no answer to {needle}"
        results = fut.result().results
        assert not results[0].successful, (needle, results[0])
        reason = results[0].reason
        assert needle in reason or "type" in reason or "range" in reason, (needle, reason)
        h.drive(0.5, v, w, roll, dt=DT)
        tail = h.margins[start:]
        assert len(tail) == h.sent - sent0, needle  # no input lost while rejecting
        assert all(m.valid and m.level == Level.WARNING for m in tail), needle
        assert all(m.liftoff_speed == pytest.approx(v_lift, rel=1e-9) for m in tail), needle
        assert h.spin_until(lambda: h.warnings[-1].level == Level.WARNING, 2.0)
        print(f"\nrejected {params[0].name}={params[0].value!r}: {reason}", end="")
    # An atomic change with one bad value changes nothing.
    fut = client.set_parameters_atomically(
        [Parameter("hold_time_s", value=2.0), Parameter("warning_speed_ratio", value=5.0)]
    )
    assert not h.wait_future(fut).result.successful
    values = h.wait_future(client.get_parameters(["hold_time_s", "warning_speed_ratio"])).values
    assert [x.double_value for x in values] == [1.0, 0.8]
    h.drive(0.5, v, w, roll, dt=DT)
    assert h.margins[-1].level == Level.WARNING and node.proc.poll() is None

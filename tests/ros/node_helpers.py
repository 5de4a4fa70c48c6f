"""Helpers for the node tests: the node as a separate process, and a test-side ROS harness.

The harness runs its own rclpy context and executor in the test process; every wait is a
spin with a deadline (matching, message arrival), never a bare sleep.  Environment: the
DDS variables (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, ROS_DOMAIN_ID) come from
tests/conftest.py, which runs before this module is imported.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from liftoff_msgs.msg import LiftoffMargin, LiftoffWarning
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from liftoff_warning.conversions import s_to_stamp, speed_to_twist, yaw_rate_roll_to_imu
from liftoff_warning.node import MARGIN_QOS

REPO = Path(__file__).resolve().parents[2]
FASTDDS_PROFILE = REPO / "tests" / "fastdds_profile.xml"
CONSOLE_SCRIPT = "liftoff_warning_node"
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
WARNINGS_READER = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def _require_loopback_env() -> None:
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST" or not os.environ.get(
        "ROS_DOMAIN_ID"
    ):
        raise RuntimeError("DDS must be confined to loopback (tests/conftest.py sets it)")


def node_env() -> dict[str, str]:
    """Environment of a node subprocess: this one (loopback DDS, domain), plus the profile."""
    _require_loopback_env()
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)  # let the child's bootstrapper run
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONUNBUFFERED"] = "1"
    return env


def console_script() -> str | None:
    """The installed ``liftoff_warning_node`` script of this interpreter's venv, if any."""
    return shutil.which(CONSOLE_SCRIPT, path=str(Path(sys.executable).parent))


class NodeProcess:
    """``liftoff_warning_node`` in a subprocess (stdout/stderr to temporary files)."""

    def __init__(self, ros_args: Sequence[str] = (), *, use_console_script: bool = False) -> None:
        script = console_script() if use_console_script else None
        if use_console_script and script is None:
            raise FileNotFoundError(CONSOLE_SCRIPT)
        cmd = [script] if script else [sys.executable, "-m", "liftoff_warning.node"]
        self.cmd = [*cmd, "--ros-args", *ros_args] if ros_args else cmd
        # Files, not pipes (a chatty node never blocks); they live as long as this object.
        self._out = tempfile.TemporaryFile()  # noqa: SIM115
        self._err = tempfile.TemporaryFile()  # noqa: SIM115
        self.proc = subprocess.Popen(
            self.cmd,
            cwd=REPO,
            env=node_env(),
            stdout=self._out,
            stderr=self._err,
            stdin=subprocess.DEVNULL,
        )

    def send(self, sig: int) -> None:
        """Send a signal to the node (by its pid)."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)

    def wait(self, timeout: float = 10.0) -> int:
        """Exit code (waits)."""
        return self.proc.wait(timeout=timeout)

    @property
    def stderr(self) -> str:
        """Everything the process wrote to stderr so far."""
        self._err.seek(0)
        return self._err.read().decode(errors="replace")

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 10.0) -> int:
        """Signal and wait; escalate to SIGKILL (then ``fastdds shm clean``) if stuck."""
        self.send(sig)
        try:
            return self.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rc = self.proc.wait()
            clean_shm()
            return rc


def clean_shm() -> None:
    """Remove Fast DDS shared-memory segments left by a killed process."""
    fastdds = Path(sys.executable).parent / "fastdds"
    if fastdds.exists():
        subprocess.run([str(fastdds), "shm", "clean"], capture_output=True, timeout=30, check=False)


class Harness:
    """Test-side node: publishes the inputs (and /clock), records the node's outputs.

    Parameters
    ----------
    ns
        Namespace of the node under test (its topics are relative to it).
    imu_topics
        The IMU topics to publish: ``("yaw_rate", "roll")`` or ``("imu",)``.
    """

    def __init__(
        self,
        ns: str,
        imu_topics: Sequence[str] = ("yaw_rate", "roll"),
        name: str = "liftoff_test_harness",
    ) -> None:
        _require_loopback_env()
        self.ns = ns.rstrip("/")
        # The discovery profile for this participant only (Fast DDS reads it when the first
        # participant of the process is created): no lasting change to the environment.
        key = "FASTRTPS_DEFAULT_PROFILES_FILE"
        saved = os.environ.get(key)
        os.environ.setdefault(key, str(FASTDDS_PROFILE))
        try:
            self.context = Context()
            rclpy.init(context=self.context)
            self.node = Node(name, context=self.context)
        finally:
            if saved is None:
                os.environ.pop(key, None)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        n = self.node
        self.speed_pub = n.create_publisher(TwistStamped, f"{self.ns}/speed", RELIABLE)
        self.imu_pubs = [n.create_publisher(Imu, f"{self.ns}/{t}", RELIABLE) for t in imu_topics]
        self.clock_pub = n.create_publisher(Clock, "/clock", RELIABLE)
        self.margins: list[LiftoffMargin] = []
        self.warnings: list[LiftoffWarning] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.margin_sub = n.create_subscription(
            LiftoffMargin, f"{self.ns}/liftoff/margin", self.margins.append, MARGIN_QOS
        )
        # Latched like the publisher, but a deeper reader queue: nothing is overwritten while
        # the test is not spinning.
        self.warning_sub = n.create_subscription(
            LiftoffWarning, f"{self.ns}/liftoff/warning", self.warnings.append, WARNINGS_READER
        )
        self.diag_sub = n.create_subscription(
            DiagnosticArray, "/diagnostics", self.diagnostics.append, RELIABLE
        )
        self.sim_time = 1000.0
        self.sent = 0

    # -- waiting ------------------------------------------------------------------------
    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin the test executor until ``predicate()`` holds or ``timeout`` (s) passes."""
        deadline = time.monotonic() + timeout
        while True:
            if predicate():
                return True
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return predicate()
            self.executor.spin_once(timeout_sec=min(0.02, remaining))

    def wait_matched(self, timeout: float = 15.0, clock: bool = True) -> bool:
        """Wait until the node subscribes to our inputs and we to its outputs."""
        pubs = [self.speed_pub, *self.imu_pubs, *([self.clock_pub] if clock else [])]
        return self.spin_until(
            lambda: (
                all(p.get_subscription_count() > 0 for p in pubs)
                and self.margin_sub.get_publisher_count() > 0
                and self.warning_sub.get_publisher_count() > 0
            ),
            timeout,
        )

    def wait_future(self, future: Any, timeout: float = 10.0) -> Any:
        """Spin until an rclpy future is done; its result."""
        assert self.spin_until(future.done, timeout), "no answer in time"
        return future.result()

    # -- driving (simulated time) ---------------------------------------------------------
    def publish_clock(self, t: float) -> None:
        """Publish /clock = ``t`` s."""
        msg = Clock()
        msg.clock = s_to_stamp(t)
        self.clock_pub.publish(msg)

    def step(
        self,
        speed: float | None,
        yaw_rate: float | None,
        roll: float | None,
        dt: float = 0.02,
        wait: bool = True,
    ) -> None:
        """Advance simulated time by ``dt``: /clock, then the inputs given (None = silent).

        With ``wait``, spin until the node answered every input (lock step, so the
        best-effort inputs are never dropped by a queue overflow).
        """
        self.sim_time += dt
        t = self.sim_time
        self.publish_clock(t)
        n = 0
        if speed is not None:
            self.speed_pub.publish(speed_to_twist(t, speed))
            n += 1
        if len(self.imu_pubs) == 1:
            if yaw_rate is not None or roll is not None:
                self.imu_pubs[0].publish(
                    yaw_rate_roll_to_imu(
                        t,
                        math.nan if yaw_rate is None else yaw_rate,
                        math.nan if roll is None else roll,
                    )
                )
                n += 1
        else:
            if yaw_rate is not None:
                self.imu_pubs[0].publish(yaw_rate_roll_to_imu(t, yaw_rate, 0.0))
                n += 1
            if roll is not None:
                self.imu_pubs[1].publish(yaw_rate_roll_to_imu(t, 0.0, roll))
                n += 1
        self.sent += n
        if wait and n:
            target = len(self.margins) + n
            self.spin_until(lambda: len(self.margins) >= target, 0.5)
        else:
            self.executor.spin_once(timeout_sec=0.0)

    def publish_unstamped(self, speed: float, yaw_rate: float, roll: float) -> None:
        """Publish one sample of each input with a zero stamp (the node uses its clock)."""
        self.speed_pub.publish(speed_to_twist(0.0, speed))
        if len(self.imu_pubs) == 1:
            self.imu_pubs[0].publish(yaw_rate_roll_to_imu(0.0, yaw_rate, roll))
        else:
            self.imu_pubs[0].publish(yaw_rate_roll_to_imu(0.0, yaw_rate, 0.0))
            self.imu_pubs[1].publish(yaw_rate_roll_to_imu(0.0, 0.0, roll))
        self.executor.spin_once(timeout_sec=0.0)

    def drive(
        self,
        duration: float,
        speed: float | None,
        yaw_rate: float | None,
        roll: float | None,
        dt: float = 0.02,
    ) -> None:
        """Hold the given inputs for ``duration`` s of simulated time."""
        for _ in range(round(duration / dt)):
            self.step(speed, yaw_rate, roll, dt)

    def close(self) -> None:
        """Destroy the test node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def replay_through_node(bag: Path, node_args: Sequence[str], monkeypatch: Any, **live: Any) -> Any:
    """Play ``bag`` into a fresh node (``use_sim_time``, the bag's topics remapped).

    Returns the :func:`~liftoff_warning.replay.replay_live` result after checking that it is
    complete (every input answered) and that the node exited cleanly on SIGINT.
    """
    from liftoff_warning.replay import replay_live

    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    node = NodeProcess(["-p", "use_sim_time:=true", *node_args])
    try:
        result = replay_live(bag, rate=live.pop("rate", 4.0), wait_s=30.0, **live)
    finally:
        assert node.stop(signal.SIGINT) == 0, node.stderr
    assert result.ok, result.error
    assert result.inputs_unanswered == 0
    return result


def levels_by_stamp(series: Any, *columns: str) -> dict[int, tuple[Any, ...]]:
    """``{stamp ns: (level, *columns)}`` of a replay series (the last evaluation per stamp)."""
    cols = [series.level.tolist()] + [getattr(series, c).tolist() for c in columns]
    return {
        round(t * 1e9): tuple(row) for t, *row in zip(series.stamp_s.tolist(), *cols, strict=True)
    }


def assert_same_at_every_stamp(offline: Any, live: Any, *columns: str) -> None:
    """Equal evaluation counts, stamp sets and ``(level, *columns)`` at every stamp."""
    assert live.evaluations == offline.evaluations
    assert live.series is not None and offline.series is not None
    want = levels_by_stamp(offline.series, *columns)
    got = levels_by_stamp(live.series, *columns)
    assert set(want) == set(got)
    diff = [(t, want[t], got[t]) for t in sorted(want) if want[t] != got[t]]
    assert not diff, f"{len(diff)} stamps differ live: {diff[:5]}"


def assert_start_up_errors(cases: dict[str, str]) -> None:
    """Each ``-p ...`` argument string makes the node exit 2 with one line naming ``needle``."""
    procs = {args: NodeProcess(args.split()) for args in cases}
    for args, needle in cases.items():
        p = procs[args]
        assert p.wait(30.0) == 2, p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], p.stderr
        assert lines[0].startswith("liftoff_warning_node: error: ")

"""Long-run (soak) measurement: hours of 100 Hz drive through the live node and the replay.

The drive is the bundled scenarios (``liftoff_warning.tools.make_bags.BUNDLED``: ramps driven too
fast and correctly, motorway curves, a roundabout, lane changes, straights), synthesised
again with speed *and* IMU at ``--hz`` (default 100 Hz) and driven back to back until
``--minutes`` are filled.  Tick ``k`` carries one speed and one IMU sample, both stamped
``T0 + (k + 1/2)/hz`` (T0 = 1.7e9 s, a real epoch), so that every margin can be matched to the
tick whose input it answers.

Live
    ``liftoff_warning_node`` in a child process (``use_sim_time``, shared IMU topic, default
    parameters) is fed the drive over loopback DDS, paced at ``--rate`` times real time, with
    ``/clock`` every 50 ms of drive time, at most 0.5 s of drive unanswered (back-pressure).
    ``--qos default`` keeps the node's own input QoS (sensor data: best effort), ``reliable``
    (the default for accelerated runs) overrides the inputs to reliable.  Margins are matched
    to inputs by their header stamp, the node's received count comes from its /diagnostics;
    the node's RSS (``/proc/<pid>/status`` VmRSS) is sampled every ``--sample-s`` of drive.
Offline
    The same drive is written as a rosbag2 MCAP and replayed with
    :func:`liftoff_warning.replay.replay_offline` (``-o`` output, no series, i.e. as the
    ``liftoff-replay BAG -o OUT`` command runs) in a child process, which samples its own
    RSS at every chunk (mapped to drive time by the inputs done).  Lost = inputs read
    without a margin written; the output bag's counts are checked from its summary.

Pass criteria (exit code 1 otherwise): zero margins lost, RSS growth from minute 5 (or
from a third of the run if shorter, ``--from-s``) to the end below 5 %.

Run: ``python -m benchmarks.soak --minutes 60 --rate 10 [--json out/soak.json]``.  The
script confines DDS to loopback in a ROS domain of its own before rclpy is imported.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if __package__ in (None, ""):
    sys.path.insert(0, str(REPO))

FASTDDS_PROFILE = REPO / "tests" / "fastdds_profile.xml"


def confine_dds(own_domain: bool) -> None:
    """DDS on loopback only; with ``own_domain`` also a ROS domain for this run.

    Must run before rclpy is imported (the node child inherits the environment).
    """
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    os.environ.pop("ROS_STATIC_PEERS", None)
    if own_domain or not os.environ.get("ROS_DOMAIN_ID"):
        os.environ["ROS_DOMAIN_ID"] = os.environ.get(
            "LIFTOFF_SOAK_DOMAIN_ID", str(110 + os.getpid() % 40)
        )
    if FASTDDS_PROFILE.exists():
        os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    os.environ.setdefault("ROS_LOG_DIR", "/tmp/liftoff-soak-roslog")


if __name__ == "__main__":  # standalone: confine before anything imports rclpy
    confine_dds(own_domain=True)

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import asdict, dataclass, field  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from benchmarks.bench_bagio import imu_cdr as _imu_cdr  # noqa: E402
from benchmarks.bench_bagio import twist_cdr  # noqa: E402

NS = 1_000_000_000
T0_NS = 1_700_000_000 * NS
SPEED_TOPIC = "/vehicle/speed"
IMU_TOPIC = "/trailer/imu"
NODE_NS = "/soak"
CLOCK_EVERY_S = 0.05
#: ``/clock`` runs this far behind the input stamps (drive time), see :func:`run_live`.
CLOCK_LAG_S = 1.0
#: At most this much drive time (s) may be unanswered before the driver waits (< lag).
WINDOW_S = 0.5
#: A wait for answers longer than this (wall s) is a stall; the driver goes on.
STALL_S = 2.0
RSS_LIMIT = 0.05
MINUTE_5_S = 300.0


# -- the drive ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Drive:
    """``n`` ticks at ``hz``: speed (m/s), yaw rate (rad/s), orientation (x, y, z, w)."""

    hz: float
    speed_mps: np.ndarray
    yaw_rate_rps: np.ndarray
    orientation_xyzw: np.ndarray
    t0_ns: int = T0_NS

    @property
    def n(self) -> int:
        """Ticks."""
        return int(self.speed_mps.shape[0])

    @property
    def period_ns(self) -> int:
        """Tick period (ns)."""
        return round(NS / self.hz)

    @property
    def duration_s(self) -> float:
        """Drive time (s)."""
        return self.n / self.hz

    @property
    def inputs(self) -> int:
        """Input messages (speed + IMU)."""
        return 2 * self.n

    @property
    def phase_ns(self) -> int:
        """Offset of the input stamps in their tick (``/clock`` ticks at offset 0)."""
        return self.period_ns // 2

    def stamp_ns(self, k: int) -> int:
        """Header stamp of tick ``k``'s speed and IMU samples (one stamp for both)."""
        return self.t0_ns + k * self.period_ns + self.phase_ns


def make_drive(minutes: float, hz: float = 100.0) -> Drive:
    """The bundled scenarios at ``hz`` (speed and IMU), back to back, ``minutes`` long."""
    from liftoff_model import load_trailer
    from liftoff_sim import SensorSpec, simulate
    from liftoff_warning.tools.make_bags import BUNDLED

    n = max(1, round(minutes * 60.0 * hz))
    sensors = SensorSpec(speed_rate_hz=hz, imu_rate_hz=hz)
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    have = 0
    while have < n:
        for spec in BUNDLED:
            d = simulate(
                spec.scenario,
                load_trailer(spec.preset),
                hand=spec.hand,
                seed=spec.seed,
                sensors=sensors,
            )
            m = min(d.speed.stamp_ns.size, d.imu.stamp_ns.size)
            parts.append(
                (
                    d.speed.linear_x_mps[:m],
                    d.imu.angular_velocity_rps[:m, 2],
                    d.imu.orientation_xyzw[:m],
                )
            )
            have += m
            if have >= n:
                break
        if have < n:  # cycle: the same drives again (no need to simulate them twice)
            base = list(parts)
            while have < n:
                for p in base:
                    parts.append(p)
                    have += p[0].size
                    if have >= n:
                        break
    speed = np.concatenate([p[0] for p in parts])[:n]
    yaw = np.concatenate([p[1] for p in parts])[:n]
    quat = np.concatenate([p[2] for p in parts])[:n]
    return Drive(hz, speed.copy(), yaw.copy(), np.ascontiguousarray(quat))


def speed_cdr(drive: Drive, k: int) -> bytes:
    """CDR of tick ``k``'s TwistStamped."""
    return twist_cdr(drive.stamp_ns(k), float(drive.speed_mps[k]))


def imu_cdr(drive: Drive, k: int) -> bytes:
    """CDR of tick ``k``'s Imu (orientation and angular velocity z)."""
    q = drive.orientation_xyzw[k]
    return _imu_cdr(
        drive.stamp_ns(k),
        (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
        (0.0, 0.0, float(drive.yaw_rate_rps[k])),
    )


def write_drive_bag(drive: Drive, path: Path) -> int:
    """Write the drive as a rosbag2 MCAP (log time = stamp); returns the input count."""
    from liftoff_warning.bagio import BagWriter

    with BagWriter(path) as w:
        w.add_topic(SPEED_TOPIC, "geometry_msgs/msg/TwistStamped", "sensor")
        w.add_topic(IMU_TOPIC, "sensor_msgs/msg/Imu", "sensor")
        for k in range(drive.n):
            w.write_raw(SPEED_TOPIC, speed_cdr(drive, k), drive.stamp_ns(k))
            w.write_raw(IMU_TOPIC, imu_cdr(drive, k), drive.stamp_ns(k) + 1000)
    return drive.inputs


# -- memory ---------------------------------------------------------------------------------
def rss_bytes(pid: int | None = None) -> int:
    """VmRSS of a process (bytes) from ``/proc/<pid>/status``; 0 if it is gone."""
    try:
        with open(f"/proc/{pid or 'self'}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return 0
    return 0


@dataclass(frozen=True)
class RssSample:
    """RSS at a drive time."""

    drive_s: float
    rss_bytes: int


def rss_growth(samples: Sequence[RssSample], from_s: float) -> tuple[int, int, float]:
    """(RSS at ``from_s``, RSS at the end, relative growth) from the first sample >= from_s."""
    after = [s for s in samples if s.drive_s >= from_s]
    if not after:
        raise ValueError(f"no RSS sample at or after {from_s:g} s of drive")
    a, b = after[0].rss_bytes, samples[-1].rss_bytes
    return a, b, (b - a) / a if a else math.inf


def default_from_s(duration_s: float) -> float:
    """Minute 5, or a third of the run for runs shorter than 15 minutes."""
    return MINUTE_5_S if duration_s >= 3 * MINUTE_5_S else duration_s / 3.0


# -- live -----------------------------------------------------------------------------------
@dataclass
class LiveResult:
    """What the live run measured.

    A margin carries the stamp of the input it answers, or a later input's: the node stamps
    an evaluation with the newest stamp it has seen, and an input processed after the next
    tick's (speed and IMU are two topics; DDS keeps no order across topics) is answered with
    that tick's stamp (``reordered`` counts them).  The speed and IMU samples of a tick share
    one stamp.  ``margins_answering`` = margins carrying an input stamp; ``lost`` = inputs
    sent - margins answering (a heartbeat that changes the level also publishes a margin,
    with the newest input stamp: ``margins_extra`` bounds those and the reordered ones);
    ``margins_other`` = margins with no input stamp at all.  ``lost_before_node`` = inputs
    sent - inputs the node counted as received (its /diagnostics): dropped on the way in.
    """

    rate: float
    hz: float
    qos: str
    drive_s: float
    wall_s: float
    inputs_sent: int
    node_received: int | None
    margins_received: int
    margins_answering: int
    margins_other: int
    margins_extra: int
    lost: int
    lost_before_node: int | None
    ticks_short: int
    reordered: int
    warnings_received: int
    levels: dict[str, int]
    max_lag_s: float
    max_lag_at_s: float
    stalls: int
    node_exit_code: int | None
    node_stderr_tail: str
    rss: list[RssSample] = field(default_factory=list)
    short_examples: list[int] = field(default_factory=list)


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    if env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST" or not env.get("ROS_DOMAIN_ID"):
        raise RuntimeError("DDS must be confined to loopback with a ROS_DOMAIN_ID first")
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONUNBUFFERED"] = "1"
    return env


def clean_shm() -> None:
    """``fastdds shm clean`` (after a SIGKILL)."""
    fastdds = Path(sys.executable).parent / "fastdds"
    if fastdds.exists():
        subprocess.run([str(fastdds), "shm", "clean"], capture_output=True, timeout=30, check=False)


def reliable_input_args(ns: str = NODE_NS) -> list[str]:
    """Node arguments: inputs reliable with depth 1000, margin publisher depth 1000."""
    out: list[str] = []
    for t in ("speed", "imu"):
        out += ["-p", f"qos_overrides.{ns}/{t}.subscription.reliability:=reliable"]
        out += ["-p", f"qos_overrides.{ns}/{t}.subscription.depth:=1000"]
    return [*out, "-p", f"qos_overrides.{ns}/liftoff/margin.publisher.depth:=1000"]


def _received(diag: Any, node_name: str) -> int | None:
    """Sum of the node's speed and yaw-rate ``received`` counters in a DiagnosticArray."""
    total, seen = 0, 0
    for st in diag.status:
        if st.name in (f"{node_name}: input speed", f"{node_name}: input yaw_rate"):
            values = {kv.key: kv.value for kv in st.values}
            total += int(values.get("received", "0"))
            seen += 1
    return total if seen == 2 else None


def run_live(
    drive: Drive,
    rate: float,
    *,
    qos: str = "reliable",
    sample_s: float = 60.0,
    node_args: Sequence[str] = (),
    match_timeout_s: float = 30.0,
    drain_timeout_s: float = 10.0,
    log: Callable[[str], None] | None = None,
) -> LiveResult:
    """Feed ``drive`` into a fresh ``liftoff_warning_node`` at ``rate`` x real time.

    ``/clock`` (every 50 ms of drive time) runs :data:`CLOCK_LAG_S` behind the input stamps,
    like a sensor clock slightly ahead of the node's: the heartbeat then evaluates at the
    newest input stamp (the node's ``_check_time``), never ahead of inputs still queued, so
    every margin carries the stamp of the input it answers.  (With the clock ahead, margins
    of inputs processed after a heartbeat carry the heartbeat's later time instead.)

    ``qos``: ``"default"`` keeps the node's input QoS (sensor data, best effort: what a
    vehicle runs); ``"reliable"`` overrides the inputs to reliable, depth 1000, so that an
    accelerated run measures the node and not the best-effort input queue.
    """
    env = _child_env()  # checks the confinement before rclpy is imported
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import TwistStamped
    from liftoff_msgs.msg import LiftoffMargin, LiftoffWarning
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu

    if qos not in ("default", "reliable"):
        raise ValueError(f"qos must be 'default' or 'reliable', not {qos!r}")
    extra = reliable_input_args() if qos == "reliable" else []
    err = tempfile.TemporaryFile()  # noqa: SIM115 - closed below
    cmd = [
        sys.executable,
        "-m",
        "liftoff_warning.node",
        "--ros-args",
        "-r",
        f"__ns:={NODE_NS}",
        "-r",
        "yaw_rate:=imu",
        "-r",
        "roll:=imu",
        "-p",
        "use_sim_time:=true",
        *extra,
        *node_args,
    ]
    proc = subprocess.Popen(
        cmd, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=err, stdin=subprocess.DEVNULL
    )
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    node = Node(
        "liftoff_soak_driver", context=ctx, start_parameter_services=False, enable_rosout=False
    )
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    speed_pub = node.create_publisher(TwistStamped, f"{NODE_NS}/speed", reliable)
    imu_pub = node.create_publisher(Imu, f"{NODE_NS}/imu", reliable)
    clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    period = drive.period_ns
    per_tick = np.zeros(drive.n, dtype=np.uint16)
    counts = {"margins": 0, "answering": 0, "other": 0, "warnings": 0}
    levels: dict[int, int] = {}
    received: list[int | None] = [None]
    tol = period // 20
    phase0 = drive.phase_ns
    t0 = drive.t0_ns
    node_name = f"{NODE_NS}/liftoff_warning_node"

    # the level's offset after the float64 block: the message's own field list (so a new
    # float64 field cannot shift it unnoticed), then turn_direction (int8) and level (uint8)
    level_at = 8 * sum(t == "double" for t in LiftoffMargin.get_fields_and_field_types().values())
    level_at += 1

    def on_margin(data: bytes) -> None:
        sec = int.from_bytes(data[4:8], "little", signed=True)
        nsec = int.from_bytes(data[8:12], "little")
        k, phase = divmod(sec * NS + nsec - t0, period)
        counts["margins"] += 1
        # the level is the message's last field (trailing padding may follow)
        frame_len = int.from_bytes(data[12:16], "little")
        lv = data[4 + (-(-(13 + frame_len) // 8) * 8) + level_at]
        levels[lv] = levels.get(lv, 0) + 1
        if 0 <= k < drive.n and abs(phase - phase0) <= tol:
            per_tick[k] += 1
            counts["answering"] += 1
        else:
            counts["other"] += 1  # heartbeat margins (level changes at a heartbeat)

    def on_warning(_data: bytes) -> None:
        counts["warnings"] += 1

    def on_diag(msg: Any) -> None:
        n = _received(msg, node_name)
        if n is not None:
            received[0] = n

    margin_sub = node.create_subscription(
        LiftoffMargin, f"{NODE_NS}/liftoff/margin", on_margin, reliable, raw=True
    )
    node.create_subscription(
        LiftoffWarning, f"{NODE_NS}/liftoff/warning", on_warning, latched, raw=True
    )
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, reliable)

    def spin_until(pred: Callable[[], bool], timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not pred():
            left = end - time.monotonic()
            if left <= 0 or proc.poll() is not None:
                return pred()
            ex.spin_once(timeout_sec=min(left, 0.05))
        return True

    def clock(t_ns: int) -> None:
        sec, nsec = divmod(t_ns, NS)
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = sec, nsec
        clock_pub.publish(msg)

    rss: list[RssSample] = []
    stalls = 0
    max_lag = max_lag_at = 0.0
    wall = 0.0
    rc: int | None = None
    try:
        ok = spin_until(
            lambda: (
                speed_pub.get_subscription_count() > 0
                and imu_pub.get_subscription_count() > 0
                and clock_pub.get_subscription_count() > 0
                and margin_sub.get_publisher_count() > 0
                and counts["warnings"] > 0  # the latched start-up warning
            ),
            match_timeout_s,
        )
        if not ok:
            raise RuntimeError(
                f"node did not match within {match_timeout_s:g} s: "
                + _tail(err, 2000).replace("\n", " | ")
            )
        # The clock must be at the drive start before the first input (the node's heartbeat
        # would otherwise see the inputs far ahead of a zero clock).
        target = counts["warnings"] + 1
        deadline = time.monotonic() + match_timeout_s
        while not spin_until(lambda: counts["warnings"] >= target, 0.2):
            if time.monotonic() > deadline:
                raise RuntimeError("the node's heartbeat did not answer /clock")
            clock(drive.t0_ns)
        clock_every = max(1, round(CLOCK_EVERY_S * drive.hz))
        clock_lag = round(CLOCK_LAG_S * drive.hz)
        window = round(WINDOW_S * drive.hz)
        slack = 0
        sample_every = max(1, round(sample_s * drive.hz))
        tick_wall = 1.0 / (drive.hz * rate)
        w0 = time.monotonic()
        for k in range(drive.n):
            due = w0 + k * tick_wall
            now = time.monotonic()
            while now < due:  # pacing at the drive's rate, receiving meanwhile
                ex.spin_once(timeout_sec=due - now)
                now = time.monotonic()
            # Back-pressure: at most WINDOW_S of drive unanswered (the clock lags by more,
            # so the heartbeat never evaluates ahead of inputs still queued in the node).
            need = 2 * (k - window) - slack

            def caught_up(need: int = need) -> bool:
                return counts["answering"] >= need

            if not caught_up() and not spin_until(caught_up, STALL_S):
                stalls += 1
                slack += need - counts["answering"]
            lag = time.monotonic() - due
            if lag > max_lag:
                max_lag, max_lag_at = lag, k / drive.hz
            if k % clock_every == 0 and k >= clock_lag:
                clock(t0 + (k - clock_lag) * period)
            speed_pub.publish(speed_cdr(drive, k))
            imu_pub.publish(imu_cdr(drive, k))
            if k % sample_every == 0:
                if proc.poll() is not None:
                    break
                rss.append(RssSample(k / drive.hz, rss_bytes(proc.pid)))
                if log is not None and k:
                    log(
                        f"  live {k / drive.hz / 60:6.1f} min  node RSS "
                        f"{rss[-1].rss_bytes / 2**20:7.2f} MiB  margins {counts['margins']}"
                    )
        wall = time.monotonic() - w0
        spin_until(lambda: bool(per_tick.min() >= 2), drain_timeout_s)
        # Let the clock run 1.5 s on so that a diagnostics report counts every input.
        end_ns = t0 + drive.n * period
        for j in range(1, 31):
            clock(end_ns + j * 50_000_000)
            spin_until(lambda: False, 0.01)
        spin_until(lambda: received[0] is not None and received[0] >= drive.inputs, 3.0)
        rss.append(RssSample(drive.duration_s, rss_bytes(proc.pid)))
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            rc = proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            clean_shm()
            rc = None
        node.destroy_node()
        ex.shutdown()
        ctx.try_shutdown()
        tail = _tail(err, 2000)
        err.close()
    names = {0: "OK", 1: "ADVISORY", 2: "WARNING", 3: "CRITICAL", 255: "UNAVAILABLE"}
    short = np.flatnonzero(per_tick < 2)
    return LiveResult(
        rate=rate,
        hz=drive.hz,
        qos=qos,
        drive_s=drive.duration_s,
        wall_s=wall,
        inputs_sent=drive.inputs,
        node_received=received[0],
        margins_received=counts["margins"],
        margins_answering=counts["answering"],
        margins_other=counts["other"],
        margins_extra=int(np.maximum(0, per_tick.astype(np.int64) - 2).sum()),
        lost=max(0, drive.inputs - counts["answering"]),
        lost_before_node=None if received[0] is None else drive.inputs - received[0],
        ticks_short=int(short.size),
        reordered=int(np.maximum(0, 2 - per_tick.astype(np.int64)).sum())
        - max(0, drive.inputs - counts["answering"]),
        warnings_received=counts["warnings"],
        levels={names.get(k, str(k)): v for k, v in sorted(levels.items())},
        max_lag_s=max_lag,
        max_lag_at_s=max_lag_at,
        stalls=stalls,
        node_exit_code=rc,
        node_stderr_tail=tail,
        rss=rss,
        short_examples=[int(x) for x in short[:20]],
    )


def _tail(f: Any, n: int) -> str:
    f.seek(0)
    return f.read().decode(errors="replace")[-n:]


# -- offline --------------------------------------------------------------------------------
@dataclass
class OfflineResult:
    """What the offline replay run measured."""

    drive_s: float
    wall_s: float
    inputs_in_bag: int
    inputs_read: int
    evaluations: int
    heartbeat_changes: int
    margins_written: int
    inputs_written: int
    output_margins: int
    output_inputs: int
    lost: int
    error: str | None
    levels_s: dict[str, float]
    rss: list[RssSample] = field(default_factory=list)


def replay_worker(bag: str, out: str, hz: float) -> int:
    """Child process: replay ``bag`` to ``out``, sampling its own RSS; JSON on stdout."""
    from liftoff_model import build_table, load_trailer
    from liftoff_warning.replay import replay_offline

    table = build_table(load_trailer("thesis-loaded"))
    rss: list[tuple[float, int]] = []

    def progress(done: int, total: int) -> None:
        rss.append((done / (2.0 * hz), rss_bytes()))

    t0 = time.perf_counter()
    r = replay_offline(bag, table, output=out, keep_series=False, progress=progress)
    wall = time.perf_counter() - t0
    rss.append((r.inputs_total / (2.0 * hz), rss_bytes()))
    json.dump(
        {
            "wall_s": wall,
            "inputs_read": r.inputs_total,
            "evaluations": r.evaluations,
            "heartbeat_changes": r.heartbeat_changes,
            "margins_written": r.margins_written,
            "inputs_written": r.inputs_written,
            "error": r.error,
            "levels_s": r.time_in_level_s,
            "rss": rss,
        },
        sys.stdout,
    )
    return 0


def run_offline(
    drive: Drive, workdir: Path, *, timeout_s: float = 3600.0, bag: Path | None = None
) -> OfflineResult:
    """Write the drive as a bag (unless given) and replay it in a child process."""
    from liftoff_warning.bagio import list_topics
    from liftoff_warning.replay import MARGIN_TOPIC

    if bag is None:
        bag = workdir / "soak-drive.mcap"
        write_drive_bag(drive, bag)
    out = workdir / "soak-replay.mcap"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "benchmarks.soak",
            "--replay-worker",
            str(bag),
            str(out),
            "--hz",
            repr(drive.hz),
        ],
        cwd=REPO,
        env=_child_env(),
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )
    if p.returncode != 0:
        raise RuntimeError(f"replay worker failed ({p.returncode}): {p.stderr[-2000:]}")
    d = json.loads(p.stdout)
    topics = {t.topic: t.message_count for t in list_topics(out)}
    in_bag = {t.topic: t.message_count for t in list_topics(bag)}
    n_in = in_bag.get(SPEED_TOPIC, 0) + in_bag.get(IMU_TOPIC, 0)
    answered = d["margins_written"] - d["heartbeat_changes"]
    return OfflineResult(
        drive_s=drive.duration_s,
        wall_s=d["wall_s"],
        inputs_in_bag=n_in,
        inputs_read=d["inputs_read"],
        evaluations=d["evaluations"],
        heartbeat_changes=d["heartbeat_changes"],
        margins_written=d["margins_written"],
        inputs_written=d["inputs_written"],
        output_margins=topics.get(MARGIN_TOPIC, 0),
        output_inputs=topics.get(SPEED_TOPIC, 0) + topics.get(IMU_TOPIC, 0),
        lost=n_in - answered,
        error=d["error"],
        levels_s=d["levels_s"],
        rss=[RssSample(t, b) for t, b in d["rss"]],
    )


# -- command line ---------------------------------------------------------------------------
def _rss_line(name: str, samples: Sequence[RssSample], from_s: float) -> tuple[str, float]:
    a, b, g = rss_growth(samples, from_s)
    return (
        f"  {name:<8} RSS at {from_s / 60:.1f} min {a / 2**20:8.2f} MiB, at the end "
        f"({samples[-1].drive_s / 60:.1f} min) {b / 2**20:8.2f} MiB: growth {g:+.2%} "
        f"(limit {RSS_LIMIT:.0%})",
        g,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns 0 if every criterion holds."""
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.soak", description=__doc__.split("\n")[0]
    )
    ap.add_argument("--minutes", type=float, default=60.0, help="drive time (default 60)")
    ap.add_argument("--rate", type=float, default=10.0, help="live: x real time (default 10)")
    ap.add_argument("--hz", type=float, default=100.0, help="speed and IMU rate (default 100)")
    ap.add_argument("--mode", choices=("both", "live", "offline"), default="both")
    ap.add_argument(
        "--qos",
        choices=("reliable", "default"),
        default="reliable",
        help="live input QoS: reliable depth 1000 (default) or the node's own best effort",
    )
    ap.add_argument("--sample-s", type=float, default=60.0, help="RSS sample period, drive s")
    ap.add_argument("--from-s", type=float, default=None, help="RSS baseline (drive s)")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    ap.add_argument("--replay-worker", nargs=2, metavar=("BAG", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.replay_worker:
        bag, out = args.replay_worker
        return replay_worker(bag, out, hz=args.hz)

    def log(s: str) -> None:
        print(s, flush=True)

    t = time.perf_counter()
    drive = make_drive(args.minutes, args.hz)
    log(
        f"soak: {drive.duration_s / 60:.1f} min of drive at {drive.hz:g} Hz (speed + IMU), "
        f"{drive.inputs} inputs; built in {time.perf_counter() - t:.1f} s; "
        f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')}, "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}"
    )
    from_s = args.from_s if args.from_s is not None else default_from_s(drive.duration_s)
    report: dict[str, Any] = {
        "minutes": args.minutes,
        "hz": args.hz,
        "rate": args.rate,
        "inputs": drive.inputs,
        "rss_from_s": from_s,
    }
    failed: list[str] = []
    if args.mode in ("both", "live"):
        log(
            f"live: node fed at {args.rate:g}x real time "
            f"({drive.inputs / drive.duration_s * args.rate:.0f} inputs/s), input QoS {args.qos}"
        )
        live = run_live(drive, args.rate, qos=args.qos, sample_s=args.sample_s, log=log)
        line, g = _rss_line("node", live.rss, from_s)
        log(
            f"  live     {live.inputs_sent} inputs sent, {live.node_received} received by the "
            f"node, {live.margins_answering} margins answering them: {live.lost} lost "
            f"({live.lost_before_node} before the node); {live.reordered} answered with a later "
            f"tick's stamp; {live.margins_other} margins with no input stamp; "
            f"{live.warnings_received} warnings; {live.stalls} stalls; wall "
            f"{live.wall_s:.1f} s; max pacing lag {live.max_lag_s * 1e3:.1f} ms (at drive "
            f"{live.max_lag_at_s:.0f} s); node exit {live.node_exit_code}"
        )
        log(f"  live     margins by level {live.levels}")
        log(line)
        report["live"] = asdict(live)
        report["live"]["rss_growth"] = g
        if live.lost:
            failed.append(f"live: {live.lost} margins lost")
        if not g < RSS_LIMIT:
            failed.append(f"live: node RSS grew {g:.2%}")
        if live.node_exit_code != 0:
            failed.append(f"live: node exit code {live.node_exit_code}")
    if args.mode in ("both", "offline"):
        with tempfile.TemporaryDirectory(prefix="liftoff-soak-") as tmp:
            t = time.perf_counter()
            bag = Path(tmp) / "soak-drive.mcap"
            write_drive_bag(drive, bag)
            size = bag.stat().st_size
            took = time.perf_counter() - t
            log(f"offline: drive bag {size / 2**20:.1f} MiB written in {took:.1f} s")
            off = run_offline(drive, Path(tmp), bag=bag)
        line, g = _rss_line("replay", off.rss, from_s)
        log(
            f"  offline  {off.inputs_in_bag} inputs in the bag, {off.inputs_read} read, "
            f"{off.margins_written} margins written ({off.heartbeat_changes} at heartbeats), "
            f"{off.lost} lost; output bag {off.output_margins} margins, {off.output_inputs} "
            f"inputs; error {off.error}; wall {off.wall_s:.1f} s"
        )
        log(line)
        report["offline"] = asdict(off)
        report["offline"]["rss_growth"] = g
        report["offline"]["bag_bytes"] = size
        if off.lost or off.error or off.output_margins != off.margins_written:
            failed.append(f"offline: {off.lost} lost, error {off.error}")
        if not g < RSS_LIMIT:
            failed.append(f"offline: replay RSS grew {g:.2%}")
    report["failed"] = failed
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=1))
    log("PASS" if not failed else "FAIL: " + "; ".join(failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

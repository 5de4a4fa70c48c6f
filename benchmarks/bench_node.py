"""Benchmarks of ``liftoff_warning_node`` across processes over DDS (loopback only).

Measured in one run, for each executor of the node (``events`` and ``single_threaded``):

1. latency input -> margin (TwistStamped in, LiftoffMargin out, ping-pong) against a bare
   relay node (TwistStamped in, TwistStamped out) started the same way, same executor:
   medians and the ratio (target: ours <= 1.5x the relay);
2. CPU of the node process fed speed at 100 Hz and one IMU at 400 Hz for ~10 s, against
   bare relays (one message out per input; typed as usually written, and raw CDR) at the
   same rates, alternating runs: medians and ratios (target: <= 1.3x the typed relay);
3. 1 kHz on every input (speed, yaw_rate, roll: 3000 msg/s in): margins counted against
   inputs sent, with the node's default sensor-data input QoS (best effort, depth 5) and
   with the inputs overridden to reliable, depth 1000 (target: zero dropped); losses are
   split into inputs lost before the node (its /diagnostics count) and margins lost after;
4. a run-time trailer change: time from the set_parameters request to the first margin
   carrying the new liftoff speed (inputs at 1 kHz; target < 100 ms).

Run: ``python benchmarks/bench_node.py`` (``--json`` for JSON, ``--quick`` for a shorter
run, ``--node-param bank_source:=estimate`` for the node on its curvature x bank table).
The script confines DDS to loopback in a domain of its own before importing rclpy.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if __package__ in (None, ""):
    sys.path.insert(0, str(REPO))

# -- DDS: loopback only, a domain of our own; set before rclpy is imported -------------------
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.pop("ROS_STATIC_PEERS", None)
# The children (node, relay) inherit it: one domain for the whole run.
os.environ.setdefault("LIFTOFF_BENCH_DOMAIN_ID", str(170 + os.getpid() % 40))
os.environ["ROS_DOMAIN_ID"] = os.environ["LIFTOFF_BENCH_DOMAIN_ID"]
_PROFILE = REPO / "tests" / "fastdds_profile.xml"
if _PROFILE.exists():
    os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(_PROFILE))
os.environ.setdefault("ROS_LOG_DIR", "/tmp/liftoff-bench-roslog")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import signal  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from typing import Any  # noqa: E402

import psutil  # noqa: E402
import rclpy  # noqa: E402
import rclpy.signals  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from liftoff_msgs.msg import LiftoffMargin  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402

from liftoff_model import load_trailer, solve_liftoff  # noqa: E402
from liftoff_warning.conversions import speed_to_twist, yaw_rate_roll_to_imu  # noqa: E402
from liftoff_warning.node import MARGIN_QOS  # noqa: E402

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
RADIUS = 60.0
TRAILERS = ("thesis-loaded", "thesis-unloaded")


# -- the bare relay (a child process) -----------------------------------------------------------
def relay_main(executor: str, raw: bool = False) -> int:
    """TwistStamped ``speed`` -> TwistStamped ``relayed``; same QoS as the node's in/out.

    Spun like the node (``spin_once`` with a timeout in a loop; EventsExecutor.spin() of
    the rclpy 7.1.6 wheels busy-loops at 100 % CPU and ignores SIGTERM).
    """
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    stop: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, f: stop.append(s))
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = Node("bare_relay")
    # One message out per message in, as the node. Typed (the relay as usually written:
    # rclpy deserialises and serialises) or raw CDR in and out (the cheapest rclpy allows).
    pub = node.create_publisher(TwistStamped, "relayed", MARGIN_QOS)
    pub_imu = node.create_publisher(Imu, "relayed_imu", MARGIN_QOS)
    node.create_subscription(TwistStamped, "speed", pub.publish, qos_profile_sensor_data, raw=raw)
    node.create_subscription(Imu, "imu", pub_imu.publish, qos_profile_sensor_data, raw=raw)
    ex = EventsExecutor() if executor == "events" else SingleThreadedExecutor()
    ex.add_node(node)
    try:
        while not stop and rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# -- processes ----------------------------------------------------------------------------------
def child_env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return env


class Child:
    """A child process (node or relay) with stderr to a temporary file."""

    def __init__(self, cmd: Sequence[str]) -> None:
        self._err = tempfile.TemporaryFile()  # noqa: SIM115 - lives with the process
        self.proc = subprocess.Popen(
            list(cmd), cwd=REPO, env=child_env(), stdout=subprocess.DEVNULL, stderr=self._err
        )
        self.ps = psutil.Process(self.proc.pid)

    def cpu_s(self) -> float:
        t = self.ps.cpu_times()
        return t.user + t.system

    def stop(self) -> int:
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            subprocess.run(
                [str(Path(sys.executable).parent / "fastdds"), "shm", "clean"],
                capture_output=True,
                check=False,
            )
            return -9

    @property
    def stderr(self) -> str:
        self._err.seek(0)
        return self._err.read().decode(errors="replace")


#: ``--node-param NAME:=VALUE`` items: extra parameters of every node started (e.g.
#: ``bank_source:=estimate`` measures the node on its curvature x bank table).
NODE_PARAMS: list[str] = []


def start_node(ns: str, executor: str, extra: Sequence[str] = ()) -> Child:
    params = [a for p in NODE_PARAMS for a in ("-p", p)]
    return Child(
        [
            sys.executable,
            "-m",
            "liftoff_warning.node",
            "--ros-args",
            "-r",
            f"__ns:={ns}",
            "-p",
            f"executor:={executor}",
            *params,
            *extra,
        ]
    )


def start_relay(ns: str, executor: str, raw: bool = False) -> Child:
    return Child(
        [
            sys.executable,
            str(Path(__file__).resolve()),
            "--relay",
            executor,
            *(["raw"] if raw else []),
            "--ros-args",
            "-r",
            f"__ns:={ns}",
        ]
    )


# -- the measuring side -------------------------------------------------------------------------
class Rig:
    """Bench-side node: publishers to the node (or relay) and a margin counter."""

    def __init__(self, ns: str, imu_topics: Sequence[str], reply: str = "margin") -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node("liftoff_bench_" + ns.strip("/").replace("/", "_"), context=self.context)
        self.ex = EventsExecutor(context=self.context)
        self.ex.add_node(self.node)
        self.speed = self.node.create_publisher(TwistStamped, f"{ns}/speed", RELIABLE)
        self.imus = [self.node.create_publisher(Imu, f"{ns}/{t}", RELIABLE) for t in imu_topics]
        self.count = 0
        self.last_at = 0.0
        self.last: Any = None
        self.max_good_stamp = -math.inf
        self.diag: dict[str, int] = {}
        self.diag_at = 0.0
        if reply == "margin":
            self.sub = self.node.create_subscription(
                LiftoffMargin, f"{ns}/liftoff/margin", self._on_reply, RELIABLE
            )
            self.node.create_subscription(
                DiagnosticArray, "/diagnostics", self._on_diag(f"{ns}/liftoff_warning_node"), 10
            )
        else:
            self.sub = self.node.create_subscription(
                TwistStamped, f"{ns}/relayed", self._on_reply, MARGIN_QOS
            )
            # the relay's IMU copies are delivered too, as the node's margins are
            self.sub_imu = self.node.create_subscription(
                Imu, f"{ns}/relayed_imu", lambda m: None, MARGIN_QOS
            )

    def _on_reply(self, msg: Any) -> None:
        self.last_at = time.perf_counter()
        self.count += 1
        self.last = msg

    def _on_diag(self, fqn: str) -> Callable[[DiagnosticArray], None]:
        def on_diag(arr: DiagnosticArray) -> None:
            got = {}
            for st in arr.status:
                if st.name.startswith(f"{fqn}: input "):
                    kv = {k.key: k.value for k in st.values}
                    got[st.name.rsplit(" ", 1)[1]] = int(kv["received"])
            if got:
                self.diag, self.diag_at = got, time.perf_counter()

        return on_diag

    def node_received(self, timeout: float = 3.0) -> int:
        """Inputs the node has received so far, from its next /diagnostics report."""
        since = time.perf_counter()
        assert self.spin_until(lambda: self.diag_at > since, timeout), "no /diagnostics"
        return sum(self.diag.values())

    def spin_until(self, pred: Callable[[], bool], timeout: float) -> bool:
        deadline = time.perf_counter() + timeout
        while not pred():
            left = deadline - time.perf_counter()
            if left <= 0:
                return False
            self.ex.spin_once(timeout_sec=min(left, 0.01))
        return True

    def wait_matched(self, timeout: float = 20.0) -> bool:
        return self.spin_until(
            lambda: (
                self.speed.get_subscription_count() > 0
                and all(p.get_subscription_count() > 0 for p in self.imus)
                and self.sub.get_publisher_count() > 0
            ),
            timeout,
        )

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def steady(frac: float = 0.5) -> tuple[float, float, float]:
    v = frac * float(solve_liftoff(load_trailer("thesis-loaded"), radius_m=RADIUS).speed_mps)
    return v, v / RADIUS, 0.0


def pctl(xs: Sequence[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


# -- 1: latency ---------------------------------------------------------------------------------
def bench_latency(executor: str, n: int) -> dict[str, Any]:
    node = start_node("/bench_lat", executor, ["-r", "yaw_rate:=imu", "-r", "roll:=imu"])
    relay = start_relay("/bench_relay", executor)
    rn = Rig("/bench_lat", ["imu"])
    rr = Rig("/bench_relay", [], reply="relayed")
    try:
        assert rn.wait_matched() and rr.wait_matched(), node.stderr + relay.stderr
        v, w, roll = steady()

        def ping(rig: Rig, pub: Any, msg: Any) -> float:
            before = rig.count
            t0 = time.perf_counter()
            pub.publish(msg)
            if not rig.spin_until(lambda: rig.count > before, 1.0):
                return math.nan
            return rig.last_at - t0

        ours, base = [], []
        for i in range(n + 50):
            now = time.time()
            ping(rn, rn.imus[0], yaw_rate_roll_to_imu(now, w, roll))
            a = ping(rn, rn.speed, speed_to_twist(now + 1e-6, v))
            b = ping(rr, rr.speed, speed_to_twist(now, v))
            if i >= 50:  # warm-up: filters settle, caches fill
                ours.append(a)
                base.append(b)
        assert rn.last is not None and rn.last.valid, "margins not valid during the latency run"
        ours = [x for x in ours if math.isfinite(x)]
        base = [x for x in base if math.isfinite(x)]
        med_o, med_b = statistics.median(ours), statistics.median(base)
        return {
            "samples": len(ours),
            "node_median_ms": med_o * 1e3,
            "node_p90_ms": pctl(ours, 0.9) * 1e3,
            "node_p99_ms": pctl(ours, 0.99) * 1e3,
            "relay_median_ms": med_b * 1e3,
            "relay_p90_ms": pctl(base, 0.9) * 1e3,
            "relay_p99_ms": pctl(base, 0.99) * 1e3,
            "ratio_median": med_o / med_b,
            "lost": n - len(ours),
        }
    finally:
        rn.close()
        rr.close()
        node.stop()
        relay.stop()


# -- paced publishing ---------------------------------------------------------------------------
def paced(
    rig: Rig, duration: float, streams: Sequence[tuple[float, Callable[[float], None]]]
) -> tuple[int, float]:
    """Publish each stream ``(rate_hz, publish(stamp))`` for ``duration`` s; (sent, last stamp)."""
    t0 = time.perf_counter()
    wall0 = time.time()
    nexts = [t0 for _ in streams]
    sent = 0
    last_stamp = 0.0
    end = t0 + duration
    while True:
        now = time.perf_counter()
        if now >= end:
            break
        for i, (rate, publish) in enumerate(streams):
            if now >= nexts[i]:
                last_stamp = wall0 + (nexts[i] - t0)
                publish(last_stamp)
                sent += 1
                nexts[i] += 1.0 / rate
        rig.ex.spin_once(timeout_sec=max(0.0, min(min(nexts) - time.perf_counter(), 0.0005)))
    return sent, last_stamp


def input_streams(
    rig: Rig, rate: float, imu_rate: float | None = None
) -> list[tuple[float, Callable[[float], None]]]:
    v, w, roll = steady()
    streams: list[tuple[float, Callable[[float], None]]] = [
        (rate, lambda t: rig.speed.publish(speed_to_twist(t, v)))
    ]
    if len(rig.imus) == 1:
        streams.append(
            (imu_rate or rate, lambda t: rig.imus[0].publish(yaw_rate_roll_to_imu(t, w, roll)))
        )
    else:
        streams.append(
            (imu_rate or rate, lambda t: rig.imus[0].publish(yaw_rate_roll_to_imu(t, w, 0.0)))
        )
        streams.append(
            (imu_rate or rate, lambda t: rig.imus[1].publish(yaw_rate_roll_to_imu(t, 0.0, roll)))
        )
    return streams


# -- 2: CPU -------------------------------------------------------------------------------------
def _cpu_of(child: Child, rig: Rig, duration: float) -> tuple[float, float, int]:
    """CPU % of one core of ``child`` fed 100 Hz speed + 400 Hz IMU for ``duration`` s."""
    assert rig.wait_matched(), child.stderr
    paced(rig, 1.0, input_streams(rig, 100.0, 400.0))  # warm-up
    c0, t0 = child.cpu_s(), time.perf_counter()
    sent, _ = paced(rig, duration, input_streams(rig, 100.0, 400.0))
    c1, t1 = child.cpu_s(), time.perf_counter()
    rig.spin_until(lambda: False, 0.1)
    return 100.0 * (c1 - c0) / (t1 - t0), t1 - t0, sent


def bench_cpu(executor: str, duration: float, rounds: int = 2) -> dict[str, Any]:
    """The node's CPU against bare relays (typed, raw) at the same rates, alternating."""
    runs: dict[str, list[float]] = {"node": [], "typed": [], "raw": []}
    sent = 0
    dur = 0.0
    for _ in range(rounds):
        for kind in runs:
            ns = f"/bench_cpu_{kind}"
            if kind == "node":
                child = start_node(ns, executor, ["-r", "yaw_rate:=imu", "-r", "roll:=imu"])
                rig = Rig(ns, ["imu"])
            else:
                child = start_relay(ns, executor, raw=kind == "raw")
                rig = Rig(ns, ["imu"], reply="relayed")
            try:
                pct, dur, sent = _cpu_of(child, rig, duration)
                runs[kind].append(pct)
            finally:
                rig.close()
                child.stop()
    med = {k: statistics.median(v) for k, v in runs.items()}
    return {
        "duration_s": dur,
        "inputs_sent": sent,
        "node_cpu_percent_of_one_core": med["node"],
        "relay_cpu_percent_of_one_core": med["typed"],
        "raw_relay_cpu_percent_of_one_core": med["raw"],
        "ratio": med["node"] / med["typed"] if med["typed"] > 0 else math.inf,
        "ratio_raw": med["node"] / med["raw"] if med["raw"] > 0 else math.inf,
        "runs": runs,
    }


# -- 3: 1 kHz on every input --------------------------------------------------------------------
def bench_throughput(executor: str, duration: float, reliable: bool) -> dict[str, Any]:
    """1 kHz on each input; losses split into inputs (at the node) and margins (to us).

    The node's own count of received inputs comes from its /diagnostics.  ``reliable``
    overrides the node's input subscriptions to reliable, depth 1000 (and the margin
    publisher to depth 1000), with the ``qos_overrides.*`` parameters.
    """
    ns = "/bench_khz"
    extra: list[str] = []
    if reliable:
        for t in ("speed", "yaw_rate", "roll"):
            extra += [
                "-p",
                f"qos_overrides.{ns}/{t}.subscription.reliability:=reliable",
                "-p",
                f"qos_overrides.{ns}/{t}.subscription.depth:=1000",
            ]
        extra += ["-p", f"qos_overrides.{ns}/liftoff/margin.publisher.depth:=1000"]
    node = start_node(ns, executor, extra)
    rig = Rig(ns, ["yaw_rate", "roll"])
    try:
        assert rig.wait_matched(), node.stderr
        paced(rig, 0.5, input_streams(rig, 1000.0))  # warm-up
        rig.spin_until(lambda: False, 0.2)
        n0, r0 = rig.count, rig.node_received()
        c0, t0 = node.cpu_s(), time.perf_counter()
        sent, _ = paced(rig, duration, input_streams(rig, 1000.0))
        t1 = time.perf_counter()
        # Drain: until nothing new for 0.2 s (before the 0.5 s stale timeout can add any).
        prev = -1
        while rig.count != prev:
            prev = rig.count
            rig.spin_until(lambda: False, 0.2)
        c1 = node.cpu_s()
        got, received = rig.count - n0, rig.node_received() - r0
        return {
            "reliable_inputs": reliable,
            "inputs_sent": sent,
            "inputs_received_by_node": received,
            "margins": got,
            "dropped": sent - got,
            "dropped_inputs": sent - received,
            "dropped_margins": received - got,
            "send_rate_msg_s": sent / (t1 - t0),
            "node_cpu_percent_of_one_core": 100.0 * (c1 - c0) / (t1 - t0),
        }
    finally:
        rig.close()
        node.stop()


# -- 4: trailer change --------------------------------------------------------------------------
def bench_trailer_change(executor: str, repeats: int) -> dict[str, Any]:
    ns = "/bench_trl"
    node = start_node(ns, executor, ["-r", "yaw_rate:=imu", "-r", "roll:=imu"])
    rig = Rig(ns, ["imu"])
    expected = {
        t: float(solve_liftoff(load_trailer(t), radius_m=RADIUS).speed_mps) for t in TRAILERS
    }
    client = AsyncParameterClient(rig.node, f"{ns}/liftoff_warning_node")
    try:
        assert rig.wait_matched() and rig.spin_until(client.services_are_ready, 10), node.stderr
        streams = input_streams(rig, 1000.0, 1000.0)
        paced(rig, 0.5, streams)
        answered, replied = [], []
        for i in range(repeats):
            target = TRAILERS[(i + 1) % 2]
            fut = client.set_parameters([Parameter("trailer", value=target)])
            t_req = time.perf_counter()
            hit: list[float] = []
            reply: list[float] = []
            deadline = t_req + 2.0
            nexts = [t_req for _ in streams]
            while not (hit and reply) and time.perf_counter() < deadline:
                now = time.perf_counter()
                for j, (rate, publish) in enumerate(streams):
                    if now >= nexts[j]:
                        publish(time.time())
                        nexts[j] += 1.0 / rate
                rig.ex.spin_once(timeout_sec=0.0005)
                m = rig.last
                if (
                    not hit
                    and m is not None
                    and abs(m.liftoff_speed - expected[target]) < 1e-3 * expected[target]
                ):
                    hit.append(rig.last_at - t_req)
                if not reply and fut.done():
                    assert fut.result().results[0].successful, fut.result()
                    reply.append(time.perf_counter() - t_req)
            answered.append(hit[0] if hit else math.nan)
            replied.append(reply[0] if reply else math.nan)
            paced(rig, 0.2, streams)
        ok = [x for x in answered if math.isfinite(x)]
        return {
            "repeats": repeats,
            "first_new_margin_median_ms": statistics.median(ok) * 1e3,
            "first_new_margin_max_ms": max(ok) * 1e3,
            "service_reply_median_ms": statistics.median(replied) * 1e3,
            "missed": repeats - len(ok),
            "liftoff_speeds_mps": expected,
        }
    finally:
        rig.close()
        node.stop()


# -- report -------------------------------------------------------------------------------------
def run(executors: Sequence[str], quick: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"cpu_count": os.cpu_count(), "domain_id": os.environ["ROS_DOMAIN_ID"]}
    for ex in executors:
        r: dict[str, Any] = {}
        r["latency"] = bench_latency(ex, 300 if quick else 1000)
        r["cpu_100hz_speed_400hz_imu"] = bench_cpu(ex, 4.0 if quick else 10.0)
        r["khz_sensor_qos"] = bench_throughput(ex, 2.0 if quick else 5.0, False)
        r["khz_reliable_inputs"] = bench_throughput(ex, 2.0 if quick else 5.0, True)
        r["trailer_change"] = bench_trailer_change(ex, 6 if quick else 20)
        out[ex] = r
    return out


def report(res: dict[str, Any]) -> str:
    lines = [
        f"liftoff_warning_node benchmarks ({res['cpu_count']} CPUs, DDS domain "
        f"{res['domain_id']}, loopback)"
    ]
    for ex in ("events", "single_threaded"):
        if ex not in res:
            continue
        r = res[ex]
        la, cpu = r["latency"], r["cpu_100hz_speed_400hz_imu"]
        k1, k2, tc = r["khz_sensor_qos"], r["khz_reliable_inputs"], r["trailer_change"]
        lines += [
            f"[executor {ex}]",
            f"  1 latency input->margin median {la['node_median_ms']:.3f} ms (p90 "
            f"{la['node_p90_ms']:.3f}, p99 {la['node_p99_ms']:.3f}); bare relay "
            f"{la['relay_median_ms']:.3f} ms (p90 {la['relay_p90_ms']:.3f}); ratio "
            f"{la['ratio_median']:.2f}x (target <= 1.5x)",
            f"  2 CPU at 100 Hz speed + 400 Hz IMU: node {cpu['node_cpu_percent_of_one_core']:.1f}"
            f" %, bare typed relay {cpu['relay_cpu_percent_of_one_core']:.1f} %, raw relay "
            f"{cpu['raw_relay_cpu_percent_of_one_core']:.1f} % of one core (medians of "
            f"{len(cpu['runs']['node'])} alternating runs of {cpu['duration_s']:.1f} s); ratio "
            f"{cpu['ratio']:.2f}x the typed relay (target <= 1.3x), {cpu['ratio_raw']:.2f}x raw",
            f"  3 1 kHz x 3 inputs, sensor-data QoS: {k1['margins']}/{k1['inputs_sent']} "
            f"margins, {k1['dropped']} dropped ({k1['dropped_inputs']} inputs at the node, "
            f"{k1['dropped_margins']} margins), node CPU "
            f"{k1['node_cpu_percent_of_one_core']:.0f} %",
            f"    1 kHz x 3 inputs, reliable depth 1000: {k2['margins']}/{k2['inputs_sent']} "
            f"margins, {k2['dropped']} dropped ({k2['dropped_inputs']} inputs at the node, "
            f"{k2['dropped_margins']} margins), node CPU "
            f"{k2['node_cpu_percent_of_one_core']:.0f} %",
            f"  4 trailer change -> first new margin median "
            f"{tc['first_new_margin_median_ms']:.1f} ms, max {tc['first_new_margin_max_ms']:.1f} "
            f"ms over {tc['repeats']} (service reply {tc['service_reply_median_ms']:.1f} ms; "
            "target < 100 ms)",
        ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmarks (or, with ``--relay``, be the relay child)."""
    args_in = list(sys.argv[1:] if argv is None else argv)
    if args_in[:1] == ["--relay"]:
        return relay_main(args_in[1], raw=args_in[2:3] == ["raw"])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON")
    ap.add_argument("--quick", action="store_true", help="shorter run")
    ap.add_argument(
        "--executor",
        choices=["events", "single_threaded", "both"],
        default="both",
        help="executor of the node (and of the relay)",
    )
    ap.add_argument(
        "--node-param",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="an extra parameter of the node (repeatable), e.g. bank_source:=estimate",
    )
    args = ap.parse_args(args_in)
    NODE_PARAMS[:] = args.node_param
    exs = ["events", "single_threaded"] if args.executor == "both" else [args.executor]
    res = run(exs, args.quick)
    print(json.dumps(res, indent=1) if args.json else report(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Live replay: play a bag into DDS against a running ``liftoff_warning_node`` (needs rclpy).

The only module of the replay that imports ROS, and only when called.
"""

from __future__ import annotations

import math
import os
import struct
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from liftoff_warning.bagio import BagError, iter_raw
from liftoff_warning.monitor import Level

from ._common import (
    CLOCK_TICK_NS,
    MARGIN_TOPIC,
    NODE_NAME,
    NS,
    WARNING_TOPIC,
    WARNING_TYPE,
    ReplayError,
    norm_type,
)
from .offline import HeartbeatTimer
from .result import Accumulator, ReplayResult
from .topics import TopicMap, topic_map_for
from .truth import truth_liftoff
from .writer import open_output


@dataclass
class _LiveState:
    """Shared between the playback loop and the subscription callbacks (spin thread)."""

    last_rx: float
    clock_ns: int = 0
    stop: bool = False
    margins: int = 0
    warnings: int = 0
    answered_ns: int = -1  # newest margin header stamp
    level: int = int(Level.UNAVAILABLE)  # level of the newest margin
    transition_ns: int = -1  # stamp of the newest margin that changed the level
    warning_ns: int = -1  # newest warning header stamp


def _msg_class(type_name: str) -> Any:
    import importlib

    pkg, _, name = norm_type(type_name).split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _cdr_stamp_ns(data: bytes) -> int:
    """``header.stamp`` (ns) of a CDR message that starts with a std_msgs/Header."""
    sec, nsec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    return int(sec) * NS + int(nsec)


def replay_live(
    path: str | os.PathLike[str],
    topic_map: TopicMap | Mapping[str, str] | str | None = None,
    output: str | os.PathLike[str] | None = None,
    *,
    rate: float = 1.0,
    wait_s: float = 10.0,
    answer_timeout_s: float = 0.5,
    node_name: str = NODE_NAME,
    keep_series: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> ReplayResult:
    """Play a bag into a running ``liftoff_warning_node`` and summarise what it publishes.

    The node must run with ``use_sim_time:=true`` and the remaps of
    :meth:`TopicMap.node_remaps`; start it fresh for results comparable with
    :func:`replay_offline` (the monitor keeps its state).

    1. Waits (at most ``wait_s``) until the node is matched both ways and its latched
       warning has arrived, then publishes ``/clock`` = the first log time until the node's
       heartbeat answers it (this proves the node reads the input topics too: their writers
       were announced before the ``/clock`` writer).
    2. Publishes, paced at ``rate`` x the recorded rate, ``/clock`` (each input's log time,
       and every 50 ms of bag time in between) and the inputs' recorded CDR on their bag
       topics.  Flow control: ``/clock`` moves on only once the node has answered the
       previous input with a margin (at most ``answer_timeout_s`` of waiting; an input not
       answered by then counts in ``inputs_unanswered``).  So the node's heartbeat never
       runs ahead of the inputs it has not processed yet, as on the road.
    3. Records ``/liftoff/margin``, ``/liftoff/warning`` and the inputs sent to ``output``;
       the summary is computed from the margins received.

    Raises
    ------
    ReplayError
        Topic problems, or no node matched within ``wait_s`` (with the command to start it).
    """
    import itertools

    import rclpy
    from builtin_interfaces.msg import Time
    from liftoff_msgs.msg import LiftoffMargin
    from rcl_interfaces.srv import GetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from liftoff_warning.conversions import margin_msg_to_evaluation

    if not (rate > 0 and math.isfinite(rate)):
        raise ReplayError(f"--rate {rate}: must be a positive number")
    path = os.fspath(path)
    infos, tmap = topic_map_for(path, topic_map, road_bank=None, axle_load=None)
    types = {t.topic: norm_type(t.type_name) for t in infos}
    inputs = tmap.input_topics
    total = sum(t.message_count for t in infos if t.topic in inputs)
    truth_abs, _n, truth_err = truth_liftoff(path, tmap.truth) if tmap.truth else (None, 0, "")
    writer = open_output(output, path, infos, inputs) if output is not None else None
    acc = Accumulator(keep_series)
    counts = dict.fromkeys(inputs, 0)
    margins = warnings = unanswered = 0
    err: str | None = truth_err or None
    trailer = "the node's (parameter not readable)"

    ctx = rclpy.Context()
    try:
        rclpy.init(context=ctx, args=[], signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node(
            "liftoff_replay", context=ctx, start_parameter_services=False, enable_rosout=False
        )
    except Exception as exc:  # rcl refuses the environment (e.g. a bad ROS_DOMAIN_ID)
        if writer is not None:
            writer.close()
        ctx.try_shutdown()
        raise ReplayError(f"cannot start ROS 2: {str(exc).splitlines()[0]}") from None
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    # (cdr, clock, LiftoffMargin or None for a warning), in arrival order
    received: deque[tuple[bytes, int, Any]] = deque()
    state = _LiveState(last_rx=time.monotonic())
    cond = threading.Condition()

    def on_margin(data: bytes) -> None:
        msg = deserialize_message(data, LiftoffMargin)
        st = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        with cond:
            received.append((data, state.clock_ns, msg))
            state.margins += 1
            state.last_rx = time.monotonic()
            state.answered_ns = max(state.answered_ns, st)
            if msg.level != state.level:  # the node publishes a warning after this margin
                state.level, state.transition_ns = msg.level, st
            cond.notify_all()

    def on_warning(data: bytes) -> None:
        st = _cdr_stamp_ns(data)
        with cond:
            received.append((data, state.clock_ns, None))
            state.warnings += 1
            state.last_rx = time.monotonic()
            state.warning_ns = max(state.warning_ns, st)
            cond.notify_all()

    def spin() -> None:
        while not state.stop and ctx.ok():
            executor.spin_once(timeout_sec=0.05)

    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    # input writers first, /clock last: SEDP announces them in this order (see step 1)
    pubs = {
        t: node.create_publisher(_msg_class(types[t]), t, QoSProfile(depth=100)) for t in inputs
    }
    clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    margin_sub = node.create_subscription(
        LiftoffMargin, MARGIN_TOPIC, on_margin, reliable, raw=True
    )
    node.create_subscription(_msg_class(WARNING_TYPE), WARNING_TOPIC, on_warning, latched, raw=True)
    thread = threading.Thread(target=spin, name="liftoff-replay-spin", daemon=True)
    thread.start()

    def drain() -> None:
        nonlocal margins, warnings
        while received:
            with cond:
                data, clock_ns, msg = received.popleft()
            if msg is not None:
                acc.add(margin_msg_to_evaluation(msg))
                margins += 1
                if writer is not None:
                    writer.write_raw(MARGIN_TOPIC, data, clock_ns)
            else:
                warnings += 1
                if writer is not None:
                    writer.write_raw(WARNING_TOPIC, data, clock_ns)

    def publish_clock(clock_ns: int) -> None:
        state.clock_ns = clock_ns
        sec, nsec = divmod(clock_ns, NS)
        clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=nsec)))

    def wait_for(predicate: Callable[[], bool], timeout_s: float) -> bool:
        with cond:
            return cond.wait_for(predicate, timeout=timeout_s)

    try:
        deadline = time.monotonic() + wait_s

        def missing() -> list[str]:
            out = [
                f"no subscriber on {t}" for t, p in pubs.items() if p.get_subscription_count() == 0
            ]
            if clock_pub.get_subscription_count() == 0:
                out.append("no /clock subscriber (use_sim_time:=true?)")
            if margin_sub.get_publisher_count() == 0:
                out.append(f"no publisher of {MARGIN_TOPIC}")
            elif state.warnings == 0:
                out.append(f"no latched {WARNING_TOPIC} received")
            return out

        while missing() and time.monotonic() < deadline:
            wait_for(lambda: False, 0.02)  # polling a condition with a deadline
        gone = missing()
        if gone:
            cmd = " ".join(
                [
                    NODE_NAME,
                    "--ros-args",
                    "-p",
                    "use_sim_time:=true",
                    *(["-p", "bank_source:=topic"] if tmap.road_bank else []),
                    *tmap.node_remaps(),
                ]
            )
            dom = os.environ.get("ROS_DOMAIN_ID", "0 (unset)")
            rng = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET (unset)")
            raise ReplayError(
                f"no liftoff node matched within {wait_s:g} s ({'; '.join(gone)}); start it "
                f"in this ROS_DOMAIN_ID={dom}, ROS_AUTOMATIC_DISCOVERY_RANGE={rng} with: {cmd}"
            )
        params = _node_params(node, node_name, GetParameters, min(2.0, wait_s))
        if "trailer" in params:
            trailer = f"{params['trailer']} (node parameter)"
            if params["trailer_overrides"]:
                trailer += " with " + " ".join(params["trailer_overrides"])
        hb = HeartbeatTimer(params.get("heartbeat_period_s", 1.0))
        sent = 0
        pending_ns: int | None = None  # stamp of the last input sent, until answered
        pending_count = 0  # margins received before it was sent

        def answered() -> None:
            """Wait for the margin (and warning, on a level change) of the last input.

            One margin per input, so the count decides; the stamp too where it is usable
            (zero, backward or out-of-range stamps are answered at the node's own time).
            """
            nonlocal pending_ns, unanswered
            if pending_ns is not None:
                due = pending_ns - 1000  # the node's float stamps round to ~0.2 us at 1.7e9 s
                by_stamp = pending_ns > 0 and due > state.answered_ns
                done = wait_for(
                    lambda: (
                        state.margins > pending_count
                        and (not by_stamp or state.answered_ns >= due)
                        and state.warning_ns >= state.transition_ns
                    ),
                    answer_timeout_s,
                )
                unanswered += not done
                pending_ns = None

        def set_clock(
            clock_ns: int, patience_s: float = answer_timeout_s, republish_s: float = 0.0
        ) -> None:
            """Publish /clock and wait for the heartbeats it fires (republishing it)."""
            before = state.warnings
            n = hb.fires(clock_ns)
            end = time.monotonic() + patience_s
            while True:
                publish_clock(clock_ns)
                if not n:
                    return
                left = end - time.monotonic()
                step = min(republish_s or left, left)
                if wait_for(lambda: state.warnings >= before + n, max(step, 0.0)) or left <= 0:
                    return

        try:
            it = iter_raw(path, list(inputs))
            first = next(it, None)
            if first is not None:
                # step 1: the clock jump to the bag start fires the node's heartbeat
                set_clock(first.log_time_ns, patience_s=min(wait_s, 3.0), republish_s=0.1)
                drain()
                wall0 = time.monotonic()
                log0 = first.log_time_ns

                def advance(clock_ns: int) -> None:
                    """Pace to bag time ``clock_ns`` and publish it on /clock."""
                    answered()
                    delay = wall0 + (clock_ns - log0) * 1e-9 / rate - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)  # pacing at the recorded rate, not synchronisation
                    set_clock(clock_ns)

                for rm in itertools.chain([first], it):
                    lg = rm.log_time_ns
                    # the clock runs through gaps between inputs (see HeartbeatTimer)
                    tick = (state.clock_ns // CLOCK_TICK_NS + 1) * CLOCK_TICK_NS
                    while tick < lg:
                        advance(tick)
                        tick += CLOCK_TICK_NS
                    if lg > state.clock_ns:
                        advance(lg)
                    else:
                        answered()
                    with cond:
                        pending_count = state.margins
                    pubs[rm.topic].publish(rm.data)
                    stamp = _cdr_stamp_ns(rm.data)
                    pending_ns = stamp if 0 < stamp < 2**31 * NS else 0
                    counts[rm.topic] += 1
                    sent += 1
                    if writer is not None:
                        writer.write_raw(rm.topic, rm.data, lg, rm.publish_time_ns)
                    drain()
                    if progress is not None and sent % 500 == 0:
                        progress(sent, total)
        except BagError as exc:
            err = str(exc)
        except KeyboardInterrupt:
            err = "interrupted"
        answered()
        # trailing outputs: wait until the node has been quiet for a moment (deadline)
        end = time.monotonic() + max(wait_s, 1.0)
        while time.monotonic() < end and time.monotonic() - state.last_rx < 0.25:
            wait_for(lambda: False, 0.05)
        drain()
    finally:
        state.stop = True
        thread.join(timeout=2.0)
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        ctx.try_shutdown()
        if writer is not None:
            writer.close()
    return acc.result(
        bag=path,
        mode="live",
        trailer=trailer,
        topics=tmap,
        inputs=counts,
        rejected=None,
        inputs_unanswered=unanswered,
        clock_resets=0,
        truth_topic=tmap.truth,
        truth_abs=truth_abs,
        output=os.fspath(output) if output is not None else None,
        margins_written=margins if writer is not None else 0,
        warnings_written=warnings if writer is not None else 0,
        inputs_written=sum(counts.values()) if writer is not None else 0,
        error=err,
    )


def _node_params(node: Any, node_name: str, srv: Any, timeout_s: float) -> dict[str, Any]:
    """``trailer``, ``trailer_overrides`` and ``heartbeat_period_s`` of the running node.

    Missing ones (no parameter service, no answer within ``timeout_s``) are left out.
    """
    name = node_name if node_name.startswith("/") else f"/{node_name}"
    client = node.create_client(srv, f"{name}/get_parameters")
    names = ["trailer", "trailer_overrides", "heartbeat_period_s"]
    try:
        if not client.wait_for_service(timeout_sec=timeout_s):
            return {}
        fut = client.call_async(srv.Request(names=names))
        end = time.monotonic() + timeout_s
        while not fut.done() and time.monotonic() < end:
            time.sleep(0.01)  # the spin thread completes the future; bounded by the deadline
        if not fut.done() or fut.result() is None or len(fut.result().values) != 3:
            return {}
        trailer, overrides, period = fut.result().values
        out: dict[str, Any] = {"trailer": trailer.string_value}
        out["trailer_overrides"] = list(overrides.string_array_value)
        if period.double_value > 0:
            out["heartbeat_period_s"] = period.double_value
        return out
    finally:
        node.destroy_client(client)

"""``liftoff-replay``: run a recorded drive through the liftoff monitor, offline or live.

Offline (default, deterministic): the bag's inputs are read with the bagio fast path (only
``twist.linear.x``, the IMU orientation and angular velocity are decoded), merged in log-time
order and fed, one evaluation per input message, through the same :class:`LiftoffMonitor`
the node runs, with the node's conversions (:mod:`liftoff_warning.conversions`) and its
heartbeat (``monitor.check`` every ``heartbeat_period_s`` of bag time, on the node timer's
grid).  :func:`replay_offline` returns a :class:`ReplayResult`; with ``output`` it also writes
a rosbag2 MCAP with the inputs (CDR copied through), ``/liftoff/margin`` (every evaluation)
and ``/liftoff/warning`` (level changes and heartbeats), as the node would have published.

Live (``--live``, :func:`replay_live`): plays the bag into DDS (``/clock`` from bag time,
then the inputs with their original stamps) against an already running
``liftoff_warning_node --ros-args -p use_sim_time:=true``, records what the node publishes
and summarises it the same way.  This module never sets ``ROS_DOMAIN_ID`` or
``ROS_AUTOMATIC_DISCOVERY_RANGE`` for a ``--live`` user; the caller's environment applies.

Times in the summary are header-stamp seconds relative to the bag start (the first
evaluation's stamp); lead times are ``truth liftoff - first time at or above the level``.
"""

from __future__ import annotations

import argparse
import array
import json
import math
import os
import re
import signal
import struct
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, TextIO, get_type_hints

import numpy as np

from liftoff_model import DEFAULT_PRESET, ConfigError
from liftoff_model.table import LiftoffTable
from liftoff_warning import conversions as conv
from liftoff_warning.bagio import (
    BagError,
    BagWriter,
    TopicInfo,
    iter_decoded,
    iter_inputs,
    iter_raw,
    list_topics,
)
from liftoff_warning.monitor import Evaluation, Level, LiftoffMonitor, MonitorParams

__all__ = [
    "MARGIN_TOPIC",
    "WARNING_TOPIC",
    "ReplayError",
    "ReplayResult",
    "ReplaySeries",
    "TopicMap",
    "bag_custom_data",
    "main",
    "main_job",
    "parse_topic_map",
    "plot_result",
    "replay_live",
    "replay_offline",
    "resolve_topic_map",
    "truth_liftoff",
]

PROG = "liftoff-replay"
SPEED_TYPE = "geometry_msgs/msg/TwistStamped"
IMU_TYPE = "sensor_msgs/msg/Imu"
TRUTH_TYPE = "liftoff_msgs/msg/DriveTruth"
MARGIN_TYPE = "liftoff_msgs/msg/LiftoffMargin"
WARNING_TYPE = "liftoff_msgs/msg/LiftoffWarning"
MARGIN_TOPIC = "/liftoff/margin"
WARNING_TOPIC = "/liftoff/warning"
NODE_NAME = "liftoff_warning_node"
DEMO_BAG = "ramp-too-fast-loaded-left.mcap"
#: Show the progress bar only for files at least this big (and a TTY, and not --quiet).
PROGRESS_MIN_BYTES = 16 * 1024 * 1024
NS = 1_000_000_000
#: ``--live`` publishes ``/clock`` at each input and at least every 50 ms of bag time.
CLOCK_TICK_NS = 50_000_000
ALARMS = (Level.ADVISORY, Level.WARNING, Level.CRITICAL)
_ROLE_KEYS = ("speed", "yaw_rate", "roll", "imu", "truth")


class ReplayError(Exception):
    """A user error (topic map, output, missing node): one line, exit code 2."""


# -- topics -------------------------------------------------------------------------------
def _norm_type(name: str) -> str:
    return name.replace("/", "/msg/", 1) if name.count("/") == 1 else name


def _listing(infos: Sequence[TopicInfo]) -> str:
    items = [f"{t.topic} ({t.type_name or '?'}, {t.message_count} msgs)" for t in infos]
    return "; ".join(items) if items else "no topics"


@dataclass(frozen=True)
class TopicMap:
    """Which bag topic feeds which monitor input (and where the drive truth is).

    Attributes
    ----------
    speed : str
        ``geometry_msgs/msg/TwistStamped`` topic (``twist.linear.x``).
    yaw_rate, roll : str
        ``sensor_msgs/msg/Imu`` topics (``angular_velocity.z``, orientation roll); the same
        topic for both feeds ``monitor.on_imu``, as the node's shared IMU subscription.
    truth : str or None
        ``liftoff_msgs/msg/DriveTruth`` topic, if any.
    """

    speed: str
    yaw_rate: str
    roll: str
    truth: str | None = None

    @property
    def shared_imu(self) -> bool:
        """Yaw rate and roll come from one topic."""
        return self.yaw_rate == self.roll

    @property
    def input_topics(self) -> tuple[str, ...]:
        """The distinct input topics, speed first."""
        return tuple(dict.fromkeys((self.speed, self.yaw_rate, self.roll)))

    def reader_roles(self) -> dict[str, str]:
        """Role -> topic for :func:`~liftoff_warning.bagio.iter_inputs`."""
        if self.shared_imu:
            return {"speed": self.speed, "imu": self.yaw_rate}
        return {"speed": self.speed, "yaw_rate": self.yaw_rate, "roll": self.roll}

    def roles_of(self, topic: str) -> str:
        """Human description of what ``topic`` feeds."""
        names = [n for n in ("speed", "yaw_rate", "roll") if getattr(self, n) == topic]
        return " + ".join(names)

    def node_remaps(self) -> list[str]:
        """``-r`` arguments that make the node subscribe to these topics."""
        out: list[str] = []
        for n in ("speed", "yaw_rate", "roll"):
            out += ["-r", f"{n}:={getattr(self, n)}"]
        return out


def parse_topic_map(text: str | None) -> dict[str, str]:
    """Parse ``speed=/a,yaw_rate=/b,roll=/b[,truth=/t]`` (``imu=/b`` sets both IMU roles).

    ``truth=none`` (or ``truth=``) disables the truth topic.

    Raises
    ------
    ReplayError
        For an unknown role or a malformed item.
    """
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or key not in _ROLE_KEYS:
            raise ReplayError(
                f"--topic-map item {item!r}: expected ROLE=TOPIC with ROLE one of "
                f"{', '.join(_ROLE_KEYS)}"
            )
        if key != "truth" and not value:
            raise ReplayError(f"--topic-map item {item!r}: empty topic")
        if key == "imu":
            out["yaw_rate"] = out["roll"] = value
        else:
            out[key] = value
    return out


def resolve_topic_map(
    infos: Sequence[TopicInfo], given: Mapping[str, str] | None = None
) -> TopicMap:
    """Complete a (possibly empty) role -> topic mapping from the bag's topics.

    Defaults: the single TwistStamped topic is the speed, the single Imu topic is both yaw
    rate and roll (when only one of them is given, the other uses the same topic), the
    single DriveTruth topic is the truth (none is fine).

    Raises
    ------
    ReplayError
        Missing or ambiguous topics, or a mapped topic of the wrong type; the message lists
        the bag's topics.
    """
    given = dict(given or {})
    by_topic = {t.topic: t for t in infos}
    by_type: dict[str, list[str]] = {}
    for t in infos:
        by_type.setdefault(_norm_type(t.type_name), []).append(t.topic)
    hint = "set --topic-map speed=TOPIC,yaw_rate=TOPIC,roll=TOPIC"

    def pick(role: str, type_name: str, optional: bool = False) -> str | None:
        if role in given:
            topic = given[role]
            if role == "truth" and topic.lower() in ("", "none"):
                return None
            info = by_topic.get(topic)
            if info is None:
                raise ReplayError(f"topic {topic!r} ({role}) not in bag; it has: {_listing(infos)}")
            if _norm_type(info.type_name) != type_name:
                raise ReplayError(
                    f"topic {topic!r} ({role}) has type {info.type_name or '?'}, "
                    f"{role} needs {type_name}"
                )
            return topic
        cands = by_type.get(type_name, [])
        if len(cands) == 1:
            return cands[0]
        if not cands:
            if optional:
                return None
            raise ReplayError(f"no {type_name} topic for {role} in bag; it has: {_listing(infos)}")
        raise ReplayError(
            f"{len(cands)} {type_name} topics could be {role} ({', '.join(cands)}): {hint}"
            + ("" if role != "truth" else " or truth=none")
        )

    if ("yaw_rate" in given) != ("roll" in given):
        one = given.get("yaw_rate") or given.get("roll")
        given.setdefault("yaw_rate", str(one))
        given.setdefault("roll", str(one))
    speed = pick("speed", SPEED_TYPE)
    yaw = pick("yaw_rate", IMU_TYPE)
    roll = pick("roll", IMU_TYPE)
    truth = pick("truth", TRUTH_TYPE, optional=True)
    assert speed is not None and yaw is not None and roll is not None
    return TopicMap(speed, yaw, roll, truth)


def _bag_topics(path: str) -> tuple[list[TopicInfo], BagError | None]:
    """Topics of the bag (from the summary, or a scan); a fault returns the partial list."""
    try:
        return list_topics(path), None
    except BagError as exc:
        partial = exc.partial if isinstance(exc.partial, list) else []
        return partial, exc
    except OSError as exc:
        raise ReplayError(f"{path}: {exc.strerror or exc}") from None


def _topic_map_for(
    path: str, topic_map: TopicMap | Mapping[str, str] | str | None
) -> tuple[list[TopicInfo], TopicMap]:
    infos, err = _bag_topics(path)
    if isinstance(topic_map, TopicMap):
        return infos, topic_map
    given = parse_topic_map(topic_map) if isinstance(topic_map, str) else topic_map
    try:
        return infos, resolve_topic_map(infos, given)
    except ReplayError:
        if err is not None:  # the fault explains it better than the topic list
            raise ReplayError(str(err)) from None
        raise


def bag_custom_data(path: str | os.PathLike[str]) -> dict[str, str]:
    """The rosbag2 ``custom_data`` of a bag (e.g. the synthesiser's ``trailer``), or ``{}``.

    Read from the ``rosbag2`` metadata record through the summary; a bag without one, or
    one that cannot be read, gives ``{}``.
    """
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            for rec in make_reader(f).iter_metadata():
                if rec.name == "rosbag2":
                    text = rec.metadata.get("serialized_metadata", "")
                    break
            else:
                return {}
    except Exception:  # any damage: no custom data (the replay reports the fault itself)
        return {}
    out: dict[str, str] = {}
    block = re.search(r"^custom_data:[ \t]*\n((?:[ \t]+.*\n?)*)", text, re.MULTILINE)
    for line in (block.group(1) if block else "").splitlines():
        key, sep, value = line.strip().partition(":")
        if sep:
            value = value.strip()
            if len(value) >= 2 and value[0] == value[-1] and value[0] in "\"'":
                value = value[1:-1]
            out[key.strip()] = value
    return out


# -- truth --------------------------------------------------------------------------------
def truth_liftoff(path: str | os.PathLike[str], topic: str) -> tuple[float | None, int, str]:
    """First truth liftoff: ``lifted`` or ``inner_wheel_load <= 0`` on the DriveTruth topic.

    Returns
    -------
    (stamp_s or None, messages read, error text or "")
        Reading stops at the first liftoff; a bag fault ends it with the error text.
    """
    n = 0
    try:
        first = True
        for m in iter_raw(path, [topic]):
            fast = _truth_fields(m.data) if m.type_name == TRUTH_TYPE else None
            if first:
                # Check the fast layout against a full decode once; otherwise decode all.
                ref = next(iter_decoded(path, [topic]), None)
                ok = (
                    fast is not None
                    and ref is not None
                    and fast[2:] == (ref.message.inner_wheel_load, ref.message.lifted)
                )
                if not ok:
                    return _truth_liftoff_decoded(path, topic)
                first = False
            n += 1
            if fast is None:
                continue  # a corrupt record (the bag error, if any, comes at the end)
            sec, nsec, load, lifted = fast
            if lifted or load <= 0.0:
                t = sec + nsec * 1e-9 if (sec or nsec) else m.log_time_ns * 1e-9
                return t, n, ""
    except BagError as exc:
        return None, n, str(exc)
    return None, n, ""


def _truth_liftoff_decoded(
    path: str | os.PathLike[str], topic: str
) -> tuple[float | None, int, str]:
    """:func:`truth_liftoff` decoding every message with mcap_ros2 (any truth layout)."""
    n = 0
    try:
        for m in iter_decoded(path, [topic]):
            n += 1
            msg = m.message
            if msg.lifted or msg.inner_wheel_load <= 0.0:
                st = msg.header.stamp
                t = st.sec + st.nanosec * 1e-9 if (st.sec or st.nanosec) else m.log_time_ns * 1e-9
                return t, n, ""
    except BagError as exc:
        return None, n, str(exc)
    return None, n, ""


_STAMP = struct.Struct("<iI")
_LEN = struct.Struct("<I")
_LOAD_LIFTED = struct.Struct("<d?")


def _truth_fields(data: bytes) -> tuple[int, int, float, bool] | None:
    """Stamp, inner-wheel load and ``lifted`` from DriveTruth CDR (little-endian), or None.

    Layout (msg_schemas/msg/DriveTruth.msg): Header (stamp, frame_id), seven float64 (speed,
    yaw_rate, curvature, lateral_accel, roll, roll_rate, inner_wheel_load), bool lifted, ...
    Offsets are relative to the CDR payload after the 4-byte encapsulation header.
    """
    if len(data) < 16 or data[1] != 1:  # 0x0001 = CDR little-endian
        return None
    sec, nsec = _STAMP.unpack_from(data, 4)
    (slen,) = _LEN.unpack_from(data, 12)
    pos = 12 + slen  # payload offset of the byte after frame_id (8 + 4 + len)
    pos = (pos + 7) & ~7  # float64 alignment
    off = 4 + pos + 6 * 8
    if off + 9 > len(data):
        return None
    load, lifted = _LOAD_LIFTED.unpack_from(data, off)
    return sec, nsec, load, lifted


# -- results ------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReplaySeries:
    """Per-evaluation time series (the margins the node publishes), numpy arrays.

    ``stamp_s`` is the evaluation (header) stamp; ``heartbeat`` marks evaluations made by the
    heartbeat (published as margins because they changed the level; offline only).
    """

    stamp_s: np.ndarray
    level: np.ndarray
    valid: np.ndarray
    heartbeat: np.ndarray
    speed_mps: np.ndarray
    liftoff_speed_mps: np.ndarray
    speed_ratio: np.ndarray
    roll_rad: np.ndarray
    liftoff_roll_rad: np.ndarray
    expected_roll_rad: np.ndarray
    roll_ratio: np.ndarray

    def __len__(self) -> int:
        return int(self.stamp_s.shape[0])


@dataclass(frozen=True)
class Extreme:
    """An extreme value over the valid evaluations and when (s from bag start) it occurred."""

    value: float
    at_s: float


@dataclass(frozen=True)
class ReplayResult:
    """Outcome of a replay (offline or live): what a person reads in the summary.

    Times ``*_s`` are seconds from the bag start (the first evaluation's stamp,
    ``start_stamp_s``); ``None`` means "never".  ``lead_time_s[level]`` is the truth
    liftoff time minus the first time the level (or a higher one) was reached: positive
    means the warning came before the liftoff.
    """

    bag: str
    mode: str
    trailer: str
    topics: TopicMap
    start_stamp_s: float
    duration_s: float
    inputs: dict[str, int]
    rejected: dict[str, dict[str, int]] | None
    inputs_unanswered: int | None
    evaluations: int
    heartbeat_changes: int
    clock_resets: int
    first_level_s: dict[str, float | None]
    truth_topic: str | None
    truth_liftoff_s: float | None
    lead_time_s: dict[str, float | None]
    min_speed_margin: Extreme | None
    max_speed_ratio: Extreme | None
    max_roll_ratio: Extreme | None
    min_time_to_liftoff: Extreme | None
    time_in_level_s: dict[str, float]
    output: str | None
    margins_written: int
    warnings_written: int
    inputs_written: int
    error: str | None = None
    series: ReplaySeries | None = None

    @property
    def ok(self) -> bool:
        """No fault while reading (or playing) the bag."""
        return self.error is None

    @property
    def unavailable_s(self) -> float:
        """Time spent UNAVAILABLE (s)."""
        return self.time_in_level_s.get(Level.UNAVAILABLE.name, 0.0)

    @property
    def inputs_total(self) -> int:
        """Input messages read (offline) or published (live)."""
        return sum(self.inputs.values())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (no series; non-finite numbers become ``None``)."""

        def clean(v: Any) -> Any:
            if isinstance(v, float):
                return v if math.isfinite(v) else None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, Extreme):
                return {"value": clean(v.value), "at_s": clean(v.at_s)}
            if isinstance(v, TopicMap):
                return {f.name: getattr(v, f.name) for f in fields(v)}
            return v

        out = {f.name: clean(getattr(self, f.name)) for f in fields(self) if f.name != "series"}
        out["unavailable_s"] = clean(self.unavailable_s)
        out["truth_liftoff"] = self.truth_text()
        return out

    def truth_text(self) -> str:
        """``"at 12.30 s"``, ``"no liftoff in truth"`` or ``"no truth topic"``."""
        if self.truth_topic is None:
            return "no truth topic"
        if self.truth_liftoff_s is None:
            return "no liftoff in truth"
        return f"at {self.truth_liftoff_s:.2f} s"

    def text(self) -> str:
        """The summary a person reads."""
        lines = [f"{PROG} ({self.mode}): {self.bag}", f"  trailer          {self.trailer}"]
        if self.evaluations:
            lines.append(
                f"  duration         {self.duration_s:.2f} s of bag time (stamps from "
                f"{self.start_stamp_s:.3f} s)"
            )
        else:
            lines.append("  duration         no input message evaluated")
        ins = ", ".join(
            f"{t} {n} ({self.topics.roles_of(t) or 'truth'})" for t, n in self.inputs.items()
        )
        lines.append(f"  inputs {'read' if self.mode == 'offline' else 'sent'}      {ins}")
        if self.rejected is None:
            rej = "not observable live (the node's /diagnostics count them)"
        elif not any(self.rejected.values()):
            rej = "none"
        else:
            rej = "; ".join(
                f"{name} {sum(r.values())} (" + ", ".join(f"{k}: {v}" for k, v in r.items()) + ")"
                for name, r in self.rejected.items()
                if r
            )
        lines.append(f"  inputs rejected  {rej}")
        if self.inputs_unanswered:
            lines.append(
                f"  NOT ANSWERED     {self.inputs_unanswered} inputs got no margin within the "
                "answer timeout (dropped on the way? the node's input QoS is best effort)"
            )
        extra = (
            f" ({self.heartbeat_changes} of them level changes at heartbeats)"
            if self.mode == "offline"
            else " (margins received)"
        )
        lines.append(f"  evaluations      {self.evaluations}{extra}")
        if self.clock_resets:
            lines.append(f"  clock resets     {self.clock_resets}")
        for lvl in ALARMS:
            t = self.first_level_s.get(lvl.name)
            if t is None:
                lines.append(f"  first {lvl.name:<10} never")
                continue
            lead = self.lead_time_s.get(lvl.name)
            if self.truth_topic is None:
                how = "(no truth topic)"
            elif self.truth_liftoff_s is None:
                how = "(no liftoff in truth)"
            elif lead is not None and lead >= 0:
                how = f"lead time {lead:.2f} s before the truth liftoff"
            else:
                how = f"LATE: {-(lead or 0.0):.2f} s after the truth liftoff"
            lines.append(f"  first {lvl.name:<10} at {t:8.2f} s   {how}")
        src = f" ({self.truth_topic})" if self.truth_topic else ""
        lines.append(f"  truth liftoff    {self.truth_text()}{src}")

        def ext(e: Extreme | None, fmt: str, unit: str) -> str:
            if e is None or not math.isfinite(e.value):
                return "n/a (no valid evaluation in a turn)"
            return f"{e.value:{fmt}}{unit} at {e.at_s:.2f} s"

        lines.append(f"  min speed margin {ext(self.min_speed_margin, '.2f', ' m/s')}")
        lines.append(f"  max speed ratio  {ext(self.max_speed_ratio, '.3f', '')}")
        lines.append(f"  max roll ratio   {ext(self.max_roll_ratio, '.3f', '')}")
        ttl = self.min_time_to_liftoff
        lines.append(
            "  min time to lift "
            + (ext(ttl, ".2f", " s") if ttl is not None and math.isfinite(ttl.value) else "never")
        )
        lines.append(
            "  time in level    "
            + ", ".join(
                f"{k} {v:.2f} s"
                for k, v in self.time_in_level_s.items()
                if k != Level.UNAVAILABLE.name
            )
        )
        lines.append(f"  UNAVAILABLE      {self.unavailable_s:.2f} s")
        if self.output:
            lines.append(
                f"  output           {self.output} ({self.inputs_written} inputs, "
                f"{self.margins_written} margins, {self.warnings_written} warnings)"
            )
        if self.error:
            lines.append(f"  ERROR            {self.error}")
        return "\n".join(lines)


class _Accumulator:
    """Summary statistics and series over evaluations, in publication order."""

    def __init__(self, keep_series: bool = True) -> None:
        self.n = 0
        self.heartbeat_changes = 0
        self.t0 = math.nan
        self.t_prev = math.nan
        self.lvl_prev = Level.UNAVAILABLE
        self.time_in = dict.fromkeys(Level, 0.0)
        self.first: dict[Level, float] = {}
        self.top = -1
        self.margin = (math.inf, math.nan)
        self.speed_ratio = (-math.inf, math.nan)
        self.roll_ratio = (-math.inf, math.nan)
        self.ttl = (math.inf, math.nan)
        self.keep = keep_series
        self.cols = {n: array.array("d") for n in _SERIES_FLOATS}
        self.lv = array.array("B")
        self.va = array.array("B")
        self.hb = array.array("B")

    def add(self, ev: Evaluation, heartbeat: bool = False) -> None:
        t = ev.stamp_s
        lvl = ev.level
        if self.n:
            dt = t - self.t_prev
            if dt > 0:
                self.time_in[self.lvl_prev] += dt
        else:
            self.t0 = t
        self.n += 1
        self.t_prev = t
        self.lvl_prev = lvl
        if heartbeat:
            self.heartbeat_changes += 1
        if lvl != Level.UNAVAILABLE and lvl > self.top:
            for a in ALARMS:
                if a <= lvl and a not in self.first:
                    self.first[a] = t
            self.top = int(lvl)
        if ev.valid:
            if ev.speed_margin_mps < self.margin[0]:
                self.margin = (ev.speed_margin_mps, t)
            if ev.speed_ratio > self.speed_ratio[0]:
                self.speed_ratio = (ev.speed_ratio, t)
            if ev.roll_ratio > self.roll_ratio[0]:
                self.roll_ratio = (ev.roll_ratio, t)
            if ev.time_to_liftoff_s < self.ttl[0]:
                self.ttl = (ev.time_to_liftoff_s, t)
        if self.keep:
            c = self.cols
            c["stamp_s"].append(t)
            c["speed_mps"].append(ev.speed_mps)
            c["liftoff_speed_mps"].append(ev.liftoff_speed_mps)
            c["speed_ratio"].append(ev.speed_ratio)
            c["roll_rad"].append(ev.roll_rad)
            c["liftoff_roll_rad"].append(ev.liftoff_roll_rad)
            c["expected_roll_rad"].append(ev.expected_roll_rad)
            c["roll_ratio"].append(ev.roll_ratio)
            self.lv.append(int(lvl))
            self.va.append(bool(ev.valid))
            self.hb.append(heartbeat)

    def series(self) -> ReplaySeries | None:
        if not self.keep:
            return None
        cols = {n: np.frombuffer(a, dtype=np.float64).copy() for n, a in self.cols.items()}
        return ReplaySeries(
            level=np.frombuffer(self.lv, dtype=np.uint8).copy(),
            valid=np.frombuffer(self.va, dtype=np.uint8).astype(bool),
            heartbeat=np.frombuffer(self.hb, dtype=np.uint8).astype(bool),
            **cols,
        )

    def result(self, **kw: Any) -> ReplayResult:
        t0 = self.t0 if self.n else math.nan
        rel = (lambda t: t - t0) if self.n else (lambda t: t)

        def ext(pair: tuple[float, float]) -> Extreme | None:
            v, t = pair
            return None if math.isnan(t) else Extreme(v, rel(t))

        truth_abs = kw.pop("truth_abs")
        truth = rel(truth_abs) if truth_abs is not None else None
        first = {a.name: (rel(self.first[a]) if a in self.first else None) for a in ALARMS}
        lead = {
            k: (truth - v if truth is not None and v is not None else None)
            for k, v in first.items()
        }
        return ReplayResult(
            start_stamp_s=t0,
            duration_s=(self.t_prev - t0) if self.n else 0.0,
            evaluations=self.n,
            heartbeat_changes=self.heartbeat_changes,
            first_level_s=first,
            truth_liftoff_s=truth,
            lead_time_s=lead,
            min_speed_margin=ext(self.margin),
            max_speed_ratio=ext(self.speed_ratio),
            max_roll_ratio=ext(self.roll_ratio),
            min_time_to_liftoff=ext(self.ttl),
            time_in_level_s={lv.name: self.time_in[lv] for lv in Level},
            series=self.series(),
            **kw,
        )


_SERIES_FLOATS = (
    "stamp_s",
    "speed_mps",
    "liftoff_speed_mps",
    "speed_ratio",
    "roll_rad",
    "liftoff_roll_rad",
    "expected_roll_rad",
    "roll_ratio",
)


def _reason_kind(reason: str) -> str:
    """``"implausible value 80.1 (allowed ...)"`` -> ``"implausible value"``."""
    m = re.match(r"(.*?)(?:\s+[-+]?\d.*)?$", reason)
    return (m.group(1) if m else reason) or reason


# -- output encoding ----------------------------------------------------------------------
class _Outputs:
    """Writes ``/liftoff/margin`` and ``/liftoff/warning`` for evaluations, as the node would.

    Margins (one per evaluation) take a fast path, about 20x quicker than building rclpy
    messages: the field mapping is not written down here but read off
    :func:`conversions.evaluation_to_margin_msg` with a probe evaluation, and checked against
    rclpy's decoding of the packed bytes; if anything does not fit, and for the (rare)
    warnings, the message from :mod:`~liftoff_warning.conversions` is written by
    :meth:`BagWriter.write`.  Padding bytes are zero either way, so the file is reproducible
    (rclpy's ``serialize_message`` leaves them uninitialised).
    """

    def __init__(self, writer: BagWriter, frame_id: str) -> None:
        self.writer = writer
        self.frame_id = frame_id
        self.margins = 0
        self.warnings = 0
        try:
            self._fast: tuple[struct.Struct, list[str], bytes] | None = self._build()
        except (KeyError, ValueError, TypeError, struct.error):
            self._fast = None

    def _build(self) -> tuple[struct.Struct, list[str], bytes]:
        from liftoff_msgs.msg import LiftoffMargin
        from rclpy.serialization import deserialize_message

        floats = [
            name
            for name, typ in get_type_hints(Evaluation).items()
            if typ is float and name != "stamp_s"
        ]
        probe_vals: dict[str, Any] = {n: 1000.0 + i for i, n in enumerate(floats)}
        probe = Evaluation(
            stamp_s=12.25,
            valid=True,
            level=Level.CRITICAL,
            reason="",
            turn_direction=-1,
            **probe_vals,
        )
        by_value: dict[Any, str] = {v: k for k, v in probe_vals.items()}
        by_value_int = {-1: "turn_direction", int(Level.CRITICAL): "level"}
        msg = conv.evaluation_to_margin_msg(probe, self.frame_id)
        frame = self.frame_id.encode("utf-8") + b"\x00"
        fmt = "<iII" + f"{len(frame)}s"
        off = 12 + len(frame)
        attrs: list[str] = []
        sizes = {"double": ("d", 8), "boolean": ("?", 1), "int8": ("b", 1), "uint8": ("B", 1)}
        for name, typ in msg.get_fields_and_field_types().items():
            if name == "header":
                continue
            code, size = sizes[typ]
            pad = -off % size
            fmt += "x" * pad + code
            off += pad + size
            value = getattr(msg, name)
            if typ == "double":
                attrs.append(by_value[value])
            elif typ == "boolean":
                attrs.append("valid")
            else:
                attrs.append(by_value_int[int(value)])
        fast = (struct.Struct(fmt), attrs, frame)
        half: dict[str, Any] = dict.fromkeys(floats, 0.5)
        for ev in (
            probe,
            Evaluation(
                stamp_s=1234.5678901,
                valid=False,
                level=Level.OK,
                reason="x",
                turn_direction=1,
                **half,
            ),
        ):
            got = deserialize_message(self._pack(fast, ev), LiftoffMargin)
            if got != conv.evaluation_to_margin_msg(ev, self.frame_id):
                raise ValueError("fast LiftoffMargin encoding does not round-trip")
        return fast

    @staticmethod
    def _pack(fast: tuple[struct.Struct, list[str], bytes], ev: Evaluation) -> bytes:
        packer, attrs, frame = fast
        st = conv.s_to_stamp(ev.stamp_s)
        vals = [getattr(ev, a) for a in attrs]
        return b"\x00\x01\x00\x00" + packer.pack(st.sec, st.nanosec, len(frame), frame, *vals)

    def margin_cdr(self, ev: Evaluation) -> bytes | None:
        """CDR of the margin message for ``ev`` (None without the fast path)."""
        return self._pack(self._fast, ev) if self._fast is not None else None

    def margin(self, ev: Evaluation, log_ns: int) -> None:
        """Write the LiftoffMargin the node publishes for ``ev``."""
        if self._fast is not None:
            self.writer.write_raw(MARGIN_TOPIC, self._pack(self._fast, ev), log_ns)
        else:
            self.writer.write(
                MARGIN_TOPIC, conv.evaluation_to_margin_msg(ev, self.frame_id), log_ns
            )
        self.margins += 1

    def warning(self, ev: Evaluation, log_ns: int) -> None:
        """Write the LiftoffWarning the node publishes for ``ev``."""
        self.writer.write(WARNING_TOPIC, conv.evaluation_to_warning_msg(ev, self.frame_id), log_ns)
        self.warnings += 1


def _open_output(
    output: str | os.PathLike[str], bag: str, infos: Sequence[TopicInfo], topics: Sequence[str]
) -> BagWriter:
    out = Path(output)
    try:
        if out.resolve() == Path(bag).resolve():
            raise ReplayError(f"-o {output}: refusing to overwrite the input bag")
        w = BagWriter(out)
    except OSError as exc:
        raise ReplayError(f"cannot write {output}: {exc.strerror or exc}") from None
    qos = {t.topic: t.qos or "sensor" for t in infos}
    types = {t.topic: _norm_type(t.type_name) for t in infos}
    try:
        for t in topics:
            w.add_topic(t, types[t], qos.get(t, "sensor"))
        w.add_topic(MARGIN_TOPIC, MARGIN_TYPE, "reliable")
        w.add_topic(WARNING_TOPIC, WARNING_TYPE, "latched")
    except (LookupError, ValueError) as exc:
        w.close()
        raise ReplayError(f"cannot write {output}: {exc}") from None
    return w


# -- offline ------------------------------------------------------------------------------
class _HeartbeatTimer:
    """The node's heartbeat in bag time: an rcl timer created at sim time 0.

    Bag time is what ``--live`` publishes on ``/clock``: each input's log time and, in
    between, every multiple of :data:`CLOCK_TICK_NS` (so that the clock runs through gaps
    in the inputs, as on the road).  The timer fires at the first clock value at or past
    its next call time, which then advances on the ``k * period`` grid past the clock
    (rcl's catch-up rule).  The check time is the node's ``_check_time``: the clock, or the
    newest stamp extrapolated if the stamps run ahead of it.
    """

    def __init__(self, period_s: float) -> None:
        self.period_ns = max(1, round(period_s * NS))
        self.next_ns = self.period_ns
        self.first_ns: int | None = None
        self.newest = -math.inf
        self.seen_at = math.nan

    def clock_at(self, log_ns: int) -> int:
        """Clock value at which the timer fires, given that the next input is at ``log_ns``."""
        first = log_ns if self.first_ns is None else self.first_ns
        tick = -(-self.next_ns // CLOCK_TICK_NS) * CLOCK_TICK_NS
        return max(first, min(tick, log_ns))

    def _step(self, clock_ns: int) -> None:
        nxt = self.next_ns + self.period_ns
        if nxt < clock_ns:
            nxt += (1 + (clock_ns - nxt - 1) // self.period_ns) * self.period_ns
        self.next_ns = nxt

    def fires(self, clock_ns: int) -> int:
        """How often the timer fires when the clock is set to ``clock_ns`` (advancing it)."""
        n = 0
        while clock_ns >= self.next_ns:
            self._step(clock_ns)
            n += 1
        return n

    def fire(self, monitor: LiftoffMonitor, clock_ns: int) -> Evaluation:
        """Run the heartbeat's ``monitor.check`` at ``clock_ns``."""
        self._step(clock_ns)
        now = clock_ns * 1e-9
        newest = max(s["last_stamp_s"] for s in monitor.input_status().values())
        if newest != self.newest:
            self.newest, self.seen_at = newest, now
        t = now if not math.isfinite(newest) else max(now, newest + (now - self.seen_at))
        return monitor.check(t)


@dataclass
class _RawCopier:
    """Copies the bag's input (and truth) messages through, in step with the inputs."""

    it: Iterator[Any] | None
    writer: BagWriter
    inputs: frozenset[str]
    written: int = 0
    skipped: int = 0

    def next_input(self) -> None:
        """Write raw messages up to and including the next input message."""
        while self.it is not None:
            try:
                rm = next(self.it)
            except (StopIteration, BagError):
                self.it = None
                return
            if not self._write(rm):
                continue
            if rm.topic in self.inputs:
                self.written += 1
                return

    def drain(self) -> None:
        """Write the messages after the last input (e.g. truth)."""
        while self.it is not None:
            try:
                rm = next(self.it)
            except (StopIteration, BagError):
                self.it = None
                return
            if self._write(rm):
                self.written += rm.topic in self.inputs

    def _write(self, rm: Any) -> bool:
        """Copy one record; a record that is not CDR (corrupt bag) is skipped and counted."""
        try:
            self.writer.write_raw(rm.topic, rm.data, rm.log_time_ns, rm.publish_time_ns)
        except ValueError:
            self.skipped += 1
            return False
        return True


def replay_offline(
    path: str | os.PathLike[str],
    table: LiftoffTable,
    params: MonitorParams | None = None,
    topic_map: TopicMap | Mapping[str, str] | str | None = None,
    output: str | os.PathLike[str] | None = None,
    *,
    heartbeat_period_s: float = 1.0,
    frame_id: str = "base_link",
    trailer: str | None = None,
    keep_series: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> ReplayResult:
    """Replay a bag through the liftoff monitor exactly as the node would process it.

    Parameters
    ----------
    path
        rosbag2 ``.mcap`` file.
    table, params
        Liftoff table of the trailer and monitor parameters (default: the node's defaults).
    topic_map
        :class:`TopicMap`, a role -> topic mapping, a ``--topic-map`` string, or ``None``
        (auto-detect, see :func:`resolve_topic_map`).
    output
        Optional ``.mcap`` to write: inputs (+ truth) copied, margins and warnings.
    heartbeat_period_s, frame_id
        As the node parameters of the same name.
    trailer
        Label for the summary (default: the table's trailer name).
    keep_series
        Keep the per-evaluation series (for plots and comparisons; about 70 B each).
    progress
        Called as ``progress(inputs_done, inputs_total)`` about once per chunk.

    Returns
    -------
    ReplayResult
        On a bag fault ``error`` is set and everything read before it is included (and
        written to ``output``).

    Raises
    ------
    ReplayError
        Topic map problems (listing the bag's topics), an unreadable bag with no topics,
        or an output that cannot be written.
    """
    path = os.fspath(path)
    infos, tmap = _topic_map_for(path, topic_map)
    monitor = LiftoffMonitor(table, params)
    roles = tmap.reader_roles()
    inputs = tmap.input_topics
    counts = dict.fromkeys(inputs, 0)
    total = sum(t.message_count for t in infos if t.topic in inputs)
    truth_abs, _n, truth_err = truth_liftoff(path, tmap.truth) if tmap.truth else (None, 0, "")
    acc = _Accumulator(keep_series)
    writer: BagWriter | None = None
    copier: _RawCopier | None = None
    outs: _Outputs | None = None
    if output is not None:
        copy = list(inputs) + ([tmap.truth] if tmap.truth else [])
        writer = _open_output(output, path, infos, copy)
        copier = _RawCopier(iter_raw(path, copy), writer, frozenset(inputs))
        outs = _Outputs(writer, frame_id)
    rejected: dict[str, dict[str, int]] = {n: {} for n in LiftoffMonitor.INPUTS}
    rej = monitor.stats.rejected
    rej_seen: dict[str, int] = {}
    rej_total = 0
    hb = _HeartbeatTimer(heartbeat_period_s)
    kinds = {"speed": 0, "imu": 1, "yaw_rate": 2, "roll": 3}
    q2r = conv.quaternion_to_roll
    on_speed, on_imu = monitor.on_speed, monitor.on_imu
    on_yaw, on_roll = monitor.on_yaw_rate, monitor.on_roll
    err: BagError | None = None
    started = False
    done = 0

    def heartbeat(clock_ns: int) -> None:
        ev = hb.fire(monitor, clock_ns)
        if ev.level_changed:
            acc.add(ev, heartbeat=True)
            if outs is not None:
                outs.margin(ev, clock_ns)
        if outs is not None:
            outs.warning(ev, clock_ns)

    try:
        try:
            for batch in iter_inputs(path, roles):
                kind = [kinds[r] for r in batch.roles]
                topic_of = [roles[r] for r in batch.roles]
                for lg, ri, st, v in zip(
                    batch.log_time_ns.tolist(),
                    batch.role_index.tolist(),
                    batch.stamp_ns.tolist(),
                    batch.values.tolist(),
                    strict=True,
                ):
                    if not started:
                        started = True
                        hb.first_ns = lg
                        # the node's latched start-up warning: UNAVAILABLE, clock at 0
                        ev0 = monitor.check(0.0)
                        if outs is not None:
                            outs.warning(ev0, lg)
                    while lg >= hb.next_ns:
                        heartbeat(hb.clock_at(lg))
                    # header stamp in seconds exactly as conversions.stamp_to_s; 0 -> clock
                    if st:
                        sec, nsec = divmod(st, NS)
                        t = sec + nsec * 1e-9
                    else:
                        t = lg * 1e-9
                    k = kind[ri]
                    if k == 0:
                        ev = on_speed(t, v[0])
                    elif k == 1:
                        ev = on_imu(t, v[7], q2r(v[0], v[1], v[2], v[3]))
                    elif k == 2:
                        ev = on_yaw(t, v[7])
                    else:
                        ev = on_roll(t, q2r(v[0], v[1], v[2], v[3]))
                    counts[topic_of[ri]] += 1
                    if len(rej) and sum(rej.values()) != rej_total:
                        rej_total = sum(rej.values())
                        status = monitor.input_status()
                        for name, n in rej.items():
                            if n != rej_seen.get(name, 0):
                                kind_txt = _reason_kind(status[name]["fault"])
                                r = rejected[name]
                                r[kind_txt] = r.get(kind_txt, 0) + n - rej_seen.get(name, 0)
                                rej_seen[name] = n
                    acc.add(ev)
                    if outs is not None and copier is not None:
                        copier.next_input()
                        outs.margin(ev, lg)
                        if ev.level_changed:
                            outs.warning(ev, lg)
                done += len(batch)
                if progress is not None:
                    progress(done, total)
        except BagError as exc:
            err = exc
        if copier is not None and err is None:
            copier.drain()
    finally:
        if writer is not None:
            writer.close()
    return acc.result(
        bag=path,
        mode="offline",
        trailer=trailer or table.trailer.name,
        topics=tmap,
        inputs=counts,
        rejected=rejected,
        inputs_unanswered=None,
        clock_resets=monitor.stats.clock_resets,
        truth_topic=tmap.truth,
        truth_abs=truth_abs,
        output=os.fspath(output) if output is not None else None,
        margins_written=outs.margins if outs is not None else 0,
        warnings_written=outs.warnings if outs is not None else 0,
        inputs_written=copier.written if copier is not None else 0,
        error=str(err) if err is not None else (truth_err or None),
    )


# -- plot ---------------------------------------------------------------------------------
def plot_result(result: ReplayResult, path: str | os.PathLike[str]) -> None:
    """Speed vs liftoff speed, roll vs liftoff and expected roll, level over time (PNG).

    Raises
    ------
    ReplayError
        Without a series (``keep_series=False``) or if the file cannot be written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = result.series
    if s is None:
        raise ReplayError("no series to plot (replayed with keep_series=False)")
    n = len(s)
    t = s.stamp_s - (result.start_stamp_s if n else 0.0)
    idx = np.arange(n)
    if n > 20000:  # decimate the lines, but keep every level change
        change = np.flatnonzero(np.diff(s.level.astype(np.int16))) if n > 1 else idx[:0]
        idx = np.unique(np.concatenate([idx[:: n // 10000], change, change + 1, [n - 1]]))
    t = t[idx]
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, sharex=True, figsize=(11, 8.5))
    v = s.speed_mps[idx]
    vl = np.where(np.isfinite(s.liftoff_speed_mps[idx]), s.liftoff_speed_mps[idx], np.nan)
    ax1.plot(t, v, label="speed", lw=1.2)
    ax1.plot(t, vl, label="liftoff speed at this radius", lw=1.2)
    finite_v = v[np.isfinite(v)]
    top = 1.6 * float(finite_v.max()) if finite_v.size else 1.0
    ax1.set_ylim(0.0, max(top, 1.0))
    ax1.set_ylabel("m/s")
    ax1.legend(loc="upper left")
    deg = np.degrees
    ax2.plot(t, deg(s.roll_rad[idx]), label="roll (measured)", lw=1.2)
    turning = np.isfinite(s.liftoff_speed_mps[idx])  # on a straight the side is undefined
    roll_lift = np.where(turning, s.liftoff_roll_rad[idx], np.nan)
    ax2.plot(t, deg(roll_lift), label="liftoff roll (in turns)", lw=1.2)
    ax2.plot(t, deg(s.expected_roll_rad[idx]), label="expected roll (model)", lw=1.0, ls="--")
    ax2.set_ylabel("deg (+ = right side down)")
    ax2.legend(loc="upper left")
    lv = s.level[idx].astype(float)
    lv[lv == Level.UNAVAILABLE] = -1.0
    ax3.step(t, lv, where="post", lw=1.4, color="tab:red")
    ax3.set_yticks([-1, 0, 1, 2, 3], ["UNAVAILABLE", "OK", "ADVISORY", "WARNING", "CRITICAL"])
    ax3.set_ylim(-1.5, 3.5)
    ax3.set_xlabel("time from bag start (s)")
    if result.truth_liftoff_s is not None:
        for ax in (ax1, ax2, ax3):
            ax.axvline(result.truth_liftoff_s, color="k", ls=":", lw=1.2)
        ax1.text(result.truth_liftoff_s, ax1.get_ylim()[1] * 0.95, " truth liftoff", va="top")
    for ax in (ax1, ax2, ax3):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{Path(result.bag).name} ({result.mode}), trailer {result.trailer}")
    fig.tight_layout()
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise ReplayError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)


# -- live ---------------------------------------------------------------------------------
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

    pkg, _, name = _norm_type(type_name).split("/")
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

    if not (rate > 0 and math.isfinite(rate)):
        raise ReplayError(f"--rate {rate}: must be a positive number")
    path = os.fspath(path)
    infos, tmap = _topic_map_for(path, topic_map)
    types = {t.topic: _norm_type(t.type_name) for t in infos}
    inputs = tmap.input_topics
    total = sum(t.message_count for t in infos if t.topic in inputs)
    truth_abs, _n, truth_err = truth_liftoff(path, tmap.truth) if tmap.truth else (None, 0, "")
    writer = _open_output(output, path, infos, inputs) if output is not None else None
    acc = _Accumulator(keep_series)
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
                acc.add(conv.margin_msg_to_evaluation(msg))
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
                [NODE_NAME, "--ros-args", "-p", "use_sim_time:=true", *tmap.node_remaps()]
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
        hb = _HeartbeatTimer(params.get("heartbeat_period_s", 1.0))
        sent = 0
        pending_ns: int | None = None  # stamp of the last input sent, until answered

        def answered() -> None:
            """Wait for the margin (and warning, on a level change) of the last input."""
            nonlocal pending_ns, unanswered
            if pending_ns is not None:
                due = pending_ns - 1000  # the node's float stamps round to ~0.2 us at 1.7e9 s
                done = wait_for(
                    lambda: state.answered_ns >= due and state.warning_ns >= state.transition_ns,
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
                    # the clock runs through gaps between inputs (see _HeartbeatTimer)
                    tick = (state.clock_ns // CLOCK_TICK_NS + 1) * CLOCK_TICK_NS
                    while tick < lg:
                        advance(tick)
                        tick += CLOCK_TICK_NS
                    if lg > state.clock_ns:
                        advance(lg)
                    else:
                        answered()
                    pubs[rm.topic].publish(rm.data)
                    stamp = _cdr_stamp_ns(rm.data)
                    pending_ns = stamp if stamp else lg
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


# -- command line -------------------------------------------------------------------------
class _Progress:
    """A one-line progress bar on a TTY (no dependency)."""

    def __init__(self, stream: TextIO, label: str) -> None:
        self.stream = stream
        self.label = label
        self.last = 0.0
        self.shown = False

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()  # display throttling only
        if now - self.last < 0.2 or total <= 0:
            return
        self.last = now
        frac = min(1.0, done / total)
        bar = "#" * int(frac * 30)
        self.stream.write(f"\r{self.label} [{bar:<30}] {frac:4.0%} {done}/{total} msgs")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * 79 + "\r")
            self.stream.flush()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Replay a recorded drive (rosbag2 MCAP) through the liftoff monitor: "
        "offline and deterministic (default), or live against a running "
        f"{NODE_NAME}.",
        epilog="Topics are auto-detected (the single TwistStamped topic is the speed, the "
        "single Imu topic gives yaw rate and roll, a DriveTruth topic is the truth); "
        "otherwise --topic-map speed=/vehicle/speed,yaw_rate=/trailer/imu,roll=/trailer/imu"
        ",truth=/truth.  Exit codes: 0 done, 2 bad input (file, topics, trailer), 130 "
        "interrupted.  --live: start the node first, e.g. "
        f"{NODE_NAME} --ros-args -p use_sim_time:=true -r speed:=/vehicle/speed "
        "-r yaw_rate:=/trailer/imu -r roll:=/trailer/imu",
    )
    p.add_argument("bag", help="rosbag2 .mcap file")
    p.add_argument(
        "--trailer",
        default=None,
        metavar="PRESET|FILE.toml|TABLE.json",
        help=f"trailer (default {DEFAULT_PRESET}); offline only",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="trailer field override (as liftoff-table)",
    )
    p.add_argument(
        "--param",
        dest="params",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="monitor parameter (as the node's -p NAME:=VALUE)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="OUT.mcap",
        help="write inputs, liftoff/margin and liftoff/warning here",
    )
    p.add_argument(
        "--topic-map",
        metavar="ROLE=TOPIC,...",
        help="roles: speed, yaw_rate, roll, imu (= yaw_rate and roll), truth (truth=none: ignore)",
    )
    p.add_argument("--plot", metavar="FILE.png", help="plot speed, roll and level over time")
    p.add_argument("--live", action="store_true", help="play into DDS against a running node")
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        metavar="X",
        help="--live: X times the recorded rate (default 1)",
    )
    p.add_argument(
        "--wait",
        type=float,
        default=10.0,
        metavar="S",
        help="--live: seconds to wait for the node (default 10)",
    )
    p.add_argument(
        "--heartbeat",
        type=float,
        default=1.0,
        metavar="S",
        help="offline: heartbeat period, as the node's heartbeat_period_s",
    )
    p.add_argument("--frame-id", default="base_link", help="offline: frame_id of the outputs")
    p.add_argument("--quiet", action="store_true", help="no summary, no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    return p


def _monitor_params(items: Sequence[str]) -> MonitorParams:
    known = {f.name: f for f in fields(MonitorParams)}
    defaults = MonitorParams()
    kw: dict[str, Any] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        name = name.strip()
        if not sep or name not in known:
            raise ReplayError(
                f"--param {item!r}: expected NAME=VALUE with NAME a monitor "
                "parameter (see liftoff_warning.monitor.MonitorParams)"
            )
        try:
            kw[name] = (int if isinstance(getattr(defaults, name), int) else float)(raw)
        except ValueError:
            raise ReplayError(f"--param {item!r}: not a number") from None
    params = MonitorParams(**kw)
    try:
        params.validate()
    except ValueError as exc:
        raise ReplayError(str(exc)) from None
    return params


def _fail(msg: str) -> int:
    print(f"{PROG}: error: {' '.join(msg.split())}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``liftoff-replay``; returns the exit code (2 for user errors)."""
    args = _parser().parse_args(argv)
    progress: _Progress | None = None
    try:
        if args.rate is not None and not args.live:
            raise ReplayError("--rate needs --live")
        if not Path(args.bag).is_file():
            raise ReplayError(f"{args.bag}: no such file")
        big = os.path.getsize(args.bag) >= PROGRESS_MIN_BYTES
        if sys.stderr.isatty() and big and not args.quiet:
            progress = _Progress(sys.stderr, PROG)
        if args.live:
            if args.trailer or args.overrides or args.params:
                print(
                    f"{PROG}: note: --trailer/--set/--param are ignored with --live (the "
                    "node's parameters apply)",
                    file=sys.stderr,
                )
            result = replay_live(
                args.bag,
                args.topic_map,
                args.output,
                rate=args.rate or 1.0,
                wait_s=args.wait,
                progress=progress,
            )
        else:
            from liftoff_warning.service import load_liftoff_table

            params = _monitor_params(args.params)
            loaded = load_liftoff_table(args.trailer or DEFAULT_PRESET, args.overrides)
            recorded = bag_custom_data(args.bag).get("trailer")
            if not args.trailer and recorded and recorded != DEFAULT_PRESET and not args.quiet:
                print(
                    f"{PROG}: note: the bag was made for trailer {recorded} (its rosbag2 "
                    f"custom_data); replaying on {DEFAULT_PRESET} (--trailer {recorded} to "
                    "match)",
                    file=sys.stderr,
                )
            if not args.heartbeat > 0:
                raise ReplayError("--heartbeat must be positive")
            result = replay_offline(
                args.bag,
                loaded.table,
                params,
                args.topic_map,
                args.output,
                heartbeat_period_s=args.heartbeat,
                frame_id=args.frame_id,
                trailer=f"{loaded.table.trailer.name} ({loaded.description})",
                keep_series=bool(args.plot),
                progress=progress,
            )
        if progress is not None:
            progress.close()
        if args.plot:
            plot_result(result, args.plot)
    except (ConfigError, ReplayError) as exc:
        if progress is not None:
            progress.close()
        return _fail(str(exc))
    except KeyboardInterrupt:
        if progress is not None:
            progress.close()
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    try:
        if args.json:
            print(json.dumps(result.to_dict(), indent=2, allow_nan=False))
        elif not args.quiet:
            print(result.text())
            if args.plot:
                print(f"  plot             {args.plot}")
    except BrokenPipeError:
        pass
    if result.error:
        processed = result.inputs_total
        return _fail(
            f"{result.error}; processed {processed} input messages read before the "
            "fault (summary" + (" and -o output" if args.output else "") + " cover them)"
        )
    return 0


def _repo_root() -> Path:
    here = Path(__file__).resolve().parents[1]
    return here if (here / "bags").is_dir() else Path.cwd()


def main_job(argv: Sequence[str] | None = None) -> int:
    """``liftoff-demo``: the README's main job.

    Replays the bundled drive ``bags/ramp-too-fast-loaded-left.mcap`` (or, if absent, the
    first bag in ``bags/``, saying so) on the default trailer twice: live, through a
    ``liftoff_warning_node`` process started here (``use_sim_time``, played at 4x), and
    offline through the same core; prints the node's summary, checks that both agree level
    for level, and writes ``out/demo-live.mcap``, ``out/demo.mcap`` and ``out/demo.png``.
    ``liftoff-demo --offline`` skips the live part.
    """
    import subprocess
    import tempfile

    args = list(argv or [])
    offline_only = "--offline" in args
    # A demo process and its node: DDS stays on this machine, on a domain of its own.
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 150))
    root = _repo_root()
    bags = root / "bags"
    bag = bags / DEMO_BAG
    if not bag.is_file():
        found = sorted(bags.glob("*.mcap")) if bags.is_dir() else []
        if not found:
            return _fail(
                f"no drive to replay: {bag} not found and {bags}/ has no .mcap (make bags)"
            )
        print(f"liftoff-demo: {DEMO_BAG} not found; replaying {found[0].name} instead")
        bag = found[0]
    out = root / "out"
    out.mkdir(exist_ok=True)
    rc = main([str(bag), "-o", str(out / "demo.mcap"), "--plot", str(out / "demo.png")])
    if offline_only or rc:
        return rc
    print("\nliftoff-demo: the same drive live through liftoff_warning_node (4x, sim time)")
    from liftoff_model import build_table, load_trailer

    tmap = resolve_topic_map(list_topics(bag), None)
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    with tempfile.TemporaryFile() as err:
        node = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "liftoff_warning.node",
                "--ros-args",
                "-p",
                "use_sim_time:=true",
                *tmap.node_remaps(),
            ],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=err,
        )
        try:
            live = replay_live(bag, tmap, out / "demo-live.mcap", rate=4.0, wait_s=30.0)
        except ReplayError as exc:
            return _fail(str(exc))
        finally:
            node.send_signal(signal.SIGINT)
            try:
                node.wait(timeout=10)
            except subprocess.TimeoutExpired:
                node.kill()
    print(live.text())
    offline = replay_offline(bag, build_table(load_trailer(DEFAULT_PRESET)))
    same = (
        live.series is not None
        and offline.series is not None
        and _levels_by_stamp(live) == _levels_by_stamp(offline)
    )
    print(
        f"liftoff-demo: node vs offline replay: {live.evaluations} vs {offline.evaluations}"
        f" evaluations, levels {'identical at every stamp' if same else 'DIFFER'}; "
        f"outputs in {out}/ (demo.png, demo.mcap, demo-live.mcap)"
    )
    return 0 if live.ok and same else 1


def _levels_by_stamp(result: ReplayResult) -> dict[int, int]:
    """Level after the last evaluation at each stamp (ns), excluding heartbeats."""
    ser = result.series
    assert ser is not None
    keep = ~ser.heartbeat
    stamps = np.round(ser.stamp_s[keep] * 1e9).astype(np.int64)
    return dict(zip(stamps.tolist(), ser.level[keep].tolist(), strict=True))


if __name__ == "__main__":
    sys.exit(main())

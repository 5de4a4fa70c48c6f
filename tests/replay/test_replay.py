"""Tests for liftoff_warning.replay: offline replay == the monitor, outputs, faults, CLI, live.

Bags are scripted here with BagWriter (steady turns and a ramp through the liftoff speed);
the ``bags/*.mcap`` drives, when present, are replayed too.  The live test starts the node
in a subprocess (loopback DDS on this run's domain, set by conftest) and compares it with
the offline replay of the same bag.
"""

from __future__ import annotations

import dataclasses
import json
import math
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import Writer

from liftoff_model import build_table, load_trailer
from liftoff_model.table import LiftoffTable
from liftoff_warning import replay
from liftoff_warning.bagio import BagWriter, DefinitionLibrary, iter_decoded, iter_raw, list_topics
from liftoff_warning.monitor import Level, LiftoffMonitor, MonitorParams
from liftoff_warning.replay import (
    ReplayError,
    TopicMap,
    parse_topic_map,
    replay_offline,
    resolve_topic_map,
)
from liftoff_warning.samples import quaternion_to_roll

REPO = Path(__file__).resolve().parents[2]
NS = 1_000_000_000
T0_NS = 1000 * NS
DT_NS = 10_000_000  # IMU 100 Hz, speed 50 Hz
SPEED, IMU, TRUTH = "/vehicle/speed", "/trailer/imu", "/truth"
NO_HEARTBEAT = 1e6  # s: a heartbeat period beyond every test bag

Profile = Callable[[float], tuple[float, float]]


def ramp(t: float) -> tuple[float, float]:
    """Straight 2 s at 14 m/s, into R = 80 m (clothoid 1 s), speeding up past liftoff, brake."""
    if t < 2.0:
        return 14.0, 0.0
    k = (1 / 80.0) * min(1.0, t - 2.0)
    v = 12.0 + 1.5 * (t - 2.0) if t < 9.0 else max(5.0, 22.5 - 4.0 * (t - 9.0))
    return v, k


def steady(v: float, radius: float) -> Profile:
    """A steady turn (radius > 0: left, < 0: right)."""
    return lambda t: (v, 1.0 / radius)


def _stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // NS, "nanosec": t_ns % NS}


def roll_to_quaternion(roll_rad: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a pure roll about x (REP 103)."""
    return (math.sin(roll_rad / 2.0), 0.0, 0.0, math.cos(roll_rad / 2.0))


def write_drive(
    path: Path,
    table: LiftoffTable,
    profile: Profile = ramp,
    seconds: float = 14.0,
    *,
    imu_topics: tuple[str, ...] = (IMU,),
    truth: bool = True,
    gap: tuple[float, float] | None = None,
    speed_override: dict[int, float] | None = None,
    duplicate_speed_at: tuple[int, ...] = (),
    chunk_size: int = 768 * 1024,
    extra_twist: bool = False,
) -> list[tuple[str, int, float, float, float]]:
    """Write a drive (speed 50 Hz, IMU 100 Hz, truth 50 Hz; stamp = log time from 1000 s).

    Returns what the monitor should see: ``(kind, log_ns, speed or yaw rate, yaw, roll)``.
    """
    written: list[tuple[str, int, float, float, float]] = []
    speed_override = speed_override or {}
    with BagWriter(path, chunk_size=chunk_size) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped")
        for t in imu_topics:
            w.add_topic(t, "sensor_msgs/msg/Imu")
        if truth:
            w.add_topic(TRUTH, "liftoff_msgs/msg/DriveTruth", "reliable")
        if extra_twist:
            w.add_topic("/cmd_vel_stamped", "geometry_msgs/msg/TwistStamped")
        for i in range(round(seconds * 100)):
            t = i * DT_NS * 1e-9
            if gap and gap[0] <= t < gap[1]:
                continue
            tn = T0_NS + i * DT_NS
            v, k = profile(t)
            roll = 0.033 * v * v * k  # about the loaded trailer's roll per lateral accel
            head = {"stamp": _stamp(tn), "frame_id": "base_link"}
            if i % 2 == 0:
                vs = speed_override.get(i, v)
                for _ in range(2 if i in duplicate_speed_at else 1):
                    w.write(SPEED, {"header": head, "twist": {"linear": {"x": vs}}}, tn)
                    written.append(("speed", tn, vs, math.nan, math.nan))
                if extra_twist:
                    w.write("/cmd_vel_stamped", {"header": head}, tn)
            x, y, z, qw = roll_to_quaternion(roll)
            imu = {
                "header": head,
                "orientation": {"x": x, "y": y, "z": z, "w": qw},
                "angular_velocity": {"z": v * k},
            }
            if len(imu_topics) == 1:
                w.write(imu_topics[0], imu, tn)
                written.append(("imu", tn, v * k, v * k, roll))
            else:
                w.write(imu_topics[0], imu, tn)
                written.append(("yaw_rate", tn, v * k, v * k, math.nan))
                w.write(imu_topics[1], imu, tn)
                written.append(("roll", tn, math.nan, math.nan, roll))
            if truth and i % 2 == 0:
                lk = table.lookup(k)
                lifted = bool(k and v >= lk.speed_mps)
                w.write(
                    TRUTH,
                    {
                        "header": head,
                        "speed": v,
                        "yaw_rate": v * k,
                        "curvature": k,
                        "lateral_accel": v * v * k,
                        "roll": roll,
                        "lifted": lifted,
                        "inner_wheel_load": -10.0 if lifted else 5000.0,
                    },
                    tn,
                )
    return written


def direct_monitor(table: LiftoffTable, written, params: MonitorParams | None = None):
    """The same samples straight into a LiftoffMonitor (no bag, no replay)."""
    m = LiftoffMonitor(table, params)
    m.check(0.0)
    out = []
    for kind, tn, a, _b, roll_in in written:
        roll = quaternion_to_roll(*roll_to_quaternion(roll_in))  # via the message
        sec, nsec = divmod(tn, NS)
        t = sec + nsec * 1e-9
        if kind == "speed":
            out.append(m.on_speed(t, a))
        elif kind == "imu":
            out.append(m.on_imu(t, a, roll))
        elif kind == "yaw_rate":
            out.append(m.on_yaw_rate(t, a))
        else:
            out.append(m.on_roll(t, roll))
    return out


@pytest.fixture(scope="module")
def table() -> LiftoffTable:
    return build_table(load_trailer("thesis-loaded"))


@pytest.fixture(scope="module")
def ramp_bag(tmp_path_factory: pytest.TempPathFactory, table: LiftoffTable) -> Path:
    p = tmp_path_factory.mktemp("ramp") / "ramp.mcap"
    write_drive(p, table, chunk_size=16 * 1024)
    return p


@pytest.fixture(scope="module")
def ramp_result(ramp_bag: Path, table: LiftoffTable, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("ramp-out") / "out.mcap"
    return replay_offline(ramp_bag, table, output=out)


# -- topic map ------------------------------------------------------------------------
def test_parse_topic_map() -> None:
    assert parse_topic_map("speed=/a, yaw_rate=/b,roll=/c") == {
        "speed": "/a",
        "yaw_rate": "/b",
        "roll": "/c",
    }
    assert parse_topic_map("imu=/b,truth=none") == {"yaw_rate": "/b", "roll": "/b", "truth": "none"}
    assert parse_topic_map(None) == {}
    for bad in ("speed", "steer=/x", "speed="):
        with pytest.raises(ReplayError):
            parse_topic_map(bad)


def test_auto_detect_and_explicit_map(ramp_bag: Path, table: LiftoffTable, tmp_path) -> None:
    infos = list_topics(ramp_bag)
    assert resolve_topic_map(infos) == TopicMap(SPEED, IMU, IMU, TRUTH)
    assert resolve_topic_map(infos, {"truth": "none"}).truth is None
    two = tmp_path / "two.mcap"
    write_drive(two, table, seconds=1.0, imu_topics=("/imu/yaw", "/imu/roll"), extra_twist=True)
    infos2 = list_topics(two)
    # two TwistStamped topics, one named like the role: the name decides (issue 8, defect 3);
    # /imu/roll is named like the roll, the other Imu topic is left for the yaw rate
    assert resolve_topic_map(infos2) == TopicMap(SPEED, "/imu/yaw", "/imu/roll", TRUTH)
    unnamed = [
        dataclasses.replace(i, topic="/imu/other") if i.topic == "/imu/roll" else i for i in infos2
    ]
    with pytest.raises(ReplayError, match="2 sensor_msgs/msg/Imu topics could be yaw_rate"):
        resolve_topic_map(unnamed, {"speed": SPEED})
    tm = resolve_topic_map(
        infos2, parse_topic_map("speed=/vehicle/speed,yaw_rate=/imu/yaw,roll=/imu/roll")
    )
    assert not tm.shared_imu and tm.reader_roles() == {
        "speed": SPEED,
        "yaw_rate": "/imu/yaw",
        "roll": "/imu/roll",
    }
    # only one of yaw_rate/roll given: the other uses the same topic
    assert resolve_topic_map(infos2, {"speed": SPEED, "roll": "/imu/roll"}).shared_imu
    with pytest.raises(
        ReplayError,
        match=r"topic '/nope' \(speed\) not in bag; it has: "
        r"/cmd_vel_stamped \(geometry_msgs/msg/TwistStamped, 50 msgs\)",
    ):
        resolve_topic_map(infos2, {"speed": "/nope"})
    with pytest.raises(ReplayError, match="has type sensor_msgs/msg/Imu, speed needs"):
        resolve_topic_map(infos2, {"speed": "/imu/yaw"})


def _infos(*pairs: tuple[str, str]) -> list:
    from liftoff_warning.bagio import TopicInfo

    return [TopicInfo(t, ty, 10, "cdr", "ros2msg", "", "", "sensor") for t, ty in pairs]


TW, IM = "geometry_msgs/msg/TwistStamped", "sensor_msgs/msg/Imu"


def test_topics_named_like_the_node_inputs_need_no_map() -> None:
    """Defect 3 of issue 8: /speed, /yaw_rate, /roll (the node's own input names)."""
    infos = _infos(("/speed", TW), ("/yaw_rate", IM), ("/roll", IM), ("/cmd", TW))
    assert resolve_topic_map(infos) == TopicMap("/speed", "/yaw_rate", "/roll", None)
    # 'imu' names both IMU roles; the namespace does not matter
    infos = _infos(("/truck/speed", TW), ("/trailer/imu", IM), ("/cab/imu_raw", IM))
    assert resolve_topic_map(infos) == TopicMap("/truck/speed", "/trailer/imu", "/trailer/imu")
    # only the roll named: yaw rate takes the one Imu topic left, or shares the roll's
    infos = _infos(("/v", TW), ("/x/roll", IM), ("/y", IM))
    assert resolve_topic_map(infos) == TopicMap("/v", "/y", "/x/roll")
    assert resolve_topic_map(_infos(("/v", TW), ("/x/roll", IM))).shared_imu
    # a name of the wrong type does not count
    infos = _infos(("/speed", IM), ("/v", TW))
    assert resolve_topic_map(infos) == TopicMap("/v", "/speed", "/speed")


def test_two_topics_named_like_a_role_are_an_error_listing_them() -> None:
    infos = _infos(("/a/speed", TW), ("/b/speed", TW), ("/imu", IM))
    with pytest.raises(
        ReplayError, match=r"2 .*TwistStamped topics are named 'speed'.*/a/speed, /b/speed"
    ):
        resolve_topic_map(infos)
    infos = _infos(("/s", TW), ("/a/imu", IM), ("/b/imu", IM))
    with pytest.raises(ReplayError, match=r"named 'imu' and could be yaw_rate \(/a/imu, /b/imu\)"):
        resolve_topic_map(infos)


def test_cli_named_topics_exit_2_when_ambiguous(tmp_path, table: LiftoffTable, capsys) -> None:
    bag = tmp_path / "amb.mcap"
    write_drive(bag, table, seconds=1.0, imu_topics=("/a/imu", "/b/imu"))
    assert replay.main([str(bag)]) == 2
    err = capsys.readouterr().err
    assert "/a/imu, /b/imu" in err and "Traceback" not in err


# -- offline replay ---------------------------------------------------------------------
def test_offline_equals_the_monitor_fed_directly(tmp_path, table: LiftoffTable) -> None:
    bag = tmp_path / "d.mcap"
    written = write_drive(bag, table, chunk_size=8 * 1024)
    res = replay_offline(bag, table, heartbeat_period_s=NO_HEARTBEAT)
    want = direct_monitor(table, written)
    s = res.series
    assert s is not None and len(s) == len(want) == res.evaluations == res.inputs_total
    np.testing.assert_array_equal(s.stamp_s, [e.stamp_s for e in want])
    np.testing.assert_array_equal(s.level, [int(e.level) for e in want])
    np.testing.assert_array_equal(s.speed_ratio, [e.speed_ratio for e in want])
    np.testing.assert_array_equal(s.roll_ratio, [e.roll_ratio for e in want])
    assert res.inputs == {SPEED: 700, IMU: 1400}
    assert res.rejected == {"speed": {}, "yaw_rate": {}, "roll": {}}


def test_offline_separate_yaw_and_roll_topics(tmp_path, table: LiftoffTable) -> None:
    bag = tmp_path / "sep.mcap"
    written = write_drive(bag, table, seconds=6.0, imu_topics=("/imu/yaw", "/imu/roll"))
    tm = "speed=/vehicle/speed,yaw_rate=/imu/yaw,roll=/imu/roll"
    res = replay_offline(bag, table, topic_map=tm, heartbeat_period_s=NO_HEARTBEAT)
    want = direct_monitor(table, written)
    assert res.series is not None
    np.testing.assert_array_equal(res.series.level, [int(e.level) for e in want])
    assert res.inputs == {SPEED: 300, "/imu/yaw": 600, "/imu/roll": 600}


def test_ramp_summary(ramp_result, table: LiftoffTable) -> None:
    r = ramp_result
    assert r.ok and r.mode == "offline" and r.trailer == "thesis-loaded"
    assert r.topics == TopicMap(SPEED, IMU, IMU, TRUTH)
    assert r.start_stamp_s == pytest.approx(1000.0) and r.duration_s == pytest.approx(13.99)
    first = r.first_level_s
    assert first["ADVISORY"] <= first["WARNING"] <= first["CRITICAL"] < r.truth_liftoff_s
    # truth: speed reaches the liftoff speed at R = 80 m during the ramp
    v_lift = table.lookup(1 / 80.0).speed_mps
    assert r.truth_liftoff_s == pytest.approx(2.0 + (v_lift - 12.0) / 1.5, abs=0.03)
    for name in ("ADVISORY", "WARNING", "CRITICAL"):
        assert r.lead_time_s[name] == pytest.approx(r.truth_liftoff_s - first[name])
        assert r.lead_time_s[name] > 1.5
    assert sum(r.time_in_level_s.values()) == pytest.approx(r.duration_s)
    assert r.unavailable_s == 0.0  # speed and IMU both at 1000.00 s
    assert r.series is not None and r.series.level[0] == Level.UNAVAILABLE
    assert r.max_speed_ratio.value > 1.2 and r.min_speed_margin.value < 0.0
    assert r.min_time_to_liftoff.value == 0.0
    assert r.max_roll_ratio.value > 1.0
    s = r.series
    assert s is not None and int(s.level[-1]) == Level.OK  # braked back below the margins


def test_summary_text_and_json(ramp_result) -> None:
    text = ramp_result.text()
    for needle in (
        "trailer          thesis-loaded",
        "inputs read      /vehicle/speed 700 (speed), /trailer/imu 1400 (yaw_rate + roll)",
        "inputs rejected  none",
        "first CRITICAL",
        "lead time",
        "truth liftoff    at",
        "UNAVAILABLE",
        "time in level    OK",
    ):
        assert needle in text
    d = json.loads(json.dumps(ramp_result.to_dict(), allow_nan=False))
    assert d["first_level_s"]["CRITICAL"] == ramp_result.first_level_s["CRITICAL"]
    assert d["truth_liftoff"].startswith("at ")
    assert d["topics"]["speed"] == SPEED and "series" not in d


def test_output_bag_is_what_the_node_publishes(ramp_bag: Path, ramp_result) -> None:
    r = ramp_result
    out = Path(r.output)
    counts = {t.topic: t.message_count for t in list_topics(out)}
    assert counts == {
        SPEED: 700,
        IMU: 1400,
        TRUTH: 700,
        replay.MARGIN_TOPIC: r.evaluations,
        replay.WARNING_TOPIC: r.warnings_written,
    }
    # inputs and truth: the recorded CDR, unchanged, in the same order
    src = [(m.topic, m.log_time_ns, m.data) for m in iter_raw(ramp_bag)]
    got = [(m.topic, m.log_time_ns, m.data) for m in iter_raw(out, [SPEED, IMU, TRUTH])]
    assert got == src
    # margins: one per evaluation, equal to conversions' message of the same evaluation
    margins = [m.message for m in iter_decoded(out, [replay.MARGIN_TOPIC])]
    assert r.series is not None and len(margins) == len(r.series)
    assert [m.level for m in margins] == r.series.level.tolist()
    ns = [m.header.stamp.sec * NS + m.header.stamp.nanosec for m in margins]
    assert ns == [round(t * NS) for t in r.series.stamp_s]
    np.testing.assert_array_equal([m.speed_ratio for m in margins], r.series.speed_ratio)
    # warnings: the start-up one, every level change, and the heartbeats: 1000 s twice (the
    # timer, created at sim time 0, catches up to the clock's jump and lands on it), 1001 ..
    warn = list(iter_decoded(out, [replay.WARNING_TOPIC]))
    changes = int(np.count_nonzero(np.diff(r.series.level.astype(int))))
    assert len(warn) == r.warnings_written == 1 + 15 + changes
    assert warn[0].message.level == Level.UNAVAILABLE
    assert warn[-1].message.level == Level.OK
    assert [w.log_time_ns for w in warn] == sorted(w.log_time_ns for w in warn)


def test_deterministic(tmp_path, ramp_bag: Path, table: LiftoffTable) -> None:
    a = replay_offline(ramp_bag, table, output=tmp_path / "a" / "out.mcap")
    b = replay_offline(ramp_bag, table, output=tmp_path / "b" / "out.mcap")
    assert (tmp_path / "a" / "out.mcap").read_bytes() == (tmp_path / "b" / "out.mcap").read_bytes()
    assert a.to_dict() | {"output": None} == b.to_dict() | {"output": None}


def test_heartbeat_sees_silent_inputs(tmp_path, table: LiftoffTable) -> None:
    """All inputs silent 4.0 .. 6.5 s: the heartbeat at 5 s (bag time) flags UNAVAILABLE."""
    bag = tmp_path / "gap.mcap"
    write_drive(bag, table, steady(12.0, 150.0), seconds=9.0, gap=(4.0, 6.5))
    r = replay_offline(bag, table)
    s = r.series
    assert s is not None and r.heartbeat_changes == 1
    i = int(np.flatnonzero(s.heartbeat)[0])
    assert s.stamp_s[i] == pytest.approx(1005.0) and s.level[i] == Level.UNAVAILABLE
    assert r.unavailable_s == pytest.approx(1.5, abs=0.03)  # 5.0 .. 6.5 s
    assert r.first_level_s["ADVISORY"] is None
    quiet = replay_offline(bag, table, heartbeat_period_s=NO_HEARTBEAT)
    assert quiet.heartbeat_changes == 0 and quiet.unavailable_s < r.unavailable_s


def test_rejected_inputs_counted_by_reason(tmp_path, table: LiftoffTable) -> None:
    bag = tmp_path / "rej.mcap"
    write_drive(
        bag,
        table,
        steady(10.0, 200.0),
        seconds=3.0,
        truth=False,
        speed_override={100: 250.0, 102: math.nan, 104: -30.0},
        duplicate_speed_at=(150,),
    )
    r = replay_offline(bag, table)
    assert r.rejected == {
        "speed": {"implausible value": 2, "value is not finite": 1, "duplicated stamp": 1},
        "yaw_rate": {},
        "roll": {},
    }
    assert (
        "inputs rejected  speed 4 (implausible value: 2, value is not finite: 1, duplicated "
        "stamp: 1)" in r.text()
    )
    assert r.truth_topic is None and "no truth topic" in r.text()


def test_no_liftoff_in_truth(tmp_path, table: LiftoffTable) -> None:
    bag = tmp_path / "slow.mcap"
    write_drive(bag, table, steady(8.0, 120.0), seconds=3.0)
    r = replay_offline(bag, table)
    assert r.truth_liftoff_s is None and r.truth_text() == "no liftoff in truth"
    assert r.lead_time_s == {"ADVISORY": None, "WARNING": None, "CRITICAL": None}
    assert r.time_in_level_s["OK"] > 2.5


def test_right_turn_and_plot(tmp_path, table: LiftoffTable) -> None:
    bag = tmp_path / "right.mcap"
    write_drive(bag, table, steady(16.0, -90.0), seconds=4.0)
    r = replay_offline(bag, table)
    assert r.max_speed_ratio.value > 0.8 and r.first_level_s["WARNING"] is not None
    replay.plot_result(r, tmp_path / "p" / "right.png")
    assert (tmp_path / "p" / "right.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- faults -----------------------------------------------------------------------------
def test_truncated_bag_processes_everything_before_the_fault(
    tmp_path, ramp_bag: Path, table: LiftoffTable
) -> None:
    data = ramp_bag.read_bytes()
    bad = tmp_path / "trunc.mcap"
    bad.write_bytes(data[: int(len(data) * 0.6)])
    out = tmp_path / "trunc-out.mcap"
    r = replay_offline(bad, table, output=out)
    assert not r.ok and "truncated" in r.error and str(bad) in r.error
    assert 0 < r.inputs_total < 2100 and r.evaluations == r.inputs_total
    counts = {t.topic: t.message_count for t in list_topics(out)}
    assert counts[replay.MARGIN_TOPIC] == r.evaluations
    assert counts[SPEED] + counts[IMU] == r.inputs_total
    full = replay_offline(ramp_bag, table)
    assert full.series is not None and r.series is not None
    n = len(r.series)
    np.testing.assert_array_equal(r.series.level, full.series.level[:n])


def _bag_with_bad_twist_schema(path: Path) -> None:
    lib = DefinitionLibrary()
    imu = lib.get("sensor_msgs/msg/Imu")
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        s1 = w.register_schema("geometry_msgs/msg/TwistStamped", "ros2msg", b"float64 speed\n")
        s2 = w.register_schema(imu.type_name, "ros2msg", imu.text.encode())
        c1 = w.register_channel(SPEED, "cdr", s1)
        c2 = w.register_channel(IMU, "cdr", s2)
        w.add_message(c1, 1, b"\x00\x01\x00\x00" + bytes(8), 1)
        w.add_message(c2, 1, b"\x00\x01\x00\x00" + bytes(300), 1)
        w.finish()


def _run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = replay.main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_cli_errors_are_one_line_exit_2(tmp_path, ramp_bag: Path, capsys) -> None:
    data = ramp_bag.read_bytes()
    trunc = tmp_path / "t.mcap"
    trunc.write_bytes(data[: len(data) // 2])
    corrupt = tmp_path / "c.mcap"
    b = bytearray(data)
    b[len(b) // 2] ^= 0xFF
    corrupt.write_bytes(bytes(b))
    schema = tmp_path / "s.mcap"
    _bag_with_bad_twist_schema(schema)
    notmcap = tmp_path / "n.mcap"
    notmcap.write_bytes(b"hello world, not a bag")
    cases = [
        (
            (str(trunc), "-o", str(tmp_path / "t-out.mcap")),
            rf"^{PROG_ERR}{trunc}: truncated.*; processed \d+ input messages read before the "
            r"fault \(summary and -o output cover them\)$",
        ),
        ((str(corrupt),), rf"^{PROG_ERR}{corrupt}: .*(CRC|corrupt).*; processed \d+ input"),
        (
            (str(schema),),
            rf"^{PROG_ERR}{schema}: topic '/vehicle/speed' \(role 'speed'\): "
            r"schema .* does not match",
        ),
        ((str(notmcap),), rf"^{PROG_ERR}{notmcap}: "),
        ((str(tmp_path / "missing.mcap"),), rf"^{PROG_ERR}.*missing.mcap: no such file$"),
        (
            (str(ramp_bag), "--topic-map", "speed=/nope"),
            rf"^{PROG_ERR}topic '/nope' \(speed\) "
            r"not in bag; it has: /trailer/imu \(sensor_msgs/msg/Imu, 1400 msgs\); ",
        ),
        ((str(ramp_bag), "--trailer", "no-such-trailer"), rf"^{PROG_ERR}.*no-such-trailer"),
        ((str(ramp_bag), "--set", "T=-3in"), rf"^{PROG_ERR}.*T"),
        (
            (str(ramp_bag), "--param", "advisory_speed_ratio=5"),
            rf"^{PROG_ERR}advisory_speed_ratio = 5.0: allowed range",
        ),
        ((str(ramp_bag), "--rate", "2"), rf"^{PROG_ERR}--rate needs --live$"),
        ((str(ramp_bag), "-o", str(ramp_bag)), rf"^{PROG_ERR}-o .*refusing to overwrite"),
    ]
    import re

    for argv, pattern in cases:
        rc, out, err = _run_cli(capsys, *argv, "--quiet")
        assert rc == 2, (argv, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1, (argv, err)
        assert re.match(pattern, lines[0]), (argv, lines[0])
        assert "Traceback" not in err and out == ""
    # the truncated bag's output holds what was processed
    counts = {t.topic: t.message_count for t in list_topics(tmp_path / "t-out.mcap")}
    assert counts[replay.MARGIN_TOPIC] == counts[SPEED] + counts[IMU] > 0


PROG_ERR = "liftoff-replay: error: "


def test_cli_summary_json_plot(tmp_path, ramp_bag: Path, capsys) -> None:
    rc, out, err = _run_cli(
        capsys, str(ramp_bag), "--plot", str(tmp_path / "r.png"), "-o", str(tmp_path / "r.mcap")
    )
    assert rc == 0 and err == ""
    assert out.startswith(f"liftoff-replay (offline): {ramp_bag}\n")
    assert "thesis-loaded (preset thesis-loaded)" in out and "plot " in out
    assert (tmp_path / "r.png").stat().st_size > 10_000
    rc, out, err = _run_cli(
        capsys,
        str(ramp_bag),
        "--json",
        "--trailer",
        "thesis-unloaded",
        "--set",
        "W_C=30000lbf",
        "--param",
        "hold_time_s=0.5",
    )
    assert rc == 0
    d = json.loads(out)
    assert d["trailer"].startswith("thesis-unloaded") and d["evaluations"] == 2100
    rc, out, err = _run_cli(capsys, str(ramp_bag), "--quiet")
    assert (rc, out, err) == (0, "", "")


def test_cli_subprocess_no_traceback(tmp_path) -> None:
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x01" * 40)
    p = subprocess.run(
        [sys.executable, "-m", "liftoff_warning.replay", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=REPO,
    )
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and p.stderr.startswith(f"{PROG_ERR}{bad}: ")


def test_main_job(tmp_path, ramp_bag: Path, monkeypatch, capsys) -> None:
    (tmp_path / "bags").mkdir()
    from liftoff_warning.tools import demo

    monkeypatch.setattr(demo, "_repo_root", lambda: tmp_path)
    assert demo.main([]) == 2
    assert "no drive to replay" in capsys.readouterr().err
    (tmp_path / "bags" / "other-drive.mcap").write_bytes(ramp_bag.read_bytes())
    assert demo.main([]) == 0
    out = capsys.readouterr().out
    assert "ramp-too-fast-loaded-left.mcap not found; replaying other-drive.mcap" in out
    assert "first CRITICAL" in out
    assert (tmp_path / "out" / "demo.png").is_file()
    assert {t.topic for t in list_topics(tmp_path / "out" / "demo.mcap")} >= {
        replay.MARGIN_TOPIC,
        replay.WARNING_TOPIC,
        SPEED,
        IMU,
    }


def test_progress_bar_only_on_a_tty(tmp_path, ramp_bag: Path, table, monkeypatch, capsys) -> None:
    import io

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    stream = Tty()
    from liftoff_warning.replay import cli

    bar = cli._Progress(stream, "x")
    bar.last = -1e9
    bar(50, 200)
    assert "[#######" in stream.getvalue() and "25% 50/200 msgs" in stream.getvalue()
    bar.close()
    assert stream.getvalue().endswith("\r")
    calls: list[tuple[int, int]] = []
    replay_offline(ramp_bag, table, progress=lambda d, t: calls.append((d, t)))
    assert calls and calls[-1] == (2100, 2100)
    # the CLI shows it only for big files on a TTY, never with --quiet
    monkeypatch.setattr(cli, "PROGRESS_MIN_BYTES", 1)
    monkeypatch.setattr(sys, "stderr", Tty())
    assert replay.main([str(ramp_bag), "--quiet"]) == 0
    assert sys.stderr.getvalue() == ""
    assert replay.main([str(ramp_bag)]) == 0
    assert "liftoff-replay [" in sys.stderr.getvalue()


def test_levels_by_stamp_keeps_the_heartbeats_level_changes(tmp_path, table) -> None:
    """The node publishes a heartbeat's level change as margins, so the map a live replay is
    compared by (``liftoff-demo``, the differential test) holds it: inputs silent for 2.5 s
    go UNAVAILABLE at heartbeat stamps, which the map keeps (a demo once left them out and
    called an identical live run different)."""
    bag = tmp_path / "gap.mcap"
    write_drive(bag, table, steady(12.0, 150.0), seconds=9.0, gap=(4.0, 6.5))
    ser = replay_offline(bag, table).series
    assert ser is not None
    beats = np.flatnonzero(ser.heartbeat)
    assert beats.size > 0
    by_stamp = ser.levels_by_stamp()
    assert len(by_stamp) == len(np.unique(np.round(ser.stamp_s * 1e9)))
    got = {by_stamp[round(float(ser.stamp_s[i]) * 1e9)] for i in beats}
    assert Level.UNAVAILABLE in got


# -- recorded drives in bags/ ---------------------------------------------------------------
BAGS = sorted((REPO / "bags").glob("*.mcap"))


@pytest.mark.parametrize("bag", BAGS, ids=[b.stem for b in BAGS])
def test_recorded_drive(bag: Path, tmp_path) -> None:
    """Every bundled drive replays cleanly; bags/README.md's expectations hold."""
    meta = replay.bag_custom_data(bag)
    table = build_table(load_trailer(meta.get("trailer", "thesis-loaded")))
    r = replay_offline(bag, table, output=tmp_path / "out.mcap")
    assert r.ok, r.error
    assert r.evaluations == r.inputs_total + r.heartbeat_changes > 0
    assert sum(r.time_in_level_s.values()) == pytest.approx(r.duration_s)
    assert r.truth_topic is not None
    assert r.series is not None and np.all(np.diff(r.series.stamp_s) >= 0)
    counts = {t.topic: t.message_count for t in list_topics(tmp_path / "out.mcap")}
    assert counts[replay.MARGIN_TOPIC] == r.evaluations
    assert r.text()
    liftoff = meta.get("liftoff_time_s", "none")
    if liftoff != "none":  # "liftoff: must reach WARNING >= 2.5 s before it"
        assert r.truth_liftoff_s == pytest.approx(float(liftoff), abs=0.02)
        assert r.lead_time_s["WARNING"] >= 2.5
    elif "peak_lateral_accel_ratio" in meta:
        assert r.truth_liftoff_s is None
        if float(meta["peak_lateral_accel_ratio"]) < 0.5:  # "benign: no WARNING/CRITICAL"
            assert r.first_level_s["WARNING"] is None, r.text()
        else:  # "near miss: warnings expected, no liftoff"
            assert r.first_level_s["ADVISORY"] is not None, r.text()


def test_bag_custom_data(tmp_path, ramp_bag: Path) -> None:
    assert replay.bag_custom_data(ramp_bag) == {}
    p = tmp_path / "cd.mcap"
    with BagWriter(p, custom_data={"trailer": "thesis-unloaded", "seed": "12"}) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped")
    assert replay.bag_custom_data(p) == {"trailer": "thesis-unloaded", "seed": "12"}
    (tmp_path / "junk.mcap").write_bytes(b"junk")
    assert replay.bag_custom_data(tmp_path / "junk.mcap") == {}


# -- live -----------------------------------------------------------------------------------
NODE_PY = REPO / "liftoff_warning" / "node.py"


@pytest.mark.ros
@pytest.mark.skipif(not NODE_PY.is_file(), reason="liftoff_warning/node.py not written yet")
@pytest.mark.parametrize("drive", ["ramp", "sensor-gap"])
def test_live_replay_matches_offline(
    drive: str, tmp_path, ramp_bag: Path, table: LiftoffTable, monkeypatch
) -> None:
    """Node in a subprocess, bag played live at 4x: the same margins as offline.

    Tolerance: none on levels, counts or stamps (stamps compared rounded to ns, as they
    travel in the header).  Where two evaluations share a stamp (speed and IMU at the same
    instant), the level after the last one is compared.  This holds because replay_live
    moves /clock on only after the node has answered the previous input (and fired the
    heartbeats the clock step implies); without that flow control, the node's heartbeat
    could run ahead of queued inputs and restamp them.  ``sensor-gap`` has all inputs
    silent for 2.5 s, so the node's heartbeat (on /clock, bag time) must flag UNAVAILABLE
    exactly where the offline model says.
    """
    from node_helpers import FASTDDS_PROFILE, NodeProcess

    if drive == "ramp":
        bag = ramp_bag
    else:
        bag = tmp_path / "gap.mcap"
        write_drive(bag, table, steady(12.0, 150.0), seconds=9.0, gap=(4.0, 6.5))
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    args = ["-p", "use_sim_time:=true", "-p", "trailer:=thesis-loaded"]
    node = NodeProcess([*args, *TopicMap(SPEED, IMU, IMU).node_remaps()])
    try:
        live = replay.replay_live(bag, output=tmp_path / "live.mcap", rate=4.0, wait_s=30.0)
    finally:
        assert node.stop(signal.SIGINT) == 0, node.stderr
    offline = replay_offline(bag, table)
    assert live.ok, live.error
    assert live.inputs_unanswered == 0
    assert live.mode == "live" and live.trailer.startswith("thesis-loaded")
    assert live.inputs == offline.inputs
    lo, off = live.series, offline.series
    assert lo is not None and off is not None

    # the map liftoff-demo compares too (heartbeat level changes included)
    want, got = off.levels_by_stamp(), lo.levels_by_stamp()
    missing = sorted(set(want) - set(got))
    assert not missing, f"{len(missing)} offline stamps not in the live margins: {missing[:5]}"
    diff = [(t, want[t], got[t]) for t in want if want[t] != got[t]]
    assert not diff, f"{len(diff)} stamps with other levels live: {diff[:5]}"
    assert live.evaluations == offline.evaluations
    # live stamps went through the header (ns): compare times to 1 us
    assert live.first_level_s == pytest.approx(offline.first_level_s, abs=1e-6)
    assert live.truth_liftoff_s == pytest.approx(offline.truth_liftoff_s, abs=1e-6)
    assert live.time_in_level_s == pytest.approx(offline.time_in_level_s, abs=1e-6)
    counts = {t.topic: t.message_count for t in list_topics(tmp_path / "live.mcap")}
    assert counts[SPEED] == offline.inputs[SPEED] and counts[IMU] == offline.inputs[IMU]
    assert counts[replay.MARGIN_TOPIC] == live.evaluations


@pytest.mark.ros
def test_live_without_a_node_is_a_clear_error(ramp_bag: Path, capsys) -> None:
    rc = replay.main(
        [
            str(ramp_bag),
            "--live",
            "--wait",
            "0.5",
            "--topic-map",
            "speed=/vehicle/speed,imu=/trailer/imu",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert err[0].startswith(
        f"{PROG_ERR}no liftoff node matched within 0.5 s (no subscriber "
        "on /vehicle/speed; no subscriber on /trailer/imu; "
    )
    assert err[0].endswith(
        "with: liftoff_warning_node --ros-args -p use_sim_time:=true -r "
        "speed:=/vehicle/speed -r yaw_rate:=/trailer/imu -r "
        "roll:=/trailer/imu"
    )


@pytest.mark.parametrize("bag", BAGS, ids=lambda p: p.stem)
def test_fast_truth_scan_equals_full_decode(bag):
    from liftoff_warning.replay.truth import _truth_liftoff_decoded, truth_liftoff

    assert truth_liftoff(bag, "/truth") == _truth_liftoff_decoded(bag, "/truth")


def test_level_changes_carry_the_monitor_reason_codes(ramp_bag: Path, table: LiftoffTable) -> None:
    """Every level change is in the result with its code and text (nothing re-derived)."""
    from liftoff_warning.reasons import Reason

    r = replay_offline(ramp_bag, table)
    s = r.series
    assert s is not None and r.level_changes
    changes = np.flatnonzero(np.diff(s.level.astype(np.int16))) + 1
    assert [c.index for c in r.level_changes] == changes.tolist()
    for c in r.level_changes:
        assert c.level == Level(int(s.level[c.index])).name
        assert set(c.reason_names) == set(Reason(c.reason_code).names)
        if c.level == "UNAVAILABLE":
            assert c.reason_code & (
                Reason.WAITING_FOR_INPUT
                | Reason.INPUT_FAULT
                | Reason.INPUT_STALE
                | Reason.WARMING_UP
            )
        elif c.level in ("ADVISORY", "WARNING", "CRITICAL") and not c.reason_code & Reason.HOLDING:
            assert c.reason_code & (
                Reason.SPEED_RATIO | Reason.ROLL_RATIO | Reason.TIME_TO_LIFTOFF | Reason.ROLL_EXCESS
            ), c
    assert (
        json.loads(json.dumps(r.to_dict()))["level_changes"][0]["level"] == r.level_changes[0].level
    )


def test_axle_load_topic_rules() -> None:
    """The calibration's optional axle-load input: found by name, given, or refused."""
    infos = _infos(
        ("/vehicle/speed", "geometry_msgs/msg/TwistStamped"),
        ("/trailer/imu", "sensor_msgs/msg/Imu"),
        ("/trailer/axle_load", "geometry_msgs/msg/WrenchStamped"),
        ("/tractor/wrench", "geometry_msgs/msg/WrenchStamped"),
    )
    # calibration off: never an input, even when the bag has one
    assert resolve_topic_map(infos).axle_load is None
    # on: by name only (another WrenchStamped is not taken by type), optional
    m = resolve_topic_map(infos, axle_load=True)
    assert m.axle_load == "/trailer/axle_load"
    assert m.reader_roles()["axle_load"] == "/trailer/axle_load"
    assert m.node_remaps()[-2:] == ["-r", "axle_load:=/trailer/axle_load"]
    assert resolve_topic_map(infos[:2], axle_load=True).axle_load is None
    given = parse_topic_map("axle_load=/tractor/wrench")
    assert resolve_topic_map(infos, given, axle_load=True).axle_load == "/tractor/wrench"
    assert resolve_topic_map(infos, {"axle_load": "none"}, axle_load=True).axle_load is None
    with pytest.raises(ReplayError, match="axle load is an input only with"):
        resolve_topic_map(infos, given)
    with pytest.raises(ReplayError, match="has type sensor_msgs/msg/Imu, axle_load needs"):
        resolve_topic_map(infos, {"axle_load": "/trailer/imu"}, axle_load=True)


def test_truth_fast_reader_equals_the_full_decode(tmp_path, monkeypatch) -> None:
    """The truth scan's column reader gives what decoding every DriveTruth with mcap_ros2
    gives (stamp, messages read, error): every bundled bag, a truncated lifting bag, and a
    bag whose DriveTruth schema differs from this project's (then it decodes every message)."""
    from liftoff_warning.bagio import _fast
    from liftoff_warning.replay import truth

    jobs = [
        (p, next(t.topic for t in list_topics(p) if t.type_name.endswith("DriveTruth")))
        for p in BAGS
    ]
    lifted = 0
    for path, topic in jobs:
        got = truth.truth_liftoff(path, topic)
        assert got == truth._truth_liftoff_decoded(path, topic), path.name
        lifted += got[0] is not None
    assert lifted >= 2  # the comparison covers liftoffs, not only their absence
    src = REPO / "bags" / "ramp-too-fast-loaded-left.mcap"
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(src.read_bytes()[: src.stat().st_size // 3])  # before its liftoff
    got = truth.truth_liftoff(cut, "/truth")
    assert got == truth._truth_liftoff_decoded(cut, "/truth")
    assert got[0] is None and got[1] > 0 and got[2]  # what was read, and where it broke
    # another DriveTruth layout: the schema check refuses the fast path, every message decodes
    other = "std_msgs/Header header\nfloat64 inner_wheel_load\nbool lifted"
    monkeypatch.setitem(_fast._CANON_TEXT, "liftoff_msgs/msg/DriveTruth", other)
    monkeypatch.setattr(_fast, "_CANON", {})
    calls = []
    decoded = truth._truth_liftoff_decoded
    monkeypatch.setattr(truth, "_truth_liftoff_decoded", lambda *a: calls.append(a) or decoded(*a))
    path, topic = jobs[0]
    assert truth.truth_liftoff(path, topic) == decoded(path, topic) and len(calls) == 1

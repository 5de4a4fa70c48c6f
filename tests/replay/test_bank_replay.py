"""The road bank in the offline replay (issue 10): the road_bank topic, auto-detection, CLI.

The bag is a quasi-static drive onto a +6 % ramp (tests/banked_bags.py); at 14.5 m/s the
flat-road limits give an ADVISORY that the banked ones do not.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from banked_bags import BANK, IMU, SPEED, ramp_drive, write_banked_bag

from liftoff_model import build_table, load_trailer
from liftoff_warning import replay, samples
from liftoff_warning.bagio import BagWriter, iter_inputs
from liftoff_warning.monitor import Level, LiftoffMonitor, MonitorParams
from liftoff_warning.reasons import Reason
from liftoff_warning.replay import ReplayError, TopicMap, replay_offline
from liftoff_warning.service import SERVICE_BANKS_RAD


@pytest.fixture(scope="module")
def tables():
    tr = load_trailer("thesis-loaded")
    return build_table(tr), build_table(tr, banks_rad=SERVICE_BANKS_RAD)


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("bank") / "ramp-6pc.mcap"
    write_banked_bag(p, ramp_drive())
    return p


@pytest.fixture(scope="module")
def faulty_bag(tmp_path_factory) -> tuple[Path, dict[str, int]]:
    p = tmp_path_factory.mktemp("bank") / "ramp-6pc-faults.mcap"
    tally = write_banked_bag(p, ramp_drive(), faults=True)
    return p, tally


def _top(res) -> Level:
    return Level(max(lv for lv in res.series.level.tolist() if lv != Level.UNAVAILABLE))


def test_replay_with_bank_sources(bag, tables) -> None:
    _, banked = tables
    zero = replay_offline(bag, banked, MonitorParams())
    assert _top(zero) == Level.ADVISORY
    assert zero.topics.road_bank is None and BANK not in zero.inputs  # not an input
    topic = replay_offline(bag, banked, MonitorParams(bank_source="topic"))
    assert topic.topics.road_bank == BANK  # the single QuaternionStamped topic
    assert topic.inputs[BANK] == 200
    assert topic.evaluations == zero.evaluations + 200  # one per bank message, as the node
    assert _top(topic) == Level.OK
    estimate = replay_offline(bag, banked, MonitorParams(bank_source="estimate"))
    assert _top(estimate) == Level.OK
    assert estimate.max_speed_ratio.value == pytest.approx(0.694, abs=0.01)


def test_bank_topic_map_rules(bag, tmp_path, tables) -> None:
    _, banked = tables
    # a named road bank without the topic source: refused (the node would not subscribe)
    with pytest.raises(ReplayError, match="bank_source=topic"):
        replay_offline(bag, banked, MonitorParams(), f"road_bank={BANK}")
    with pytest.raises(ReplayError, match="road_bank"):
        replay_offline(bag, banked, MonitorParams(), TopicMap(SPEED, IMU, IMU, None, BANK))
    # explicit map with the topic source: fine
    res = replay_offline(
        bag, banked, MonitorParams(bank_source="topic"), f"speed={SPEED},imu={IMU},road_bank={BANK}"
    )
    assert res.topics.road_bank == BANK and res.error is None
    # the topic source on a bag without a road bank: a clear error listing the topics
    plain = tmp_path / "plain.mcap"
    with BagWriter(plain) as w:
        w.add_topic(SPEED, "geometry_msgs/msg/TwistStamped")
        w.add_topic(IMU, "sensor_msgs/msg/Imu")
        head = {"stamp": {"sec": 1000, "nanosec": 0}, "frame_id": ""}
        w.write(SPEED, {"header": head, "twist": {"linear": {"x": 10.0}}}, 1000 * 10**9)
        w.write(IMU, {"header": head, "orientation": {"w": 1.0}}, 1000 * 10**9)
    with pytest.raises(ReplayError, match=r"QuaternionStamped road bank topic.*no topic"):
        replay_offline(plain, banked, MonitorParams(bank_source="topic"))


def test_faulty_bank_topic_falls_back_and_flags(faulty_bag, tables) -> None:
    """NaN, zero stamps and a 1.5 s silence on the bank topic: 0 used and BANK_UNKNOWN,
    never UNAVAILABLE, never a crash; the same CDR through samples.feed as the replay."""
    path, tally = faulty_bag
    assert set(tally) == {"nan", "zero stamp", "silence"}, tally
    _, banked = tables
    mon = LiftoffMonitor(banked, MonitorParams(bank_source="topic"))
    roles = {"speed": SPEED, "imu": IMU, "road_bank": BANK}
    unknown_at = []
    evs = []
    for b in iter_inputs(path, roles):
        codes = [samples.ROLE_CODES[r] for r in b.roles]
        for ri, st, v in zip(
            b.role_index.tolist(), b.stamp_ns.tolist(), b.values.tolist(), strict=True
        ):
            ev = samples.feed(mon, codes[ri], st, v)
            evs.append(ev)
            if ev.valid and ev.reason_code & Reason.BANK_UNKNOWN:
                unknown_at.append(ev.stamp_s)
    assert mon.bank_faults == tally["nan"] + tally["zero stamp"]
    t0 = evs[0].stamp_s
    rel = [t - t0 for t in unknown_at]
    # the silence (14.0-15.5 s, timeout 0.5 s) is flagged, and so is each refused sample
    assert any(14.5 <= t <= 15.6 for t in rel)
    assert all(e.level != Level.UNAVAILABLE for e in evs[300:])
    for e in evs:
        if e.valid and e.reason_code & Reason.BANK_UNKNOWN:
            assert e.road_bank_rad == 0.0 and "road bank unknown" in e.reason
    replayed = replay_offline(path, banked, MonitorParams(bank_source="topic"))
    assert replayed.error is None and replayed.evaluations == len(evs) + 0


def test_cli_bank_source(bag, capsys) -> None:
    assert replay.main([str(bag), "--param", "bank_source=topic", "--json", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["first_level_s"]["ADVISORY"] is None
    assert replay.main([str(bag), "--json", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["first_level_s"]["ADVISORY"] is not None
    assert replay.main([str(bag), "--param", "bank_source=banked"]) == 2
    err = capsys.readouterr().err
    assert "bank_source" in err and "zero, parameter, topic, estimate" in err

"""Node vs offline replay with a bank source on (issue 10): identical levels at every stamp.

The +6 % ramp of tests/banked_bags.py, with NaN, zero-stamped and missing road bank messages,
is played live through a node process started with ``bank_source:=topic`` (it subscribes to
``road_bank``, QuaternionStamped, and builds a table over curvature x bank) and with
``bank_source:=estimate``, and replayed offline with the same parameters.  Every wait is
bounded (``replay_live``'s deadlines, ``NodeProcess.stop``).
"""

from __future__ import annotations

import signal

import numpy as np
import pytest
from banked_bags import BANK, IMU, SPEED, ramp_drive, write_banked_bag

from liftoff_model import build_table, load_trailer
from liftoff_warning.monitor import Level, MonitorParams
from liftoff_warning.replay import TopicMap, replay_live, replay_offline
from liftoff_warning.service import SERVICE_BANKS_RAD

pytestmark = pytest.mark.ros

NS = 1_000_000_000


@pytest.mark.parametrize("source", ["topic", "estimate"])
def test_node_and_offline_replay_agree_with_a_bank_source(tmp_path, monkeypatch, source) -> None:
    from node_helpers import FASTDDS_PROFILE, NodeProcess

    bag = tmp_path / "ramp-6pc.mcap"
    tally = write_banked_bag(bag, ramp_drive(), faults=True)
    assert tally
    tmap = TopicMap(SPEED, IMU, IMU, None, BANK if source == "topic" else None)
    table = build_table(load_trailer("thesis-loaded"), banks_rad=SERVICE_BANKS_RAD)
    offline = replay_offline(bag, table, MonitorParams(bank_source=source), tmap)
    assert offline.error is None
    levels = set(offline.series.level.tolist()) - {Level.UNAVAILABLE}
    # the banked limits: OK, but for the flat-road ADVISORY while the bank topic is silent
    assert levels == ({Level.OK, Level.ADVISORY} if source == "topic" else {Level.OK}), levels
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    args = ["-p", "use_sim_time:=true", "-p", "trailer:=thesis-loaded"]
    node = NodeProcess([*args, "-p", f"bank_source:={source}", *tmap.node_remaps()])
    try:
        live = replay_live(bag, tmap, rate=4.0, wait_s=30.0)
    finally:
        assert node.stop(signal.SIGINT) == 0, node.stderr
    assert live.ok, live.error
    assert live.inputs_unanswered == 0
    assert live.evaluations == offline.evaluations
    lo, off = live.series, offline.series
    assert lo is not None and off is not None

    def by_stamp(stamps: np.ndarray, values: np.ndarray) -> dict[int, float]:
        return {round(t * NS): x for t, x in zip(stamps.tolist(), values.tolist(), strict=True)}

    want, got = by_stamp(off.stamp_s, off.level), by_stamp(lo.stamp_s, lo.level)
    assert set(want) == set(got)
    diff = [(t, want[t], got[t]) for t in want if want[t] != got[t]]
    assert not diff, f"{len(diff)} stamps with other levels live: {diff[:5]}"
    # and the speed ratios (the banked limits), stamp by stamp
    ws, gs = by_stamp(off.stamp_s, off.speed_ratio), by_stamp(lo.stamp_s, lo.speed_ratio)
    bad = [t for t in ws if not (ws[t] == gs[t] or (ws[t] != ws[t] and gs[t] != gs[t]))]
    assert not bad, f"{len(bad)} stamps with other speed ratios live"
    # the road roll the margins were corrected for: LiftoffMargin.road_bank, stamp by stamp
    wb, gb = by_stamp(off.stamp_s, off.road_bank_rad), by_stamp(lo.stamp_s, lo.road_bank_rad)
    assert wb == gb
    assert max(abs(x) for x in wb.values()) > 0.03  # the +6 % bank (3.4 deg) was used
    if source == "topic":
        assert "(road bank)" in node.stderr


def test_bad_bank_parameters_exit_2_naming_the_field() -> None:
    from node_helpers import assert_start_up_errors

    cases = {
        "-p bank_source:=banked": "zero, parameter, topic, estimate",
        "-p bank_source:=topic -p road_bank_rad:=0.9": "road_bank_rad",
    }
    assert_start_up_errors(cases)

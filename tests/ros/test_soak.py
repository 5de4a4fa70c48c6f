"""Short soak (CI): minutes of 100 Hz drive through the live node and the offline replay.

The full measurement is ``python -m benchmarks.soak --minutes 60`` (RELIABILITY.md); this
runs the same code on a few minutes of drive, accelerated:

* live, inputs overridden to reliable (depth 1000): 3 min of drive at 10x (2000 inputs/s);
* live, the node's own input QoS (sensor data, best effort, as deployed): 1 min at 2x;
* offline replay (``liftoff-replay BAG -o OUT``, no series) of a 10 min drive.

Each must answer every input (margins matched to inputs by stamp: zero lost), and the RSS
of the node / the replay must stay flat: growth from a third of the run to its end < 5 %.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from benchmarks.soak import (  # noqa: E402
    RSS_LIMIT,
    Drive,
    LiveResult,
    make_drive,
    rss_growth,
    run_live,
    run_offline,
)

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def drive_3min() -> Drive:
    return make_drive(3.0)


def _check_live(r: LiveResult) -> float:
    assert r.node_exit_code == 0, r.node_stderr_tail
    assert "Traceback" not in r.node_stderr_tail, r.node_stderr_tail
    assert r.lost == 0, (r.lost, r.short_examples)
    assert r.lost_before_node == 0, r.lost_before_node
    assert r.margins_answering == r.inputs_sent
    a, b, g = rss_growth(r.rss, r.drive_s / 3.0)
    assert g < RSS_LIMIT, (a, b, g)
    return g


def test_live_node_accelerated_reliable_inputs(drive_3min: Drive) -> None:
    r = run_live(drive_3min, 10.0, qos="reliable", sample_s=10.0)
    g = _check_live(r)
    # the drive is not benign: every level occurs (ramp-too-fast reaches CRITICAL)
    assert {"OK", "ADVISORY", "WARNING", "CRITICAL"} <= set(r.levels), r.levels
    print(
        f"\nsoak live 10x reliable: {r.inputs_sent} inputs, {r.lost} lost, "
        f"{r.reordered} answered with a later stamp, RSS growth {g:+.2%}, wall {r.wall_s:.1f} s"
    )


def test_live_node_default_input_qos(drive_3min: Drive) -> None:
    one_min = Drive(
        drive_3min.hz,
        drive_3min.speed_mps[:6000],
        drive_3min.yaw_rate_rps[:6000],
        drive_3min.orientation_xyzw[:6000],
    )
    r = run_live(one_min, 2.0, qos="default", sample_s=5.0)
    g = _check_live(r)
    print(
        f"\nsoak live 2x default QoS: {r.inputs_sent} inputs, {r.lost} lost, "
        f"RSS growth {g:+.2%}, wall {r.wall_s:.1f} s"
    )


def test_offline_replay_of_a_ten_minute_drive(tmp_path: Path) -> None:
    drive = make_drive(10.0)
    r = run_offline(drive, tmp_path, timeout_s=300.0)
    assert r.error is None
    assert r.inputs_read == r.inputs_in_bag == drive.inputs
    assert r.lost == 0
    assert r.output_margins == r.margins_written == r.evaluations
    assert r.output_inputs == r.inputs_written == drive.inputs
    a, b, g = rss_growth(r.rss, r.drive_s / 3.0)
    assert g < RSS_LIMIT, (a, b, g)
    print(
        f"\nsoak offline: {r.inputs_read} inputs, {r.margins_written} margins, {r.lost} lost, "
        f"RSS {a / 2**20:.1f} -> {b / 2**20:.1f} MiB ({g:+.2%}), wall {r.wall_s:.1f} s"
    )

"""The node's online calibration (issue 11) over loopback DDS: apply, publish, persist.

A trailer 0.5 m higher than configured drives alternating left and right curves (the roll is
the true trailer's model steady roll); the node in ``calibration:=apply`` must publish
``liftoff/calibration``, flag the mismatch in ``/diagnostics`` and the warning reason, swap
in the lower liftoff speed, and after a restart on the same store start from what it knew.
"""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest
from liftoff_msgs.msg import LiftoffCalibration
from node_helpers import LATCHED, Harness, NodeProcess

from liftoff_model import build_table, liftoff, load_trailer
from liftoff_warning.calibration import trailer_with

pytestmark = pytest.mark.ros

NS = "/lw_calib"
TRAILER = "thesis-loaded"
DT = 0.02
RADIUS = 200.0


def _true():
    base = load_trailer(TRAILER)
    return base, trailer_with(base, base.cg_height_m + 0.5, 0.0)


def _node(store: Path) -> NodeProcess:
    return NodeProcess(
        [
            "-r",
            f"__ns:={NS}",
            "-p",
            "use_sim_time:=true",
            "-p",
            f"trailer:={TRAILER}",
            "-p",
            "calibration:=apply",
            "-p",
            "trailer_id:=truck-1",
            "-p",
            f"calibration_store:={store}",
            "-p",
            "diagnostics_period_s:=0.5",
        ]
    )


def _harness(node: NodeProcess) -> tuple[Harness, list[LiftoffCalibration]]:
    h = Harness(NS)
    got: list[LiftoffCalibration] = []
    h.node.create_subscription(LiftoffCalibration, f"{NS}/liftoff/calibration", got.append, LATCHED)
    assert h.wait_matched(20.0), node.stderr
    return h, got


def test_apply_publish_persist(tmp_path: Path) -> None:
    base, true = _true()
    tab = build_table(true)
    store = tmp_path / "calibration.json"
    node = _node(store)
    try:
        h, got = _harness(node)
        try:
            for i in range(5):
                side = 1 if i % 2 == 0 else -1
                v = 0.55 * liftoff(true, RADIUS, "left" if side > 0 else "right").speed_mps
                k = side / RADIUS
                roll = tab.expected_roll_rad(k, v * v / RADIUS)
                h.drive(7.0, v, v * k, roll, dt=DT)
                h.drive(3.0, v, 0.0, 0.0, dt=DT)
            assert h.spin_until(lambda: len(got) >= 4, 5.0), node.stderr
            last = got[-1]
            assert last.state in (LiftoffCalibration.STATE_MISMATCH,), last.summary
            assert last.applied and last.mode == LiftoffCalibration.MODE_APPLY
            assert last.trailer_id == "truck-1" and last.curves_used == 5
            assert len(last.radius_m) == 4 and list(last.direction) == [1, -1, 1, -1]
            v_est = last.liftoff_speed_mps[0]
            assert v_est < 0.95 * liftoff(base, 100.0, "left").speed_mps
            # the monitor now runs on the estimated trailer's table
            h.drive(3.0, 15.0, 15.0 / RADIUS, tab.expected_roll_rad(1 / RADIUS, 15**2 / RADIUS))
            m = h.margins[-1]
            truth = build_table(true).lookup(1 / RADIUS).speed_mps
            configured = build_table(base).lookup(1 / RADIUS).speed_mps
            # the default tyre-roll correction reads this rigid-model roll ~7 % optimistic
            assert m.liftoff_speed == pytest.approx(truth, rel=0.1)
            assert m.liftoff_speed < 0.9 * configured
            assert h.spin_until(
                lambda: any(
                    "calibration" in s.name and s.level in (1, b"\x01")
                    for d in h.diagnostics
                    for s in d.status
                ),
                5.0,
            )
            assert h.spin_until(
                lambda: any("calibration mismatch" in w.reason for w in h.warnings), 5.0
            )
        finally:
            h.close()
    finally:
        assert node.stop(signal.SIGTERM) == 0, node.stderr
    doc = json.loads(store.read_text())
    assert len(doc["trailers"]["truck-1"]["segments"]) >= 5
    # restart on the same store: the estimate is back at once (latched), nothing relearnt
    node = _node(store)
    try:
        h, got = _harness(node)
        try:
            assert h.spin_until(lambda: len(got) >= 1, 10.0), node.stderr
            assert got[-1].curves_used == 5 and got[-1].applied
        finally:
            h.close()
    finally:
        assert node.stop(signal.SIGTERM) == 0, node.stderr


def test_bad_calibration_parameter_exits_2() -> None:
    p = NodeProcess(["-p", "calibration:=sometimes"])
    assert p.wait(30.0) == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "calibration = 'sometimes'" in lines[0], p.stderr

"""``liftoff-operating-point``'s parameter file, loaded by the node over loopback DDS.

The node runs in a subprocess in a namespace of its own (``--params-file``, the YAML the tool
prints with its default key ``/**/liftoff_warning_node``, which matches any namespace); the
test asks the node's parameter service for every scaled threshold and compares it with what
:func:`liftoff_warning.operating_point.at_operating_point` computes.  Waits are spins with
deadlines; DDS stays on loopback in tests/conftest.py's domain.
"""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
from node_helpers import Harness, NodeProcess
from rclpy.parameter_client import AsyncParameterClient

from liftoff_warning.operating_point import SCALED_PARAMS, at_operating_point, scaled_values
from liftoff_warning.tools.operating_point import run

pytestmark = pytest.mark.ros

NS = "/lw_operating_point"


def test_the_node_loads_the_operating_points_parameter_file(tmp_path: Path) -> None:
    path = tmp_path / "operating_point.yaml"
    path.write_text(run(["1.25"]) + "\n")
    node = NodeProcess(
        ["-r", f"__ns:={NS}", "-p", "use_sim_time:=true", "--params-file", str(path)]
    )
    h = Harness(NS, name="harness_operating_point")
    try:
        client = AsyncParameterClient(h.node, f"{NS}/liftoff_warning_node")
        assert h.spin_until(client.services_are_ready, 20.0), node.stderr
        values = h.wait_future(client.get_parameters(list(SCALED_PARAMS))).values
        got = dict(zip(SCALED_PARAMS, (v.double_value for v in values), strict=True))
        assert got == scaled_values(at_operating_point(1.25))
        assert got["warning_speed_ratio"] == pytest.approx(0.8 * (1.25 / 0.64) ** 0.5)
    finally:
        h.close()
        rc = node.stop(signal.SIGTERM)
    assert rc == 0, node.stderr
    assert "Traceback" not in node.stderr and "ignoring unknown parameter" not in node.stderr

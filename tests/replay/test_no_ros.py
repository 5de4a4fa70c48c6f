"""The offline replay runs with no ROS installed (issue 8): rclpy and the message packages
blocked, ``liftoff-replay`` (without ``--live``) still replays a bundled drive, writes its
output MCAP, and gives the same summary as with ROS present."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "bags" / "ramp-too-fast-loaded-left.mcap"
BLOCKED = (
    "rclpy",
    "rosidl_runtime_py",
    "rosidl_parser",
    "liftoff_msgs",
    "sensor_msgs",
    "geometry_msgs",
    "std_msgs",
    "builtin_interfaces",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "rcl_interfaces",
)
RUNNER = f"""
import importlib.abc, json, sys
BLOCKED = {BLOCKED!r}
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{{name}} blocked: no ROS here")
        return None
sys.meta_path.insert(0, Block())
for m in list(sys.modules):
    if m.split(".")[0] in BLOCKED:
        del sys.modules[m]
from liftoff_warning.replay.cli import main
rc = main(sys.argv[1:])
loaded = sorted({{m.split(".")[0] for m in sys.modules}} & set(BLOCKED))
print("LOADED", json.dumps(loaded), file=sys.stderr)
sys.exit(rc)
"""


@pytest.mark.skipif(not BAG.is_file(), reason="bundled bag missing")
def test_offline_replay_without_ros(tmp_path: Path) -> None:
    out = tmp_path / "out.mcap"
    p = subprocess.run(
        [sys.executable, "-c", RUNNER, str(BAG), "--json", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert "LOADED []" in p.stderr
    summary = json.loads(p.stdout)
    q = subprocess.run(
        [sys.executable, "-m", "liftoff_warning.replay", str(BAG), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert q.returncode == 0, q.stderr
    with_ros = json.loads(q.stdout)
    for key in ("first_level_s", "lead_time_s", "evaluations", "inputs", "rejected"):
        assert summary[key] == with_ros[key], key
    assert summary["margins_written"] == summary["evaluations"]
    assert out.stat().st_size > 0

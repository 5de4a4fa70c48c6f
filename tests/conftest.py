"""Test-wide settings: DDS confined to loopback on a per-run domain, deterministic hypothesis.

This module runs before any test imports rclpy, so every rclpy process started by the tests
(this one and the node subprocesses, which inherit the environment) stays on this machine.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile

import pytest
from hypothesis import HealthCheck, settings

# -- DDS: loopback only, one domain per test run (never left to the user's shell) ---------
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.pop("ROS_STATIC_PEERS", None)
os.environ["ROS_DOMAIN_ID"] = os.environ.get(
    "LIFTOFF_TEST_DOMAIN_ID", str(10 + (os.getpid() % 150))
)
os.environ.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "liftoff-test-roslog"))
# Fast DDS discovery: 20 initial announcements at 100 ms (see shared notes: < 0.5 s matching).
os.environ.setdefault(
    "FASTRTPS_DEFAULT_PROFILES_FILE", os.path.join(os.path.dirname(__file__), "fastdds_profile.xml")
)

# -- hypothesis: deterministic, so a CI failure reproduces -----------------------------
settings.register_profile(
    "deterministic",
    derandomize=True,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough", parent=settings.get_profile("deterministic"), max_examples=2000
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))

# -- layers: tests/{model,sim,core,replay} need no ROS; tests/ros needs rclpy --------------
# The ROS harness (node_helpers.py) lives in tests/ros; make it importable from any layer.
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "ros"))
sys.path.insert(0, os.path.dirname(__file__))  # tests/oracles.py
# Found, not imported: the offline layers' tests check that they never import rclpy.
HAVE_ROS = importlib.util.find_spec("rclpy") is not None
collect_ignore_glob = [] if HAVE_ROS else ["ros/*"]
#: .ci/run sets this: a ROS test that is skipped (or not collected) fails the run there.
REQUIRE_ROS = os.environ.get("LIFTOFF_REQUIRE_ROS") == "1"
_ros_skipped: list[str] = []


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """ROS tests outside tests/ros (marked ``ros``) skip cleanly without rclpy."""
    if HAVE_ROS:
        return
    skip = pytest.mark.skip(reason="rclpy not importable (offline-only install)")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.skipped and "ros" in report.keywords:
        _ros_skipped.append(report.nodeid)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if REQUIRE_ROS and (_ros_skipped or not HAVE_ROS):
        what = ", ".join(_ros_skipped[:5]) or "tests/ros (rclpy not importable)"
        print(f"\nLIFTOFF_REQUIRE_ROS=1: ROS tests were skipped: {what}")
        session.exitstatus = 1

"""Test-wide settings: DDS confined to loopback on a per-run domain, deterministic hypothesis.

This module runs before any test imports rclpy, so every rclpy process started by the tests
(this one and the node subprocesses, which inherit the environment) stays on this machine.
"""

from __future__ import annotations

import os
import tempfile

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

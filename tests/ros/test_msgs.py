"""Tests of the liftoff_msgs ROS 2 interface package (msg_schemas/) and the ros2-run registration.

These tests import rclpy only for serialisation: no node, no DDS traffic.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

# Precautions, before anything imports rclpy: DDS stays on loopback, in a domain of our own.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", "77")
# ament_index_python only searches $AMENT_PREFIX_PATH (which nothing sets in a pip venv):
# put this venv's prefix first, as sourcing a ROS workspace would.
_ament = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
if sys.prefix not in _ament:
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join([sys.prefix, *_ament])

import pytest  # noqa: E402
from ament_index_python.packages import (  # noqa: E402
    get_package_prefix,
    get_package_share_directory,
)
from ament_index_python.resources import has_resource  # noqa: E402
from liftoff_msgs.msg import DriveTruth, LiftoffMargin, LiftoffWarning  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SRC_MSG_DIR = REPO / "msg_schemas" / "msg"
MSG_TYPES = {
    "LiftoffMargin": LiftoffMargin,
    "LiftoffWarning": LiftoffWarning,
    "DriveTruth": DriveTruth,
}
INF = math.inf

EXPECTED_FIELDS = {
    "LiftoffMargin": {
        "header": "std_msgs/Header",
        "valid": "boolean",
        "speed": "double",
        "yaw_rate": "double",
        "curvature": "double",
        "path_radius": "double",
        "liftoff_speed": "double",
        "speed_margin": "double",
        "speed_ratio": "double",
        "lateral_accel": "double",
        "liftoff_lateral_accel": "double",
        "lateral_accel_ratio": "double",
        "roll": "double",
        "liftoff_roll": "double",
        "roll_ratio": "double",
        "expected_roll": "double",
        "roll_excess": "double",
        "time_to_liftoff": "double",
        "road_bank": "double",
        "turn_direction": "int8",
        "level": "uint8",
    },
    "LiftoffWarning": {
        "header": "std_msgs/Header",
        "level": "uint8",
        "reason": "string",
        "speed_ratio": "double",
        "roll_ratio": "double",
        "time_to_liftoff": "double",
        "reason_code": "uint32",
    },
    "DriveTruth": {
        "header": "std_msgs/Header",
        "speed": "double",
        "yaw_rate": "double",
        "curvature": "double",
        "lateral_accel": "double",
        "roll": "double",
        "roll_rate": "double",
        "inner_wheel_load": "double",
        "lifted": "boolean",
        "steady_roll": "double",
    },
}

# One distinct, non-default value per field (incl. inf, negatives, non-ASCII text).
SAMPLES = {
    "LiftoffMargin": {
        "valid": True,
        "speed": 17.25,
        "yaw_rate": -0.125,
        "curvature": -0.0075,
        "path_radius": -133.3,
        "liftoff_speed": 21.5,
        "speed_margin": 4.25,
        "speed_ratio": 0.802,
        "lateral_accel": -2.16,
        "liftoff_lateral_accel": 3.4,
        "lateral_accel_ratio": 0.635,
        "roll": -0.031,
        "liftoff_roll": -0.07,
        "roll_ratio": 0.443,
        "expected_roll": -0.029,
        "roll_excess": 0.002,
        "time_to_liftoff": INF,
        "road_bank": -0.0349,
        "turn_direction": LiftoffMargin.TURN_RIGHT,
        "level": LiftoffWarning.LEVEL_ADVISORY,
    },
    "LiftoffWarning": {
        "level": LiftoffWarning.LEVEL_CRITICAL,
        "reason": "roll_ratio 0.97 ≥ 0.95 (critical)",
        "speed_ratio": 0.99,
        "roll_ratio": 0.97,
        "time_to_liftoff": 0.8,
    },
    "DriveTruth": {
        "speed": 22.0,
        "yaw_rate": 0.2,
        "curvature": 0.00909,
        "lateral_accel": 4.4,
        "roll": 0.065,
        "roll_rate": -0.01,
        "inner_wheel_load": -12.5,
        "lifted": True,
        "steady_roll": 0.063,
    },
}


def _filled(name: str):
    msg = MSG_TYPES[name](**SAMPLES[name])
    msg.header.stamp.sec = 1_700_000_123
    msg.header.stamp.nanosec = 456_789_000
    msg.header.frame_id = "base_link"
    return msg


def test_warning_constants() -> None:
    assert LiftoffWarning.LEVEL_OK == 0
    assert LiftoffWarning.LEVEL_ADVISORY == 1
    assert LiftoffWarning.LEVEL_WARNING == 2
    assert LiftoffWarning.LEVEL_CRITICAL == 3
    assert LiftoffWarning.LEVEL_UNAVAILABLE == 255
    # uint8, not byte: plain ints in Python.
    assert all(
        type(getattr(LiftoffWarning, c)) is int
        for c in (
            "LEVEL_OK",
            "LEVEL_ADVISORY",
            "LEVEL_WARNING",
            "LEVEL_CRITICAL",
            "LEVEL_UNAVAILABLE",
        )
    )


def test_margin_constants() -> None:
    assert LiftoffMargin.TURN_RIGHT == -1
    assert LiftoffMargin.TURN_STRAIGHT == 0
    assert LiftoffMargin.TURN_LEFT == 1


@pytest.mark.parametrize("name", sorted(MSG_TYPES))
def test_field_names_and_types(name: str) -> None:
    assert MSG_TYPES[name].get_fields_and_field_types() == EXPECTED_FIELDS[name]


@pytest.mark.parametrize("name", sorted(MSG_TYPES))
def test_defaults(name: str) -> None:
    msg = MSG_TYPES[name]()
    assert msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0
    assert msg.header.frame_id == ""
    for field, ros_type in EXPECTED_FIELDS[name].items():
        value = getattr(msg, field)
        if ros_type == "double":
            assert value == 0.0 and type(value) is float, field
        elif ros_type == "boolean":
            assert value is False, field
        elif ros_type == "string":
            assert value == "", field
    # Levels default to UNAVAILABLE (fail safe): an unfilled message never says "OK".
    if name in ("LiftoffMargin", "LiftoffWarning"):
        assert msg.level == LiftoffWarning.LEVEL_UNAVAILABLE
        assert type(msg.level) is int
    if name == "LiftoffMargin":
        assert msg.turn_direction == LiftoffMargin.TURN_STRAIGHT
        assert msg.valid is False


def test_level_is_uint8_checked() -> None:
    # Jazzy checks field types/ranges only with check_fields=True or ROS_PYTHON_CHECK_FIELDS=1.
    # Unchecked, an out-of-range uint8 silently wraps on serialisation (256 -> 0 = LEVEL_OK).
    with pytest.raises(AssertionError):
        LiftoffWarning(level=256, check_fields=True)
    with pytest.raises(AssertionError):
        LiftoffMargin(turn_direction=-129, check_fields=True)
    with pytest.raises(AssertionError):
        LiftoffWarning(level=b"\x01", check_fields=True)
    LiftoffWarning(level=LiftoffWarning.LEVEL_UNAVAILABLE, check_fields=True)


@pytest.mark.parametrize("name", sorted(MSG_TYPES))
def test_serialization_round_trip(name: str) -> None:
    msg = _filled(name)
    data = serialize_message(msg)
    assert isinstance(data, bytes) and len(data) > 8
    back = deserialize_message(data, MSG_TYPES[name])
    assert back.header.stamp.sec == 1_700_000_123
    assert back.header.stamp.nanosec == 456_789_000
    assert back.header.frame_id == "base_link"
    for field, value in SAMPLES[name].items():
        assert getattr(back, field) == value, field
    assert back == msg


def test_round_trip_special_floats() -> None:
    m = LiftoffMargin(path_radius=INF, liftoff_speed=-INF, speed_margin=math.nan)
    back = deserialize_message(serialize_message(m), LiftoffMargin)
    assert back.path_radius == INF
    assert back.liftoff_speed == -INF
    assert math.isnan(back.speed_margin)


def test_package_prefix_and_share() -> None:
    prefix = get_package_prefix("liftoff_msgs")
    assert Path(prefix).resolve() == Path(sys.prefix).resolve()
    share = Path(get_package_share_directory("liftoff_msgs"))
    assert share == Path(prefix) / "share" / "liftoff_msgs"
    assert (share / "package.xml").is_file()
    assert has_resource("rosidl_interfaces", "liftoff_msgs")


@pytest.mark.parametrize("name", sorted(MSG_TYPES))
def test_installed_msg_matches_source(name: str) -> None:
    share_msg = Path(get_package_share_directory("liftoff_msgs")) / "msg"
    installed = share_msg / f"{name}.msg"
    assert installed.is_file()
    assert (share_msg / f"{name}.idl").is_file()
    # A stale install (msg edited, package not rebuilt) fails here.
    assert installed.read_text() == (SRC_MSG_DIR / f"{name}.msg").read_text()


@pytest.mark.parametrize("name", sorted(MSG_TYPES))
def test_type_description_json_has_rihs01_hash(name: str) -> None:
    path = Path(get_package_share_directory("liftoff_msgs")) / "msg" / f"{name}.json"
    doc = json.loads(path.read_text())
    hashes = {h["type_name"]: h["hash_string"] for h in doc["type_hashes"]}
    own = hashes[f"liftoff_msgs/msg/{name}"]
    assert re.fullmatch(r"RIHS01_[0-9a-f]{64}", own)
    # Dependencies carry the same hashes as the std_msgs wheel's own descriptions.
    header_json = Path(get_package_share_directory("std_msgs")) / "msg" / "Header.json"
    std_hashes = {
        h["type_name"]: h["hash_string"] for h in json.loads(header_json.read_text())["type_hashes"]
    }
    assert hashes["std_msgs/msg/Header"] == std_hashes["std_msgs/msg/Header"]
    type_desc = doc["type_description_msg"]["type_description"]
    assert type_desc["type_name"] == f"liftoff_msgs/msg/{name}"
    assert [f["name"] for f in type_desc["fields"]] == list(EXPECTED_FIELDS[name])


@pytest.mark.parametrize("name", sorted(MSG_TYPES))
def test_every_field_documented(name: str) -> None:
    """Each field and constant line in the .msg is preceded by a comment line."""
    lines = (SRC_MSG_DIR / f"{name}.msg").read_text().splitlines()
    for i, line in enumerate(lines):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        assert i > 0 and lines[i - 1].strip().startswith("#"), (
            f"{name}.msg: undocumented {stripped!r}"
        )


def test_mcap_ros2_decodes_with_installed_schema() -> None:
    """The installed .msg text works as a rosbag2-style MCAP schema (ros2msg)."""
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    share = Path(sys.prefix) / "share"
    sep = "=" * 80
    deps = ""
    for dep, rel in (
        ("std_msgs/Header", "std_msgs/msg/Header.msg"),
        ("builtin_interfaces/Time", "builtin_interfaces/msg/Time.msg"),
    ):
        deps += f"\n{sep}\nMSG: {dep}\n" + (share / rel).read_text()
    for name in sorted(MSG_TYPES):
        text = (share / "liftoff_msgs" / "msg" / f"{name}.msg").read_text() + deps
        schema = Schema(
            id=1, name=f"liftoff_msgs/msg/{name}", encoding="ros2msg", data=text.encode()
        )
        decoder = DecoderFactory().decoder_for("cdr", schema)
        assert decoder is not None
        decoded = decoder(serialize_message(_filled(name)))
        assert decoded.header.frame_id == "base_link"
        for field, value in SAMPLES[name].items():
            assert getattr(decoded, field) == value, field


def test_ros2_run_registration() -> None:
    """`ros2 run liftoff_warning liftoff_warning_node` would find the executable."""
    assert has_resource("packages", "liftoff_warning")
    prefix = Path(get_package_prefix("liftoff_warning"))
    assert prefix.resolve() == Path(sys.prefix).resolve()
    assert (Path(get_package_share_directory("liftoff_warning")) / "package.xml").is_file()
    exe = prefix / "lib" / "liftoff_warning" / "liftoff_warning_node"
    assert exe.is_file()
    assert os.access(exe, os.X_OK)
    # What `ros2 run` lists: executable files in <prefix>/lib/<package>/.
    listed = [p.name for p in exe.parent.iterdir() if p.is_file() and os.access(p, os.X_OK)]
    assert listed == ["liftoff_warning_node"]


def test_ros2_run_executable_runs_entry_point(tmp_path: Path) -> None:
    """lib/liftoff_warning/liftoff_warning_node runs liftoff_warning.node:main with this venv's
    interpreter and passes the arguments through. A stub module stands in for the real node
    (cwd comes first on sys.path), so no node is started and no DDS traffic happens.
    The environment mimics a parent from ANOTHER venv (bootstrap guard set, no
    LD_LIBRARY_PATH): the stub must still be able to use the ROS libraries."""
    stub = tmp_path / "liftoff_warning"
    stub.mkdir()
    (stub / "__init__.py").write_text("")
    (stub / "node.py").write_text(
        textwrap.dedent(
            """
            import sys

            def main():
                from rclpy.serialization import serialize_message
                from liftoff_msgs.msg import LiftoffWarning
                n = len(serialize_message(LiftoffWarning(reason="stub")))
                print("STUB", sys.prefix, n, *sys.argv, flush=True)
                return 3
            """
        )
    )
    exe = (
        Path(get_package_prefix("liftoff_warning"))
        / "lib"
        / "liftoff_warning"
        / "liftoff_warning_node"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("LD_LIBRARY_PATH", "PYTHONPATH")}
    env["_ROS_WHEELS_BOOTSTRAP_COMPLETE"] = "1"
    proc = subprocess.run(
        [str(exe), "--ros-args", "-p", "x:=1"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 3, proc.stderr
    words = proc.stdout.split()
    assert words[0] == "STUB"
    assert Path(words[1]).resolve() == Path(sys.prefix).resolve()
    assert int(words[2]) > 0
    assert words[3:] == ["liftoff_warning_node", "--ros-args", "-p", "x:=1"]

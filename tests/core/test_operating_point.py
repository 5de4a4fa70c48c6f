"""The operating point: every threshold moved with the WARNING lateral-acceleration ratio.

``liftoff_warning.operating_point`` (used by ``make quality``'s sweep and by the
``liftoff-operating-point`` tool) and the tool's output and errors.  No ROS here (the node
loading the tool's parameter file: tests/ros/test_operating_point_node.py).
"""

from __future__ import annotations

import json
import math
import shlex

import pytest
from hypothesis import given
from hypothesis import strategies as st

from liftoff_warning.monitor import PARAM_RANGES, MonitorParams
from liftoff_warning.operating_point import (
    NOMINAL_WARNING_ACCEL_RATIO,
    OPERATING_POINT_RANGE,
    SCALED_PARAMS,
    at_operating_point,
    scaled_values,
)
from liftoff_warning.replay.cli import parse_monitor_params
from liftoff_warning.tools.operating_point import main, run

RATIOS = st.floats(*OPERATING_POINT_RANGE)


def test_the_nominal_point_is_the_released_defaults():
    assert at_operating_point(NOMINAL_WARNING_ACCEL_RATIO) == MonitorParams()
    assert MonitorParams().warning_speed_ratio ** 2 == pytest.approx(NOMINAL_WARNING_ACCEL_RATIO)


def test_a_point_scales_speed_roll_and_time_as_lateral_acceleration_does():
    """At twice the nominal ratio: speed ratios x sqrt 2, roll ratios x 2 (capped under
    their range's top), times to liftoff / 2, the gates x sqrt 2; nothing else moves."""
    d, p = MonitorParams(), at_operating_point(2 * NOMINAL_WARNING_ACCEL_RATIO)
    r = math.sqrt(2.0)
    assert p.warning_speed_ratio == pytest.approx(d.warning_speed_ratio * r)
    assert p.critical_speed_ratio == pytest.approx(d.critical_speed_ratio * r)
    assert p.warning_roll_ratio == pytest.approx(d.warning_roll_ratio * 2)
    assert p.critical_roll_ratio == pytest.approx(d.critical_roll_ratio * 2)
    assert p.warning_ttl_s == pytest.approx(d.warning_ttl_s / 2)
    assert p.ttl_min_speed_ratio == pytest.approx(d.ttl_min_speed_ratio * r)
    unscaled = [f for f in vars(d) if f not in SCALED_PARAMS]
    assert unscaled and all(getattr(p, f) == getattr(d, f) for f in unscaled)


@given(RATIOS, RATIOS)
def test_every_point_in_range_is_valid_and_ordered(a: float, b: float):
    lo, hi = sorted((a, b))
    p, q = at_operating_point(lo), at_operating_point(hi)  # each validates
    for x in (p, q):
        assert x.advisory_speed_ratio < x.warning_speed_ratio < x.critical_speed_ratio
        assert x.advisory_ttl_s > x.warning_ttl_s > x.critical_ttl_s
        assert x.warning_roll_ratio <= PARAM_RANGES["warning_roll_ratio"][1]
    # A higher point warns later: no threshold of it is easier to reach.
    assert q.warning_speed_ratio >= p.warning_speed_ratio
    assert q.warning_roll_ratio >= p.warning_roll_ratio
    assert q.warning_ttl_s <= p.warning_ttl_s


@pytest.mark.parametrize("bad", [0.29, 3.01, math.nan, -1.0])
def test_a_point_out_of_range_names_the_range(bad: float):
    with pytest.raises(ValueError, match=r"outside 0\.3 to 3\.0"):
        at_operating_point(bad)


def test_the_tools_replay_words_give_the_same_parameters():
    words = shlex.split(run(["1.45", "--format", "replay"]))
    items = [w for w in words if w != "--param"]
    assert len(items) == len(SCALED_PARAMS)
    assert parse_monitor_params(items) == at_operating_point(1.45)


def test_the_tools_yaml_and_ros_args_list_every_scaled_parameter():
    yaml_text = run(["0.9"])
    assert "/**/liftoff_warning_node:\n  ros__parameters:" in yaml_text
    values = scaled_values(at_operating_point(0.9))
    for name, v in values.items():
        assert f"    {name}: {v!r}" in yaml_text
    ros = run(["0.9", "--format", "ros-args"]).split()
    assert ros[::2] == ["-p"] * len(values)
    assert ros[1::2] == [f"{n}:={v!r}" for n, v in values.items()]


def test_the_tool_starts_from_the_users_values():
    p = parse_monitor_params(
        shlex.split(run(["1.28", "--format", "replay", "--param", "warning_ttl_s=4"]))[1::2]
    )
    assert p.warning_ttl_s == pytest.approx(2.0)  # 4 s at 0.64, halved at 1.28


def test_the_tool_prints_what_make_quality_measured_there(tmp_path, capsys):
    summary = tmp_path / "summary.json"
    point = {
        "threshold": 1.0,
        "timely": 68.4,
        "lead_ge_2_5_avail_ge_4": 29.0,
        "missed": 0.0,
        "false_warning": 31.2,
    }
    summary.write_text(json.dumps({"set": "heldout", "metrics": {"ours": [point]}}))
    text = run(["1.0", "--quality", str(summary)])
    assert "# measured by make quality on the heldout set at this point: timely 68.4 %" in text
    assert "benign drives with a WARNING 31.2 %" in text
    assert main(["1.1", "--quality", str(summary)]) == 2
    assert "ratio 1.1 is not a swept point (1)" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["0.1"], "outside 0.3 to 3.0"),
        (["1.0", "--param", "warning_ttl_s=x"], "not a number"),
        (["1.0", "--param", "nope=1"], "expected NAME=VALUE"),
        (["1.0", "--quality", "/nonexistent/summary.json"], "cannot read"),
    ],
)
def test_user_errors_are_one_line_and_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("liftoff-operating-point: error: ") and needle in err
    assert "Traceback" not in err and err.count("\n") == 1

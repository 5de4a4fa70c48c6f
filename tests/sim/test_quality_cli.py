"""``make quality``'s ``--param`` (and ``calibration_quality``'s): a bad value, or one the
threshold sweep would push out of its range, is refused with the parameter's name and range
(exit 2) before anything is simulated."""

from __future__ import annotations

import pytest

from benchmarks.quality import OURS, SWEEPS, main
from liftoff_warning.monitor import PARAM_RANGES, MonitorParams
from liftoff_warning.operating_point import at_operating_point


@pytest.mark.parametrize(
    ("params", "expected"),
    [
        (["warning_roll_ratio=7"], "warning_roll_ratio"),
        (["no_such_parameter=1"], "no_such_parameter"),
        (
            ["critical_ttl_s=0.06"],
            "sweep's WARNING ratio 0.8: critical_ttl_s = 0.048: allowed range [0.05, 60]",
        ),
    ],
)
def test_bad_params_exit_2_before_simulating(tmp_path, capsys, params, expected):
    argv = ["--set", "dev", "--cache", str(tmp_path / "cache"), "--out", str(tmp_path / "out")]
    for p in params:
        argv += ["--param", p]
    assert main(argv) == 2
    assert expected in capsys.readouterr().err
    assert not (tmp_path / "cache").exists()  # nothing simulated


@pytest.mark.parametrize(
    ("param", "expected"),
    [("warning_roll_ratio=7", "warning_roll_ratio"), ("no_such_parameter=1", "no_such_parameter")],
)
def test_calibration_quality_bad_param_exits_2(capsys, param, expected):
    """``benchmarks.calibration_quality --param`` is parsed as ``liftoff-replay`` parses it,
    before any plant drive starts."""
    from benchmarks import calibration_quality

    assert calibration_quality.main(["--param", param]) == 2
    err = capsys.readouterr().err
    assert err.startswith("calibration_quality: ") and expected in err


def test_the_sweep_keeps_roll_levels_in_range_and_order_where_they_pass_its_top():
    """Up the sweep the roll ratios grow with the WARNING ratio; past their range's top
    (twice the liftoff roll) they stay just under it, ordered, instead of refusing the
    user's ``--param`` (a CRITICAL roll ratio of 0.9 passes it at the sweep's 1.45)."""
    top = PARAM_RANGES["critical_roll_ratio"][1]
    base = MonitorParams(advisory_roll_ratio=0.76, warning_roll_ratio=0.8, critical_roll_ratio=0.9)
    last = at_operating_point(SWEEPS[OURS][-1], base)
    assert (last.advisory_roll_ratio, last.warning_roll_ratio, last.critical_roll_ratio) == (
        top - 0.02,
        top - 0.01,
        top,
    )
    nominal = at_operating_point(0.64, base)
    assert nominal.critical_roll_ratio == pytest.approx(0.9)  # unscaled at the nominal point
    for ratio in SWEEPS[OURS]:
        p = at_operating_point(ratio, base)  # validates
        assert p.advisory_roll_ratio < p.warning_roll_ratio < p.critical_roll_ratio <= top

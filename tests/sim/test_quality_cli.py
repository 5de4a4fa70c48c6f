"""``make quality``'s ``--param`` (and ``calibration_quality``'s): a bad value, or one the
threshold sweep would push out of its range, is refused with the parameter's name and range
(exit 2) before anything is simulated."""

from __future__ import annotations

import pytest

from benchmarks.quality import main


@pytest.mark.parametrize(
    ("params", "expected"),
    [
        (["warning_roll_ratio=7"], "warning_roll_ratio"),
        (["no_such_parameter=1"], "no_such_parameter"),
        (
            ["advisory_roll_ratio=1.8", "warning_roll_ratio=1.9", "critical_roll_ratio=2.0"],
            "sweep's WARNING ratio 0.72: advisory_roll_ratio = 2.025: allowed range [0.05, 2]",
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

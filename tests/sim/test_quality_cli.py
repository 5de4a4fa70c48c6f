"""``make quality``'s ``--param``: a bad value, or one the threshold sweep would push out of its
range, is refused with the parameter's name and range (exit 2) before anything is simulated."""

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

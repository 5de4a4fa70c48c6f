"""Lookup table accuracy, persistence and the liftoff-table CLI."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from liftoff_model import (
    MODEL_VERSION,
    ConfigError,
    build_table,
    load_table,
    load_trailer,
    solve_liftoff,
    solve_steady,
)
from liftoff_model.cli import main


@pytest.fixture(scope="module", params=["thesis-loaded", "thesis-hung-cargo"])
def table(request):
    return build_table(load_trailer(request.param))


def test_interpolation_error_between_grid_points(table):
    """Issue 2 targets: <= 0.05 % in speed and <= 0.001 deg in roll, 15 m .. 5 km, both turns.
    Measured (this test's grid of 4000 radii per direction): ~5e-5 % and ~3e-8 deg."""
    radii = np.geomspace(15.0, 5000.0, 4000)
    worst_v, worst_psi = 0.0, 0.0
    for side in (1, -1):
        exact = solve_liftoff(table.trailer, radius_m=radii, direction=side)
        looked = [table.lookup(side / r) for r in radii]
        v = np.array([lk.speed_mps for lk in looked])
        psi = np.array([side * lk.roll_rad for lk in looked])
        assert all(lk.in_table and lk.valid and lk.direction == side for lk in looked)
        worst_v = max(worst_v, float(np.max(np.abs(v / exact.speed_mps - 1))))
        worst_psi = max(worst_psi, float(np.max(np.abs(psi - exact.roll_rad))))
    assert worst_v < 0.05 / 100 / 100  # 100x inside the requirement
    assert math.degrees(worst_psi) < 0.001 / 100


def test_straight_road_and_signs(table):
    s = table.lookup(0.0)
    assert s.speed_mps == math.inf and s.direction == 0 and s.valid
    assert s.lateral_accel_mps2 == pytest.approx(table.lookup(1e-7).lateral_accel_mps2, rel=1e-6)
    left, right = table.lookup(1 / 200), table.lookup(-1 / 200)
    assert left.roll_rad > 0 > right.roll_rad  # REP 103: outward roll of a left turn is > 0
    assert left.speed_mps == pytest.approx(right.speed_mps, rel=1e-12)  # symmetric trailer
    tiny = table.lookup(1e-12)
    assert tiny.speed_mps > 1e4 and math.isfinite(tiny.speed_mps)
    assert not math.isfinite(table.lookup(math.nan).speed_mps)


def test_beyond_the_table_holds_last_node(table):
    lk = table.lookup(1 / 8.0)
    assert not lk.in_table and lk.valid
    assert lk.speed_mps == pytest.approx(math.sqrt(lk.lateral_accel_mps2 * 8.0))


def test_expected_roll_matches_direct_steady_solve(table):
    rng = np.random.default_rng(7)
    for _ in range(200):
        radius = 10 ** rng.uniform(math.log10(15), math.log10(5000))
        side = int(rng.choice([1, -1]))
        frac = rng.uniform(0, 1.2)
        a = frac * table.lookup(side / radius).lateral_accel_mps2
        exact = float(
            solve_steady(
                table.trailer, lateral_accel_mps2=a, curvature_per_m=1 / radius, direction=side
            ).roll_rad
        )
        assert_allclose(table.expected_roll_rad(side / radius, a), side * exact, atol=1e-5)


def test_save_load_exact(table, tmp_path):
    path = tmp_path / "table.json"
    table.save(path)
    back = load_table(path)
    assert back.trailer == table.trailer and back.model_version == MODEL_VERSION
    for a, b in ((back.left, table.left), (back.right, table.right)):
        for name in (
            "lateral_accel_mps2",
            "roll_rad",
            "status",
            "swing_rad",
            "azimuth_rad",
            "steady_roll_rad",
        ):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    doc = json.loads(path.read_text())
    doc["model_version"] = "something-else/0"
    path.write_text(json.dumps(doc))
    with pytest.raises(ConfigError, match="regenerate"):
        load_table(path)
    path.write_text("{not json")
    with pytest.raises(ConfigError, match="not a JSON table"):
        load_table(path)


def test_cli_json_rows_and_table_file(tmp_path, capsys):
    out = tmp_path / "t.json"
    assert main(["--trailer", "thesis-hung-cargo", "--format", "json", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    row = doc["rows"][5]
    for key in (
        "radius_m",
        "direction",
        "liftoff_speed_mps",
        "liftoff_roll_deg",
        "lateral_accel_g",
        "converged",
    ):
        assert key in row
    assert row["cargos"][0].keys() == {"swing_deg", "azimuth_deg"}
    assert {r["direction"] for r in doc["rows"]} == {"left", "right"}
    assert doc["units"]["liftoff_speed_mps"] == "m/s" and doc["model_version"] == MODEL_VERSION
    tab = load_table(out)  # the JSON output is the node's table file
    assert tab.trailer == load_trailer("thesis-hung-cargo")


def test_cli_radius_text_and_csv(capsys):
    assert main(["--radius", "1000", "--direction", "left", "--trailer", "thesis-unloaded"]) == 0
    text = capsys.readouterr().out
    assert "72.988" in text and "1.5085" in text
    assert main(["--radius", "100", "--radius", "1000", "--format", "csv", "--set", "T=62in"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert len(rows) == 4 and rows[0]["direction"] == "left"
    exact = solve_liftoff(load_trailer("thesis-loaded", ["T=62in"]), radius_m=[100.0])
    assert float(rows[0]["liftoff_speed_mps"]) == pytest.approx(exact.speed_mps[0], rel=1e-15)


def test_cli_radius_table_is_not_a_node_table(tmp_path):
    out = tmp_path / "r.json"
    assert main(["--radius", "50", "--format", "json", "-o", str(out)]) == 0
    with pytest.raises(ConfigError, match="no lookup grid"):
        load_table(out)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "W_C=-1lbf"], "box_weight (W_C)"),
        (["--radius", "5"], "must be at least L/2"),
        (["--trailer", "nope"], "not a preset"),
        (["--set", "bogus=1m"], "unknown key 'bogus'"),
        (["--log-radii", "1:2"], "RMIN:RMAX:N"),
    ],
)
def test_cli_user_errors_exit_2_without_traceback(args, needle):
    proc = subprocess.run(
        [sys.executable, "-m", "liftoff_model.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_cli_plot(tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "p.png"
    assert main(["--direction", "left", "--plot", str(png), "-o", str(tmp_path / "x.txt")]) == 0
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"

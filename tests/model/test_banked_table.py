"""The lookup table over curvature x road bank (liftoff_model.banked) and its JSON versions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from liftoff_model import ConfigError, build_table, load_table, load_trailer, solve_liftoff
from liftoff_model.banked import BankedTable, load_banked_table
from liftoff_model.cli import main
from liftoff_model.road import Road, parse_angle

BANKS = [parse_angle(x) for x in ("-2%", "0", "4%", "8%")]


@pytest.fixture(scope="module")
def banked() -> BankedTable:
    return build_table(load_trailer("van-loaded-real-tyres"), intervals=32, banks_rad=BANKS)


def test_nodes_equal_direct_solves(banked):
    tr = banked.trailer
    for b, tab in zip(BANKS, banked.tables, strict=True):
        k = tab.curvature_per_m[5]
        direct = solve_liftoff(tr, curvature_per_m=np.array([k]), road=Road(b))
        assert_allclose(banked.limits(k, b).speed_mps, direct.speed_mps[0], rtol=1e-12)


def test_bilinear_between_banks_is_close_to_the_model(banked):
    """Between nodes (2 % bank steps, 32 curvature intervals) within 0.1 % in speed."""
    tr = banked.trailer
    b = parse_angle("1%")
    for radius in (30.0, 75.0, 400.0):
        for side in (1, -1):
            direct = solve_liftoff(tr, radius_m=np.array([radius]), direction=side, road=Road(b))
            got = banked.limits(side / radius, b)
            assert got.valid and got.in_table and got.direction == side
            assert_allclose(got.speed_mps, direct.speed_mps[0], rtol=1e-3)


def test_outside_the_bank_range_is_flagged(banked):
    got = banked.limits(0.01, parse_angle("12%"))
    assert got.valid and not got.in_table
    assert_allclose(got.speed_mps, banked.limits(0.01, BANKS[-1]).speed_mps)


def test_json_round_trip_and_versions(tmp_path, banked):
    path = tmp_path / "banked.json"
    banked.save(path)
    assert json.loads(path.read_text())["format"] == "liftoff-table/2"
    back = load_banked_table(path)
    assert_allclose(back.bank_rad, banked.bank_rad)
    assert back.limits(0.02, 0.01) == banked.limits(0.02, 0.01)
    with pytest.raises(ConfigError, match="load_banked_table"):
        load_table(path)
    # A single-bank (version 1) file still loads with both readers.
    flat = build_table(load_trailer("thesis-loaded"), intervals=16)
    old = tmp_path / "flat.json"
    flat.save(old)
    doc = json.loads(old.read_text())
    assert doc["format"] == "liftoff-table/1" and "road_bank_rad" not in doc
    assert load_table(old).limits(0.01) == flat.limits(0.01)
    one = load_banked_table(old)
    assert one.limits(0.01, 0.0) == flat.limits(0.01)


def test_cli_road_bank(tmp_path, capsys):
    out = tmp_path / "t.json"
    rc = main(["--road-bank=-2%,0,6%", "--intervals", "8", "--format", "json", "-o", str(out)])
    assert rc == 0
    tab = load_banked_table(out)
    assert_allclose(tab.bank_rad, [math.atan(-0.02), 0.0, math.atan(0.06)])
    assert main(["--road-bank", "6%", "--radius", "100"]) == 0
    assert "3.434" in capsys.readouterr().out
    assert main(["--road-bank", "steep"]) == 2


# -- the vectorised grid solve equals the point-wise solves --------------------------------
# Each kind of solve the table uses: the exact reduced form of the banked road (thesis
# presets), Newton in (psi, a) (hung cargo on a bank) and in (psi, phi_t, y_t, a) with chord
# steps (compliant tyres).
GRID_PRESETS = ("thesis-loaded", "thesis-partial", "thesis-hung-cargo", "van-loaded-real-tyres")
GRID_BANKS = [parse_angle(x) for x in ("-2%", "0", "3%", "8%")]
#: Values that are zero in exact arithmetic (the rest roll of a symmetric trailer) are
#: rounding noise (~1e-15 rad) in both solves: compared absolutely.
ATOL = 1e-12


@pytest.fixture(scope="module", params=GRID_PRESETS)
def grid_table(request) -> BankedTable:
    return build_table(load_trailer(request.param), intervals=48, banks_rad=GRID_BANKS)


def test_banked_grid_equals_pointwise_extended_solves(grid_table):
    from liftoff_model.extended import solve_liftoff_extended, solve_steady_extended

    tr = grid_table.trailer
    rng = np.random.default_rng(7)
    for b, tab in zip(GRID_BANKS, grid_table.tables, strict=True):
        road = Road(bank_rad=b)
        nodes = [0, *rng.choice(np.arange(1, tab.curvature_per_m.size), 3, replace=False)]
        for side in (1, -1):
            grid = tab.side(side)
            for i in nodes:
                k = float(tab.curvature_per_m[i])
                point = solve_liftoff_extended(
                    tr, curvature_per_m=np.array([k]), direction=side, road=road
                )
                assert int(point.status[0]) == int(grid.status[i])
                assert_allclose(grid.lateral_accel_mps2[i], point.lateral_accel_mps2[0], rtol=1e-9)
                assert_allclose(grid.roll_rad[i], point.box_roll_gravity_rad[0], rtol=1e-9)
                for j in rng.choice(tab.accel_fraction.size, 3, replace=False):
                    a = float(grid.lateral_accel_mps2[i] * tab.accel_fraction[j])
                    st = solve_steady_extended(
                        tr,
                        lateral_accel_mps2=np.array([a]),
                        curvature_per_m=np.array([k]),
                        direction=side,
                        road=road,
                    )
                    assert_allclose(
                        grid.steady_roll_rad[i, j],
                        st.box_roll_gravity_rad[0],
                        rtol=1e-9,
                        atol=ATOL,
                    )


@pytest.mark.parametrize("preset", ["thesis-loaded", "thesis-unloaded", "thesis-partial"])
def test_reduced_banked_steady_state_satisfies_the_full_equations(preset):
    """The steady grid of the thesis presets is solved on the reduced form of the road: its
    roll and inner-wheel load hold on the full moment balances (compliance.py)."""
    from liftoff_model.compliance import extended_residuals
    from liftoff_model.extended import solve_steady_extended
    from liftoff_model.solve import Status, _residual_scale

    tr = load_trailer(preset)
    rng = np.random.default_rng(3)
    a = rng.uniform(0.0, 4.0, 200)
    k = rng.uniform(0.0, 0.1, 200)
    for b in GRID_BANKS:
        for side in (1, -1):
            st = solve_steady_extended(
                tr, lateral_accel_mps2=a, curvature_per_m=k, direction=side, road=Road(b)
            )
            assert np.isin(st.status, (Status.CONVERGED, Status.LIFTED)).all()
            psi = st.suspension_roll_rad
            full = extended_residuals(tr, psi, None, None, a, k, side, Road(b))
            assert np.max(np.abs(full.roll)) <= 1e-9 * _residual_scale(tr)
            assert_allclose(st.inner_wheel_load_n, full.inner_load_n, rtol=1e-9, atol=1e-6)

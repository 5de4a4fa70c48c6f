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

"""Config fields beyond the rigid idealisation: tyres, lash, [[tank]] tables, new presets."""

from __future__ import annotations

import math

import pytest
from numpy.testing import assert_allclose

from liftoff_model import ConfigError, load_trailer
from liftoff_model.config import (
    EXTENSION_FIELDS,
    TANK_FIELDS,
    load_document,
    trailer_from_dict,
    trailer_to_dict,
)


def test_thesis_presets_stay_rigid_and_new_presets_are_not():
    for p in ("thesis-loaded", "thesis-unloaded", "thesis-partial", "thesis-hung-cargo"):
        assert load_trailer(p).idealised
    van = load_trailer("van-loaded-real-tyres")
    assert van.tyre_vertical_stiffness_npm == 3.6e6 and van.tyre_lateral_stiffness_npm == 2.0e6
    tank = load_trailer("tanker-partial").tanks[0]
    assert tank.compartments == 3 and tank.fill_ratio == 0.6
    # diesel 830 kg/m^3, 60 % of pi (1 m)^2 x 10.5 m
    assert_allclose(tank.liquid_weight_n, 830 * 9.80665 * 0.6 * math.pi * 10.5)


def test_rigid_word_and_units():
    tr = load_trailer("van-loaded-real-tyres", ["k_t=rigid", "tyre_lateral_stiffness=RIGID"])
    assert math.isinf(tr.tyre_vertical_stiffness_npm) and math.isinf(tr.tyre_lateral_stiffness_npm)
    tr = load_trailer(
        "thesis-loaded", ["k_t=5000 lbf/in", "suspension_lash=0.5 deg", "tyre_crown_radius=20 in"]
    )
    assert_allclose(tr.tyre_vertical_stiffness_npm, 5000 * 4.4482216152605 / 0.0254)
    assert_allclose(tr.tyre_crown_radius_m, 0.508)
    assert_allclose(tr.suspension_lash_rad, math.radians(0.5))
    assert not tr.idealised


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("k_t=10 N/m", "tyre_vertical_stiffness"),
        ("k_y=stiff", "tyre_lateral_stiffness"),
        ("fifth_wheel_lash=20 deg", "fifth_wheel_lash"),
        ("r_c=4 m", "tyre_crown_radius"),
        ("tank1.fill_ratio=1.5", "fill_ratio"),
        ("tank1.radius=1 kg", "radius"),
        ("tank2.fill_ratio=0.5", "no tank number 2"),
    ],
)
def test_bad_values_name_the_field(override, message):
    with pytest.raises(ConfigError, match=message):
        load_trailer("tanker-partial", [override])


def test_tank_table_rules():
    doc = load_document("tanker-partial")
    base = dict(doc["tank"][0])
    both = {**base, "semi_axis_lat": "1.2 m", "semi_axis_vert": "0.9 m"}
    with pytest.raises(ConfigError, match="radius"):
        trailer_from_dict({**doc, "tank": [both]})
    weight = {**base, "liquid_weight": "100 kN"}
    with pytest.raises(ConfigError, match="liquid_weight"):
        trailer_from_dict({**doc, "tank": [weight]})
    ellipse = {k: v for k, v in both.items() if k != "radius"}
    tr = trailer_from_dict({**doc, "tank": [ellipse]})
    assert tr.tanks[0].semi_axis_lat_m == 1.2 and tr.tanks[0].semi_axis_vert_m == 0.9
    with pytest.raises(ConfigError, match="compartments"):
        trailer_from_dict({**doc, "tank": [{**base, "compartments": 2.5}]})
    with pytest.raises(ConfigError, match="unknown key"):
        trailer_from_dict({**doc, "tank": [{**base, "volume": "3 m^3"}]})


def test_fill_override_keeps_density():
    tr = load_trailer("tanker-partial", ["tank1.fill_ratio=0.3"])
    assert_allclose(tr.tanks[0].liquid_weight_n, 830 * 9.80665 * 0.3 * math.pi * 10.5)


def test_round_trip_and_spec_is_complete():
    for p in ("van-loaded-real-tyres", "tanker-partial"):
        tr = load_trailer(p)
        assert trailer_from_dict(trailer_to_dict(tr)) == tr
    for s in (*EXTENSION_FIELDS, *TANK_FIELDS):
        assert s.name and s.symbol and s.meaning and s.describe_range()
    assert all(s.typical for s in EXTENSION_FIELDS)
    assert (
        "tyre_vertical_stiffness" not in trailer_to_dict(load_trailer("thesis-loaded"))["trailer"]
    )


def test_typical_values_come_from_the_spec_text() -> None:
    from liftoff_model.config import EXTENSION_FIELDS, typical_value, with_typical

    for spec in EXTENSION_FIELDS:
        if spec.typical:
            v = typical_value(spec.name)
            assert spec.low <= v <= spec.high, spec.name
    assert typical_value("tyre_vertical_stiffness") == pytest.approx(3.6e6)
    assert typical_value("suspension_lash") == pytest.approx(math.radians(0.5))
    t = with_typical(load_trailer("thesis-loaded"), "tyre_vertical_stiffness")
    assert t.tyre_vertical_stiffness_npm == pytest.approx(3.6e6) and not t.idealised
    with pytest.raises(ConfigError, match="no typical value for 'box_weight'"):
        typical_value("box_weight")

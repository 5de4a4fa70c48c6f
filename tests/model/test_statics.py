"""The static axle load and the box weight from it (liftoff_model.statics)."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from liftoff_model import load_trailer
from liftoff_model.config import ConfigError
from liftoff_model.statics import axle_load_n, box_weight_from_axle_load

LBF = 4.4482216152605


@pytest.mark.parametrize("name", ["thesis-loaded", "thesis-unloaded", "thesis-hung-cargo"])
def test_round_trip_on_the_presets(name: str) -> None:
    tr = load_trailer(name)
    assert_allclose(box_weight_from_axle_load(tr, axle_load_n(tr)), tr.box_weight_n, rtol=1e-12)


def test_loaded_preset_by_hand() -> None:
    # Appendix [Li2001]: N L = W_C a + W_Q L, by hand from the preset's own numbers
    tr = load_trailer("thesis-loaded")
    L, a = tr.kingpin_to_roll_centre_m, tr.cg_long_m
    want = (tr.box_weight_n * a + tr.undercarriage_weight_n * L) / L
    assert_allclose(axle_load_n(tr), want, rtol=1e-12)
    # the axle carries less than the whole trailer (the fifth wheel the rest) and more than
    # the undercarriage alone
    assert tr.undercarriage_weight_n < axle_load_n(tr) < tr.box_weight_n + tr.undercarriage_weight_n


@given(st.floats(0.3, 2.0))
def test_box_weight_scales_the_axle_share(f: float) -> None:
    tr = load_trailer("thesis-loaded")
    heavier = replace(tr, box_weight_n=tr.box_weight_n * f)
    assert_allclose(
        box_weight_from_axle_load(tr, axle_load_n(heavier)), heavier.box_weight_n, rtol=1e-12
    )


@pytest.mark.parametrize("load", [float("nan"), float("inf"), -1.0, 0.0])
def test_impossible_loads_are_refused_with_the_limit(load: float) -> None:
    tr = load_trailer("thesis-loaded")
    with pytest.raises(ConfigError, match=r"axle_load = .* must be finite and above"):
        box_weight_from_axle_load(tr, load)


def test_liquid_and_hung_cargo_count_at_their_positions() -> None:
    tank = load_trailer("tanker-partial")
    assert tank.tanks
    dry = replace(tank, tanks=())
    extra = (
        sum(t.liquid_weight_n * t.long_pos_m for t in tank.tanks) / tank.kingpin_to_roll_centre_m
    )
    assert_allclose(axle_load_n(tank) - axle_load_n(dry), extra, rtol=1e-12)
    assert_allclose(
        box_weight_from_axle_load(tank, axle_load_n(tank)), tank.box_weight_n, rtol=1e-12
    )

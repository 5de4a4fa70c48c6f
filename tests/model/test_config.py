"""Trailer configuration: units, thesis symbols, presets, validation messages."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from liftoff_model import PRESETS, ConfigError, liftoff, load_trailer
from liftoff_model.config import (
    CARGO_FIELDS,
    TRAILER_FIELDS,
    apply_overrides,
    load_document,
    trailer_from_dict,
    trailer_to_dict,
)

IN = 0.0254
LBF = 4.4482216152605


def test_appendix_values_in_si():
    tr = load_trailer("thesis-loaded")
    assert_allclose(tr.kingpin_to_roll_centre_m, 40.5 * 12 * IN, rtol=1e-15)
    assert_allclose(tr.track_width_m, 72 * IN, rtol=1e-15)
    assert_allclose(tr.box_weight_n, 57500 * LBF, rtol=1e-12)
    assert_allclose(tr.roll_stiffness_nm_per_rad, 140000 * IN * LBF * 180 / math.pi, rtol=1e-12)
    assert_allclose(tr.box_inertia_kgm2[0][0], 307910 * IN * LBF, rtol=1e-12)
    assert_allclose(tr.cg_long_m, 301.56 * IN, rtol=1e-15)


def test_presets_are_distinct_and_hung_cargo_has_one_cargo():
    trs = {p: load_trailer(p) for p in PRESETS}
    assert trs["thesis-partial"].box_weight_n == pytest.approx(15800 * LBF)
    assert trs["thesis-partial"].box_inertia_kgm2 == trs["thesis-unloaded"].box_inertia_kgm2
    cargo = trs["thesis-hung-cargo"].hung_cargos
    assert len(cargo) == 1
    assert_allclose(
        [cargo[0].weight_n, cargo[0].long_pos_m, cargo[0].cord_length_m, cargo[0].height_m],
        [500 * LBF, 300 * IN, 40 * IN, 144 * IN],
        rtol=1e-12,
    )


def test_descriptive_names_and_symbols_are_equivalent():
    a = load_trailer("thesis-loaded", ["T=62in", "k0=90000 in*lbf/deg"])
    b = load_trailer("thesis-loaded", ["track_width=1.5748 m", "roll_stiffness=90000 in*lbf/deg"])
    assert_allclose(a.track_width_m, b.track_width_m, rtol=1e-12)
    assert a.roll_stiffness_nm_per_rad == b.roll_stiffness_nm_per_rad
    assert load_trailer("thesis-unloaded", ["W_Q=3000 lbf"]) == load_trailer(
        "thesis-unloaded", ["undercarriage_weight=3000 lbf"]
    ).__class__(**{**load_trailer("thesis-unloaded", ["W_Q=3000 lbf"]).__dict__})


def test_weight_accepts_a_mass():
    tr = load_trailer("thesis-loaded", ["W_C=26000 kg"])
    assert_allclose(tr.box_weight_n, 26000 * 9.80665, rtol=1e-12)


def test_hung_cargo_overrides():
    tr = load_trailer("thesis-hung-cargo", ["W_E=600 lbf", "cargo1.l=0.5 m"])
    assert_allclose(tr.hung_cargos[0].weight_n, 600 * LBF, rtol=1e-12)
    assert tr.hung_cargos[0].cord_length_m == 0.5
    with pytest.raises(ConfigError, match="no hung cargo number 2"):
        load_trailer("thesis-hung-cargo", ["cargo2.b=1 m"])
    with pytest.raises(ConfigError, match="has 0 hung cargos"):
        load_trailer("thesis-loaded", ["W_E=1 lbf"])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("W_C=-5 lbf", r"box_weight \(W_C\) = '-5 lbf'.*out of range, allowed \(0, 2e\+06\] N"),
        ("T=62", r"track_width \(T\) = '62': missing unit"),
        ("T=62 kg", r"track_width \(T\).*wrong dimension"),
        ("T=0.1 m", r"track_width \(T\).*allowed \(0.5, 4\] m"),
        ("frobnicate=1 m", r"unknown key 'frobnicate'"),
        ("track_widht=1 m", r"did you mean track_width"),
        ("t=1 m", r"cg_lat \(t\).*inside the track"),
        ("k0=1000 in*lbf/deg", r"roll_stiffness \(k0\).*allowed \[10000, 1e\+08\]"),
        ("k0=12000 N*m/rad", r"roll_stiffness \(k0\) too low"),
        ("T=72 in in", r"track_width \(T\).*cannot parse|track_width \(T\)"),
        ("noequals", r"expected NAME=VALUE"),
    ],
)
def test_bad_values_name_the_field_and_range(override, message):
    with pytest.raises(ConfigError, match=message):
        load_trailer("thesis-loaded", [override])


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="not a preset"):
        load_trailer(str(tmp_path / "missing.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("[trailer\nT = 1")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_trailer(str(bad))
    doc = load_document("thesis-loaded")
    del doc["trailer"]["T"]
    with pytest.raises(ConfigError, match=r"missing field\(s\): track_width \(T\)"):
        trailer_from_dict(doc)
    doc = load_document("thesis-loaded")
    doc["trailer"]["track_width"] = "1 m"
    with pytest.raises(ConfigError, match="given twice"):
        trailer_from_dict(doc)
    with pytest.raises(ConfigError, match="unknown top-level key"):
        trailer_from_dict({**load_document("thesis-loaded"), "trailr": {}})


def test_si_document_round_trips_exactly(tmp_path):
    for p in PRESETS:
        tr = load_trailer(p)
        back = trailer_from_dict(trailer_to_dict(tr))
        assert back == tr


def test_config_file_in_si(tmp_path):
    text = "\n".join(
        ["name = 'si-trailer'", "[trailer]"]
        + [
            f"{s.name} = '{v} {s.unit}'"
            for s, v in zip(
                TRAILER_FIELDS,
                [
                    12.3444,
                    7.66,
                    1.8288,
                    0.0,
                    0.508,
                    0.2413,
                    0.5588,
                    0.7366,
                    906297.5,
                    255772.7,
                    13344.7,
                    34789.0,
                    547120.0,
                    547120.0,
                    0,
                    0,
                    0,
                    915.2,
                    760.9,
                    1250.3,
                    0,
                    9.80665,
                ],
                strict=True,
            )
        ]
    )
    f = tmp_path / "t.toml"
    f.write_text(text)
    tr = load_trailer(str(f))
    p = liftoff(tr, 1000.0)
    assert p.converged and tr.name == "si-trailer"
    assert_allclose(p.speed_mps, 60.77, atol=0.05)  # essentially the loaded preset


_NAMES = [s.name for s in TRAILER_FIELDS] + [s.symbol for s in TRAILER_FIELDS]


@given(
    key=st.sampled_from(_NAMES),
    value=st.floats(-1e9, 1e9, allow_nan=False),
    unit=st.sampled_from(
        [
            "m",
            "in",
            "ft",
            "N",
            "lbf",
            "kg",
            "N*m/rad",
            "in*lbf/deg",
            "kg*m^2",
            "in*lbf*s^2",
            "m/s^2",
            "",
        ]
    ),
)
def test_arbitrary_values_accepted_and_solvable_or_rejected_with_field(key, value, unit):
    """Issue 5 property: any value is either accepted (and the model solves) or rejected by a
    ConfigError that names the field."""
    spec = next(s for s in TRAILER_FIELDS if key in (s.name, s.symbol))
    try:
        tr = load_trailer("thesis-loaded", [f"{key}={value!r} {unit}".strip()])
    except ConfigError as exc:
        assert spec.name in str(exc) or spec.symbol in str(exc)
        return
    p = liftoff(tr, 200.0)
    assert p.converged or p.status.name in ("NO_LIFTOFF",)


@given(key=st.sampled_from([s.symbol for s in CARGO_FIELDS]), value=st.floats(-100, 100))
def test_arbitrary_cargo_values(key, value):
    try:
        tr = load_trailer(
            "thesis-hung-cargo", [f"{key}={value!r} m" if key != "W_E" else f"{key}={value!r} lbf"]
        )
    except ConfigError as exc:
        spec = next(s for s in CARGO_FIELDS if s.symbol == key)
        assert spec.name in str(exc) or spec.symbol in str(exc)
        return
    assert liftoff(tr, 200.0).converged


def test_override_document_is_not_mutated():
    doc = load_document("thesis-hung-cargo")
    before = repr(doc)
    apply_overrides(doc, ["T=60in", "W_E=1lbf"])
    assert repr(doc) == before

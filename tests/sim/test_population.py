"""The scenario population: deterministic sampling, labels, and two short plant drives."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from liftoff_sim import population as pop


def test_sampling_is_deterministic_and_sets_differ() -> None:
    a = pop.sample_population("dev", 40)
    b = pop.sample_population("dev", 40)
    c = pop.sample_population("heldout", 40)
    assert a == b
    assert [s.key() for s in a] == [s.key() for s in b]
    assert {s.params for s in a}.isdisjoint({s.params for s in c})
    assert len({s.name for s in a}) == 40
    assert {s.hand for s in a} == {"left", "right"}
    assert all(s.bank_rad == 0.0 for s in a)


def test_every_family_has_a_finite_road() -> None:
    specs = pop.sample_population("dev", 120)
    assert {s.family for s in specs} == set(pop.FAMILIES)
    assert any(s.overrides for s in specs)  # random loads
    assert {s.preset for s in specs} >= {"thesis-loaded", "thesis-hung-cargo"}
    for s in specs:
        road, speed, dur = pop.road_and_speed(s)
        assert 5.0 < dur < 40.0
        t = np.linspace(0.0, dur, 50)
        v = speed(t)
        assert np.all(v > 0) and np.all(v < 32.0)
        k = road.curvature(np.linspace(0.0, float(np.max(v)) * dur, 200))
        assert np.all(np.abs(k) < 1.0 / 15.0)
        if s.family == "ramp":
            assert 40.0 <= s.param("radius_m") <= 150.0
        if s.family in ("dlc", "obstacle"):
            assert 20.0 <= s.param("speed_mps") <= 30.0


def test_labels_and_onsets() -> None:
    assert pop.label_of(3.0, 0.0) == pop.LIFTING
    assert pop.label_of(None, 0.19) == pop.NEAR_MISS
    assert pop.label_of(None, 0.2) == pop.BENIGN
    t = np.arange(0.0, 10.0, 0.5)
    k = np.where((t >= 2.0) & (t < 4.0), 0.01, 0.0) + np.where(t >= 6.0, -0.01, 0.0)
    assert pop.curvature_onsets(t, k) == [2.0, 6.0]


def _ramp(name: str, arc_speed_ratio: float) -> pop.DriveSpec:
    tr = pop._trailer("thesis-loaded", ())
    v = arc_speed_ratio * pop._liftoff_speed(tr, 60.0, "left")
    params = {
        "radius_m": 60.0,
        "clothoid_m": 40.0,
        "entry_speed_mps": v,
        "arc_speed_mps": v,
        "brake_mps2": 0.0,
        "approach_s": 1.0,
        "arc_s": 4.0,
    }
    return pop.DriveSpec(
        name, "ramp", "thesis-loaded", (), "left", 7, tuple(sorted(params.items()))
    )


@pytest.mark.parametrize(
    ("ratio", "label"), [(1.12, pop.LIFTING), (0.6, pop.BENIGN)], ids=["fast", "slow"]
)
def test_short_plant_drives_are_labelled_and_replay(
    tmp_path: Path, ratio: float, label: str
) -> None:
    pytest.importorskip("mujoco")
    from liftoff_warning.replay import replay_offline

    spec = _ramp(f"test-{label}", ratio)
    [rec] = pop.run_population([spec], tmp_path, processes=1)
    assert rec.label == label
    assert rec.curvature_onsets_s and 1.0 < rec.curvature_onsets_s[0] < 1.3
    if label == pop.LIFTING:
        assert rec.liftoff_time_s is not None and rec.liftoff_time_s > rec.curvature_onsets_s[0]
        assert rec.min_load_fraction == 0.0
    else:
        assert rec.liftoff_time_s is None and rec.min_load_fraction > 0.5
    meta = json.loads(Path(rec.bag).with_suffix(".json").read_text())
    assert meta["label"] == label
    # cached: the second run simulates nothing and returns the same record
    [again] = pop.run_population([spec], tmp_path, processes=1)
    assert again == rec
    res = replay_offline(rec.bag, pop._table(spec.trailer()))
    assert res.error is None
    if rec.liftoff_time_s is not None:
        assert res.truth_liftoff_s == pytest.approx(rec.liftoff_time_s, abs=0.02)

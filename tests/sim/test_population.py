"""The scenario population: deterministic sampling, labels, and two short plant drives."""

from __future__ import annotations

import json
import math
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


def test_a_larger_set_keeps_the_smaller_one_as_its_prefix() -> None:
    """Drive i depends on (seed, i) only: growing the dev set (160 -> 700) leaves the first
    160 drives, their cache keys and every figure measured on them unchanged."""
    small = pop.sample_population("dev", 160)
    large = pop.sample_population("dev")
    assert len(large) == pop.SET_SIZES["dev"] > len(small)
    assert [s.key() for s in large[:160]] == [s.key() for s in small]
    assert sum(s.family == "spiral" for s in large) >= 60  # enough spirals to tune on


def test_banks_are_drawn_in_their_ranges_with_level_roads_among_them() -> None:
    specs = pop.sample_population("dev", 160)
    rise = {
        f: np.array([math.tan(s.bank_rad) for s in specs if s.family in f])
        for f in (pop.SUPERELEVATED, pop.CROSS_SLOPED)
    }
    sup, cross = rise[pop.SUPERELEVATED], rise[pop.CROSS_SLOPED]
    assert np.all((sup >= -0.02) & (sup <= 0.08)) and sup.max() > 0.07 and sup.min() < -0.01
    assert np.all(np.abs(cross) <= 0.02) and cross.max() > 0.01 and cross.min() < -0.01
    assert 0.1 < np.mean(sup == 0.0) < 0.4 and 0.3 < np.mean(cross == 0.0) < 0.7


def test_superelevation_follows_the_curvature_toward_the_centre() -> None:
    tr = pop._trailer("thesis-loaded", ())
    for hand, sign in (("left", 1.0), ("right", -1.0)):
        spec = pop.DriveSpec(
            "s",
            "s-curve",
            "thesis-loaded",
            (),
            hand,
            1,
            tuple(
                sorted(
                    {
                        "radius1_m": 80.0,
                        "radius2_m": 160.0,
                        "arc1_m": 50.0,
                        "arc2_m": 50.0,
                        "clothoid_m": 40.0,
                        "speed_mps": 15.0,
                        "approach_s": 3.0,
                    }.items()
                )
            ),
            bank_rad=0.06,
        )
        road, _, _ = pop.road_and_speed(spec)
        bank = pop.bank_profile(spec, road)
        assert bank is not None
        s_arc1 = 45.0 + 40.0 + 25.0
        s_arc2 = 45.0 + 40.0 + 50.0 + 40.0 + 25.0
        # + lowers the left edge (plant convention): toward the centre of each arc
        assert float(bank(np.array([s_arc1]))[0]) == pytest.approx(sign * 0.06)
        assert float(bank(np.array([s_arc2]))[0]) == pytest.approx(-sign * 0.03)
        assert float(bank(np.array([10.0]))[0]) == 0.0
        mid_clothoid = float(bank(np.array([45.0 + 20.0]))[0])
        assert 0.0 < sign * mid_clothoid < 0.06
    cross = pop.DriveSpec(
        "c", "dlc", "thesis-loaded", (), "right", 1, (("speed_mps", 20.0),), bank_rad=-0.015
    )
    f = pop.bank_profile(cross, pop.Road((pop.straight(100.0),)))
    assert f is not None and np.all(f(np.array([0.0, 50.0, 99.0])) == -0.015)
    level = pop.DriveSpec("l", "ramp", "thesis-loaded", (), "left", 1, (), bank_rad=0.0)
    assert pop.bank_profile(level, pop.Road((pop.straight(100.0),))) is None
    # speeds drawn against the rigid liftoff speed on the bank: superelevation raises it
    assert pop._liftoff_speed(tr, 100.0, "left", 0.06) > pop._liftoff_speed(tr, 100.0, "left")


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


def test_a_cross_sloped_straight_reaches_the_plant_and_the_imu(tmp_path: Path) -> None:
    """The drive's bank is the plant's road: on a 2 % cross-slope (left edge down) the IMU
    roll relative to gravity is the slope (REP 103: left side down = negative roll) plus the
    box leaning further downhill on its springs and tyres."""
    pytest.importorskip("mujoco")
    from benchmarks.quality import read_inputs
    from liftoff_model.table import build_table
    from liftoff_warning import samples
    from liftoff_warning.monitor import LiftoffMonitor

    params = {
        "speed_mps": 20.0,
        "speed_change_mps": 0.0,
        "wiggle_per_m": 1e-6,
        "wiggle_period_m": 300.0,
        "duration_s": 6.0,
    }
    slope = math.atan(0.02)
    spec = pop.DriveSpec(
        "test-cross-slope",
        "straight",
        "thesis-loaded",
        (),
        "left",
        7,
        tuple(sorted(params.items())),
        bank_rad=slope,
    )
    [rec] = pop.run_population([spec], tmp_path, processes=1)
    assert rec.label == pop.BENIGN and rec.spec.bank_rad == slope
    assert json.loads(Path(rec.bag).with_suffix(".json").read_text())["spec"]["bank_rad"] == slope
    mon = LiftoffMonitor(build_table(spec.trailer()))
    rolls = [
        ev.roll_rad
        for role, st, v in read_inputs(rec.bag)
        if (ev := samples.feed(mon, role, st, v)).stamp_s - pop.START_TIME_NS * 1e-9 > 2.0
    ]
    roll = float(np.median(rolls))
    assert -slope - 0.012 < roll < -slope - 0.001

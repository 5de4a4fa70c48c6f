"""The twins of benchmarks/quality_bound.py: the same drive up to the divergence, then tighter.

A twin is only evidence if, up to ``t_d``, its road, speed and bank are exactly the benign
drive's (so the plant and the sensors see the same thing) and afterwards its curvature keeps
growing; and if it is a drive the family's ranges allow.  No plant run here (the benchmark
does those).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from benchmarks.quality_bound import CLOTHOID_ARC, RATIO_RANGE, run_in_end_m, twin_of
from liftoff_sim.population import (
    SUPERELEVATION_RANGE,
    _liftoff_speed,
    bank_profile,
    road_and_speed,
    sample_population,
)

SPECS = {s.name: s for s in sample_population("heldout")}
# A level constant-speed ramp, a banked braking ramp, a banked spiral; an S-curve, a
# roundabout entered braking and a highway curve (a clothoid into the first arc).
NAMES = (
    "heldout-0223-ramp",
    "heldout-0015-ramp",
    "heldout-0234-spiral",
    "heldout-0039-s-curve",
    "heldout-0073-roundabout",
    "heldout-0116-highway",
)


def _distance(speed, t_s: float) -> float:
    t = np.linspace(0.0, t_s, 20001)
    v = speed(t)
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))


@pytest.mark.parametrize("name", NAMES)
def test_twin_is_the_same_drive_until_the_divergence(name):
    spec = SPECS[name]
    found = twin_of(spec)
    assert found is not None
    twin, t_d = found
    road, speed, _ = road_and_speed(spec)
    road_t, speed_t, _ = road_and_speed(twin)
    t = np.linspace(0.0, t_d - 1e-6, 2000)
    assert_allclose(speed_t(t), speed(t), rtol=1e-6)  # the generator ramps to t_e + 1 us
    s_d = _distance(speed, t_d)
    s = np.linspace(0.0, s_d - 0.05, 3000)
    assert_allclose(road_t.curvature(s), road.curvature(s), rtol=1e-9, atol=1e-12)
    if spec.bank_rad:
        assert_allclose(bank_profile(twin, road_t)(s), bank_profile(spec, road)(s), atol=1e-9)
    # Where j's run-in ends (at or after t_d: a braking ramp's speed parts first) the twin's
    # curvature keeps growing to a tighter arc.
    s_end = run_in_end_m(spec)
    assert s_end >= s_d - 1e-6
    later = np.linspace(s_end + 5.0, s_end + 20.0, 50)
    assert np.all(np.abs(road_t.curvature(later)) > np.abs(road.curvature(later)) + 1e-5)


@pytest.mark.parametrize("name", NAMES)
def test_twin_is_inside_the_family_ranges(name):
    spec = SPECS[name]
    twin, _ = twin_of(spec)
    p = dict(twin.params)
    if twin.family == "ramp":
        r, v = p["radius_m"], p["arc_speed_mps"]
        assert 40.0 <= r <= 150.0 and 40.0 <= p["clothoid_m"] <= 140.0
        v0 = math.sqrt(v * v + 2 * p["brake_mps2"] * 0.8 * p["clothoid_m"])
        assert_allclose(p["entry_speed_mps"], v0, rtol=1e-9)  # the family's entry-speed rule
    elif twin.family == "spiral":
        r, v = p["end_radius_m"], p["speed_mps"]
        assert 40.0 <= r <= 100.0 and 120.0 <= p["spiral_m"] <= 260.0
    else:
        key, r_lo, clo_hi = CLOTHOID_ARC[twin.family]
        r, v = p[key], p["speed_mps"]
        assert r_lo <= r < dict(spec.params)[key] and p["clothoid_m"] <= clo_hi
        assert p["clothoid_m"] * r == pytest.approx(
            dict(spec.params)["clothoid_m"] * dict(spec.params)[key]
        )
    assert v <= 30.0
    if twin.family == "s-curve":  # the family's speed rule: 0.95 of the tighter arc's
        r = min(r, p["radius2_m"])
        v = v / 0.95
    ratio = v / _liftoff_speed(twin.trailer(), r, twin.hand, twin.bank_rad)
    if twin.family == "highway":  # a highway curve's speed does not depend on the load
        assert ratio >= RATIO_RANGE[0]
    else:
        assert RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]
    lo, hi = SUPERELEVATION_RANGE
    assert lo <= math.tan(twin.bank_rad) <= hi


def test_drives_without_a_run_in_have_no_twin():
    for spec in SPECS.values():
        if spec.family not in ("ramp", "spiral", *CLOTHOID_ARC):
            assert twin_of(spec) is None

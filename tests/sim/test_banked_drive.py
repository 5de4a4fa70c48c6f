"""liftoff_sim.banked: the quasi-static banked drive is consistent (issue 10)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from liftoff_model import build_table, load_trailer, solve_steady
from liftoff_model.road import Road
from liftoff_sim.banked import quasi_static_drive, ramp_profile


@pytest.mark.parametrize("side", [1, -1])
def test_imu_roll_is_road_roll_plus_box_roll_and_ay_is_consistent(side) -> None:
    tr = load_trailer("thesis-loaded")
    six = math.atan(0.06)
    kf, bf = ramp_profile(entry_s=1.0, transition_s=2.0, radius_m=100.0, bank_rad=six, side=side)
    d = quasi_static_drive(
        tr,
        duration_s=4.0,
        speed_mps=lambda t: 15.0 + 0 * t,
        curvature_per_m=kf,
        superelevation_rad=bf,
        rate_hz=50.0,
    )
    np.testing.assert_allclose(d.imu_roll_rad, d.road_roll_rad + d.box_roll_road_rad, atol=1e-12)
    # REP 103: a left turn (side +1) superelevated falls to the left: road roll < 0
    assert d.road_roll_rad[-1] == pytest.approx(-side * six, abs=5e-4)
    a_c = d.speed_mps**2 * d.curvature_per_m
    phi = d.imu_roll_rad
    np.testing.assert_allclose(
        d.lateral_specific_force_mps2, a_c * np.cos(phi) + tr.gravity_mps2 * np.sin(phi)
    )
    # the box leans outward relative to the road on the arc; to gravity the bank less
    # (at 0.23 g on 6 % it even leans slightly inward)
    assert side * d.box_roll_road_rad[-1] > 0.05
    assert side * d.imu_roll_rad[-1] == pytest.approx(
        side * d.box_roll_road_rad[-1] - six, abs=5e-4
    )
    # on the arc the box roll is the extended model's at that bank
    st = solve_steady(
        tr,
        lateral_accel_mps2=15.0**2 / 100.0,
        curvature_per_m=0.01,
        direction=side,
        road=Road(bank_rad=float(d.superelevation_rad[-1])),
    )
    assert side * d.imu_roll_rad[-1] == pytest.approx(float(st.roll_rad), abs=1e-12)
    # flat part: the thesis's steady roll (zero there on the straight, to rounding: the
    # symmetric trailer's rest roll is a solver's root, ~1e-15)
    assert d.imu_roll_rad[0] == pytest.approx(0.0, abs=1e-12)
    assert d.lateral_specific_force_mps2[0] == pytest.approx(0.0, abs=1e-12)
    flat = build_table(tr)
    assert d.imu_roll_rad[0] == pytest.approx(flat.expected_roll_rad(0.0, 0.0), abs=1e-9)


def test_superelevation_on_a_straight_is_refused() -> None:
    with pytest.raises(ValueError, match="straight"):
        quasi_static_drive(
            load_trailer("thesis-loaded"),
            duration_s=1.0,
            speed_mps=lambda t: 10 + 0 * t,
            curvature_per_m=lambda t: 0 * t,
            superelevation_rad=lambda t: 0.03 + 0 * t,
        )

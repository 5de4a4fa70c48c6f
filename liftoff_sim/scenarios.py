"""The named scenarios: a road and a speed profile each (the drives in ``bags/``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .profile import SpeedChange, SpeedProfile
from .road import Road, arc, clothoid, lane_change, spiral, straight

Hand = Literal["left", "right"]


# ======================================================================================
# Scenarios
# ======================================================================================
@dataclass(frozen=True)
class ScenarioSpec:
    """A named drive: road, speed profile, duration and what a fleet engineer expects.

    Parameters
    ----------
    name
        Scenario (and bag) name.
    title
        One-line summary.
    road
        The road for the left-hand version (mirrored for ``hand="right"``).
    speed
        Speed profile.
    duration_s
        Length of the drive (s).
    handed
        Whether a right-hand version differs (mirrored curvature).
    benign_ratio_limit
        Upper bound on the peak lateral-acceleration ratio (lateral acceleration over the
        steady liftoff lateral acceleration at the same radius) for every trailer and hand,
        or ``None`` for a scenario meant to lift the loaded trailer's inner wheels.
    """

    name: str
    title: str
    road: Road
    speed: SpeedProfile
    duration_s: float
    handed: bool = True
    benign_ratio_limit: float | None = None


def _kmh(v: float) -> float:
    return v / 3.6


def _ramp_road() -> Road:
    # Cloverleaf loop ramp turning 270 deg: deceleration lane, entry clothoid, decreasing-
    # radius spiral 250 m -> 50 m, tight arc, exit clothoid (ends at 577 m), merge lane.
    # Heading: 0.16 + ln(5) * 150 / 200 + 137 / 50 + 0.6 = 4.71 rad.
    return Road(
        (
            straight(150.0),
            clothoid(80.0, 0.0, 1.0 / 250.0),
            spiral(150.0, 250.0, 50.0),
            arc(50.0, 137.0),
            clothoid(60.0, 1.0 / 50.0, 0.0),
            straight(300.0),
        )
    )


def _build_scenarios() -> dict[str, ScenarioSpec]:
    ramp = _ramp_road()
    specs = [
        ScenarioSpec(
            name="highway-curve",
            title="Motorway curve, R = 550 m with 150 m clothoids, at a legal 88 km/h",
            road=Road(
                (
                    straight(250.0),
                    clothoid(150.0, 0.0, 1 / 550.0),
                    arc(550.0, 600.0),
                    clothoid(150.0, 1 / 550.0, 0.0),
                    straight(300.0),
                )
            ),
            speed=SpeedProfile(_kmh(88.0)),
            duration_s=58.0,
            benign_ratio_limit=0.35,
        ),
        ScenarioSpec(
            name="ramp-too-fast",
            title=(
                "Cloverleaf exit ramp entered at 80 km/h; the driver brakes late (30 m into "
                "the 250 -> 50 m spiral) and too weakly (1.2 m/s^2)"
            ),
            road=ramp,
            speed=SpeedProfile(
                _kmh(80.0),
                (
                    SpeedChange(-1.2, _kmh(40.0), at_arc_length_m=260.0),
                    SpeedChange(0.8, _kmh(70.0), at_arc_length_m=577.0),
                ),
            ),
            duration_s=45.0,
            benign_ratio_limit=None,
        ),
        ScenarioSpec(
            name="ramp-correct",
            title=(
                "The same loop ramp, braked early at 2 m/s^2 on the deceleration lane to "
                "30 km/h, accelerating again on the merge"
            ),
            road=ramp,
            speed=SpeedProfile(
                _kmh(80.0),
                (
                    SpeedChange(-2.0, _kmh(30.0), at_arc_length_m=0.0),
                    SpeedChange(1.0, _kmh(70.0), at_arc_length_m=577.0),
                ),
            ),
            duration_s=75.0,
            benign_ratio_limit=0.5,
        ),
        ScenarioSpec(
            name="roundabout",
            title=(
                "Roundabout: braking approach, right-hand entry deflection (R 30 m), "
                "half a turn round the R 22 m circle at 20 km/h, exit, accelerate"
            ),
            road=Road(
                (
                    straight(120.0),
                    clothoid(10.0, 0.0, -1 / 30.0),
                    arc(-30.0, 12.0),
                    clothoid(15.0, -1 / 30.0, 1 / 22.0),
                    arc(22.0, 69.0),
                    clothoid(15.0, 1 / 22.0, -1 / 30.0),
                    arc(-30.0, 12.0),
                    clothoid(10.0, -1 / 30.0, 0.0),
                    straight(200.0),
                )
            ),
            speed=SpeedProfile(
                _kmh(50.0),
                (
                    SpeedChange(-1.5, _kmh(20.0), at_arc_length_m=60.0),
                    SpeedChange(1.0, _kmh(50.0), at_arc_length_m=263.0),
                ),
            ),
            duration_s=48.0,
            benign_ratio_limit=0.5,
        ),
        ScenarioSpec(
            name="double-lane-change",
            title=("Double lane change (obstacle avoidance), 3.5 m each way over 100 m at 80 km/h"),
            road=Road(
                (
                    straight(150.0),
                    lane_change(100.0, 3.5),
                    straight(50.0),
                    lane_change(100.0, -3.5),
                    straight(250.0),
                )
            ),
            speed=SpeedProfile(_kmh(80.0)),
            duration_s=26.0,
            benign_ratio_limit=0.35,
        ),
        ScenarioSpec(
            name="straight-noise",
            title="Long straight at 90 km/h: sensor noise, bias and jitter only",
            road=Road((straight(1600.0),)),
            speed=SpeedProfile(_kmh(90.0)),
            duration_s=60.0,
            handed=False,
            benign_ratio_limit=0.01,
        ),
    ]
    return {s.name: s for s in specs}


#: The registered scenarios by name (names are also bag names).
SCENARIOS: dict[str, ScenarioSpec] = _build_scenarios()


def _lookup_scenario(name: str) -> ScenarioSpec:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None

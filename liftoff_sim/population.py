"""Seeded scenario populations, simulated on the MuJoCo plant, cached as rosbag2 MCAP.

A *population* is a list of :class:`DriveSpec` (plain, hashable data: family, trailer, hand,
the family's parameters, a noise seed) drawn deterministically from a set name and a seed
(:func:`sample_population`).  Families a fleet engineer recognises:

``ramp``         straight approach, clothoid entry, arc of radius 40-150 m; braking from none
                 to hard (0-3.5 m/s^2) over the entry; the speed in the arc is drawn relative
                 to the rigid model's liftoff speed there.
``spiral``       decreasing-radius spiral (radius 300-600 m down to 40-100 m) at constant
                 speed, then the final arc.
``dlc``          double lane change at 20-30 m/s (3.5 m offset, 50-110 m per change).
``obstacle``     obstacle avoidance at 20-30 m/s: one short, sharp lane change and the return.
``s-curve``      two opposite arcs joined by clothoids.
``roundabout``   braking approach, a tight circle (20-35 m) for 0.4-0.7 of a turn, exit.
``highway``      long curve (300-1000 m) at a legal 80-105 km/h.
``straight``     long straight with lane-keeping wiggles and speed changes.

Trailers: the four presets, random loads (weight, CG height, lateral offset on the loaded
box's geometry) and hung cargo.  Each drive runs on the plant with compliant tyres
(:meth:`~liftoff_sim.plant.PlantConfig.realistic`) on a road with a bank (the plant's
:class:`~liftoff_sim.plant.road.BankedPathRoad`, ``DriveSpec.bank_rad``, see
:func:`bank_profile`): the curved families are superelevated -2 % to +8 % (a quarter level),
the bank following the curvature (full on the tightest arc, run in along the clothoids);
lane changes and straights have a constant cross-slope of up to 2 % either way (half level).
The speeds drawn relative to the liftoff speed use the rigid model on that bank, so the bank
does not change the mix of labels; the algorithms are configured as for a level road (a user
does not know the bank).  Each drive is labelled:

- ``lifting``: the plant's inner wheels lifted (measured contact loads);
- ``near-miss``: no liftoff, minimum inner load below 20 % of static;
- ``benign``: otherwise.

:func:`run_population` simulates (``multiprocessing`` pool) or reuses the cached drive bags
``CACHE/<key>.mcap`` + ``<key>.json`` (key = hash of the spec and of the simulation code):
speed TwistStamped 50 Hz, trailer IMU 100 Hz (orientation, gyro, specific force), truth
``liftoff_msgs/msg/DriveTruth`` 100 Hz, and the truth metadata (liftoff time, minimum load
fraction, curvature onset times) in the bag's custom data and the JSON sidecar.

``mujoco`` is imported only inside the worker (via :mod:`liftoff_sim.plant`), so sampling and
reading cached metadata need no plant.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from liftoff_model import Trailer, load_trailer
from liftoff_model.table import build_table

from .bagout import sensor_records, truth_record, write_drive_bag
from .road import Road, Segment, arc, clothoid, lane_change, spiral, straight

#: Label of a drive.
LIFTING, NEAR_MISS, BENIGN = "lifting", "near-miss", "benign"
#: Near miss: minimum inner-wheel load below this fraction of its static load (no liftoff).
NEAR_MISS_FRACTION = 0.20
#: |curvature| above which a road counts as curving (1/m): the onset for the available lead.
ONSET_CURVATURE_PER_M = 1.0 / 2000.0
#: Bump when the population's simulation or bag layout changes (part of the cache key).
POPULATION_VERSION = "population-2"
#: Seeds of the two sets (different seeds: nothing of the held-out set is seen in tuning).
SET_SEEDS = {"dev": 20260101, "heldout": 977_331}
#: Default sizes.  Drive ``i`` of a set is drawn from ``(seed, i)`` alone, so a larger set
#: keeps the smaller one as its prefix (its cached drives and figures stay valid): the dev
#: set grew 160 -> 700 in stop 19, because 160 held 3 lifting spirals (all timely) and hid
#: what 700 shows (17 of its 33 untimely drives are spirals).
SET_SIZES = {"dev": 700, "heldout": 330}

FAMILIES: dict[str, float] = {
    "ramp": 0.34,
    "spiral": 0.14,
    "dlc": 0.10,
    "obstacle": 0.06,
    "s-curve": 0.10,
    "roundabout": 0.08,
    "highway": 0.10,
    "straight": 0.08,
}
PRESET_WEIGHTS: dict[str, float] = {
    "thesis-loaded": 0.25,
    "thesis-unloaded": 0.12,
    "thesis-partial": 0.10,
    "thesis-hung-cargo": 0.10,
    "random": 0.43,
}

START_TIME_NS = 1_700_000_000 * 10**9

#: Families on superelevated curves (bank follows the curvature) and on a straight road with
#: a constant cross-slope (the vehicle's own lane changes do not bank the road).
SUPERELEVATED = frozenset({"ramp", "spiral", "s-curve", "roundabout", "highway"})
CROSS_SLOPED = frozenset({"dlc", "obstacle", "straight"})
#: Superelevation range (rise over run, + toward the curve centre) and share of level curves.
SUPERELEVATION_RANGE = (-0.02, 0.08)
LEVEL_CURVE_SHARE = 0.25
#: Plant step on a banked road (the road plane is re-posed once per step: plant/run.py).
BANKED_STEP_S = 0.0005
#: Cross-slope range of straight roads (rise over run, + lowers the left edge), level share.
CROSS_SLOPE_RANGE = (-0.02, 0.02)
LEVEL_STRAIGHT_SHARE = 0.5


# ======================================================================================
# Specs
# ======================================================================================
@dataclass(frozen=True)
class DriveSpec:
    """One drive of a population (plain data; ``params`` sorted name/value pairs)."""

    name: str
    family: str
    preset: str
    overrides: tuple[str, ...]
    hand: str
    seed: int
    params: tuple[tuple[str, float], ...]
    bank_rad: float = 0.0
    """Road bank (rad): on :data:`SUPERELEVATED` families the superelevation of the tightest
    arc, + toward the curve centre; on :data:`CROSS_SLOPED` ones the constant cross-slope,
    + lowering the left edge (:func:`bank_profile`)."""

    def param(self, key: str) -> float:
        """One family parameter."""
        return dict(self.params)[key]

    def trailer(self) -> Trailer:
        """The trailer (preset + overrides), as the algorithms are configured."""
        return _trailer(self.preset, self.overrides)

    def key(self) -> str:
        """Cache key: the spec and the simulation code's version."""
        blob = json.dumps(asdict(self), sort_keys=True) + "|" + code_version()
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


_TRAILERS: dict[tuple[str, tuple[str, ...]], Trailer] = {}


def _trailer(preset: str, overrides: tuple[str, ...]) -> Trailer:
    k = (preset, overrides)
    if k not in _TRAILERS:
        _TRAILERS[k] = load_trailer(preset, overrides)
    return _TRAILERS[k]


def code_version() -> str:
    """Hash of the code a cached drive depends on: the plant, the sensor models, and
    :data:`POPULATION_VERSION` (bump it when this module's roads, speeds or bag layout
    change; edits elsewhere in this module keep the cache)."""
    here = Path(__file__).resolve().parent
    files = [*sorted((here / "plant").glob("*.py")), here / "sensors.py"]
    h = hashlib.sha256(POPULATION_VERSION.encode())
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _pick(rng: np.random.Generator, weights: dict[str, float]) -> str:
    names = list(weights)
    p = np.array([weights[n] for n in names])
    return str(names[int(rng.choice(len(names), p=p / p.sum()))])


def _random_overrides(rng: np.random.Generator) -> tuple[str, ...]:
    """A random load on the loaded box's geometry: weight, CG height, lateral offset."""
    w = float(rng.uniform(15000.0, 60000.0))
    h = float(rng.uniform(8.0, 45.0))
    t = float(rng.uniform(-8.0, 8.0)) if rng.random() < 0.6 else 0.0
    i11 = 307910.0 * w / 57500.0
    i22 = 4842462.0 * w / 57500.0
    return (
        f"W_C={w:.0f} lbf",
        f"h={h:.1f} in",
        f"t={t:.1f} in",
        f"I_C11={i11:.0f} in*lbf*s^2",
        f"I_C22={i22:.0f} in*lbf*s^2",
        f"I_C33={i22:.0f} in*lbf*s^2",
    )


def _liftoff_speed(trailer: Trailer, radius_m: float, hand: str, bank_rad: float = 0.0) -> float:
    """The rigid model's liftoff speed on ``radius_m``; ``bank_rad`` toward the centre."""
    tab = _table(trailer, bank_rad)
    k = (1.0 if hand == "left" else -1.0) / radius_m
    return float(tab.limits(k)[0])


_TABLES: dict[tuple[int, float], Any] = {}


def _table(trailer: Trailer, bank_rad: float = 0.0) -> Any:
    k = (id(trailer), bank_rad)
    if k not in _TABLES:
        _TABLES[k] = (
            build_table(trailer)
            if bank_rad == 0.0
            else build_table(trailer, road_bank_rad=bank_rad)
        )
    return _TABLES[k]


def _draw_bank(rng: np.random.Generator, family: str) -> float:
    """A drive's ``bank_rad`` (see :attr:`DriveSpec.bank_rad`)."""
    if family in SUPERELEVATED:
        level, (lo, hi) = LEVEL_CURVE_SHARE, SUPERELEVATION_RANGE
    else:
        level, (lo, hi) = LEVEL_STRAIGHT_SHARE, CROSS_SLOPE_RANGE
    if rng.random() < level:
        return 0.0
    return float(math.atan(rng.uniform(lo, hi)))


def bank_profile(spec: DriveSpec, road: Road) -> Callable[[np.ndarray], np.ndarray] | None:
    """The plant's bank along A's distance ``s`` (rad, + lowers the left edge), or ``None``.

    Superelevated families: ``bank_rad * clip(|kappa(s)| / kappa_max, 0, 1)`` toward the
    curve's centre (sign of ``kappa``), ``kappa_max`` the road's largest curvature, so the
    tightest arc has the full bank, wider arcs proportionally less, and the bank runs in
    along the clothoids; cross-sloped families: ``bank_rad`` everywhere.
    """
    b = spec.bank_rad
    if b == 0.0:
        return None
    if spec.family in CROSS_SLOPED:

        def cross_slope(s: np.ndarray) -> np.ndarray:
            return np.full(np.shape(s), b)

        return cross_slope
    k_max = float(np.max(np.abs(road.curvature(np.linspace(0.0, road.length_m, 20001)))))
    if k_max <= 0.0:
        return None

    def superelevation(s: np.ndarray) -> np.ndarray:
        k = road.curvature(np.asarray(s, float))
        return b * np.clip(np.abs(k) / k_max, 0.0, 1.0) * np.sign(k)

    return superelevation


def _speed_ratio(rng: np.random.Generator) -> float:
    """Speed over the rigid liftoff speed: a mixture dense around the threshold."""
    u = rng.random()
    if u < 0.35:
        return float(rng.uniform(0.60, 0.86))
    if u < 0.65:
        return float(rng.uniform(0.86, 0.97))
    return float(rng.uniform(0.97, 1.15))


def _family_params(
    family: str, rng: np.random.Generator, trailer: Trailer, hand: str, bank_rad: float = 0.0
) -> dict[str, float]:
    u = rng.uniform

    def _liftoff(radius_m: float) -> float:
        return _liftoff_speed(trailer, radius_m, hand, bank_rad)

    if family == "ramp":
        radius = float(u(40.0, 150.0))
        v_arc = min(_speed_ratio(rng) * _liftoff(radius), 30.0)
        brake = 0.0 if rng.random() < 0.35 else float(u(0.5, 3.5))
        clo = float(u(40.0, 140.0))
        v0 = min(math.sqrt(v_arc**2 + 2 * brake * 0.8 * clo), 31.0)
        return {
            "radius_m": radius,
            "clothoid_m": clo,
            "entry_speed_mps": v0,
            "arc_speed_mps": v_arc,
            "brake_mps2": brake,
            "approach_s": float(u(3.0, 6.0)),
            "arc_s": 7.0,
        }
    if family == "spiral":
        r2 = float(u(40.0, 100.0))
        v = min(_speed_ratio(rng) * _liftoff(r2), 30.0)
        return {
            "start_radius_m": float(u(300.0, 600.0)),
            "end_radius_m": r2,
            "spiral_m": float(u(120.0, 260.0)),
            "speed_mps": v,
            "approach_s": float(u(3.0, 5.0)),
            "arc_s": 3.0,
        }
    if family in ("dlc", "obstacle"):
        short = family == "obstacle"
        return {
            "speed_mps": float(u(20.0, 30.0)),
            "change_m": float(u(35.0, 60.0) if short else u(50.0, 110.0)),
            "offset_m": float(u(2.5, 3.7)),
            "gap_m": float(u(0.0, 15.0) if short else u(15.0, 40.0)),
            "approach_s": float(u(3.0, 5.0)),
        }
    if family == "s-curve":
        r1, r2 = float(u(60.0, 250.0)), float(u(60.0, 250.0))
        r_min = min(r1, r2)
        v = min(_speed_ratio(rng) * 0.95 * _liftoff(r_min), 30.0)
        return {
            "radius1_m": r1,
            "radius2_m": r2,
            "arc1_m": float(u(30.0, 90.0)),
            "arc2_m": float(u(30.0, 90.0)),
            "clothoid_m": float(u(30.0, 80.0)),
            "speed_mps": v,
            "approach_s": float(u(3.0, 5.0)),
        }
    if family == "roundabout":
        radius = float(u(20.0, 35.0))
        v = min(_speed_ratio(rng) * _liftoff(radius), 16.0)
        return {
            "radius_m": radius,
            "turn_fraction": float(u(0.4, 0.7)),
            "clothoid_m": float(u(10.0, 25.0)),
            "entry_speed_mps": float(u(v, v + 6.0)),
            "speed_mps": v,
            "approach_s": float(u(4.0, 6.0)),
        }
    if family == "highway":
        return {
            "radius_m": float(u(300.0, 1000.0)),
            "clothoid_m": float(u(60.0, 150.0)),
            "speed_mps": float(u(22.0, 29.2)),
            "arc_s": float(u(8.0, 12.0)),
            "approach_s": float(u(3.0, 5.0)),
        }
    if family == "straight":
        return {
            "speed_mps": float(u(15.0, 29.0)),
            "speed_change_mps": float(u(-5.0, 3.0)),
            "wiggle_per_m": float(u(5e-5, 3e-4)),
            "wiggle_period_m": float(u(150.0, 400.0)),
            "duration_s": float(u(18.0, 24.0)),
        }
    raise ValueError(f"unknown family {family!r}")


def sample_population(
    set_name: str, n: int | None = None, seed: int | None = None
) -> list[DriveSpec]:
    """``n`` drive specs of the set ``set_name`` ("dev" or "heldout"), deterministic."""
    base = SET_SEEDS[set_name] if seed is None else seed
    count = SET_SIZES.get(set_name, 100) if n is None else n
    out = []
    for i in range(count):
        rng = np.random.default_rng([base, i])
        family = _pick(rng, FAMILIES)
        kind = _pick(rng, PRESET_WEIGHTS)
        preset, overrides = (
            ("thesis-loaded", _random_overrides(rng)) if kind == "random" else (kind, ())
        )
        hand = "left" if rng.random() < 0.5 else "right"
        trailer = _trailer(preset, overrides)
        # The bank from its own stream: the other draws stay those of a level population.
        bank = _draw_bank(np.random.default_rng([base, i, 1]), family)
        params = _family_params(
            family, rng, trailer, hand, bank if family in SUPERELEVATED else 0.0
        )
        name = f"{set_name}-{i:04d}-{family}"
        out.append(
            DriveSpec(
                name=name,
                family=family,
                preset=preset,
                overrides=overrides,
                hand=hand,
                seed=int(zlib.crc32(f"{base}|{i}".encode())),
                params=tuple(sorted(params.items())),
                bank_rad=bank,
            )
        )
    return out


# ======================================================================================
# Roads and speeds
# ======================================================================================
def _speed_fn(
    times: Sequence[float], speeds: Sequence[float]
) -> Callable[[np.ndarray], np.ndarray]:
    t_k, v_k = np.asarray(times, float), np.asarray(speeds, float)

    def speed(t: np.ndarray) -> np.ndarray:
        return np.interp(t, t_k, v_k)

    return speed


def road_and_speed(
    spec: DriveSpec,
) -> tuple[Road, Callable[[np.ndarray], np.ndarray], float]:
    """Road (already mirrored for a right hand), speed of time and duration of a spec."""
    p = dict(spec.params)
    segs: list[Segment]
    fam = spec.family
    if fam == "ramp":
        v0, va, b = p["entry_speed_mps"], p["arc_speed_mps"], p["brake_mps2"]
        approach = v0 * p["approach_s"]
        k = 1.0 / p["radius_m"]
        segs = [straight(approach), clothoid(p["clothoid_m"], 0.0, k), arc(p["radius_m"], 2000.0)]
        # Braking starts at the clothoid (as the driver sees the ramp), lasts until v_arc.
        t_b = p["approach_s"]
        t_e = t_b + ((v0 - va) / b if b > 0 else 0.0)
        t_clo = p["clothoid_m"] / (0.5 * (v0 + va))
        dur = t_b + max(t_clo, t_e - t_b) + p["arc_s"]
        speed = _speed_fn([0.0, t_b, t_e + 1e-6, dur + 10.0], [v0, v0, va, va])
    elif fam == "spiral":
        v = p["speed_mps"]
        segs = [
            straight(v * p["approach_s"]),
            clothoid(30.0, 0.0, 1.0 / p["start_radius_m"]),
            spiral(p["spiral_m"], p["start_radius_m"], p["end_radius_m"]),
            arc(p["end_radius_m"], 2000.0),
        ]
        dur = p["approach_s"] + (30.0 + p["spiral_m"]) / v + p["arc_s"]
        speed = _speed_fn([0.0, 1.0], [v, v])
    elif fam in ("dlc", "obstacle"):
        v = p["speed_mps"]
        e = p["offset_m"]
        segs = [
            straight(v * p["approach_s"]),
            lane_change(p["change_m"], e),
            straight(max(p["gap_m"], 0.1)),
            lane_change(p["change_m"], -e),
            straight(2000.0),
        ]
        dur = p["approach_s"] + (2 * p["change_m"] + p["gap_m"]) / v + 4.0
        speed = _speed_fn([0.0, 1.0], [v, v])
    elif fam == "s-curve":
        v = p["speed_mps"]
        k1, k2, lc = 1.0 / p["radius1_m"], -1.0 / p["radius2_m"], p["clothoid_m"]
        segs = [
            straight(v * p["approach_s"]),
            clothoid(lc, 0.0, k1),
            arc(p["radius1_m"], p["arc1_m"]),
            clothoid(lc, k1, k2),
            arc(-p["radius2_m"], p["arc2_m"]),
            clothoid(lc, k2, 0.0),
            straight(2000.0),
        ]
        dur = p["approach_s"] + (3 * lc + p["arc1_m"] + p["arc2_m"]) / v + 3.0
        speed = _speed_fn([0.0, 1.0], [v, v])
    elif fam == "roundabout":
        v0, v = p["entry_speed_mps"], p["speed_mps"]
        r, lc = p["radius_m"], p["clothoid_m"]
        turn = 2 * math.pi * r * p["turn_fraction"]
        approach = v0 * p["approach_s"]
        segs = [
            straight(approach),
            clothoid(lc, 0.0, 1.0 / r),
            arc(r, turn),
            clothoid(lc, 1.0 / r, 0.0),
            straight(2000.0),
        ]
        t_b = max(p["approach_s"] - 2.5, 0.5)
        t_e = t_b + max((v0 - v) / 2.0, 0.1)
        dur = p["approach_s"] + (2 * lc + turn) / v + 4.0
        speed = _speed_fn([0.0, t_b, t_e, dur + 10.0], [v0, v0, v, v])
    elif fam == "highway":
        v, k, lc = p["speed_mps"], 1.0 / p["radius_m"], p["clothoid_m"]
        segs = [
            straight(v * p["approach_s"]),
            clothoid(lc, 0.0, k),
            arc(p["radius_m"], v * p["arc_s"]),
            clothoid(lc, k, 0.0),
            straight(2000.0),
        ]
        dur = p["approach_s"] + (2 * lc) / v + p["arc_s"] + 2.0
        speed = _speed_fn([0.0, 1.0], [v, v])
    elif fam == "straight":
        v, dv, dur = p["speed_mps"], p["speed_change_mps"], p["duration_s"]
        amp, per = p["wiggle_per_m"], p["wiggle_period_m"]
        n_w = int(v * dur / per) + 2
        segs = [straight(v * 2.0)]
        for j in range(n_w):
            sgn = 1.0 if j % 2 == 0 else -1.0
            segs += [clothoid(per / 4, 0.0, sgn * amp), clothoid(per / 4, sgn * amp, 0.0)]
        segs.append(straight(2000.0))
        speed = _speed_fn([0.0, 0.3 * dur, 0.6 * dur, dur + 10], [v, v, max(v + dv, 5.0), v + dv])
    else:
        raise ValueError(f"unknown family {fam!r}")
    road = Road(tuple(segs))
    if spec.hand == "right":
        road = road.mirrored()
    return road, speed, float(round(dur, 2))


# ======================================================================================
# Labels and truth metadata
# ======================================================================================
def label_of(liftoff_time_s: float | None, min_load_fraction: float) -> str:
    """``lifting`` / ``near-miss`` (min inner load < 20 % static) / ``benign``."""
    if liftoff_time_s is not None:
        return LIFTING
    if min_load_fraction < NEAR_MISS_FRACTION:
        return NEAR_MISS
    return BENIGN


def curvature_onsets(t_s: np.ndarray, kappa: np.ndarray) -> list[float]:
    """Times at which ``|kappa|`` rises through :data:`ONSET_CURVATURE_PER_M` (s)."""
    a = np.abs(np.asarray(kappa, float)) >= ONSET_CURVATURE_PER_M
    idx = np.flatnonzero(a[1:] & ~a[:-1]) + 1
    out = [float(t_s[i]) for i in idx]
    if a.size and a[0]:
        out.insert(0, float(t_s[0]))
    return out


@dataclass
class DriveRecord:
    """A simulated (or cached) drive: where its bag is and its truth."""

    spec: DriveSpec
    bag: str
    label: str
    liftoff_time_s: float | None
    min_load_fraction: float
    curvature_onsets_s: list[float]
    status: str
    duration_s: float
    sim_wall_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def start_ns(self) -> int:
        """Bag stamp of the drive's ``t = 0`` (ns)."""
        return START_TIME_NS


def _meta(rec: DriveRecord) -> dict[str, Any]:
    d = asdict(rec)
    return d


def _record_from_meta(d: dict[str, Any]) -> DriveRecord:
    s = d["spec"]
    spec = DriveSpec(
        name=s["name"],
        family=s["family"],
        preset=s["preset"],
        overrides=tuple(s["overrides"]),
        hand=s["hand"],
        seed=int(s["seed"]),
        params=tuple((str(k), float(v)) for k, v in s["params"]),
        bank_rad=float(s["bank_rad"]),
    )
    return DriveRecord(
        spec=spec,
        bag=d["bag"],
        label=d["label"],
        liftoff_time_s=d["liftoff_time_s"],
        min_load_fraction=float(d["min_load_fraction"]),
        curvature_onsets_s=list(d["curvature_onsets_s"]),
        status=d["status"],
        duration_s=float(d["duration_s"]),
        sim_wall_s=float(d.get("sim_wall_s", 0.0)),
        extra=dict(d.get("extra", {})),
    )


# ======================================================================================
# Simulation and cache
# ======================================================================================
def simulate_spec(spec: DriveSpec, bag_path: str | os.PathLike[str]) -> DriveRecord:
    """Run one spec on the plant (realistic tyres) and write its bag; returns the record."""
    from liftoff_sim.plant import DriveInput, PlantConfig, plant_sensor_samples, simulate_plant

    from .sensors import SensorSpec

    t0 = time.perf_counter()
    trailer = spec.trailer()
    road, speed, dur = road_and_speed(spec)
    bank = bank_profile(spec, road)
    cfg = (
        PlantConfig.realistic() if bank is None else PlantConfig.realistic(timestep_s=BANKED_STEP_S)
    )
    drive = DriveInput(road.curvature, speed, dur, settle_s=1.0, bank_rad=bank)
    res = simulate_plant(trailer, drive, cfg)
    sp, imu = plant_sensor_samples(res, SensorSpec(), seed=spec.seed)
    onsets = curvature_onsets(res.t_s, res.curvature_per_m)
    label = label_of(res.liftoff_time_s, res.min_load_fraction)
    rec = DriveRecord(
        spec=spec,
        bag=os.fspath(bag_path),
        label=label,
        liftoff_time_s=res.liftoff_time_s,
        min_load_fraction=float(res.min_load_fraction),
        curvature_onsets_s=onsets,
        status=res.status.value,
        duration_s=float(res.t_s[-1]),
        extra={
            "peak_lateral_accel_mps2": float(
                np.max(np.abs(res.speed_mps**2 * res.curvature_per_m))
            ),
            "liftoff_side": res.liftoff_side,
        },
    )
    _write_bag(Path(bag_path), res, sp, imu, rec)
    rec.sim_wall_s = time.perf_counter() - t0
    return rec


def _write_bag(path: Path, res: Any, sp: Any, imu: Any, rec: DriveRecord) -> None:

    custom = {
        "generator": "liftoff_sim.population (MuJoCo plant, PlantConfig.realistic())",
        "drive": rec.spec.name,
        "family": rec.spec.family,
        "trailer": rec.spec.preset,
        "trailer_overrides": json.dumps(list(rec.spec.overrides)),
        "hand": rec.spec.hand,
        "label": rec.label,
        "liftoff_time_s": "none" if rec.liftoff_time_s is None else repr(rec.liftoff_time_s),
        "min_load_fraction": repr(rec.min_load_fraction),
        "curvature_onsets_s": json.dumps(rec.curvature_onsets_s),
    }
    records = sensor_records(sp, imu)
    # Truth at 100 Hz (every other 200 Hz record).
    t_lift = rec.liftoff_time_s
    step = max(1, round(0.01 / float(res.t_s[1] - res.t_s[0])))
    for i in range(0, res.t_s.size, step):
        t = float(res.t_s[i])
        k = float(res.curvature_per_m[i])
        left, right = float(res.left_wheel_load_n[i]), float(res.right_wheel_load_n[i])
        inner = left if k > 0 else (right if k < 0 else min(left, right))
        lifted = t_lift is not None and t >= t_lift
        if not lifted:
            inner = max(inner, 1.0)  # a dip shorter than the plant's 50 ms hold is no liftoff
        ns = START_TIME_NS + round(t * 1e9)
        v = float(res.speed_mps[i])
        fields = {
            "speed": v,
            "yaw_rate": float(res.yaw_rate_rps[i]),
            "curvature": k,
            "lateral_accel": v * v * k,
            "roll": float(res.roll_rad[i]),
            "roll_rate": 0.0,
            "inner_wheel_load": inner,
            "lifted": bool(lifted),
            "steady_roll": 0.0,
        }
        records.append(truth_record(ns, fields))
    tmp = path.with_suffix(".tmp")
    write_drive_bag(tmp, records, custom, path.name)
    os.replace(tmp, path)


def _cached(spec: DriveSpec, cache: Path) -> DriveRecord | None:
    key = spec.key()
    meta, bag = cache / f"{key}.json", cache / f"{key}.mcap"
    if meta.is_file() and bag.is_file():
        rec = _record_from_meta(json.loads(meta.read_text()))
        rec.bag = os.fspath(bag)
        return rec
    return None


def _work(args: tuple[DriveSpec, str]) -> dict[str, Any]:
    spec, cache = args
    key = spec.key()
    rec = simulate_spec(spec, Path(cache) / f"{key}.mcap")
    meta = _meta(rec)
    tmp = Path(cache) / f"{key}.json.tmp"
    tmp.write_text(json.dumps(meta))
    os.replace(tmp, Path(cache) / f"{key}.json")
    return meta


def run_population(
    specs: Iterable[DriveSpec],
    cache_dir: str | os.PathLike[str] = "out/quality-cache",
    processes: int = 2,
    progress: Callable[[int, int, DriveRecord], None] | None = None,
) -> list[DriveRecord]:
    """Simulate (or load from the cache) every spec; records in the specs' order."""
    cache = Path(cache_dir)
    cache.mkdir(parents=True, exist_ok=True)
    specs = list(specs)
    out: dict[str, DriveRecord] = {}
    todo = []
    for s in specs:
        rec = _cached(s, cache)
        if rec is None:
            todo.append(s)
        else:
            out[s.name] = rec
    done = len(out)
    if todo:
        # Longest first for a balanced pool.
        order = sorted(todo, key=lambda s: -road_and_speed(s)[2])
        jobs = [(s, os.fspath(cache)) for s in order]
        if processes > 1:
            import multiprocessing as mp

            ctx = mp.get_context("spawn")
            with ctx.Pool(processes) as pool:
                for meta in pool.imap_unordered(_work, jobs):
                    rec = _record_from_meta(meta)
                    out[rec.spec.name] = rec
                    done += 1
                    if progress is not None:
                        progress(done, len(specs), rec)
        else:
            for job in jobs:
                rec = _record_from_meta(_work(job))
                out[rec.spec.name] = rec
                done += 1
                if progress is not None:
                    progress(done, len(specs), rec)
    return [out[s.name] for s in specs]


def counts(records: Iterable[DriveRecord]) -> dict[str, int]:
    """Drives per label."""
    c = {LIFTING: 0, NEAR_MISS: 0, BENIGN: 0}
    for r in records:
        c[r.label] = c.get(r.label, 0) + 1
    return c


__all__ = [
    "BENIGN",
    "CROSS_SLOPED",
    "FAMILIES",
    "LIFTING",
    "NEAR_MISS",
    "NEAR_MISS_FRACTION",
    "ONSET_CURVATURE_PER_M",
    "SUPERELEVATED",
    "DriveRecord",
    "DriveSpec",
    "bank_profile",
    "code_version",
    "counts",
    "curvature_onsets",
    "label_of",
    "road_and_speed",
    "run_population",
    "sample_population",
    "simulate_spec",
]

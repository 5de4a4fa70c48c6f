"""``make quality``'s diagnostics of false warnings: the first WARNING's source (its reason
bits) per drive, warned benign drives counted by source and family, and by how close each
benign drive came to liftoff (its minimum inner load)."""

from __future__ import annotations

import math

import pytest

from benchmarks.quality import (
    MIN_LOAD_BANDS,
    NOMINAL,
    OURS,
    SWEEPS,
    false_warning_sources,
    point_metrics,
    report,
    run_levels,
    warning_source,
)
from liftoff_model import build_table, load_trailer
from liftoff_sim.population import BENIGN, START_TIME_NS, DriveRecord, DriveSpec
from liftoff_warning import samples
from liftoff_warning.monitor import Level, LiftoffMonitor
from liftoff_warning.reasons import Reason

_FIELDS = samples.FAST_LAYOUTS["sensor_msgs/msg/Imu"].fields


def _imu(yaw_rate_rps: float, roll_rad: float) -> list[float]:
    v = [0.0] * len(_FIELDS)
    v[_FIELDS.index("angular_velocity.z")] = yaw_rate_rps
    v[_FIELDS.index("orientation.x")] = math.sin(roll_rad / 2)
    v[_FIELDS.index("orientation.w")] = math.cos(roll_rad / 2)
    return v


def _steady_turn(table, frac: float, roll_rad: float | None, radius_m: float = 120.0):
    """Bag-like messages of a 5 s steady left turn at ``frac`` of the liftoff speed (roll:
    the model's, or ``roll_rad``)."""
    v = frac * table.lookup(1 / radius_m).speed_mps
    w = v / radius_m
    phi = table.expected_roll_rad(1 / radius_m, v * v / radius_m) if roll_rad is None else roll_rad
    msgs = []
    for i in range(1, 501):
        st = START_TIME_NS + i * 10_000_000
        msgs.append((samples.SPEED, st, [v]))
        msgs.append((samples.IMU, st + 2_000_000, _imu(w, phi)))
    return msgs


@pytest.fixture(scope="module")
def table():
    return build_table(load_trailer("thesis-loaded"))


def test_the_first_warning_is_attributed_to_the_threshold_that_raised_it(table):
    # 0.83 of the liftoff speed with the model's roll: the speed ratio (0.80) raises WARNING
    trace = run_levels(LiftoffMonitor(table), _steady_turn(table, 0.83, None))
    assert trace.first_warning_s is not None and 0.0 < trace.first_warning_s < 5.0
    assert trace.first_warning_reason & Reason.SPEED_RATIO
    assert warning_source(trace.first_warning_reason).startswith("SPEED_RATIO")
    assert Level.WARNING in trace.levels
    # 0.6 of it (lateral acceleration 0.36) but rolled to 0.7 of the liftoff roll: roll ratio
    lift_roll = table.lookup(1 / 120.0).roll_rad
    trace = run_levels(LiftoffMonitor(table), _steady_turn(table, 0.6, 0.7 * lift_roll))
    assert warning_source(trace.first_warning_reason).startswith("ROLL_RATIO")
    # a gentle turn: no WARNING, no source
    trace = run_levels(LiftoffMonitor(table), _steady_turn(table, 0.5, None))
    assert trace.first_warning_s is None and trace.first_warning_reason == 0
    assert trace.levels == [Level.UNAVAILABLE, Level.OK]  # waiting for the IMU, then OK


def test_warning_source_names_the_level_raising_bits_only():
    code = Reason.TIME_TO_LIFTOFF | Reason.ROLL_EXCESS | Reason.HOLDING | Reason.BANK_UNKNOWN
    assert warning_source(int(code)) == "TIME_TO_LIFTOFF+ROLL_EXCESS"
    assert warning_source(0) == "index"  # a peer's level comes from its one index


def test_sources_are_counted_by_family_most_frequent_first():
    warned = [
        ("ramp", "ROLL_RATIO"),
        ("dlc", "TIME_TO_LIFTOFF"),
        ("ramp", "TIME_TO_LIFTOFF"),
        ("dlc", "TIME_TO_LIFTOFF"),
        ("spiral", None),
    ]
    got = false_warning_sources(warned)
    assert list(got) == ["TIME_TO_LIFTOFF", "ROLL_RATIO", "unknown"]
    assert got["TIME_TO_LIFTOFF"] == {"dlc": 2, "ramp": 1}
    assert list(got["TIME_TO_LIFTOFF"]) == ["dlc", "ramp"]


def _benign(name: str, family: str, min_load: float) -> DriveRecord:
    spec = DriveSpec(name, family, "thesis-loaded", (), "left", 0, ())
    return DriveRecord(spec, "", BENIGN, None, min_load, [], "ok", 10.0)


def _five_benign():
    """Five benign drives, three warned at ours' nominal point (name -> source)."""
    recs = [
        _benign("a", "ramp", 0.25),
        _benign("b", "ramp", 0.35),
        _benign("c", "dlc", 0.5),
        _benign("d", "highway", 0.95),
        _benign("e", "straight", 1.0),
    ]
    warned = {"a": "ROLL_RATIO", "b": "TIME_TO_LIFTOFF", "d": "TIME_TO_LIFTOFF"}
    i = SWEEPS[OURS].index(NOMINAL[OURS])
    evals = {}
    for r in recs:
        rows: list[dict] = [{"warning": False, "advisory": False} for _ in SWEEPS[OURS]]
        src = warned.get(r.spec.name)
        rows[i] = {
            "warning": src is not None,
            "advisory": src is not None,
            "first_warning_s": 1.0 if src else None,
            "first_warning_source": src,
        }
        evals[r.spec.name] = {"results": {OURS: rows}}
    return recs, evals, i


def test_point_metrics_band_the_benign_drives_by_their_minimum_load():
    recs, evals, i = _five_benign()
    m = point_metrics(recs, evals, OURS, i)
    assert m["false_warning"] == pytest.approx(60.0)
    bands = {(lo, hi): (n, w) for lo, hi, n, w in m["false_warning_by_min_load"]}
    assert [(lo, hi) for lo, hi, _n, _w in m["false_warning_by_min_load"]] == list(MIN_LOAD_BANDS)
    assert bands[(0.2, 0.4)] == (2, 2)
    assert bands[(0.4, 0.6)] == (1, 0)
    assert bands[(0.6, 0.8)] == (0, 0)
    assert bands[(0.8, math.inf)] == (2, 1)
    assert m["false_warning_sources"] == {
        "ROLL_RATIO": {"ramp": 1},
        "TIME_TO_LIFTOFF": {"highway": 1, "ramp": 1},
    }


def test_the_report_prints_the_sources_and_bands_and_keeps_each_false_warnings_start(tmp_path):
    recs, evals, _i = _five_benign()
    lines: list[str] = []
    out = report(recs, evals, tmp_path, False, echo=lines.append, algorithms=(OURS,))
    text = "\n".join(lines)
    assert "TIME_TO_LIFTOFF: 2 (highway 1, ramp 1)" in text
    assert "ROLL_RATIO: 1 (ramp 1)" in text
    head = next(i for i, ln in enumerate(lines) if "by their minimum inner load" in ln)
    band_row = lines[head + 2]  # (after the bands' header)
    assert band_row.split()[1:] == ["100.0%", "0.0%", "nan%", "50.0%"]
    assert out["nominal"][OURS]["false_warning_first"] == {
        "a": [1.0, "ROLL_RATIO"],
        "b": [1.0, "TIME_TO_LIFTOFF"],
        "d": [1.0, "TIME_TO_LIFTOFF"],
    }

"""Online calibration (issue 11): segments, the steady-roll fit, store, apply rule, tools.

Fast: synthetic segments from the model itself, synthetic evaluations, the bundled (rigid
model) bags, and one short MuJoCo plant drive (~20 s).  The full plant proof is
``python -m benchmarks.calibration``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import liftoff_model as lm
from liftoff_warning.calibration import (
    CalibrationError,
    CalibrationParams,
    CalibrationState,
    Segment,
    SegmentDetector,
    SegmentKind,
    estimate,
    trailer_with,
)
from liftoff_warning.calibration.store import CalibrationStore, trailer_fingerprint
from liftoff_warning.monitor import Evaluation, Level
from liftoff_warning.service import CalibrationMode, CalibrationService

BAGS = Path(__file__).resolve().parents[2] / "bags"
RIGID = CalibrationParams(tyre_stiffness_n_per_m=0.0)


@pytest.fixture(scope="module")
def base() -> lm.Trailer:
    return lm.load_trailer("thesis-loaded")


def model_segments(true: lm.Trailer, n: int, seed: int = 0, noise_deg: float = 0.05, bias=0.0):
    """Curve segments whose roll is the true trailer's steady roll (+ noise + bias)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        side = 1 if i % 2 == 0 else -1
        r = float(rng.uniform(150, 600))
        a_l = lm.liftoff(true, r, "left" if side > 0 else "right").lateral_accel_mps2
        a = float(rng.uniform(0.45, 0.65)) * a_l
        psi = lm.solve_steady(
            true,
            lateral_accel_mps2=a,
            curvature_per_m=1 / r,
            direction="left" if side > 0 else "right",
        ).roll_rad
        roll = side * float(psi) + bias + math.radians(noise_deg) * rng.standard_normal()
        out.append(
            Segment(
                SegmentKind.CURVE,
                10.0 * i,
                10.0 * i + 8,
                math.sqrt(a * r),
                side / r,
                side * a,
                roll,
                math.radians(0.05),
                32,
            )
        )
    return out


@pytest.mark.parametrize(("dh", "t"), [(0.3, 0.0), (0.8, 0.0), (0.0, 0.1)])
def test_fit_recovers_height_and_offset(base, dh, t):
    true = trailer_with(base, base.cg_height_m + dh, t)
    est = estimate(base, model_segments(true, 8), RIGID)
    assert est.cg_height_m == pytest.approx(true.cg_height_m, abs=0.03)
    assert est.cg_lat_m == pytest.approx(t, abs=0.01)
    for r in (100.0, 300.0):
        for d in (1, -1):
            f = est.figure(r, d)
            v = lm.liftoff(true, r, "left" if d > 0 else "right").speed_mps
            assert f.low_mps <= v <= f.high_mps or abs(f.speed_mps / v - 1) < 0.01
            assert abs(f.speed_mps / v - 1) < 0.02
    assert est.state == CalibrationState.MISMATCH
    assert est.curves_used == 8


def test_states_and_roll_bias(base):
    true = base
    assert estimate(base, [], RIGID).state == CalibrationState.LEARNING
    assert estimate(base, model_segments(true, 2), RIGID).state == CalibrationState.LEARNING
    est = estimate(base, model_segments(true, 8), RIGID)
    assert est.state == CalibrationState.CONFIDENT and est.max_half_width_ratio <= 0.05
    # a roll-sensor bias is a lean (an offset) unless commissioned
    biased = model_segments(true, 8, bias=math.radians(0.5))
    assert abs(estimate(base, biased, RIGID).cg_lat_m) > 0.01
    p = CalibrationParams(tyre_stiffness_n_per_m=0.0, roll_bias_rad=math.radians(0.5))
    assert estimate(base, biased, p).cg_lat_m == pytest.approx(0.0, abs=0.005)


def test_banked_segment_rejected(base):
    segs = model_segments(base, 8)
    s = segs[3]
    banked = Segment(
        s.kind,
        s.start_s,
        s.end_s,
        s.speed_mps,
        s.curvature_per_m,
        s.lateral_accel_mps2,
        s.roll_rad - s.direction * 0.05,
        s.roll_std_rad,
        s.bins,
    )
    segs[3] = banked
    est = estimate(base, segs, RIGID)
    assert est.segments_rejected == 1
    assert est.cg_height_m == pytest.approx(base.cg_height_m, abs=0.02)


def test_weight_product_only_and_measured(base):
    """Only W x h is learned at the configured weight; a measured weight removes the bias."""
    true = trailer_with(base, base.cg_height_m + 0.5, 0.0, 0.6 * base.box_weight_n)
    v_true = lm.liftoff(true, 100, "left").speed_mps
    est = estimate(base, model_segments(true, 8), RIGID)
    assert est.figure(100.0, 1).speed_mps / v_true - 1 > 0.1  # documented bias (+15-18 %)
    p = CalibrationParams(tyre_stiffness_n_per_m=0.0, known_box_weight_n=true.box_weight_n)
    est = estimate(base, model_segments(true, 8), p)
    assert est.weight_measured
    assert est.figure(100.0, 1).speed_mps == pytest.approx(v_true, rel=0.01)


def test_axle_load_input_measures_the_weight(base):
    """The axle-load input (EBS) gives W_C by the static balance: the 60 % box is learned."""
    from liftoff_model.statics import axle_load_n

    true = trailer_with(base, base.cg_height_m + 0.5, 0.0, 0.6 * base.box_weight_n)
    v_true = lm.liftoff(true, 100, "left").speed_mps
    svc = CalibrationService(base, CalibrationMode.ADVISE, params=RIGID)
    svc.segments = model_segments(true, 8)
    assert svc._refit().figure(100.0, 1).speed_mps / v_true - 1 > 0.1  # without it: biased
    rng = np.random.default_rng(3)
    n_true = axle_load_n(true)
    got = [
        svc.on_axle_load(1.0 + 0.1 * i, n_true * (1 + 0.03 * rng.standard_normal()))
        for i in range(3000)
    ]  # 5 min at 10 Hz, 3 % noise (bumps, braking)
    assert any(e is not None for e in got)
    est = svc.estimate
    assert est is not None and est.weight_measured
    assert est.box_weight_n == pytest.approx(true.box_weight_n, rel=0.01)
    assert est.figure(100.0, 1).speed_mps == pytest.approx(v_true, rel=0.01)
    assert svc.axle_load_rejected == 0
    # faults change nothing and are counted: NaN, out-of-order, less than the empty trailer
    before = svc.params.known_box_weight_n
    for stamp, load in ((400.0, math.nan), (10.0, n_true), (401.0, 1.0), (402.0, -5.0)):
        assert svc.on_axle_load(stamp, load) is None
    assert svc.axle_load_rejected == 4 and svc.params.known_box_weight_n == before
    off = CalibrationService(base, CalibrationMode.OFF)
    assert off.on_axle_load(1.0, n_true) is None and off.params.known_box_weight_n is None


def test_bad_params_name_the_field(base):
    with pytest.raises(CalibrationError, match="roll_bias"):
        estimate(base, [], CalibrationParams(roll_bias_rad=math.nan))
    with pytest.raises(CalibrationError, match="known_box_weight"):
        CalibrationParams(known_box_weight_n=-1.0).validate()
    with pytest.raises(lm.ConfigError, match="calibration = 'on'"):
        CalibrationMode.parse("on")


# -- segment detection on synthetic evaluations -----------------------------------------
def _ev(t, v, k, roll, valid=True, bank=0.0):
    return Evaluation(
        t,
        valid,
        Level.OK,
        "",
        speed_mps=v,
        curvature_per_m=k,
        lateral_accel_mps2=v * v * k,
        roll_rad=roll,
        road_bank_rad=bank,
    )


@pytest.mark.parametrize(("bank", "used"), [(0.0, True), (0.008, True), (-0.03, False)])
def test_detector_rejects_banked_curves(bank, used):
    """A curve on a road banked beyond max_road_bank_rad (bank_source topic/estimate) is not
    a segment: the fit is against the flat-road model."""
    det = SegmentDetector()
    segs = []
    for i in range(1500):  # 15 s of a steady left curve, 2 m/s^2
        segs += det.add(_ev(0.01 * i, 20.0, 1 / 200, 0.02, bank=bank))[0]
    segs += det.flush()
    curves = [s for s in segs if s.kind == SegmentKind.CURVE]
    assert bool(curves) == used
    assert (det.banked_evaluations > 0) == (not used)


def test_detector_steady_curve_transient_and_stop():
    det = SegmentDetector()
    segs: list[Segment] = []
    t = 0.0
    dt = 0.01

    def run(seconds, v, k, roll):
        nonlocal t
        for _ in range(round(seconds / dt)):
            out, stop = det.add(
                _ev(
                    t,
                    v(t) if callable(v) else v,
                    k(t) if callable(k) else k,
                    roll(t) if callable(roll) else roll,
                )
            )
            segs.extend(out)
            t += dt
            if stop:
                segs.append("stop")  # type: ignore[arg-type]

    run(10, 20.0, 0.0, 0.0)  # straight: one straight segment
    t0 = t
    run(8, 20.0, lambda x: min(1.0, (x - t0) / 8) / 200, lambda x: 0.02 * min(1.0, (x - t0) / 8))
    run(12, 20.0, 1 / 200, 0.02)  # steady left curve: 2 m/s^2
    t1 = t
    run(6, 20.0, lambda x: (1 + 0.3 * math.sin(3 * (x - t1))) / 200, 0.02)  # wavering: nothing
    run(10, 20.0, 0.0, 0.0)
    curves = [s for s in segs if isinstance(s, Segment) and s.kind == SegmentKind.CURVE]
    straights = [s for s in segs if isinstance(s, Segment) and s.kind == SegmentKind.STRAIGHT]
    assert len(curves) == 1
    c = curves[0]
    assert c.direction == 1 and c.lateral_accel_mps2 == pytest.approx(2.0, rel=1e-3)
    assert c.roll_rad == pytest.approx(0.02) and 8.0 <= c.duration_s <= 12.5
    assert len(straights) >= 1
    run(301, 0.0, 0.0, 0.0)  # a stop long enough to reload
    assert "stop" in segs


# -- store, service, apply rule --------------------------------------------------------
def test_store_restart_and_new_trailer(tmp_path, base):
    path = tmp_path / "cal.json"
    segs = model_segments(base, 3)
    st = CalibrationStore(path)
    st.save("truck-7", trailer_fingerprint(base), segs)
    again = CalibrationStore(path)
    assert again.load("truck-7", trailer_fingerprint(base)) == segs
    other = trailer_with(base, 1.0, 0.0)
    assert again.load("truck-7", trailer_fingerprint(other)) == []
    assert again.load("truck-8", trailer_fingerprint(base)) == []
    svc = CalibrationService(
        base, CalibrationMode.ADVISE, trailer_id="truck-7", store_path=str(path)
    )
    assert svc.estimate is not None and svc.estimate.curves_used == 3
    path.write_text("{not json")
    with pytest.raises(CalibrationError, match="calibration_store"):
        CalibrationStore(path)


def test_apply_is_conservative(base):
    svc = CalibrationService(base, CalibrationMode.APPLY, params=RIGID)
    higher = trailer_with(base, base.cg_height_m + 0.5, 0.0)  # lower liftoff speed
    svc.segments = model_segments(higher, 4, noise_deg=0.3)
    est = svc._refit()
    assert est.state != CalibrationState.LEARNING and est.max_half_width_ratio > 0.025
    assert svc.take_table() is not None  # lower: applied as soon as confident
    lower = trailer_with(base, base.cg_height_m - 0.3, 0.0)  # higher liftoff speed
    unweighed = CalibrationService(base, CalibrationMode.APPLY, params=RIGID)
    unweighed.segments = model_segments(lower, 12, noise_deg=0.05)
    unweighed._refit()
    assert unweighed.take_table() is None  # higher needs a measured weight
    weighed = CalibrationParams(tyre_stiffness_n_per_m=0.0, known_box_weight_n=base.box_weight_n)
    svc2 = CalibrationService(base, CalibrationMode.APPLY, params=weighed)
    svc2.segments = model_segments(lower, 4, noise_deg=0.3)
    est = svc2._refit()
    assert 0.025 < est.max_half_width_ratio <= 0.05
    assert svc2.take_table() is None  # higher: not yet
    svc2.segments = model_segments(lower, 12, noise_deg=0.05)
    est = svc2._refit()
    assert est.max_half_width_ratio <= 0.025 and svc2.take_table() is not None


# -- replay and tools on the bundled bags -------------------------------------------------
_WARNED: dict[tuple[str, str], bool] = {}


def _warned(bag, trailer, calibration=None):
    from liftoff_warning.replay import replay_offline

    if calibration is None and (bag, trailer) in _WARNED:
        return _WARNED[bag, trailer]

    res = replay_offline(
        BAGS / bag,
        lm.build_table(lm.load_trailer(trailer)),
        keep_series=False,
        calibration=calibration,
    )
    warned = res.first_level_s.get("ADVISORY") is not None
    if calibration is None:
        _WARNED[bag, trailer] = warned
    return warned


BENIGN = {
    "highway-curve-loaded-left.mcap": "thesis-loaded",
    "roundabout-unloaded-left.mcap": "thesis-unloaded",
}


def test_apply_warns_a_subset_on_benign_drives():
    for bag, true in BENIGN.items():
        for configured in ("thesis-loaded", "thesis-unloaded"):
            svc = CalibrationService(lm.load_trailer(configured), CalibrationMode.APPLY)
            applied = _warned(bag, configured, svc)
            if applied:
                assert _warned(bag, true) or _warned(bag, configured), (bag, configured)


def test_replay_and_calibrate_cli(tmp_path, capsys):
    from liftoff_warning.replay.cli import main as replay_main
    from liftoff_warning.tools.calibrate import main as cal_main

    bag = str(BAGS / "highway-curve-loaded-left.mcap")
    assert replay_main([bag, "--param", "calibration=bogus"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "calibration = 'bogus'" in err
    store = tmp_path / "s.json"
    assert (
        replay_main(
            [
                bag,
                "--quiet",
                "--param",
                "calibration=advise",
                "--param",
                "trailer_id=t1",
                "--calibration-store",
                str(store),
            ]
        )
        == 0
    )
    assert "t1" in json.loads(store.read_text())["trailers"]
    out = tmp_path / "cal.toml"
    assert (
        cal_main([bag, str(BAGS / "highway-curve-loaded-right.mcap"), "-o", str(out), "--json"])
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc["curves_used"] >= 2 and len(doc["liftoff"]) == 4
    tr = lm.load_trailer(str(out))
    assert tr.cg_height_m == pytest.approx(doc["cg_height_m"])
    assert cal_main(["/nonexistent.mcap"]) == 2
    assert "no such file" in capsys.readouterr().err
    # the axle-load reading gives the weight (the configured trailer's own load: unchanged)
    from liftoff_model.statics import axle_load_n

    n = axle_load_n(lm.load_trailer("thesis-loaded"))
    assert cal_main([bag, "--axle-load", f"{0.8 * n}", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert (
        doc["weight_measured"]
        and doc["box_weight_n"] < lm.load_trailer("thesis-loaded").box_weight_n
    )
    assert cal_main([bag, "--axle-load", "-3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "axle_load = -3.0 N" in err
    assert cal_main([bag, "--axle-load", f"{n}", "--weight", "1e5"]) == 2
    assert "not both" in capsys.readouterr().err


# -- one short MuJoCo plant drive -----------------------------------------------------------
#: The plant's quasi-static liftoff speed at R = 100 m (realistic tyres) of the CG +0.3 m
#: case, from ``python -m benchmarks.calibration`` (quasi_static_liftoff_speed, ~40 s).
PLANT_TRUTH_CG03_MPS = 15.852


def test_plant_drive_cg_higher(base):
    pytest.importorskip("mujoco")
    from benchmarks.calibration import CASES, run_case

    out = run_case(CASES[0], n_curves=2)
    hist = out["history"]
    _t, est = hist[-1]
    v = est.figure(100.0, 1).speed_mps
    assert est.curves_used == 2 and est.max_half_width_ratio < 0.1
    assert abs(v / PLANT_TRUTH_CG03_MPS - 1) < 0.05
    assert lm.liftoff(base, 100, "left").speed_mps / PLANT_TRUTH_CG03_MPS - 1 > 0.15

"""liftoff-fleet: Dask runs over the bundled bags plus corrupt copies (tests/fleet_helpers).

A LocalCluster with 2 worker processes on 127.0.0.1; no rclpy anywhere.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from fleet_helpers import BAGS, GARBAGE, TRAILER_MAP, TRUNCATED, local_client, make_drive_dir

from liftoff_warning.fleet import metrics
from liftoff_warning.fleet.cli import main, prepare, run_fleet
from liftoff_warning.monitor import Level, MonitorParams
from liftoff_warning.replay import replay_offline
from liftoff_warning.service import load_liftoff_table

pytestmark = pytest.mark.timeout(600)


@pytest.fixture(scope="module")
def client():
    c, cluster = local_client(2)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def drives(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_drive_dir(tmp_path_factory.mktemp("fleet"))


@pytest.fixture(scope="module")
def tmap(drives: Path) -> str:
    p = drives.parent / "trailers.csv"
    p.write_text(TRAILER_MAP)
    return str(p)


@pytest.fixture(scope="module")
def first_run(client, drives: Path, tmap: str):
    out = drives.parent / "out"
    plan = prepare([str(drives)], trailer_map=tmap)
    res = run_fleet(plan, out, client=client, progress=None)
    return plan, out, res


def _rows(out: Path) -> dict[str, dict]:
    return {r["file"]: r for r in pq.read_table(out / "drives.parquet").to_pylist()}


def test_cluster_is_loopback_only(client) -> None:
    info = client.scheduler_info()
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    assert len(info["workers"]) == 2
    assert all(a.startswith("tcp://127.0.0.1:") for a in info["workers"])
    assert all(w["nthreads"] == 1 for w in info["workers"].values())


def _profiler_enabled() -> bool:
    import dask

    return bool(dask.config.get("distributed.worker.profile.enabled"))


def test_local_workers_without_the_profiler_and_with_a_large_trim_threshold(client) -> None:
    # ~10 % of a replay's CPU (bench_fleet); the nannies pass the config to the workers
    assert set(client.run(_profiler_enabled).values()) == {False}
    assert _profiler_enabled()  # only the cluster's workers: the caller's config is untouched
    from liftoff_warning.fleet.runner import WORKER_TRIM_BYTES

    trims = client.run(lambda: __import__("os").environ.get("MALLOC_TRIM_THRESHOLD_"))
    assert set(trims.values()) == {str(WORKER_TRIM_BYTES)}
    mmaps = client.run(lambda: __import__("os").environ.get("MALLOC_MMAP_THRESHOLD_"))
    assert set(mmaps.values()) == {str(WORKER_TRIM_BYTES)}


def test_rows_and_errors(first_run, drives: Path) -> None:
    _, out, res = first_run
    stats = res["stats"]
    n = len(list(drives.glob("*.mcap")))
    assert stats.total == n == 17 and stats.computed == n and stats.cached == 0
    assert not stats.rclpy_on_workers, "the offline replay imported rclpy on a worker"
    rows = _rows(out)
    assert len(rows) == n
    assert rows[GARBAGE]["error"] and rows[GARBAGE]["evaluations"] == 0
    trunc = rows[TRUNCATED]
    assert trunc["error"] and trunc["evaluations"] > 1000  # what was read before the fault
    good = {k: r for k, r in rows.items() if k not in (GARBAGE, TRUNCATED)}
    assert all(r["error"] == "" for r in good.values())
    assert {r["trailer"] for k, r in good.items() if "unloaded" in k} == {"thesis-unloaded"}
    fast = good["ramp-too-fast-loaded-left.mcap"]
    assert fast["truth_liftoff_s"] == pytest.approx(17.49, abs=0.01)
    assert fast["warning_lead_s"] >= 2.5 and fast["critical_lead_s"] > 0
    assert fast["near_miss_episodes"] >= 1 and fast["direction"] == "left"
    assert good["ramp-too-fast-loaded-right.mcap"]["direction"] == "right"
    assert good["straight-noise-loaded-left.mcap"]["direction"] == "straight"
    for r in good.values():
        assert r["distance_km"] > 0.3
        assert r["duration_s"] > 20
        if r["truth_liftoff_s"] is None:
            assert r["warning_lead_s"] is None and r["critical_lead_s"] is None
    # events: every level change, with a reason
    ev = pq.read_table(out / "events.parquet").to_pylist()
    mine = [e for e in ev if e["file"] == "ramp-too-fast-loaded-left.mcap"]
    assert [e["level"] for e in mine][:4] == ["OK", "ADVISORY", "WARNING", "CRITICAL"]
    assert all(e["reason_code"] and e["reason"] for e in ev)
    assert (out / "report.html").is_file() and (out / "distributions.parquet").is_file()


def test_rows_equal_per_drive_replay(first_run, drives: Path) -> None:
    """Each row's first-level times (and the stored replay summary) equal replay_offline."""
    plan, out, _ = first_run
    rows = _rows(out)
    tables = {t: load_liftoff_table(t) for t in ("thesis-loaded", "thesis-unloaded")}
    for spec in plan.specs:
        if spec.name == GARBAGE:
            continue
        lt = tables[spec.trailer]
        ref = replay_offline(
            spec.path,
            lt.table,
            MonitorParams(),
            None,
            None,
            heartbeat_period_s=1.0,
            trailer=f"{lt.table.trailer.name} ({lt.description})",
            keep_series=False,
        ).to_dict()
        row = rows[spec.name]
        for lvl in ("ADVISORY", "WARNING", "CRITICAL"):
            assert row[f"first_{lvl.lower()}_s"] == ref["first_level_s"][lvl], (spec.name, lvl)
        part = json.loads((out / "parts" / f"{spec.key}.json").read_text())
        assert part["replay"] == json.loads(json.dumps(ref)), spec.name  # liftoff-replay --json
        assert row["time_warning_s"] == ref["time_in_level_s"]["WARNING"]
        assert row["max_speed_ratio"] == ref["max_speed_ratio"]["value"]


def test_rerun_skips_and_param_change_recomputes(first_run, client, drives: Path, tmap: str):
    plan, out, _ = first_run
    before = _rows(out)
    again = run_fleet(prepare([str(drives)], trailer_map=tmap), out, client=client, progress=None)
    assert again["stats"].computed == 0 and again["stats"].cached == len(plan.specs)
    assert _rows(out) == before
    plan2 = prepare([str(drives)], trailer_map=tmap, params=["warning_ttl_s=5.0"])
    assert {s.key for s in plan2.specs}.isdisjoint(s.key for s in plan.specs)
    changed = run_fleet(plan2, out, client=client, progress=None)
    assert changed["stats"].computed == len(plan.specs)
    rows = _rows(out)
    f = "ramp-too-fast-loaded-left.mcap"
    assert rows[f]["first_warning_s"] < before[f]["first_warning_s"]


def test_worker_count_does_not_change_results(first_run, drives: Path, tmap: str, tmp_path):
    """The CLI with its own 1-worker LocalCluster gives the rows of the 2-worker run."""
    plan, out, _ = first_run
    sub = tmp_path / "sub"
    sub.mkdir()
    names = ["ramp-too-fast-loaded-right.mcap", "roundabout-unloaded-left.mcap", GARBAGE]
    for n in names:
        (sub / n).symlink_to(drives / n)
    out1 = tmp_path / "out1"
    rc = main([str(sub / "*.mcap"), "--trailer-map", tmap, "-o", str(out1), "--workers", "1"])
    assert rc == 1  # the garbage drive is an error row
    one = _rows(out1)
    by_name = {s.name: s for s in plan.specs}
    skip = ("path", "compute_s", "cache_key", "mtime")
    for n in names:
        part = json.loads((out / "parts" / f"{by_name[n].key}.json").read_text())
        a = {k: v for k, v in one[n].items() if k not in skip}
        b = {k: v for k, v in part["row"].items() if k not in skip}
        if n == GARBAGE:
            a.pop("error"), b.pop("error")  # the message names the path
        assert a == b, n


def test_batches_of_drives_give_the_rows_of_single_drive_tasks(first_run, client, tmp_path):
    """Three drives per task (the last batch shorter): the same rows and events."""
    from liftoff_warning.fleet.runner import MAX_BATCH, batch_size

    assert [batch_size(n, 2) for n in (0, 15, 16, 40, 64, 10_000)] == [1, 1, 1, 2, 4, MAX_BATCH]
    plan, out, _ = first_run
    out3 = tmp_path / "out3"
    res = run_fleet(plan, out3, client=client, progress=None, batch=3, window=2)
    assert res["stats"].computed == len(plan.specs) and res["stats"].lost == 0
    skip = ("compute_s",)
    for spec in plan.specs:
        a = json.loads((out / "parts" / f"{spec.key}.json").read_text())
        b = json.loads((out3 / "parts" / f"{spec.key}.json").read_text())
        assert {k: v for k, v in a["row"].items() if k not in skip} == {
            k: v for k, v in b["row"].items() if k not in skip
        }, spec.name
        assert a["events"] == b["events"], spec.name


def test_trailer_map_no_match_is_an_error_row(client, drives: Path, tmp_path) -> None:
    csv = tmp_path / "only-loaded.csv"
    csv.write_text("glob,trailer\n*-loaded-*,thesis-loaded\n")
    out = tmp_path / "o"
    res = run_fleet(
        prepare(
            [str(drives / "r*unloaded*.mcap"), str(drives / "ramp-correct-loaded-left.mcap")],
            trailer_map=str(csv),
        ),
        out,
        client=client,
        progress=None,
    )
    rows = _rows(out)
    assert res["stats"].computed == 1
    unl = [r for n, r in rows.items() if "unloaded" in n]
    assert len(unl) == 3 and all("no row of --trailer-map" in r["error"] for r in unl)
    assert rows["ramp-correct-loaded-left.mcap"]["error"] == ""


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["{d}/nothing-*.mcap"], "no drive found"),
        (["{d}/missing.mcap"], "no such file"),
        (["{d}", "--trailer-map", "{bad_csv}"], "bad.csv:3"),
        (["{d}", "--trailer-map", "{no_header}"], "no-header.csv:1"),
        (["{d}", "--param", "warning_speed_ratio=abc"], "warning_speed_ratio"),
        (["{d}", "--param", "warnin_speed_ratio=0.8"], "warnin_speed_ratio"),
        (["{d}", "--param", "warning_speed_ratio=5"], "warning_speed_ratio"),
        (["{d}", "--trailer", "no-such-preset"], "no-such-preset"),
        (["{d}", "--topic-map", "sped=/x"], "--topic-map"),
        (["{d}", "--trailer", "thesis-loaded", "--trailer-map", "{bad_csv}"], "not allowed"),
        (["{d}", "--workers", "0"], "--workers"),
    ],
)
def test_user_errors_one_line_exit_2(argv, needle, tmp_path, drives: Path, capsys) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("glob,trailer\n*,thesis-loaded\n*x*,thesis-loaded,extra\n")
    nh = tmp_path / "no-header.csv"
    nh.write_text("*,thesis-loaded\n")
    args = [a.format(d=drives, bad_csv=bad, no_header=nh) for a in argv]
    rc = main([*args, "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and err.startswith("liftoff-fleet: error:"), err
    assert needle in err


def test_console_script_no_traceback(tmp_path) -> None:
    exe = Path(sys.executable).with_name("liftoff-fleet")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "liftoff_warning.fleet.cli"]
    p = subprocess.run(
        [*cmd, str(tmp_path / "*.mcap"), "-o", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.count("\n") == 1 and "no drive found" in p.stderr


def test_the_fleet_path_imports_no_rclpy() -> None:
    """A fresh interpreter running one drive through the fleet's task code loads no rclpy
    (the test process itself may have it: the ROS layer's tests import it)."""
    code = (
        "import sys\n"
        "from liftoff_warning.fleet import adapter, cli, tasks\n"
        "from liftoff_warning.replay import replay_offline\n"
        "from liftoff_warning.service import load_liftoff_table\n"
        f"replay_offline({str(BAGS / 'roundabout-loaded-left.mcap')!r}, "
        "load_liftoff_table('thesis-loaded').table, keep_series=False)\n"
        "assert 'rclpy' not in sys.modules, sorted(m for m in sys.modules if 'rcl' in m)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr


# -- metrics (pure) ----------------------------------------------------------------------
U, OK, A, W, C = (
    int(x) for x in (Level.UNAVAILABLE, Level.OK, Level.ADVISORY, Level.WARNING, Level.CRITICAL)
)


def test_open_interval_lead_rules() -> None:
    t = np.arange(10, dtype=float)
    lead = metrics.open_interval_lead
    lv = np.array([OK, W, W, OK, W, U, C, U, W, W])
    assert lead(t, lv, 8.5, W) == pytest.approx(8.5 - 4)  # UNAVAILABLE does not close it
    assert lead(t, lv, 6.2, C) == pytest.approx(0.2)
    assert lead(t, lv, 8.5, C) is None  # a WARNING closed the CRITICAL interval
    assert lead(t, lv, 3.5, W) is None  # OK at liftoff: no warning open
    lv2 = np.array([OK, U, U, W, U, U, U, U, U, U])
    assert lead(t, lv2, 9.0, W) == pytest.approx(6.0)  # UNAVAILABLE never opens one
    lv3 = np.array([U] * 10)
    assert lead(t, lv3, 9.0, W) is None


def test_near_miss_and_histograms() -> None:
    t = np.arange(0, 10, 0.1)
    ratio = np.where((t > 2) & (t < 3) | (t > 3.5) & (t < 4) | (t > 7) & (t < 8), 0.85, 0.3)
    eps = metrics.near_miss_episodes(t, ratio, 0.0)
    assert len(eps) == 2  # the first two are < 1 s apart
    assert eps[0]["peak_ratio"] == pytest.approx(0.85)
    direction = np.where(t < 5, 1, -1).astype(np.int8)
    dur = np.full(t.shape, 0.1)
    h = metrics.histograms(ratio, direction, dur)
    assert sum(h["left"]) == pytest.approx(5.0) and sum(h["right"]) == pytest.approx(5.0)
    assert metrics.distance_km(t, np.full(t.shape, 20.0)) == pytest.approx(20 * 9.9 / 1000)
    assert math.isclose(metrics.NEAR_MISS_RATIO**0.5, 0.894427, rel_tol=1e-6)


def test_killed_run_resumes_with_the_missing_drives_only(first_run, client, drives, tmap):
    plan, out, _ = first_run
    run_fleet(plan, out, client=client, progress=None)  # the default-parameter parts again
    gone = [s for s in plan.specs[::3]]
    for s in gone:
        (out / "parts" / f"{s.key}.json").unlink()
    (out / "parts" / f".{plan.specs[1].key}.123.tmp").write_text("{half a file")  # killed
    res = run_fleet(prepare([str(drives)], trailer_map=tmap), out, client=client, progress=None)
    assert res["stats"].computed == len(gone)
    assert res["stats"].cached == len(plan.specs) - len(gone)


def test_fsspec_url_input(tmp_path) -> None:
    """A URL input (fsspec ``memory://`` here) is listed by fsspec and fetched by the task."""
    import fsspec

    from liftoff_warning.fleet import adapter, inputs, tasks

    src = Path(__file__).resolve().parents[2] / "bags" / "roundabout-loaded-left.mcap"
    fs = fsspec.filesystem("memory")
    fs.pipe("/fleet-test/roundabout-loaded-left.mcap", src.read_bytes())
    try:
        found = inputs.expand_inputs(["memory://fleet-test/*.mcap"])
        assert [f.name for f in found] == ["roundabout-loaded-left.mcap"]
        assert found[0].path.startswith("memory://") and found[0].size == src.stat().st_size
        f = found[0]
        spec = tasks.DriveSpec(f.path, f.name, f.size, f.mtime, "thesis-loaded", "k")
        trailer = adapter.load_trailer_table("thesis-loaded")
        opts = tasks.RunOptions(MonitorParams(), None, 1.0)
        got = tasks.run_drive(spec, trailer, opts)
        ref = tasks.run_drive(
            tasks.DriveSpec(str(src), f.name, f.size, f.mtime, "thesis-loaded", "k"),
            trailer,
            opts,
        )
        assert got["row"]["error"] == ""
        skip = ("path", "compute_s")
        assert {k: v for k, v in got["row"].items() if k not in skip} == {
            k: v for k, v in ref["row"].items() if k not in skip
        }
        with pytest.raises(adapter.FleetUserError, match="no drive found"):
            inputs.expand_inputs(["memory://fleet-test/nothing-*.mcap"])
    finally:
        fs.rm("/fleet-test", recursive=True)

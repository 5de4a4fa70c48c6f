"""Per-drive work: replay one drive and reduce it to the fleet's row, events and histograms.

:func:`run_drive` is what a Dask worker runs (a few at a time: :func:`run_batch`).  It is pure in
the sense that matters for a cluster: its result depends only on its arguments and the file's bytes,
it writes nothing (the client writes the part files), and it never raises: every failure becomes a
row with ``error`` set.  No rclpy: the offline replay without an output file does not need ROS.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from liftoff_warning.fleet import metrics
from liftoff_warning.fleet.adapter import LoadedTrailer, ReplayError, replay_drive
from liftoff_warning.monitor import Level, MonitorParams

#: Columns of drives.parquet, in order, with their Arrow type.
ROW_SCHEMA: tuple[tuple[str, str], ...] = (
    ("file", "string"),
    ("path", "string"),
    ("trailer", "string"),
    ("trailer_label", "string"),
    ("direction", "string"),
    ("duration_s", "float64"),
    ("distance_km", "float64"),
    ("evaluations", "int64"),
    ("inputs_read", "int64"),
    ("inputs_rejected", "int64"),
    ("rejected", "string"),
    ("first_advisory_s", "float64"),
    ("first_warning_s", "float64"),
    ("first_critical_s", "float64"),
    ("truth_liftoff_s", "float64"),
    ("warning_lead_s", "float64"),
    ("critical_lead_s", "float64"),
    ("max_speed_ratio", "float64"),
    ("max_speed_ratio_at_s", "float64"),
    ("max_lat_accel_ratio", "float64"),
    ("max_roll_ratio", "float64"),
    ("max_roll_ratio_at_s", "float64"),
    ("min_speed_margin_mps", "float64"),
    ("min_time_to_liftoff_s", "float64"),
    ("time_ok_s", "float64"),
    ("time_advisory_s", "float64"),
    ("time_warning_s", "float64"),
    ("time_critical_s", "float64"),
    ("time_unavailable_s", "float64"),
    ("near_miss_episodes", "int64"),
    ("heartbeat_changes", "int64"),
    ("size_bytes", "int64"),
    ("mtime", "float64"),
    ("error", "string"),
    ("compute_s", "float64"),
    ("cache_key", "string"),
)
ROW_COLUMNS = tuple(n for n, _ in ROW_SCHEMA)


@dataclass(frozen=True)
class DriveSpec:
    """One drive to replay: where it is, what it was when listed, on which trailer."""

    path: str
    name: str
    size: int
    mtime: float
    trailer: str
    key: str = ""
    error: str = ""  # set when the drive cannot even be submitted (no trailer match, stat)


@dataclass(frozen=True)
class RunOptions:
    """What every drive of a run shares."""

    params: MonitorParams
    topic_map: str | None
    heartbeat_period_s: float


def is_url(path: str) -> bool:
    """A fsspec URL (``s3://``, ``http://`` ...), as opposed to a local path."""
    return "://" in path and not path.startswith("file://")


def local_path(path: str) -> str:
    """``file:///x`` -> ``/x``; other local paths unchanged."""
    return path[len("file://") :] if path.startswith("file://") else path


def empty_row(spec: DriveSpec, error: str = "") -> dict[str, Any]:
    """A row with only the drive's identity (and an error)."""
    row: dict[str, Any] = dict.fromkeys(ROW_COLUMNS)
    row.update(
        file=spec.name,
        path=spec.path,
        trailer=spec.trailer,
        trailer_label="",
        direction="",
        rejected="",
        size_bytes=spec.size,
        mtime=spec.mtime,
        error=error,
        cache_key=spec.key,
        evaluations=0,
        inputs_read=0,
        inputs_rejected=0,
        near_miss_episodes=0,
        heartbeat_changes=0,
    )
    return row


def error_result(spec: DriveSpec, error: str, *, transient: bool) -> dict[str, Any]:
    """The task result of a drive that could not be replayed at all."""
    return {
        "key": spec.key,
        "row": empty_row(spec, " ".join(error.split()) or "failed"),
        "events": [],
        "hist": {d: [0.0] * len(metrics.RATIO_EDGES) for d in metrics.DIRECTIONS},
        "near_misses": [],
        "timeline": None,
        "replay": None,
        "transient": transient,
        "rclpy_loaded": "rclpy" in sys.modules,
    }


def run_drive(spec: DriveSpec, trailer: LoadedTrailer, opts: RunOptions) -> dict[str, Any]:
    """Replay one drive; return its row, events, histograms, near misses and timeline.

    Never raises: a corrupt bag gives the figures of what was read before the fault plus
    ``error``; an unreadable one an error row.  ``transient`` marks errors that may go away
    on a rerun (I/O errors), which are then not cached.
    """
    t_start = time.perf_counter()  # task cost for the report only
    tmpdir: str | None = None
    try:
        if is_url(spec.path):
            tmpdir = tempfile.mkdtemp(prefix="liftoff-fleet-")
            local = os.path.join(tmpdir, spec.name or "drive.mcap")
            _fetch(spec.path, local)
        else:
            local = local_path(spec.path)
        result = replay_drive(
            local,
            trailer.table,
            opts.params,
            opts.topic_map,
            heartbeat_period_s=opts.heartbeat_period_s,
            trailer_label=trailer.label,
        )
        out = summarise(spec, result, opts.params)
        out["row"]["trailer_label"] = trailer.label
    except ReplayError as exc:
        out = error_result(spec, str(exc), transient=False)
    except OSError as exc:
        out = error_result(spec, f"{spec.path}: {exc.strerror or exc}", transient=True)
    except Exception as exc:  # a bug or an unforeseen fault: a row, never the end of the run
        where = traceback.extract_tb(exc.__traceback__)[-1]
        msg = f"internal error {type(exc).__name__}: {exc} ({where.filename}:{where.lineno})"
        out = error_result(spec, msg, transient=False)
    finally:
        if tmpdir is not None:
            shutil.rmtree(tmpdir, ignore_errors=True)
    out["row"]["compute_s"] = time.perf_counter() - t_start
    out["rclpy_loaded"] = "rclpy" in sys.modules
    return out


def run_batch(
    specs: list[DriveSpec], trailers: dict[str, LoadedTrailer], opts: RunOptions
) -> list[dict[str, Any]]:
    """:func:`run_drive` for each spec, in order (one Dask task for a few drives)."""
    return [run_drive(spec, trailers[spec.trailer], opts) for spec in specs]


def _fetch(url: str, dest: str) -> None:
    import fsspec

    with fsspec.open(url, "rb") as src, open(dest, "wb") as dst:
        shutil.copyfileobj(src, dst, 1 << 20)


def summarise(spec: DriveSpec, result: Any, params: MonitorParams) -> dict[str, Any]:
    """Reduce a :class:`ReplayResult` (with series) to the fleet's per-drive output."""
    d = result.to_dict()
    s = result.series
    t0 = float(result.start_stamp_s) if result.evaluations else 0.0
    row = empty_row(spec, result.error or "")
    first = d["first_level_s"]
    rej = d.get("rejected") or {}
    row.update(
        duration_s=d["duration_s"],
        evaluations=d["evaluations"],
        inputs_read=int(sum(d["inputs"].values())),
        inputs_rejected=int(sum(sum(r.values()) for r in rej.values())),
        rejected=", ".join(
            f"{name} {k}: {n}" for name, r in sorted(rej.items()) for k, n in sorted(r.items())
        ),
        first_advisory_s=first.get(Level.ADVISORY.name),
        first_warning_s=first.get(Level.WARNING.name),
        first_critical_s=first.get(Level.CRITICAL.name),
        truth_liftoff_s=d["truth_liftoff_s"],
        heartbeat_changes=d["heartbeat_changes"],
    )
    for col, key in (("max_speed_ratio", "max_speed_ratio"), ("max_roll_ratio", "max_roll_ratio")):
        ext = d.get(key)
        row[col] = ext["value"] if ext else None
        row[f"{col}_at_s"] = ext["at_s"] if ext else None
    msm, ttl = d.get("min_speed_margin"), d.get("min_time_to_liftoff")
    row["min_speed_margin_mps"] = msm["value"] if msm else None
    row["min_time_to_liftoff_s"] = ttl["value"] if ttl else None
    for lv in Level:
        row[f"time_{lv.name.lower()}_s"] = d["time_in_level_s"].get(lv.name, 0.0)
    msr = row["max_speed_ratio"]
    row["max_lat_accel_ratio"] = msr * msr if msr is not None and math.isfinite(msr) else None

    hist = {dname: [0.0] * len(metrics.RATIO_EDGES) for dname in metrics.DIRECTIONS}
    events: list[dict[str, Any]] = []
    near: list[dict[str, float]] = []
    tl: dict[str, list[Any]] | None = None
    if s is not None and len(s):
        turning = metrics.turning_mask(s.valid, s.liftoff_speed_mps)
        ratio = metrics.lat_accel_ratio(s.speed_ratio, turning)
        direction = metrics.direction_of(s.liftoff_roll_rad)
        dur = metrics._durations(s.stamp_s)
        hist = metrics.histograms(ratio, direction, dur)
        left, right = sum(hist["left"]), sum(hist["right"])
        row["direction"] = (
            "straight" if left + right < 1.0 else ("left" if left >= right else "right")
        )
        row["distance_km"] = metrics.distance_km(s.stamp_s, s.speed_mps)
        near = metrics.near_miss_episodes(s.stamp_s, ratio, t0)
        row["near_miss_episodes"] = len(near)
        if result.truth_liftoff_s is not None:
            truth_abs = t0 + float(result.truth_liftoff_s)
            row["warning_lead_s"] = metrics.open_interval_lead(
                s.stamp_s, s.level, truth_abs, int(Level.WARNING)
            )
            row["critical_lead_s"] = metrics.open_interval_lead(
                s.stamp_s, s.level, truth_abs, int(Level.CRITICAL)
            )
        events = metrics.level_events(result, s)
        tl = metrics.timeline(s.stamp_s, ratio, s.roll_ratio, s.level, t0)
    else:
        row["distance_km"] = 0.0
        row["direction"] = "straight"
    for k, v in list(row.items()):
        if isinstance(v, float | np.floating) and not math.isfinite(float(v)):
            row[k] = None
    return {
        "key": spec.key,
        "row": row,
        "events": events,
        "hist": hist,
        "near_misses": near,
        "timeline": tl,
        "replay": d,
        "transient": False,
    }

"""Combine the part files of a run into drives.parquet, events.parquet and the fleet figures.

Streams the parts once, in drive order (sorted paths): rows and events are collected, the
histograms summed per (trailer, turn direction), and only the timelines of the
:data:`TOP_N` drives that came closest to liftoff are kept (a bounded heap).
"""

from __future__ import annotations

import heapq
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from liftoff_warning.fleet import metrics
from liftoff_warning.fleet.tasks import ROW_SCHEMA

TOP_N = 50
EVENT_SCHEMA: tuple[tuple[str, str], ...] = (
    ("file", "string"),
    ("path", "string"),
    ("trailer", "string"),
    ("stamp_s", "float64"),
    ("t_s", "float64"),
    ("level", "string"),
    ("previous_level", "string"),
    ("heartbeat", "bool_"),
    ("reason_code", "string"),
    ("reason", "string"),
    ("speed_mps", "float64"),
    ("liftoff_speed_mps", "float64"),
    ("speed_margin_mps", "float64"),
    ("speed_ratio", "float64"),
    ("lat_accel_ratio", "float64"),
    ("roll_ratio", "float64"),
    ("roll_deg", "float64"),
    ("liftoff_roll_deg", "float64"),
)


@dataclass
class FleetSummary:
    """Everything the report shows."""

    rows: list[dict[str, Any]]
    hist: dict[tuple[str, str], list[float]]  # (trailer, direction) -> seconds per bin
    near_miss: dict[str, dict[str, float]]  # group -> episodes, km, per_1000_km
    closest: list[dict[str, Any]]  # rows + "timeline" + "near_misses", closest first
    events_count: int
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def errors(self) -> int:
        return sum(1 for r in self.rows if r.get("error"))


def closeness(row: Mapping[str, Any]) -> tuple[int, float]:
    """Sort key, larger = closer to liftoff: a truth liftoff first, then max |a_y|/a_lift."""
    r = row.get("max_lat_accel_ratio")
    return (1 if row.get("truth_liftoff_s") is not None else 0, r if r is not None else -1.0)


def combine(parts: Iterable[dict[str, Any] | None], outdir: str | Path) -> FleetSummary:
    """Write ``drives.parquet``, ``events.parquet``, ``distributions.parquet`` and
    ``near_misses.parquet`` in ``outdir``; return the figures for the report."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(outdir)
    rows: list[dict[str, Any]] = []
    events: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    nbins = len(metrics.RATIO_EDGES)
    hist: dict[tuple[str, str], np.ndarray] = {}
    heap: list[tuple[tuple[int, float], int, dict[str, Any]]] = []
    for i, part in enumerate(parts):
        if part is None:
            continue
        row = part["row"]
        rows.append(row)
        ident = {"file": row["file"], "path": row["path"], "trailer": row["trailer"]}
        for ev in part.get("events") or []:
            events.append({**ident, **ev})
        for ep in part.get("near_misses") or []:
            episodes.append({**ident, "direction": row.get("direction") or "", **ep})
        for d, secs in (part.get("hist") or {}).items():
            acc = hist.setdefault((row["trailer"], d), np.zeros(nbins))
            acc += np.asarray(secs, dtype=float)
        if part.get("timeline"):
            item = (
                closeness(row),
                -i,
                {**row, "timeline": part["timeline"], "near_misses": part.get("near_misses") or []},
            )
            if len(heap) < TOP_N:
                heapq.heappush(heap, item)
            elif item[:2] > heap[0][:2]:
                heapq.heapreplace(heap, item)
    closest = [x[2] for x in sorted(heap, key=lambda x: x[:2], reverse=True)]

    def table(records: list[dict[str, Any]], schema: tuple[tuple[str, str], ...]) -> Any:
        sch = pa.schema([(n, getattr(pa, t)()) for n, t in schema])
        cols = {n: [r.get(n) for r in records] for n, _ in schema}
        return pa.Table.from_pydict(cols, schema=sch)

    pq.write_table(table(rows, ROW_SCHEMA), out / "drives.parquet")
    pq.write_table(table(events, EVENT_SCHEMA), out / "events.parquet")
    dist = []
    edges = metrics.RATIO_EDGES
    for (trailer, d), secs in sorted(hist.items()):
        total = float(secs.sum())
        for b in range(nbins):
            dist.append(
                {
                    "trailer": trailer,
                    "direction": d,
                    "ratio_lo": edges[b],
                    "ratio_hi": edges[b + 1] if b + 1 < nbins else math.inf,
                    "seconds": float(secs[b]),
                    "fraction": float(secs[b]) / total if total > 0 else 0.0,
                }
            )
    dist_schema = (
        ("trailer", "string"),
        ("direction", "string"),
        ("ratio_lo", "float64"),
        ("ratio_hi", "float64"),
        ("seconds", "float64"),
        ("fraction", "float64"),
    )
    pq.write_table(table(dist, dist_schema), out / "distributions.parquet")
    ep_schema = (
        ("file", "string"),
        ("path", "string"),
        ("trailer", "string"),
        ("direction", "string"),
        ("start_s", "float64"),
        ("end_s", "float64"),
        ("peak_ratio", "float64"),
    )
    pq.write_table(table(episodes, ep_schema), out / "near_misses.parquet")
    return FleetSummary(
        rows=rows,
        hist={k: v.tolist() for k, v in hist.items()},
        near_miss=near_miss_rates(rows),
        closest=closest,
        events_count=len(events),
    )


def near_miss_rates(rows: Iterable[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """Near-miss episodes per 1,000 km: the fleet, per trailer, per trailer and direction."""
    acc: dict[str, list[float]] = {}
    for r in rows:
        km = float(r.get("distance_km") or 0.0)
        n = float(r.get("near_miss_episodes") or 0)
        t, d = r.get("trailer") or "?", r.get("direction")
        groups = ["fleet"]
        if r.get("evaluations"):  # drives that could not be read count in the fleet only
            groups += [f"trailer {t}", f"trailer {t}, {d} drives"]
        for g in groups:
            a = acc.setdefault(g, [0.0, 0.0, 0.0])
            a[0] += n
            a[1] += km
            a[2] += 1
    return {
        g: {
            "episodes": a[0],
            "km": a[1],
            "drives": a[2],
            "per_1000_km": a[0] / a[1] * 1000.0 if a[1] > 0 else math.nan,
        }
        for g, a in acc.items()
    }


def write_summary(summary: FleetSummary, stats: Mapping[str, Any], outdir: str | Path) -> None:
    """``summary.json``: run counts, settings and the near-miss rates."""
    doc = {
        "drives": len(summary.rows),
        "errors": summary.errors,
        "events": summary.events_count,
        "run": dict(stats),
        "settings": summary.settings,
        "near_miss": {
            g: {k: (v if math.isfinite(v) else None) for k, v in d.items()}
            for g, d in summary.near_miss.items()
        },
    }
    Path(outdir, "summary.json").write_text(json.dumps(doc, indent=2, default=str) + "\n")

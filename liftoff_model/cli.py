"""``liftoff-table``: tabulate liftoff speed and roll against path radius for a trailer."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import MODEL_VERSION, __version__
from .config import DEFAULT_PRESET, PRESETS, ConfigError, load_trailer, trailer_to_dict
from .errors import report
from .road import Road, RoadError, parse_angle
from .solve import solve_liftoff
from .table import (
    DEFAULT_INTERVALS,
    DEFAULT_MIN_RADIUS_M,
    TABLE_FORMAT,
    UNITS,
    build_table,
    solution_rows,
)
from .trailer import Trailer

EPILOG = f"""\
Trailer: a preset ({", ".join(PRESETS)}; default {DEFAULT_PRESET}) or a TOML file
with units on every value (see liftoff_model/presets/*.toml). Override any value with
--set NAME=VALUE using the descriptive name or the thesis symbol, e.g.
  --set T=62in --set k0="90000 in*lbf/deg" --set cargo1.l=0.5m

Without --radius the rows are the on-board lookup grid: uniform in curvature from
straight road to {DEFAULT_MIN_RADIUS_M:g} m, so that the node's interpolation error is
uniform; --log-radii RMIN:RMAX:N gives a log-spaced grid instead. JSON output written
without --radius/--log-radii is the node's table file (liftoff_warning_node
trailer:=FILE.json).

--road-bank ANGLE solves on a banked road: degrees (3.4, 3.4deg) or a slope (6% =
atan(0.06)); positive = the road falls toward the centre of the curve (superelevation),
negative = adverse (outside crown). A comma list (-2%,0,6%) makes a table over curvature x
bank (JSON format liftoff-table/2, read with liftoff_model.banked.load_banked_table).
"""


def add_trailer_arguments(
    p: argparse.ArgumentParser, default: str | None, metavar: str, what: str
) -> None:
    """``--trailer`` and ``--set NAME=VALUE`` (repeatable), as every tool takes them."""
    p.add_argument(
        "--trailer",
        default=default,
        metavar=metavar,
        help=f"{what} (default {DEFAULT_PRESET})",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override one trailer value, by name or thesis symbol (repeatable)",
    )


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="liftoff-table",
        description="Liftoff speed and cargo-box roll at inner-wheel liftoff against path "
        "radius, from the 3-D two-rigid-body trailer model of Li (2001).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_trailer_arguments(p, DEFAULT_PRESET, "PRESET_OR_FILE", "preset name or TOML config file")
    p.add_argument(
        "--radius",
        action="append",
        type=float,
        default=[],
        metavar="R",
        help="path radius in metres (repeatable); default: the lookup grid",
    )
    p.add_argument(
        "--log-radii", metavar="RMIN:RMAX:N", help="log-spaced radii instead of the lookup grid"
    )
    p.add_argument(
        "--min-radius",
        type=float,
        default=DEFAULT_MIN_RADIUS_M,
        metavar="M",
        help=f"smallest radius of the lookup grid (default {DEFAULT_MIN_RADIUS_M:g})",
    )
    p.add_argument(
        "--intervals",
        type=int,
        default=DEFAULT_INTERVALS,
        metavar="N",
        help=f"curvature intervals of the lookup grid (default {DEFAULT_INTERVALS})",
    )
    p.add_argument(
        "--road-bank",
        metavar="ANGLE[,ANGLE...]",
        help="road bank: degrees or a slope such as 6%% (+ = falls toward the curve centre)",
    )
    p.add_argument("--direction", choices=("left", "right", "both"), default="both")
    p.add_argument("--format", choices=("text", "csv", "json"), default="text")
    p.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="plot liftoff speed and roll against radius (needs matplotlib)",
    )
    p.add_argument(
        "--version",
        action="version",
        version=f"liftoff-table {__version__} (model {MODEL_VERSION})",
    )
    return p


def _fail(msg: str) -> int:
    return report("liftoff-table", msg)


def _radii(args: argparse.Namespace, trailer: Trailer) -> np.ndarray | None:
    if args.radius and args.log_radii:
        raise ConfigError("give either --radius or --log-radii, not both")
    if args.radius:
        r = np.array(args.radius, dtype=float)
    elif args.log_radii:
        try:
            lo_s, hi_s, n_s = args.log_radii.split(":")
            lo, hi, n = float(lo_s), float(hi_s), int(n_s)
        except ValueError:
            raise ConfigError(f"--log-radii {args.log_radii!r}: expected RMIN:RMAX:N") from None
        if not (0 < lo < hi and n >= 2):
            raise ConfigError("--log-radii: need 0 < RMIN < RMAX and N >= 2")
        r = np.geomspace(lo, hi, n)
    else:
        return None
    bad = r[~(r >= trailer.min_radius_m)] if r.size else r
    if bad.size:
        raise ConfigError(
            f"radius {bad[0]:g} m: must be at least L/2 = "
            f"{trailer.min_radius_m:.3f} m (and finite, positive)"
        )
    return r


def _text(rows: list[dict[str, Any]], trailer: Trailer) -> str:
    out = io.StringIO()
    out.write(f"# liftoff-table {__version__}, model {MODEL_VERSION}; trailer: {trailer.name}\n")
    banked = any("road_bank_deg" in r for r in rows)
    if trailer.idealised and not banked:
        out.write("# outward roll of the cargo box about the A-P axis; lateral accel of the axle\n")
    else:
        out.write(
            "# extended model: outward roll of the cargo box relative to gravity (tyre +\n"
            "# suspension roll - bank); lateral accel of the axle\n"
        )
    cargo = any("cargos" in r for r in rows)
    head = (
        f"{'radius_m':>10} {'dir':>5} {'v_m/s':>9} {'v_km/h':>8} {'roll_deg':>9} "
        f"{'a_g':>7} {'status':>10}"
    )
    if banked:
        head += f" {'bank_deg':>8}"
    if cargo:
        head += "  cargo swing/azimuth deg"
    out.write(head + "\n")

    def f(x: Any, fmt: str) -> str:
        return "inf" if x is None else format(x, fmt)

    for r in rows:
        radius = "straight" if r["radius_m"] is None else format(r["radius_m"], ".2f")
        speed = r["liftoff_speed_mps"]
        line = (
            f"{radius:>10} {r['direction']:>5} {f(speed, '9.3f'):>9} "
            f"{f(r['liftoff_speed_kmh'], '8.1f'):>8} "
            f"{f(r['liftoff_roll_deg'], '9.4f'):>9} {f(r['lateral_accel_g'], '7.4f'):>7} "
            f"{r['status']:>10}"
        )
        if banked:
            line += f" {r['road_bank_deg']:8.3f}"
        for c in r.get("cargos", []):
            line += f"  {f(c['swing_deg'], '.3f')}/{f(c['azimuth_deg'], '.3f')}"
        out.write(line + "\n")
    return out.getvalue()


def _csv(rows: list[dict[str, Any]]) -> str:
    out = io.StringIO()
    n_cargo = max((len(r.get("cargos", [])) for r in rows), default=0)
    fields = [
        "radius_m",
        "curvature_per_m",
        "direction",
        "liftoff_speed_mps",
        "liftoff_speed_kmh",
        "liftoff_roll_deg",
        "lateral_accel_mps2",
        "lateral_accel_g",
        "converged",
        "status",
    ]
    banked = any("road_bank_deg" in r for r in rows)
    if banked:
        fields.append("road_bank_deg")
    n_fixed = len(fields)
    for j in range(n_cargo):
        fields += [f"cargo{j + 1}_swing_deg", f"cargo{j + 1}_azimuth_deg"]
    w = csv.writer(out, lineterminator="\n")
    w.writerow(fields)
    for r in rows:
        vals: list[Any] = []
        for k in fields[:n_fixed]:
            v = r[k]
            if v is None:
                v = "inf" if k in ("radius_m", "liftoff_speed_mps", "liftoff_speed_kmh") else ""
            vals.append(repr(v) if isinstance(v, float) else v)
        for c in r.get("cargos", []):
            vals += [
                "" if c["swing_deg"] is None else repr(c["swing_deg"]),
                "" if c["azimuth_deg"] is None else repr(c["azimuth_deg"]),
            ]
        w.writerow(vals)
    return out.getvalue()


def _plot(path: str, rows: list[dict[str, Any]], trailer: Trailer) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ConfigError("--plot needs matplotlib (pip install matplotlib)") from None
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for direction, style in (("left", "-"), ("right", "--")):
        sel = [
            r
            for r in rows
            if r["direction"] == direction and r["radius_m"] is not None and r["converged"]
        ]
        if not sel:
            continue
        rad = [r["radius_m"] for r in sel]
        ax1.plot(rad, [r["liftoff_speed_mps"] for r in sel], style, label=f"{direction} turn")
        ax2.plot(rad, [r["liftoff_roll_deg"] for r in sel], style, label=f"{direction} turn")
    ax1.set_xscale("log")
    ax1.set_ylabel("liftoff speed v (m/s)")
    ax2.set_ylabel("liftoff roll angle psi (deg)")
    ax2.set_xlabel("path radius R (m)")
    ax1.set_title(f"Inner-wheel liftoff, {trailer.name} (Li 2001, Figs 4.1-4.4)")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _banks(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        return [parse_angle(t) for t in text.split(",") if t.strip()] or None
    except RoadError as exc:
        raise ConfigError(f"--road-bank: {exc}") from None


def _banked(
    args: argparse.Namespace,
    trailer: Trailer,
    radii: np.ndarray | None,
    directions: list[str],
    banks: list[float],
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Rows (each with ``road_bank_deg``) and the document for one or more road banks."""
    rows: list[dict[str, Any]] = []
    doc: dict[str, Any]
    if radii is None:
        if len(banks) == 1:
            doc = build_table(
                trailer,
                min_radius_m=args.min_radius,
                intervals=args.intervals,
                road_bank_rad=banks[0],
            ).to_document()
            subs = [doc]
        else:
            doc = build_table(
                trailer, min_radius_m=args.min_radius, intervals=args.intervals, banks_rad=banks
            ).to_document()
            subs = doc["tables"]
        for sub in subs:
            sub["rows"] = [r for r in sub["rows"] if r["direction"] in directions]
            for r in sub["rows"]:
                r["road_bank_deg"] = math.degrees(sub.get("road_bank_rad", 0.0))
            rows.extend(sub["rows"])
        return doc, rows
    for b in banks:
        for d in directions:
            sol = solve_liftoff(trailer, radius_m=radii, direction=d, road=Road(bank_rad=b))
            for r in solution_rows(sol):
                r["road_bank_deg"] = math.degrees(b)
                rows.append(r)
    doc = {
        "format": TABLE_FORMAT,
        "model_version": MODEL_VERSION,
        "generator": f"liftoff_model {__version__}",
        "trailer": trailer_to_dict(trailer),
        "units": {**UNITS, "road_bank_deg": "deg (+ = road falls toward the curve centre)"},
        "rows": rows,
    }
    return doc, rows


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``liftoff-table``; returns the exit code (2 for user errors)."""
    args = _parser().parse_args(argv)
    try:
        trailer = load_trailer(args.trailer, args.overrides)
        radii = _radii(args, trailer)
        directions = ["left", "right"] if args.direction == "both" else [args.direction]
        banks = _banks(args.road_bank)
        doc: dict[str, Any]
        if banks is not None and (len(banks) > 1 or banks[0] != 0.0):
            doc, rows = _banked(args, trailer, radii, directions, banks)
        elif radii is None:
            if args.intervals < 4 or args.intervals > 100000:
                raise ConfigError("--intervals: allowed 4 .. 100000")
            table = build_table(trailer, min_radius_m=args.min_radius, intervals=args.intervals)
            doc = table.to_document()
            rows = [r for r in doc["rows"] if r["direction"] in directions]
            doc["rows"] = rows
        else:
            rows = []
            for d in directions:
                rows.extend(solution_rows(solve_liftoff(trailer, radius_m=radii, direction=d)))
            doc = {
                "format": TABLE_FORMAT,
                "model_version": MODEL_VERSION,
                "generator": f"liftoff_model {__version__}",
                "trailer": trailer_to_dict(trailer),
                "units": UNITS,
                "rows": rows,
            }
        if args.format == "json":
            text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
        elif args.format == "csv":
            text = _csv(rows)
        else:
            text = _text(rows, trailer)
        if args.plot:
            if radii is None:  # the lookup grid is coarse in log R: plot a smooth sweep
                sweep = np.geomspace(max(args.min_radius, 1.01 * trailer.min_radius_m), 5000, 200)
                rows_plot = []
                for d in directions:
                    rows_plot.extend(
                        solution_rows(solve_liftoff(trailer, radius_m=sweep, direction=d))
                    )
                _plot(args.plot, rows_plot, trailer)
            else:
                _plot(args.plot, rows, trailer)
        if args.output:
            try:
                Path(args.output).write_text(text)
            except OSError as exc:
                raise ConfigError(f"cannot write {args.output}: {exc.strerror}") from None
        else:
            sys.stdout.write(text)
    except ConfigError as exc:
        return _fail(str(exc))
    except BrokenPipeError:
        return 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``liftoff-operating-point``: the monitor's thresholds at a point of its measured trade-off.

``liftoff-operating-point 1.0`` prints the parameters that put the monitor at the WARNING
lateral-acceleration ratio 1.0 of ``make quality``'s sweep (0.64 as released; every
threshold moves with it, :mod:`liftoff_warning.operating_point`):

- ``--format yaml`` (default): a ROS 2 parameter file for the node
  (``--ros-args --params-file FILE``);
- ``--format ros-args``: ``-p NAME:=VALUE`` words for ``ros2 run`` / the console script;
- ``--format replay``: ``--param NAME=VALUE`` words for ``liftoff-replay`` and
  ``liftoff-fleet``.

``--param NAME=VALUE`` starts from other values than the released defaults (as
``liftoff-replay --param``; they are scaled too).  ``--quality out/quality/heldout/summary.json``
adds what ``make quality`` measured at that point (timely and false-warning rates, as
comments in the YAML, on stderr otherwise): the point must be one of the sweep's.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from liftoff_model.errors import LiftoffError, report
from liftoff_warning.cliargs import add_param_argument
from liftoff_warning.operating_point import (
    NOMINAL_WARNING_ACCEL_RATIO,
    OPERATING_POINT_RANGE,
    SCALED_PARAMS,
    at_operating_point,
    scaled_values,
)
from liftoff_warning.replay._common import NODE_NAME
from liftoff_warning.replay.cli import ReplayError, parse_monitor_params

PROG = "liftoff-operating-point"
FORMATS = ("yaml", "ros-args", "replay")


class OperatingPointError(LiftoffError):
    """A user error of this tool (bad ratio, parameter or summary file)."""


def _parser() -> argparse.ArgumentParser:
    lo, hi = OPERATING_POINT_RANGE
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0].split(": ", 1)[1])
    p.add_argument(
        "ratio",
        type=float,
        help=f"WARNING lateral-acceleration ratio, {lo} to {hi} "
        f"(released {NOMINAL_WARNING_ACCEL_RATIO}; higher = later and fewer warnings)",
    )
    p.add_argument("--format", choices=FORMATS, default="yaml")
    add_param_argument(p, "start from this monitor parameter value (as liftoff-replay --param)")
    p.add_argument("--quality", metavar="SUMMARY.json", help="make quality's summary.json")
    p.add_argument(
        "--node-name",
        default=f"/**/{NODE_NAME}",
        help="the YAML's node key (default: the node in any namespace)",
    )
    return p


def measured_at(summary_path: str, ratio: float) -> dict[str, Any]:
    """``make quality``'s metrics of ours at the sweep point ``ratio`` of a summary.json."""
    path = Path(summary_path)
    try:
        doc = json.loads(path.read_text())
        points = doc["metrics"]["ours"]
        name = str(doc.get("set", "?"))
    except OSError as exc:
        raise OperatingPointError(f"{path}: cannot read: {exc.strerror}") from None
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise OperatingPointError(f"{path}: not a make quality summary.json ({exc})") from None
    for pt in points:
        if abs(float(pt["threshold"]) - ratio) < 1e-9:
            return {"set": name, **pt}
    swept = ", ".join(f"{float(pt['threshold']):g}" for pt in points)
    raise OperatingPointError(f"{path}: ratio {ratio:g} is not a swept point ({swept})")


def _measured_line(m: dict[str, Any]) -> str:
    return (
        f"measured by make quality on the {m['set']} set at this point: "
        f"timely {m['timely']:.1f} %, >= 2.5 s when 4 s available "
        f"{m['lead_ge_2_5_avail_ge_4']:.1f} %, missed {m['missed']:.1f} %, "
        f"benign drives with a WARNING {m['false_warning']:.1f} %"
    )


def render(values: dict[str, float], fmt: str, node_name: str, comments: list[str]) -> str:
    """The parameters as a ROS 2 YAML parameter file or as command-line words."""
    if fmt == "ros-args":
        return " ".join(f"-p {n}:={v!r}" for n, v in values.items())
    if fmt == "replay":
        return " ".join(f"--param {n}={v!r}" for n, v in values.items())
    lines = [f"# {c}" for c in comments]
    lines += [f"{node_name}:", "  ros__parameters:"]
    lines += [f"    {n}: {v!r}" for n, v in values.items()]
    return "\n".join(lines)


def run(argv: Sequence[str] | None) -> str:
    args = _parser().parse_args(argv)
    try:
        base = parse_monitor_params(args.params)
        params = at_operating_point(args.ratio, base)
    except (ReplayError, ValueError) as exc:
        raise OperatingPointError(str(exc)) from None
    comments = [
        f"{PROG} {args.ratio:g}: every threshold moved by {args.ratio:g} / "
        f"{NOMINAL_WARNING_ACCEL_RATIO} (make quality's sweep); {len(SCALED_PARAMS)} parameters"
    ]
    if args.quality:
        measured = _measured_line(measured_at(args.quality, args.ratio))
        if args.format == "yaml":
            comments.append(measured)
        else:
            print(measured, file=sys.stderr)
    return render(scaled_values(params), args.format, args.node_name, comments)


def main(argv: Sequence[str] | None = None) -> int:
    try:
        print(run(argv))
    except OperatingPointError as exc:
        return report(PROG, exc)
    return 0


if __name__ == "__main__":
    sys.exit(main())

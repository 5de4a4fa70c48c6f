"""``liftoff-calibrate``: the online calibration's estimator over recorded drives.

Every bag is replayed offline (:func:`liftoff_warning.replay.replay_offline`, topics found as
``liftoff-replay`` finds them) through one :class:`~liftoff_warning.service.CalibrationService`
in ``advise`` mode: the quasi-steady segments of all drives are fitted together (a stop of
5 minutes or more inside a drive forgets what came before, as on the road).  ``-o`` writes
the estimated trailer as a TOML file that loads with ``--trailer`` everywhere.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from liftoff_model import DEFAULT_PRESET, ConfigError, build_table
from liftoff_model.cli import add_trailer_arguments
from liftoff_model.config import load_trailer, trailer_to_dict
from liftoff_model.errors import report
from liftoff_model.statics import box_weight_from_axle_load
from liftoff_warning.calibration import CalibrationError, CalibrationParams
from liftoff_warning.calibration.report import estimate_to_dict
from liftoff_warning.replay import ReplayError, replay_offline
from liftoff_warning.service import CalibrationMode, CalibrationService

PROG = "liftoff-calibrate"


def _toml_str(s: str) -> str:
    return json.dumps(s)  # a JSON string is a valid TOML basic string


def trailer_toml(doc: dict[str, Any], comment: str = "") -> str:
    """TOML text of a :func:`liftoff_model.config.trailer_to_dict` document."""
    lines = [f"# {c}" for c in comment.splitlines() if c] if comment else []
    lines.append(f"name = {_toml_str(str(doc['name']))}")
    lines += ["", "[trailer]"]
    lines += [f"{k} = {_toml_str(v)}" for k, v in doc["trailer"].items()]
    for cargo in doc.get("hung_cargo", []):
        lines += ["", "[[hung_cargo]]"] + [f"{k} = {_toml_str(v)}" for k, v in cargo.items()]
    return "\n".join(lines) + "\n"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Estimate the trailer's CG height and lateral offset (and its liftoff "
        "speeds with a 95 %% interval) from the roll response in recorded drives.",
    )
    p.add_argument("bags", nargs="+", metavar="BAG", help="rosbag2 .mcap files")
    add_trailer_arguments(p, None, "PRESET|FILE.toml", "the configured trailer")
    p.add_argument("--topic-map", metavar="ROLE=TOPIC,...", help="as liftoff-replay")
    p.add_argument(
        "--roll-bias",
        type=float,
        default=0.0,
        metavar="RAD",
        help="roll-sensor bias from commissioning (rad, REP 103)",
    )
    p.add_argument(
        "--weight",
        type=float,
        default=None,
        metavar="N",
        help="measured cargo-box weight (N; e.g. from axle loads); default the "
        "configured weight (then only weight x CG height is learned)",
    )
    p.add_argument(
        "--axle-load",
        type=float,
        default=None,
        metavar="N",
        help="static rear axle-group load, both sides (N; trailer EBS or bellows reading at "
        "rest on a level road): the box weight by the moment balance about the fifth wheel",
    )
    p.add_argument("-o", "--output", metavar="TRAILER.toml", help="write the estimated trailer")
    p.add_argument("--json", action="store_true", help="print the estimate as JSON")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.roll_bias is not None and not math.isfinite(args.roll_bias):
            raise CalibrationError("--roll-bias must be finite")
        source = args.trailer or DEFAULT_PRESET
        if source.lower().endswith(".json"):
            raise ConfigError(
                f"--trailer {source}: a table file has no trailer to calibrate; "
                "give a preset or a TOML file"
            )
        trailer = load_trailer(source, args.overrides)
        weight = args.weight
        if args.axle_load is not None:
            if weight is not None:
                raise CalibrationError("give --weight or --axle-load, not both")
            weight = box_weight_from_axle_load(trailer, args.axle_load)
        svc = CalibrationService(
            trailer,
            CalibrationMode.ADVISE,
            params=CalibrationParams(roll_bias_rad=args.roll_bias, known_box_weight_n=weight),
        )
        table = build_table(trailer)
        errors = []
        for bag in args.bags:
            if not Path(bag).is_file():
                raise ReplayError(f"{bag}: no such file")
            res = replay_offline(
                bag, table, topic_map=args.topic_map, keep_series=False, calibration=svc
            )
            if res.error:
                errors.append(f"{bag}: {res.error}")
            svc.new_drive()
        est = svc.estimate
        if est is None:
            from liftoff_warning.calibration import estimate

            est = estimate(trailer, [], svc.params)
        name = f"{trailer.name}-calibrated"
        from dataclasses import replace

        est_tr = replace(est.trailer, name=name)
        if args.output:
            doc = trailer_to_dict(est_tr)
            comment = (
                f"liftoff-calibrate from {len(args.bags)} drive(s) on {trailer.name}: "
                f"{est.state.name.lower()}, {est.curves_used} curves"
            )
            try:
                Path(args.output).write_text(trailer_toml(doc, comment))
            except OSError as exc:
                raise CalibrationError(f"-o {args.output}: cannot write ({exc})") from None
        if args.json:
            d = estimate_to_dict(est)
            d["trailer"] = trailer_to_dict(est_tr)
            d["errors"] = errors
            print(json.dumps(d, indent=2, allow_nan=False))
        else:
            print(f"{PROG}: {est.summary()}")
            for n in est.notes:
                print(f"  note: {n}")
            if args.output:
                print(f"  wrote {args.output} (--trailer {args.output})")
        for e in errors:
            print(f"{PROG}: warning: {e}", file=sys.stderr)
    except (ConfigError, ReplayError, CalibrationError) as exc:
        return report(PROG, exc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

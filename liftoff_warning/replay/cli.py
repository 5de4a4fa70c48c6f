"""``liftoff-replay``: run a recorded drive through the liftoff monitor, offline or live.

Offline (default, deterministic, no ROS needed): the bag's inputs are fed, one evaluation
per input message, through the same core as the node (:func:`replay_offline`); with
``-o`` a rosbag2 MCAP with the inputs, ``/liftoff/margin`` and ``/liftoff/warning`` as the
node would have published them.  Live (``--live``, :func:`replay_live`): plays the bag into
DDS against an already running ``liftoff_warning_node --ros-args -p use_sim_time:=true``.
This module never sets ``ROS_DOMAIN_ID`` or ``ROS_AUTOMATIC_DISCOVERY_RANGE`` for a
``--live`` user; the caller's environment applies.

Times in the summary are header-stamp seconds relative to the bag start (the first
evaluation's stamp); lead times are ``truth liftoff - first time at or above the level``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any, TextIO

from liftoff_model import DEFAULT_PRESET, ConfigError
from liftoff_model.cli import add_trailer_arguments
from liftoff_model.errors import report
from liftoff_warning.calibration import CalibrationError, CalibrationParams
from liftoff_warning.calibration.report import estimate_to_dict
from liftoff_warning.cliargs import add_param_argument
from liftoff_warning.monitor import PARAM_CHOICES, MonitorParams
from liftoff_warning.service import (
    CalibrationMode,
    CalibrationService,
    banks_for,
    load_liftoff_table,
)

from ._common import NODE_NAME, PROG, ReplayError
from .offline import replay_offline
from .plot import plot_result
from .topics import bag_custom_data

PROGRESS_MIN_BYTES = 16 * 1024 * 1024


class _Progress:
    """A one-line progress bar on a TTY (no dependency)."""

    def __init__(self, stream: TextIO, label: str) -> None:
        self.stream = stream
        self.label = label
        self.last = 0.0
        self.shown = False

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()  # display throttling only
        if now - self.last < 0.2 or total <= 0:
            return
        self.last = now
        frac = min(1.0, done / total)
        bar = "#" * int(frac * 30)
        self.stream.write(f"\r{self.label} [{bar:<30}] {frac:4.0%} {done}/{total} msgs")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * 79 + "\r")
            self.stream.flush()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Replay a recorded drive (rosbag2 MCAP) through the liftoff monitor: "
        "offline and deterministic (default), or live against a running "
        f"{NODE_NAME}.",
        epilog="Topics are auto-detected (the single TwistStamped topic is the speed, the "
        "single Imu topic gives yaw rate and roll, a DriveTruth topic is the truth); "
        "otherwise --topic-map speed=/vehicle/speed,yaw_rate=/trailer/imu,roll=/trailer/imu"
        ",truth=/truth.  Exit codes: 0 done, 2 bad input (file, topics, trailer), 130 "
        "interrupted.  --live: start the node first, e.g. "
        f"{NODE_NAME} --ros-args -p use_sim_time:=true -r speed:=/vehicle/speed "
        "-r yaw_rate:=/trailer/imu -r roll:=/trailer/imu",
    )
    p.add_argument("bag", help="rosbag2 .mcap file")
    add_trailer_arguments(p, None, "PRESET|FILE.toml|TABLE.json", "trailer, offline only")
    add_param_argument(
        p,
        "monitor parameter (as the node's -p NAME:=VALUE); also the node's "
        "calibration=off|advise|apply, trailer_id=ID, roll_bias=RAD",
    )
    p.add_argument(
        "--calibration-store",
        metavar="FILE.json",
        help="calibration store to start from and update (default: an empty one in memory)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="OUT.mcap",
        help="write inputs, liftoff/margin and liftoff/warning here",
    )
    p.add_argument(
        "--topic-map",
        metavar="ROLE=TOPIC,...",
        help="roles: speed, yaw_rate, roll, imu (= yaw_rate and roll), truth (truth=none: "
        "ignore), road_bank (geometry_msgs/QuaternionStamped; with --param bank_source=topic)",
    )
    p.add_argument("--plot", metavar="FILE.png", help="plot speed, roll and level over time")
    p.add_argument("--live", action="store_true", help="play into DDS against a running node")
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        metavar="X",
        help="--live: X times the recorded rate (default 1)",
    )
    p.add_argument(
        "--wait",
        type=float,
        default=10.0,
        metavar="S",
        help="--live: seconds to wait for the node (default 10)",
    )
    p.add_argument(
        "--heartbeat",
        type=float,
        default=1.0,
        metavar="S",
        help="offline: heartbeat period, as the node's heartbeat_period_s",
    )
    p.add_argument("--frame-id", default="base_link", help="offline: frame_id of the outputs")
    p.add_argument("--quiet", action="store_true", help="no summary, no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    return p


#: The node's non-monitor parameters that ``--param`` takes too.
CALIBRATION_PARAMS = ("calibration", "trailer_id", "roll_bias")


def split_node_params(items: Sequence[str]) -> tuple[list[str], dict[str, str]]:
    """``(monitor NAME=VALUE items, {calibration param: raw value})``."""
    rest: list[str] = []
    calib: dict[str, str] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        if sep and name.strip() in CALIBRATION_PARAMS:
            calib[name.strip()] = raw.strip()
        else:
            rest.append(item)
    return rest, calib


def calibration_service(
    trailer: Any,
    calib: dict[str, str],
    store: str | None,
    banks_rad: Sequence[float] | None = None,
) -> CalibrationService | None:
    """The :class:`CalibrationService` for ``--param calibration=...`` (None when off)."""
    mode = CalibrationMode.parse(calib.get("calibration", "off"))
    if mode is CalibrationMode.OFF:
        if store or set(calib) - {"calibration"}:
            raise ReplayError(
                "--calibration-store / trailer_id / roll_bias need "
                "--param calibration=advise or apply"
            )
        return None
    try:
        bias = float(calib.get("roll_bias", "0"))
    except ValueError:
        raise ReplayError(f"--param roll_bias={calib['roll_bias']!r}: not a number") from None
    return CalibrationService(
        trailer,
        mode,
        trailer_id=calib.get("trailer_id", ""),
        store_path=store,
        params=CalibrationParams(roll_bias_rad=bias),
        banks_rad=banks_rad,
    )


def parse_monitor_params(items: Sequence[str]) -> MonitorParams:
    known = {f.name: f for f in fields(MonitorParams)}
    defaults = MonitorParams()
    kw: dict[str, Any] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        name = name.strip()
        if not sep or name not in known:
            raise ReplayError(
                f"--param {item!r}: expected NAME=VALUE with NAME a monitor "
                "parameter (see liftoff_warning.monitor.MonitorParams)"
            )
        if name in PARAM_CHOICES:
            kw[name] = raw.strip()  # validated below, naming the allowed values
            continue
        try:
            kw[name] = (int if isinstance(getattr(defaults, name), int) else float)(raw)
        except ValueError:
            raise ReplayError(f"--param {item!r}: not a number") from None
    params = MonitorParams(**kw)
    try:
        params.validate()
    except ValueError as exc:
        raise ReplayError(str(exc)) from None
    return params


def fail(msg: str) -> int:
    """One line on stderr, exit code 2 (:func:`liftoff_model.errors.report`)."""
    return report(PROG, msg)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``liftoff-replay``; returns the exit code (2 for user errors)."""
    args = _parser().parse_args(argv)
    progress: _Progress | None = None
    calib: CalibrationService | None = None
    try:
        if args.rate is not None and not args.live:
            raise ReplayError("--rate needs --live")
        if not Path(args.bag).is_file():
            raise ReplayError(f"{args.bag}: no such file")
        big = os.path.getsize(args.bag) >= PROGRESS_MIN_BYTES
        if sys.stderr.isatty() and big and not args.quiet:
            progress = _Progress(sys.stderr, PROG)
        if args.live:
            if args.trailer or args.overrides or args.params:
                print(
                    f"{PROG}: note: --trailer/--set/--param are ignored with --live (the "
                    "node's parameters apply)",
                    file=sys.stderr,
                )
            from .live import replay_live

            result = replay_live(
                args.bag,
                args.topic_map,
                args.output,
                rate=args.rate or 1.0,
                wait_s=args.wait,
                progress=progress,
            )
        else:
            monitor_items, calib_items = split_node_params(args.params)
            params = parse_monitor_params(monitor_items)
            banks = banks_for(params.bank_source)
            loaded = load_liftoff_table(args.trailer or DEFAULT_PRESET, args.overrides, banks)
            calib = calibration_service(
                loaded.table.trailer, calib_items, args.calibration_store, banks
            )
            recorded = bag_custom_data(args.bag).get("trailer")
            if not args.trailer and recorded and recorded != DEFAULT_PRESET and not args.quiet:
                print(
                    f"{PROG}: note: the bag was made for trailer {recorded} (its rosbag2 "
                    f"custom_data); replaying on {DEFAULT_PRESET} (--trailer {recorded} to "
                    "match)",
                    file=sys.stderr,
                )
            if not args.heartbeat > 0:
                raise ReplayError("--heartbeat must be positive")
            result = replay_offline(
                args.bag,
                loaded.table,
                params,
                args.topic_map,
                args.output,
                heartbeat_period_s=args.heartbeat,
                frame_id=args.frame_id,
                trailer=f"{loaded.table.trailer.name} ({loaded.description})",
                keep_series=bool(args.plot),
                progress=progress,
                calibration=calib,
            )
        if progress is not None:
            progress.close()
        if args.plot:
            plot_result(result, args.plot)
    except (ConfigError, ReplayError, CalibrationError) as exc:
        if progress is not None:
            progress.close()
        return fail(str(exc))
    except KeyboardInterrupt:
        if progress is not None:
            progress.close()
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    try:
        cal = None if args.live or calib is None else calib.estimate
        if args.json:
            doc = result.to_dict()
            if cal is not None and calib is not None:
                doc["calibration"] = estimate_to_dict(cal, applied=calib.applied is not None)
            print(json.dumps(doc, indent=2, allow_nan=False))
        elif not args.quiet:
            print(result.text())
            if cal is not None:
                print(f"  calibration      {cal.summary()}")
            if args.plot:
                print(f"  plot             {args.plot}")
    except BrokenPipeError:
        pass
    if result.error:
        processed = result.inputs_total
        return fail(
            f"{result.error}; processed {processed} input messages read before the "
            "fault (summary" + (" and -o output" if args.output else "") + " cover them)"
        )
    return 0

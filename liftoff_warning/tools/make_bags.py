"""``liftoff-make-bags``: synthesise the bundled drives into rosbag2 MCAP files in ``bags/``.

Every bag is a deterministic function of its name (scenario, trailer, hand; the noise seed is
derived from the name), so ``liftoff-make-bags bags/`` regenerates the directory byte for
byte with the pinned library versions.  Topics:

``/vehicle/speed``  geometry_msgs/msg/TwistStamped, 50 Hz (``twist.linear.x``)
``/trailer/imu``    sensor_msgs/msg/Imu, 100 Hz (cargo-box IMU: yaw rate, orientation)
``/truth``          liftoff_msgs/msg/DriveTruth, 100 Hz (what really happened)
"""

from __future__ import annotations

import argparse
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from liftoff_model import load_trailer
from liftoff_model.errors import report
from liftoff_sim import SCENARIOS, DriveResult, simulate
from liftoff_sim.bagout import (  # noqa: F401 - the bundled bags' topics, re-exported
    IMU_TOPIC,
    MSG_DIRS,
    SPEED_TOPIC,
    TRUTH_TOPIC,
    sensor_records,
    truth_record,
    write_drive_bag,
)


@dataclass(frozen=True)
class BagSpec:
    """One bundled drive."""

    scenario: str
    preset: str
    hand: str

    @property
    def name(self) -> str:
        """File stem, e.g. ``ramp-too-fast-loaded-left``."""
        return f"{self.scenario}-{self.preset.removeprefix('thesis-')}-{self.hand}"

    @property
    def seed(self) -> int:
        """Noise seed derived from the name (stable across runs and machines)."""
        return zlib.crc32(self.name.encode())


#: The bundled set: every scenario for the loaded and the unloaded box; the curves also
#: mirrored (right-hand) for the loaded box.
BUNDLED: tuple[BagSpec, ...] = (
    BagSpec("ramp-too-fast", "thesis-loaded", "left"),
    BagSpec("ramp-too-fast", "thesis-loaded", "right"),
    BagSpec("ramp-too-fast", "thesis-unloaded", "left"),
    BagSpec("ramp-correct", "thesis-loaded", "left"),
    BagSpec("ramp-correct", "thesis-loaded", "right"),
    BagSpec("ramp-correct", "thesis-unloaded", "left"),
    BagSpec("highway-curve", "thesis-loaded", "left"),
    BagSpec("highway-curve", "thesis-loaded", "right"),
    BagSpec("highway-curve", "thesis-unloaded", "left"),
    BagSpec("roundabout", "thesis-loaded", "left"),
    BagSpec("roundabout", "thesis-unloaded", "left"),
    BagSpec("double-lane-change", "thesis-loaded", "left"),
    BagSpec("double-lane-change", "thesis-unloaded", "left"),
    BagSpec("straight-noise", "thesis-loaded", "left"),
    BagSpec("straight-noise", "thesis-unloaded", "left"),
)


def write_drive(drive: DriveResult, path: Path, spec: BagSpec) -> int:
    """Write one drive as a rosbag2 MCAP file; returns the number of messages."""
    custom = {
        "scenario": drive.scenario,
        "trailer": spec.preset,
        "hand": drive.hand,
        "seed": str(drive.seed),
        "liftoff_time_s": "none" if drive.liftoff_time_s is None else repr(drive.liftoff_time_s),
        "peak_lateral_accel_ratio": repr(drive.peak_lateral_accel_ratio),
        "generator": "liftoff-make-bags (liftoff_sim.drive)",
    }
    records = sensor_records(drive.speed, drive.imu)
    tr = drive.truth
    for i in range(tr.stamp_ns.size):
        ns = int(tr.stamp_ns[i])
        fields = {
            "speed": float(tr.speed_mps[i]),
            "yaw_rate": float(tr.yaw_rate_rps[i]),
            "curvature": float(tr.curvature_per_m[i]),
            "lateral_accel": float(tr.lateral_accel_mps2[i]),
            "roll": float(tr.roll_rad[i]),
            "roll_rate": float(tr.roll_rate_rps[i]),
            "inner_wheel_load": float(tr.inner_wheel_load_n[i]),
            "lifted": bool(tr.lifted[i]),
            "steady_roll": float(tr.steady_roll_rad[i]),
        }
        records.append(truth_record(ns, fields))
    return write_drive_bag(path, records, custom, path.name)


def simulate_spec(spec: BagSpec) -> DriveResult:
    """Run the drive synthesiser for one bundled bag."""
    return simulate(spec.scenario, load_trailer(spec.preset), hand=spec.hand, seed=spec.seed)


def _readme_row(spec: BagSpec, drive: DriveResult, size: int) -> str:
    lift = "none" if drive.liftoff_time_s is None else f"{drive.liftoff_time_s:.2f} s"
    expect = (
        "liftoff: must reach WARNING >= 2.5 s before it"
        if drive.liftoff_time_s
        else (
            "near miss: warnings expected, no liftoff"
            if drive.peak_lateral_accel_ratio > 0.6
            else "benign: no WARNING/CRITICAL"
        )
    )
    return (
        f"| `{spec.name}.mcap` | {spec.scenario} | {spec.preset} | {spec.hand} | "
        f"{drive.duration_s:.0f} s | {lift} | {drive.peak_lateral_accel_ratio:.2f} | "
        f"{expect} | {size / 1024:.0f} KiB |"
    )


def write_readme(out: Path, rows: list[str], descriptions: dict[str, str]) -> None:
    """Write ``bags/README.md`` describing every bag."""
    lines = [
        "# Bundled drives",
        "",
        "Synthesised by `liftoff-make-bags bags/` (`make bags`) from `liftoff_sim/`:",
        "the path and speed profile of each scenario are prescribed, the cargo-box roll about",
        "the A-P axis is integrated from the thesis's motion equation (3.13) with a roll damping",
        "ratio of 0.2, and the inner-wheel load comes from (3.11); liftoff truth is the first",
        "time it reaches zero. Sensors: speed 50 Hz, trailer IMU 100 Hz, with noise, biases and",
        "stamp jitter (seeded from the bag name, so the files regenerate byte for byte).",
        "",
        "Topics: `/vehicle/speed` (geometry_msgs/msg/TwistStamped), `/trailer/imu`",
        "(sensor_msgs/msg/Imu), `/truth` (liftoff_msgs/msg/DriveTruth). rosbag2 MCAP layout",
        "(profile ros2, ros2msg schemas, cdr, QoS and type hashes, rosbag2 metadata record).",
        "",
        "`peak a/a_lift` is the peak lateral acceleration over the steady liftoff lateral",
        "acceleration at the same radius (from the synthesiser's truth).",
        "",
        "| file | scenario | trailer | hand | duration | truth liftoff | peak a/a_lift | "
        "what should happen | size |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
        "## Scenarios",
        "",
    ]
    for name, text in descriptions.items():
        lines += [f"- **{name}**: {text}"]
    out.write_text("\n".join(lines) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``liftoff-make-bags [OUT_DIR] [--only NAME ...]``."""
    ap = argparse.ArgumentParser(
        prog="liftoff-make-bags",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("out", nargs="?", default="bags", help="output directory (default bags)")
    ap.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="NAME",
        help="only this bag (file stem), repeatable",
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    specs = [s for s in BUNDLED if not args.only or s.name in args.only]
    if args.only and len(specs) != len(set(args.only)):
        known = ", ".join(s.name for s in BUNDLED)
        report("liftoff-make-bags", f"unknown bag in --only (known: {known})")
        return 2
    rows = []
    for spec in specs:
        drive = simulate_spec(spec)
        path = out / f"{spec.name}.mcap"
        n = write_drive(drive, path, spec)
        size = path.stat().st_size
        rows.append(_readme_row(spec, drive, size))
        lift = "-" if drive.liftoff_time_s is None else f"{drive.liftoff_time_s:.2f} s"
        print(
            f"{path}: {n} messages, {size / 1024:.0f} KiB, liftoff {lift}, "
            f"peak ratio {drive.peak_lateral_accel_ratio:.2f}"
        )
    if not args.only:
        desc = {name: SCENARIOS[name].title for name in dict.fromkeys(s.scenario for s in BUNDLED)}
        write_readme(out / "README.md", rows, desc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

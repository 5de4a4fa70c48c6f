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
from liftoff_warning.bagio import BagWriter

SPEED_TOPIC = "/vehicle/speed"
IMU_TOPIC = "/trailer/imu"
TRUTH_TOPIC = "/truth"
MSG_DIRS = {"liftoff_msgs": str(Path(__file__).resolve().parents[2] / "msg_schemas" / "msg")}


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


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": int(ns // 1_000_000_000), "nanosec": int(ns % 1_000_000_000)}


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
    records: list[tuple[int, int, str, dict]] = []
    sp = drive.speed
    for i in range(sp.stamp_ns.size):
        ns = int(sp.stamp_ns[i])
        msg = {
            "header": {"stamp": _stamp(ns), "frame_id": "base_link"},
            "twist": {"linear": {"x": float(sp.linear_x_mps[i])}},
        }
        records.append((ns, 0, SPEED_TOPIC, msg))
    imu = drive.imu
    for i in range(imu.stamp_ns.size):
        ns = int(imu.stamp_ns[i])
        q = imu.orientation_xyzw[i]
        w = imu.angular_velocity_rps[i]
        f = imu.linear_acceleration_mps2[i]
        msg = {
            "header": {"stamp": _stamp(ns), "frame_id": "trailer_imu"},
            "orientation": {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])},
            "angular_velocity": {"x": float(w[0]), "y": float(w[1]), "z": float(w[2])},
            "linear_acceleration": {"x": float(f[0]), "y": float(f[1]), "z": float(f[2])},
        }
        records.append((ns, 1, IMU_TOPIC, msg))
    tr = drive.truth
    for i in range(tr.stamp_ns.size):
        ns = int(tr.stamp_ns[i])
        msg = {
            "header": {"stamp": _stamp(ns), "frame_id": "base_link"},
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
        records.append((ns, 2, TRUTH_TOPIC, msg))
    records.sort(key=lambda r: (r[0], r[1]))
    path.parent.mkdir(parents=True, exist_ok=True)
    with BagWriter(path, msg_dirs=MSG_DIRS, custom_data=custom, file_name=path.name) as bag:
        bag.add_topic(SPEED_TOPIC, "geometry_msgs/msg/TwistStamped", qos="sensor")
        bag.add_topic(IMU_TOPIC, "sensor_msgs/msg/Imu", qos="sensor")
        bag.add_topic(TRUTH_TOPIC, "liftoff_msgs/msg/DriveTruth", qos="reliable")
        for ns, _, topic, msg in records:
            bag.write(topic, msg, ns)
    return len(records)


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

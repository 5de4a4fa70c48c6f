"""A simulated drive as a rosbag2 MCAP: the topics, the sensor messages, the writing.

One layout for every drive this project simulates (the bundled bags of
``liftoff-make-bags`` and the plant population's cache): speed ``TwistStamped``, trailer
``Imu`` (orientation, gyro, specific force) and ``liftoff_msgs/DriveTruth``, written in
(stamp, topic order) with the project's message definitions.  ``liftoff_warning.bagio`` is
imported only when a bag is written (the simulation itself needs no bag I/O).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

SPEED_TOPIC = "/vehicle/speed"
IMU_TOPIC = "/trailer/imu"
TRUTH_TOPIC = "/truth"
#: ``.msg`` directories of the project's own messages (``liftoff_msgs``) for the writer.
MSG_DIRS = {"liftoff_msgs": str(Path(__file__).resolve().parents[1] / "msg_schemas" / "msg")}

#: A message to write: (stamp ns, topic order for ties, topic, message as a dict).
Record = tuple[int, int, str, dict[str, Any]]


def stamp(ns: int) -> dict[str, int]:
    """A ``builtin_interfaces/Time`` dict from integer nanoseconds."""
    return {"sec": int(ns // 1_000_000_000), "nanosec": int(ns % 1_000_000_000)}


def sensor_records(speed: Any, imu: Any) -> list[Record]:
    """Speed and IMU messages of sampled sensors (``liftoff_sim.sensors`` samples)."""
    out: list[Record] = []
    for ns, x in zip(speed.stamp_ns.tolist(), speed.linear_x_mps.tolist(), strict=True):
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": "base_link"},
            "twist": {"linear": {"x": x}},
        }
        out.append((ns, 0, SPEED_TOPIC, msg))
    for ns, q, w, f in zip(
        imu.stamp_ns.tolist(),
        imu.orientation_xyzw.tolist(),
        imu.angular_velocity_rps.tolist(),
        imu.linear_acceleration_mps2.tolist(),
        strict=True,
    ):
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": "trailer_imu"},
            "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]},
            "angular_velocity": {"x": w[0], "y": w[1], "z": w[2]},
            "linear_acceleration": {"x": f[0], "y": f[1], "z": f[2]},
        }
        out.append((ns, 1, IMU_TOPIC, msg))
    return out


def truth_record(ns: int, fields: Mapping[str, Any]) -> Record:
    """One ``liftoff_msgs/DriveTruth`` message (``fields``: every field but the header)."""
    return (ns, 2, TRUTH_TOPIC, {"header": {"stamp": stamp(ns), "frame_id": "base_link"}, **fields})


def write_drive_bag(
    path: Path, records: Sequence[Record], custom: Mapping[str, str], file_name: str
) -> int:
    """Write ``records`` in (stamp, topic order) to ``path``; returns the message count."""
    from liftoff_warning.bagio import BagWriter

    path.parent.mkdir(parents=True, exist_ok=True)
    with BagWriter(path, msg_dirs=MSG_DIRS, custom_data=dict(custom), file_name=file_name) as bag:
        bag.add_topic(SPEED_TOPIC, "geometry_msgs/msg/TwistStamped", qos="sensor")
        bag.add_topic(IMU_TOPIC, "sensor_msgs/msg/Imu", qos="sensor")
        bag.add_topic(TRUTH_TOPIC, "liftoff_msgs/msg/DriveTruth", qos="reliable")
        for ns, _, topic, msg in sorted(records, key=lambda r: (r[0], r[1])):
            bag.write(topic, msg, ns)
    return len(records)

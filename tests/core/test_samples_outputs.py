"""The one sample conversion and the output encoding, without ROS.

- :func:`samples.decode_cdr` (the node's path) gives exactly the columns of the replay's
  column reader for the same bytes, little and big endian;
- :func:`samples.feed` applies the zero-stamp and REP 145 rules with their codes;
- :mod:`outputs` bytes decode (mcap_ros2, from the .msg definitions) field for field to the
  evaluation, NaN/inf included; reason codes reach LiftoffWarning.
"""

from __future__ import annotations

import io
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from mcap_ros2.decoder import DecoderFactory
from oracles import MARGIN_FIELDS

from liftoff_model import build_table, load_trailer
from liftoff_warning import outputs, samples
from liftoff_warning.bagio import BagWriter, iter_inputs, iter_raw
from liftoff_warning.monitor import Evaluation, Level, LiftoffMonitor
from liftoff_warning.reasons import InputFault, Reason

MSG_DIR = Path(__file__).resolve().parents[2] / "msg_schemas" / "msg"
NS = 1_000_000_000


def _schema(name: str) -> object:
    """A schema-like object for mcap_ros2's decoder: the .msg text with its dependencies."""
    from liftoff_warning.bagio import DefinitionLibrary

    lib = DefinitionLibrary(msg_dirs={"liftoff_msgs": MSG_DIR})
    text, _deps = lib.full_text(f"liftoff_msgs/msg/{name}")

    class S:
        id = 1
        encoding = "ros2msg"
        data = text.encode()

    S.name = f"liftoff_msgs/msg/{name}"
    return S


def _decode(name: str, data: bytes) -> object:
    return DecoderFactory().decoder_for("cdr", _schema(name))(data)  # type: ignore[arg-type]


def _imu(i: int) -> dict:
    return {
        "header": {"stamp": {"sec": 1000 + i, "nanosec": 123 * i}, "frame_id": "x" * (i % 9)},
        "orientation": {"x": 0.01 * i, "y": -0.02, "z": 0.003, "w": 0.99},
        "orientation_covariance": [-1.0 if i % 3 == 0 else 0.1] + [0.0] * 8,
        "angular_velocity": {"x": 0.1, "y": 0.2, "z": 1e-3 * i},
        "angular_velocity_covariance": [-1.0 if i % 4 == 0 else 0.2] + [0.0] * 8,
        "linear_acceleration": {"x": 0.5, "y": -1.5 * i, "z": 9.8},
        "linear_acceleration_covariance": [0.3] + [0.0] * 8,
    }


def test_decode_cdr_equals_the_replay_column_reader(tmp_path: Path) -> None:
    bag = tmp_path / "b.mcap"
    with BagWriter(bag) as w:
        w.add_topic("/imu", "sensor_msgs/msg/Imu")
        w.add_topic("/speed", "geometry_msgs/msg/TwistStamped")
        for i in range(50):
            w.write("/imu", _imu(i), (1000 + i) * NS)
            twist = {"header": _imu(i)["header"], "twist": {"linear": {"x": 0.5 * i}}}
            w.write("/speed", twist, (1000 + i) * NS + 1)
    columns = []
    for b in iter_inputs(bag, {"imu": "/imu", "speed": "/speed"}):
        columns += list(zip(b.stamp_ns.tolist(), b.values.tolist(), strict=True))
    raw = list(iter_raw(bag, ["/imu", "/speed"]))
    assert len(raw) == len(columns) == 100
    for rm, (stamp_ns, vals) in zip(raw, columns, strict=True):
        got_stamp, got = samples.decode_cdr(rm.type_name, rm.data)
        assert got_stamp == stamp_ns
        n = len(got)
        np.testing.assert_array_equal(np.array(got), np.array(vals[:n]))


def test_decode_cdr_big_endian_and_short_messages() -> None:
    frame = b"ab\x00"
    body = struct.pack(">iII", 5, 7, len(frame)) + frame + b"\x00" * 1 + struct.pack(">d", 3.5)
    data = b"\x00\x00\x00\x00" + body + b"\x00" * 40
    stamp, vals = samples.decode_cdr("geometry_msgs/msg/TwistStamped", data)
    assert stamp == 5 * NS + 7 and vals == (3.5,)
    with pytest.raises(samples.SampleDecodeError, match="too short"):
        samples.decode_cdr("sensor_msgs/msg/Imu", data)
    with pytest.raises(samples.SampleDecodeError, match="not a CDR message"):
        samples.decode_cdr("sensor_msgs/msg/Imu", b"\x01\x02")


def _monitor() -> LiftoffMonitor:
    return LiftoffMonitor(build_table(load_trailer("thesis-loaded")))


IMU_FIELDS = 13


def _imu_cols(qw: float = 1.0, ocov: float = 0.0, wz: float = 0.01, wcov: float = 0.0) -> list:
    cols = [0.0] * IMU_FIELDS
    cols[3], cols[4], cols[7], cols[8] = qw, ocov, wz, wcov
    return cols


@pytest.mark.parametrize(
    ("cols", "role", "faults"),
    [
        (_imu_cols(ocov=-1.0), samples.IMU, {"roll": InputFault.NOT_PROVIDED}),
        (_imu_cols(wcov=-1.0), samples.IMU, {"yaw_rate": InputFault.NOT_PROVIDED}),
        (_imu_cols(qw=0.0), samples.ROLL, {"roll": InputFault.VALUE_NOT_FINITE}),
        (_imu_cols(wz=math.inf), samples.YAW_RATE, {"yaw_rate": InputFault.VALUE_NOT_FINITE}),
        (_imu_cols(wcov=-1.0), samples.YAW_RATE, {"yaw_rate": InputFault.NOT_PROVIDED}),
        (_imu_cols(ocov=-1.0), samples.YAW_RATE, {}),  # the roll's flag is not the yaw rate's
    ],
)
def test_feed_rules(cols: list, role: int, faults: dict) -> None:
    mon = _monitor()
    ev = samples.feed(mon, role, 10 * NS, cols)
    st = mon.input_status()
    for name in ("yaw_rate", "roll"):
        assert st[name].fault_code == faults.get(name, InputFault.NONE), name
    assert ev.level == Level.UNAVAILABLE  # the speed never arrived
    assert ev.reason_code & Reason.WAITING_FOR_INPUT


def test_zero_stamp_refused_for_every_role() -> None:
    for role, names in (
        (samples.SPEED, ("speed",)),
        (samples.IMU, ("yaw_rate", "roll")),
        (samples.YAW_RATE, ("yaw_rate",)),
        (samples.ROLL, ("roll",)),
    ):
        mon = _monitor()
        cols = [12.0] if role == samples.SPEED else _imu_cols()
        samples.feed(mon, role, 0, cols)
        for n in names:
            assert mon.input_status()[n].fault_code == InputFault.ZERO_STAMP
            assert mon.input_status()[n].received == 1


def _evaluation(i: int) -> Evaluation:
    rng = np.random.default_rng(i)
    specials = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-300]
    skip = ("stamp_s", "valid", "level", "reason", "turn_direction", "level_changed", "reason_code")
    vals = {
        f: (specials[i % 6] if i % 3 == 0 else float(rng.normal(0, 50)))
        for f in Evaluation._fields
        if f not in skip
    }
    return Evaluation(
        stamp_s=1000.0 + i * 0.01337,
        valid=bool(i % 2),
        level=list(Level)[i % 5],
        reason=["", "speed 85% of liftoff speed", "ä" * 300][i % 3],
        turn_direction=(i % 3) - 1,
        reason_code=int(Reason.SPEED_RATIO | Reason.HOLDING) if i % 2 else 0,
        **vals,
    )


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("frame", ["", "base_link", "ß" * 33])
def test_margin_and_warning_bytes_decode_field_for_field(frame: str) -> None:
    for i in range(30):
        ev = _evaluation(i)
        m = _decode("LiftoffMargin", outputs.margin_cdr(ev, frame))
        sec, nsec = outputs.stamp_parts(ev.stamp_s)
        assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (
            sec,
            nsec,
            frame,
        )
        assert m.valid == ev.valid and m.level == int(ev.level)
        assert m.turn_direction == ev.turn_direction
        for field, attr in MARGIN_FIELDS.items():
            assert _same(getattr(m, field), getattr(ev, attr)), field
        wmsg = _decode("LiftoffWarning", outputs.warning_cdr(ev, frame))
        assert wmsg.level == int(ev.level) and wmsg.reason == ev.reason
        assert wmsg.reason_code == ev.reason_code
        for field, attr in (
            ("speed_ratio", "speed_ratio"),
            ("roll_ratio", "roll_ratio"),
            ("time_to_liftoff", "time_to_liftoff_s"),
        ):
            assert _same(getattr(wmsg, field), getattr(ev, attr)), field


def test_padding_is_zero_and_output_is_reproducible() -> None:
    ev = _evaluation(4)
    assert outputs.margin_cdr(ev, "a") == outputs.margin_cdr(ev, "a")
    buf = io.BytesIO(outputs.warning_cdr(ev, "a"))
    assert buf.getvalue()[:4] == b"\x00\x01\x00\x00"


@pytest.mark.parametrize(
    ("t", "parts"),
    [
        (0.0, (0, 0)),
        (-1.0, (0, 0)),
        (math.nan, (0, 0)),
        (1.5, (1, 500_000_000)),
        (3e9, (2**31 - 1, 999_999_999)),
    ],
)
def test_stamp_parts(t: float, parts: tuple[int, int]) -> None:
    assert outputs.stamp_parts(t) == parts


def test_axle_load_decode_and_tick(tmp_path: Path) -> None:
    """WrenchStamped force.z through both paths; for the monitor an axle load is a tick."""
    bag = tmp_path / "w.mcap"
    with BagWriter(bag) as w:
        w.add_topic("/axle_load", "geometry_msgs/msg/WrenchStamped")
        for i in range(5):
            head = {"stamp": {"sec": 1000 + i, "nanosec": 5}, "frame_id": "base_link" * i}
            wrench = {"force": {"x": 1.0, "y": 2.0, "z": 9e4 + i}, "torque": {"z": 7.0}}
            w.write("/axle_load", {"header": head, "wrench": wrench}, (1000 + i) * NS)
    rows = [
        (st, v)
        for b in iter_inputs(bag, {"axle_load": "/axle_load"})
        for st, v in zip(b.stamp_ns.tolist(), b.values.tolist(), strict=True)
    ]
    raw = list(iter_raw(bag, ["/axle_load"]))
    for i, (rm, (st, v)) in enumerate(zip(raw, rows, strict=True)):
        got_stamp, got = samples.decode_cdr(rm.type_name, rm.data)
        assert got_stamp == st == (1000 + i) * NS + 5
        assert got[0] == v[0] == 9e4 + i
        assert samples.axle_load(st, v) == (pytest.approx(1000 + i + 5e-9), 9e4 + i)
    assert samples.axle_load(0, [9e4]) == (0.0, 9e4)  # zero stamp: the service refuses 0 s
    m = LiftoffMonitor(build_table(load_trailer("thesis-loaded")))
    ev = samples.feed(m, samples.AXLE_LOAD, 1000 * NS, [9e4])
    assert ev.level == Level.UNAVAILABLE and m.stats.evaluations == 1
    assert sum(m.stats.rejected.values()) == 0  # not an input of the monitor: nothing refused

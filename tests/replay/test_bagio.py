"""Tests for liftoff_warning.bagio: rosbag2 MCAP writing, fast/generic reading, faults.

Deterministic, no ROS graph (rclpy is used only for ``rclpy.serialization`` when present).
"""

from __future__ import annotations

import io
import json
import math
import random
import struct
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory

from liftoff_warning.bagio import (
    LIBRARY,
    BagError,
    BagWarning,
    BagWriter,
    DefinitionLibrary,
    QosProfile,
    format_topics,
    iter_decoded,
    iter_input_records,
    iter_inputs,
    iter_raw,
    list_topics,
    read_inputs,
)

NS = 1_000_000_000
T0 = 1_700_000_000_000_000_000
SHARE = Path(sys.prefix) / "share"
TOPICS = {
    "/vehicle/twist": ("geometry_msgs/msg/TwistStamped", "sensor"),
    "/imu/data": ("sensor_msgs/msg/Imu", "sensor"),
    "/clock": ("rosgraph_msgs/msg/Clock", "reliable"),
    "/steer": ("std_msgs/msg/Float64", "latched"),
}
ROLES = {"speed": "/vehicle/twist", "imu": "/imu/data"}
# frame_id lengths 0..10 plus multi-byte UTF-8 exercise every header alignment
FRAMES = [
    "",
    "a",
    "ab",
    "abc",
    "base",
    "base_",
    "base_l",
    "base_li",
    "base_lin",
    "base_link",
    "imu_link_x",
    "Zürich-ü",
]


def _stamp(t: int) -> dict[str, int]:
    return {"sec": t // NS, "nanosec": t % NS}


def twist_msg(i: int) -> dict:
    t = T0 + i * 10_000_000
    return {
        "header": {"stamp": _stamp(t), "frame_id": FRAMES[i % len(FRAMES)]},
        "twist": {
            "linear": {"x": 0.25 * i - 3.0, "y": float(i), "z": -1.5},
            "angular": {"x": 1.0, "y": 2.0, "z": 0.01 * i},
        },
    }


def imu_msg(i: int) -> dict:
    t = T0 + i * 10_000_000 - 5_000_000  # stamp differs from log time
    return {
        "header": {"stamp": _stamp(t), "frame_id": FRAMES[(i * 7) % len(FRAMES)]},
        "orientation": {"x": 0.01 * i, "y": -0.02, "z": 0.03 * (i % 5), "w": 0.99},
        "orientation_covariance": np.arange(9, dtype=float) * i,  # numpy on purpose
        "angular_velocity": {"x": 0.1, "y": -0.001 * i, "z": 1e-3 * i * i},
        "angular_velocity_covariance": [0.5] * 9,
        "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 9.81},
        "linear_acceleration_covariance": tuple(range(9)),
    }


def clock_msg(i: int) -> dict:
    return {"clock": _stamp(T0 + i * 10_000_000)}


def steer_msg(i: int) -> dict:
    return {"data": math.sin(i / 10.0)}


def write_sample(target, n: int = 120, **kw) -> None:
    """Four topics, n rounds; all four messages of a round share one log time."""
    kw.setdefault("chunk_size", 4096)
    with BagWriter(target, **kw) as w:
        for topic, (type_name, qos) in TOPICS.items():
            w.add_topic(topic, type_name, qos)
        for i in range(n):
            t = T0 + i * 10_000_000
            w.write("/vehicle/twist", twist_msg(i), t)
            w.write("/imu/data", imu_msg(i), t, publish_time_ns=t - 1)
            w.write("/clock", clock_msg(i), t)
            w.write("/steer", steer_msg(i), t)


def expected_records(n: int) -> list[tuple]:
    out = []
    for i in range(n):
        t = T0 + i * 10_000_000
        tw, im = twist_msg(i), imu_msg(i)
        st = tw["header"]["stamp"]
        out.append((t, "speed", st["sec"] * NS + st["nanosec"], (tw["twist"]["linear"]["x"],)))
        st = im["header"]["stamp"]
        o, w, a = im["orientation"], im["angular_velocity"], im["linear_acceleration"]
        oc = float(im["orientation_covariance"][0])
        wc = float(im["angular_velocity_covariance"][0])
        ac = float(im["linear_acceleration_covariance"][0])
        vals = (o["x"], o["y"], o["z"], o["w"], oc, w["x"], w["y"], w["z"], wc)
        vals += (a["x"], a["y"], a["z"], ac)
        out.append((t, "imu", st["sec"] * NS + st["nanosec"], vals))
    return out


@pytest.fixture(scope="module")
def bag_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("bag") / "sample"
    write_sample(d / "sample_0.mcap", write_metadata_yaml=True)
    return d


@pytest.fixture(scope="module")
def bag(bag_dir: Path) -> Path:
    return bag_dir / "sample_0.mcap"


@pytest.fixture(scope="module")
def bag_bytes(bag: Path) -> bytes:
    return bag.read_bytes()


def chunk_layout(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, length, message count) of every chunk, from mcap's own reader."""
    summary = make_reader(io.BytesIO(data)).get_summary()
    assert summary is not None
    idx = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    from mcap.records import Chunk, Message

    chunks = [
        r for r in StreamReader(io.BytesIO(data), emit_chunks=True).records if isinstance(r, Chunk)
    ]
    assert len(chunks) == len(idx)
    counts = [sum(isinstance(r, Message) for r in breakup_chunk(c)) for c in chunks]
    return [(c.chunk_start_offset, c.chunk_length, k) for c, k in zip(idx, counts, strict=True)]


def mcap_ros2_decode(data: bytes) -> list[tuple[str, int, object]]:
    """Reference decoding: mcap reader + mcap_ros2 decoder factory, log-time order."""
    r = make_reader(io.BytesIO(data), decoder_factories=[DecoderFactory()])
    return [(ch.topic, m.log_time, d) for _s, ch, m, d in r.iter_decoded_messages()]


def collect(it):
    """Consume an iterator; return (items, BagError or None)."""
    items = []
    try:
        for x in it:
            items.append(x)
    except BagError as exc:
        return items, exc
    return items, None


def assert_records_equal(got: list[tuple], want: list[tuple]) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g == w


# =============================================================== writer layout
def test_header_profile_library_and_schema_text(bag_bytes: bytes) -> None:
    r = make_reader(io.BytesIO(bag_bytes), validate_crcs=True)
    h = r.get_header()
    assert (h.profile, h.library) == ("ros2", LIBRARY)
    schemas = {s.name: s for s in r.get_summary().schemas.values()}
    assert set(schemas) == {t for t, _ in TOPICS.values()}
    for s in schemas.values():
        assert s.encoding == "ros2msg"
    text = schemas["geometry_msgs/msg/TwistStamped"].data.decode()
    sep = "\n" + "=" * 80 + "\nMSG: "
    parts = text.split(sep)
    # root text verbatim, then dependencies depth first, sorted, each once (as rosbag2)
    assert parts[0] == (SHARE / "geometry_msgs/msg/TwistStamped.msg").read_text()
    names = [p.split("\n", 1)[0] for p in parts[1:]]
    assert names == [
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3",
        "std_msgs/Header",
        "builtin_interfaces/Time",
    ]
    for name, part in zip(names, parts[1:], strict=True):
        pkg, typ = name.split("/")
        assert part.split("\n", 1)[1] == (SHARE / pkg / "msg" / f"{typ}.msg").read_text()
    imu = schemas["sensor_msgs/msg/Imu"].data.decode()
    assert imu.count("MSG: geometry_msgs/Vector3") == 1  # used three times, written once
    assert "MSG: geometry_msgs/Quaternion" in imu and "MSG: builtin_interfaces/Time" in imu


def test_channel_metadata(bag_bytes: bytes) -> None:
    yaml = pytest.importorskip("yaml")
    summary = make_reader(io.BytesIO(bag_bytes)).get_summary()
    want = {
        "sensor": ("best_effort", "volatile"),
        "reliable": ("reliable", "volatile"),
        "latched": ("reliable", "transient_local"),
    }
    seen = set()
    for ch in summary.channels.values():
        type_name, qos = TOPICS[ch.topic]
        seen.add(ch.topic)
        assert ch.message_encoding == "cdr"
        assert set(ch.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        pkg, _, typ = type_name.split("/")
        doc = json.loads((SHARE / pkg / "msg" / f"{typ}.json").read_text())
        assert ch.metadata["topic_type_hash"] == doc["type_hashes"][0]["hash_string"]
        assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        profiles = yaml.safe_load(ch.metadata["offered_qos_profiles"])
        assert isinstance(profiles, list) and len(profiles) == 1
        p = profiles[0]
        assert (p["reliability"], p["durability"]) == want[qos]
        assert p["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        assert list(p) == [
            "history",
            "depth",
            "reliability",
            "durability",
            "deadline",
            "lifespan",
            "liveliness",
            "liveliness_lease_duration",
            "avoid_ros_namespace_conventions",
        ]
    assert seen == set(TOPICS)


def test_rosbag2_metadata_record(bag_bytes: bytes, bag_dir: Path) -> None:
    yaml = pytest.importorskip("yaml")
    r = make_reader(io.BytesIO(bag_bytes))
    recs = [m for m in r.iter_metadata() if m.name == "rosbag2"]
    assert len(recs) == 1 and set(recs[0].metadata) == {"serialized_metadata"}
    text = recs[0].metadata["serialized_metadata"]
    assert not text.endswith("\n")
    md = yaml.safe_load(text)
    assert md["version"] == 9 and md["storage_identifier"] == "mcap"
    assert md["ros_distro"] == "jazzy"
    assert md["message_count"] == 4 * 120
    assert md["starting_time"]["nanoseconds_since_epoch"] == T0
    assert md["duration"]["nanoseconds"] == 119 * 10_000_000
    assert md["compression_format"] == "" and md["compression_mode"] == ""
    assert md["custom_data"] is None
    assert md["relative_file_paths"] == ["sample_0.mcap"]
    assert md["files"] == [
        {
            "path": "sample_0.mcap",
            "starting_time": {"nanoseconds_since_epoch": T0},
            "duration": {"nanoseconds": 119 * 10_000_000},
            "message_count": 480,
        }
    ]
    topics = {t["topic_metadata"]["name"]: t for t in md["topics_with_message_count"]}
    assert set(topics) == set(TOPICS)
    assert [t["topic_metadata"]["name"] for t in md["topics_with_message_count"]] == sorted(TOPICS)
    for name, t in topics.items():
        assert t["message_count"] == 120
        tm = t["topic_metadata"]
        assert tm["type"] == TOPICS[name][0] and tm["serialization_format"] == "cdr"
        assert tm["type_description_hash"].startswith("RIHS01_")
        assert isinstance(tm["offered_qos_profiles"], list)  # version 9: a sequence
    # metadata.yaml is the same document under rosbag2_bagfile_information
    doc = yaml.safe_load((bag_dir / "metadata.yaml").read_text())
    assert doc == {"rosbag2_bagfile_information": md}


def test_empty_bag_metadata() -> None:
    yaml = pytest.importorskip("yaml")
    buf = io.BytesIO()
    with BagWriter(buf) as w:
        w.add_topic("/x", "std_msgs/msg/Float64")
    md = yaml.safe_load(
        next(make_reader(io.BytesIO(buf.getvalue())).iter_metadata()).metadata[
            "serialized_metadata"
        ]
    )
    assert md["message_count"] == 0
    assert md["starting_time"]["nanoseconds_since_epoch"] == 2**63 - 1
    assert md["topics_with_message_count"][0]["message_count"] == 0
    assert list(iter_raw(buf.getvalue())) == []


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_byte_for_byte_reproducible(tmp_path: Path, compression: str) -> None:
    a, b = tmp_path / "a" / "x_0.mcap", tmp_path / "b" / "x_0.mcap"
    write_sample(a, 40, compression=compression)
    write_sample(b, 40, compression=compression)
    mem = io.BytesIO()
    write_sample(mem, 40, compression=compression, file_name="x_0.mcap")
    assert a.read_bytes() == b.read_bytes() == mem.getvalue()
    summary = make_reader(io.BytesIO(mem.getvalue())).get_summary()
    want = {"zstd": "zstd", "lz4": "lz4", "none": ""}[compression]
    assert {c.compression for c in summary.chunk_indexes} == {want}


# ============================================================ read-back checks
def test_roundtrip_mcap_with_crc_validation(bag_bytes: bytes) -> None:
    # the stream reader checks chunk CRCs and the data-section CRC
    records = list(StreamReader(io.BytesIO(bag_bytes), validate_crcs=True).records)
    assert records
    r = make_reader(io.BytesIO(bag_bytes), validate_crcs=True, decoder_factories=[DecoderFactory()])
    got: dict[str, list] = {t: [] for t in TOPICS}
    for _schema, ch, msg, dec in r.iter_decoded_messages():
        got[ch.topic].append((msg.log_time, dec))
    assert all(len(v) == 120 for v in got.values())
    for i, (t, m) in enumerate(got["/vehicle/twist"]):
        assert t == T0 + i * 10_000_000
        want = twist_msg(i)
        assert m.header.frame_id == want["header"]["frame_id"]
        assert m.twist.linear.x == want["twist"]["linear"]["x"]
        assert m.twist.angular.z == want["twist"]["angular"]["z"]
    for i, (_t, m) in enumerate(got["/imu/data"]):
        assert list(m.orientation_covariance) == list(np.arange(9.0) * i)
        assert m.linear_acceleration.z == 9.81
    assert [m.data for _t, m in got["/steer"]] == [steer_msg(i)["data"] for i in range(120)]
    assert [m.clock.nanosec for _t, m in got["/clock"]] == [
        clock_msg(i)["clock"]["nanosec"] for i in range(120)
    ]


@pytest.mark.parametrize("as_dir", [False, True])
def test_roundtrip_rosbags(bag_dir: Path, bag: Path, as_dir: bool) -> None:
    rosbag2 = pytest.importorskip("rosbags.rosbag2")
    typesys = pytest.importorskip("rosbags.typesys")
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    with rosbag2.Reader(bag_dir if as_dir else bag) as reader:
        assert reader.message_count == 480
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in conns.items()} == {t: v[0] for t, v in TOPICS.items()}
        assert all(c.msgcount == 120 for c in conns.values())
        if as_dir:  # rosbags takes the type hash from metadata.yaml only
            assert all(c.digest.startswith("RIHS01_") for c in conns.values())
        qos = conns["/steer"].ext.offered_qos_profiles[0]
        assert qos.reliability.name == "RELIABLE" and qos.durability.name == "TRANSIENT_LOCAL"
        n = {t: 0 for t in TOPICS}
        for conn, t, raw in reader.messages():
            i = n[conn.topic]
            n[conn.topic] += 1
            assert t == T0 + i * 10_000_000
            m = store.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/vehicle/twist":
                assert m.twist.linear.x == twist_msg(i)["twist"]["linear"]["x"]
                assert m.header.frame_id == twist_msg(i)["header"]["frame_id"]
            elif conn.topic == "/imu/data":
                assert m.angular_velocity.z == imu_msg(i)["angular_velocity"]["z"]
                assert list(m.orientation_covariance) == list(np.arange(9.0) * i)
            elif conn.topic == "/steer":
                assert m.data == steer_msg(i)["data"]
        assert n == {t: 120 for t in TOPICS}


def test_roundtrip_fast_reader(bag: Path, bag_bytes: bytes) -> None:
    want = expected_records(120)
    assert_records_equal(list(iter_input_records(bag, ROLES)), want)
    assert_records_equal(list(iter_input_records(bag_bytes, ROLES)), want)
    data = read_inputs(bag, ROLES)
    assert data.error is None
    speed, imu = data["speed"], data["imu"]
    assert (speed.type_name, imu.type_name) == (
        "geometry_msgs/msg/TwistStamped",
        "sensor_msgs/msg/Imu",
    )
    assert speed.values.shape == (120, 1) and imu.values.shape == (120, 13)
    assert speed.log_time_ns.dtype == np.int64
    np.testing.assert_array_equal(speed.column("twist.linear.x"), [r[3][0] for r in want[::2]])
    np.testing.assert_array_equal(imu.values, np.array([r[3] for r in want[1::2]]))
    np.testing.assert_array_equal(imu.stamp_ns, [r[2] for r in want[1::2]])
    roles, rows = data.merged_order()
    assert [("speed", "imu")[r] for r in roles[:4]] == ["speed", "imu", "speed", "imu"]
    assert rows[:4].tolist() == [0, 0, 1, 1]
    batches = list(iter_inputs(bag, ROLES))
    assert len(batches) > 3  # several chunks, streamed
    t = np.concatenate([b.log_time_ns for b in batches])
    assert np.all(np.diff(t) >= 0) and len(t) == 240
    assert batches[0].roles == ("speed", "imu")
    assert batches[0].fields[1][7] == "angular_velocity.z"
    assert np.isnan(batches[0].values[batches[0].role_index == 0, 1:]).all()


def test_roundtrip_mcap_ros2_generic(bag: Path) -> None:
    ref = mcap_ros2_decode(bag.read_bytes())
    got = list(iter_decoded(bag))
    assert len(got) == len(ref) == 480
    for (topic, t, msg), d in zip(ref, got, strict=True):
        assert (d.topic, d.log_time_ns) == (topic, t)
        assert repr(d.message) == repr(msg)  # generated classes differ per reader
    imu = [d for d in got if d.topic == "/imu/data"]
    assert imu[3].publish_time_ns == imu[3].log_time_ns - 1
    only = list(iter_decoded(bag, ["/steer"]))
    assert [d.message.data for d in only] == [steer_msg(i)["data"] for i in range(120)]
    raw = list(iter_raw(bag, "/clock"))
    assert len(raw) == 120 and raw[0].data[:4] == b"\x00\x01\x00\x00"
    assert raw[0].type_name == "rosgraph_msgs/msg/Clock"


def test_list_topics(bag: Path) -> None:
    infos = list_topics(bag)
    assert [(t.topic, t.type_name, t.message_count, t.qos) for t in infos] == [
        ("/clock", "rosgraph_msgs/msg/Clock", 120, "reliable"),
        ("/imu/data", "sensor_msgs/msg/Imu", 120, "sensor"),
        ("/steer", "std_msgs/msg/Float64", 120, "latched"),
        ("/vehicle/twist", "geometry_msgs/msg/TwistStamped", 120, "sensor"),
    ]
    assert all(t.type_hash.startswith("RIHS01_") for t in infos)
    text = format_topics(infos)
    assert text.splitlines()[1].split() == ["/imu/data", "sensor_msgs/msg/Imu", "120", "msgs"]


def test_missing_topic_lists_what_the_bag_has(bag: Path, bag_bytes: bytes) -> None:
    with pytest.raises(BagError) as ei:
        read_inputs(bag, {"speed": "/speed", "imu": "/imu/data"})
    msg = str(ei.value)
    assert "'/speed'" in msg and "role 'speed'" in msg and "it has:" in msg
    assert "/vehicle/twist (geometry_msgs/msg/TwistStamped, 120 msgs)" in msg
    assert "\n" not in msg and ei.value.topic == "/speed"
    with pytest.raises(BagError, match="'/nope' not in bag; it has: /clock"):
        list(iter_decoded(bag, ["/nope"]))
    # without a summary (truncated in the summary) the check happens at the end
    items, err = collect(iter_input_records(bag_bytes[:-30], {"speed": "/speed"}))
    assert items == [] and err is not None and "truncated" in str(err)
    with pytest.raises(BagError, match=r"wrong type|decodes only"):
        read_inputs(bag, {"speed": "/steer"})


def test_writer_rejects_bad_input(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "w_0.mcap") as w:
        w.add_topic("/a", "std_msgs/msg/Float64")
        with pytest.raises(ValueError, match="add_topic"):
            w.write("/b", {"data": 1.0}, 1)
        with pytest.raises(ValueError, match="log_time_ns"):
            w.write("/a", {"data": 1.0}, -1)
        with pytest.raises(ValueError, match="encode"):
            w.write("/a", {"data": "not a number"}, 1)
        with pytest.raises(ValueError, match="CDR"):
            w.write_raw("/a", b"\x07", 1)
        with pytest.raises(ValueError, match="already added"):
            w.add_topic("/a", "std_msgs/msg/Float64", "reliable")
        with pytest.raises(LookupError, match="NoSuchType"):
            w.add_topic("/c", "std_msgs/msg/NoSuchType")
        w.add_topic("/a", "std_msgs/msg/Float64")  # same again: no-op
        w.add_topic("/q", "std_msgs/msg/Float64", QosProfile(reliability="reliable", depth=5))
    assert w.closed
    with pytest.raises(ValueError, match="closed"):
        w.write("/a", {"data": 1.0}, 1)


def test_type_hash_from_msg_dirs_and_graceful_missing(tmp_path: Path) -> None:
    own = tmp_path / "msg"
    own.mkdir()
    (own / "Margin.msg").write_text("std_msgs/Header header\nfloat64 margin\n")
    same = tmp_path / "std"
    same.mkdir()
    (same / "Float64.msg").write_bytes((SHARE / "std_msgs/msg/Float64.msg").read_bytes())
    lib = DefinitionLibrary({"liftoff_test_msgs": own, "std_msgs": same})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # installed types never warn
        f64 = lib.get("std_msgs/msg/Float64")
    assert f64.type_hash.startswith("RIHS01_") and f64.files == (str(same / "Float64.msg"),)
    with pytest.warns(BagWarning, match="liftoff_test_msgs/msg/Margin"):
        d = lib.get("liftoff_test_msgs/msg/Margin")
    assert d.type_hash == ""
    assert "MSG: std_msgs/Header" in d.text and "MSG: builtin_interfaces/Time" in d.text
    (same / "Float64.msg").write_text("float64 data\nfloat64 extra\n")  # differs: no hash
    with pytest.warns(BagWarning):
        assert DefinitionLibrary({"std_msgs": same}).get("std_msgs/msg/Float64").type_hash == ""
    buf = io.BytesIO()
    with pytest.warns(BagWarning), BagWriter(buf, msg_dirs={"liftoff_test_msgs": own}) as w:
        w.add_topic("/margin", "liftoff_test_msgs/msg/Margin", "reliable")
        w.write("/margin", {"header": {"frame_id": "m"}, "margin": 0.5}, 5)
    (m,) = iter_decoded(buf.getvalue())
    assert m.message.margin == 0.5
    assert list_topics(buf.getvalue())[0].type_hash == ""


def test_write_raw_big_endian_and_unsupported_encapsulation() -> None:
    frame = b"be\x00"
    head = struct.pack(">iII", 12, 345, len(frame)) + frame
    head += b"\x00" * (-len(head) % 8)
    be = b"\x00\x00\x00\x00" + head + struct.pack(">6d", 7.25, 0, 0, 0, 0, 0)
    buf = io.BytesIO()
    with BagWriter(buf) as w:
        w.add_topic("/t", "geometry_msgs/msg/TwistStamped")
        w.write_raw("/t", be, 10)
    assert list(iter_input_records(buf.getvalue(), {"speed": "/t"})) == [
        (10, "speed", 12 * NS + 345, (7.25,))
    ]
    xcdr2 = b"\x00\x07\x00\x00" + be[4:]
    buf = io.BytesIO()
    with BagWriter(buf) as w:
        w.add_topic("/t", "geometry_msgs/msg/TwistStamped")
        w.write("/t", twist_msg(0), 5)
        w.write_raw("/t", xcdr2, 10)
    items, err = collect(iter_input_records(buf.getvalue(), {"speed": "/t"}))
    assert len(items) == 1 and err is not None
    assert "encapsulation 0x0007" in str(err) and "'/t'" in str(err) and "byte" in str(err)


def test_out_of_order_writes_are_read_in_time_order() -> None:
    rng = random.Random(7)
    times = [T0 + i * 1_000_000 for i in range(600)]
    rng.shuffle(times)
    buf = io.BytesIO()
    with BagWriter(buf, chunk_size=2048) as w:
        w.add_topic("/t", "geometry_msgs/msg/TwistStamped")
        w.add_topic("/f", "std_msgs/msg/Float64")
        for k, t in enumerate(times):
            w.write("/t", {"twist": {"linear": {"x": float(k)}}}, t)
            w.write("/f", {"data": float(k)}, t)
    data = buf.getvalue()
    recs = list(iter_input_records(data, {"speed": "/t"}))
    assert [r[0] for r in recs] == sorted(times)
    raw = list(iter_raw(data))
    assert [m.log_time_ns for m in raw] == sorted(times + times)
    assert [m.topic for m in raw[:4]] == ["/t", "/f", "/t", "/f"]  # ties: file order


def test_unchunked_files_and_truncation_per_message(bag_bytes: bytes) -> None:
    src = make_reader(io.BytesIO(bag_bytes)).get_summary()
    out = io.BytesIO()
    w = Writer(out, use_chunking=False, compression=CompressionType.NONE)
    w.start("ros2", "test")
    for s in src.schemas.values():
        w.register_schema(s.name, s.encoding, s.data)
    for c in src.channels.values():
        w.register_channel(c.topic, c.message_encoding, c.schema_id, c.metadata)
    offsets = []
    for m in iter_raw(bag_bytes):
        cid = next(c.id for c in src.channels.values() if c.topic == m.topic)
        w.add_message(cid, m.log_time_ns, m.data, m.publish_time_ns)
        offsets.append(out.tell())  # end of this Message record
    w.finish()
    data = out.getvalue()
    assert_records_equal(list(iter_input_records(data, ROLES)), expected_records(120))
    every4 = offsets[3::4]  # twist is the first of each round of four
    for k in (0, 10, 57, 119):
        cut = every4[k] - 1  # inside round k's last record: rounds 0..k-1 complete
        items, err = collect(iter_input_records(data[:cut], ROLES))
        assert err is not None and f"byte {offsets[4 * k + 2]}" in str(err)
        assert_records_equal(items, expected_records(120)[: 2 * k + 2])


# ================================================================ fault handling
def _good_prefix(layout: list[tuple[int, int, int]], cut: int) -> int:
    return sum(n for off, length, n in layout if off + length <= cut)


@pytest.mark.timeout(120)
def test_truncation_at_many_offsets(bag_bytes: bytes) -> None:
    layout = chunk_layout(bag_bytes)
    assert len(layout) >= 5
    size = len(bag_bytes)
    cuts: set[int] = set(range(0, 80)) | set(range(size - 400, size))
    for off, length, _n in layout:
        cuts |= {
            off,
            off + 1,
            off + 9,
            off + length // 3,
            off + length // 2,
            off + length - 1,
            off + length,
            off + length + 1,
        }
    rng = random.Random(1)
    cuts |= {rng.randrange(size) for _ in range(60)}
    full_raw = list(iter_raw(bag_bytes))
    full_fast = expected_records(120)
    t_start = time.monotonic()
    for cut in sorted(c for c in cuts if 0 <= c < size):
        data = bag_bytes[:cut]
        n_good = _good_prefix(layout, cut)
        raw, err = collect(iter_raw(data))
        assert err is not None, cut
        msg = str(err)
        assert "\n" not in msg and ("byte" in msg or "empty" in msg), msg
        assert [(m.topic, m.log_time_ns, m.data) for m in raw] == [
            (m.topic, m.log_time_ns, m.data) for m in full_raw[:n_good]
        ], cut
        fast, err2 = collect(iter_input_records(data, ROLES))
        assert err2 is not None
        n_fast = sum(1 for m in full_raw[:n_good] if m.topic in ROLES.values())
        assert_records_equal(fast, full_fast[:n_fast])
    assert time.monotonic() - t_start < 100


def test_truncation_partial_results_of_functions(bag_bytes: bytes) -> None:
    layout = chunk_layout(bag_bytes)
    off, length, _ = layout[3]
    data = bag_bytes[: off + length // 2]
    with pytest.raises(BagError) as ei:
        read_inputs(data, ROLES)
    part = ei.value.partial
    assert part is not None and part.error is ei.value
    n = sum(k for *_, k in layout[:3])
    got = sum(len(s) for s in part.series.values())
    assert 0 < got <= n
    assert f"byte {off}" in str(ei.value) and ei.value.offset == off
    assert ei.value.record == "Chunk"
    soft = read_inputs(data, ROLES, strict=False)
    assert soft.error is not None and len(soft["speed"]) == len(part["speed"])
    with pytest.raises(BagError) as ei2:
        list_topics(data)
    infos = {t.topic: t.message_count for t in ei2.value.partial}
    assert sum(infos.values()) == n and set(infos) == set(TOPICS)
    # decoded: everything before the fault, then the error
    dec, err = collect(iter_decoded(data))
    assert len(dec) == n and err is not None


@pytest.mark.timeout(300)
@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_every_single_byte_flip_is_reported(compression: str) -> None:
    buf = io.BytesIO()
    write_sample(buf, 12, compression=compression, chunk_size=1500)
    data = buf.getvalue()
    good = {(m.topic, m.log_time_ns, m.data) for m in iter_raw(data)}
    assert len(good) == 48
    step = 1 if compression == "none" else 3
    t_start = time.monotonic()
    for i in range(0, len(data), step):
        bad = bytearray(data)
        bad[i] ^= 0x10
        items, err = collect(iter_raw(bytes(bad)))
        assert err is not None, f"flip at {i} went unnoticed"
        assert "\n" not in str(err)
        # CRCs are checked before delivery: whatever was delivered is genuine
        assert {(m.topic, m.log_time_ns, m.data) for m in items} <= good, i
    assert time.monotonic() - t_start < 250


def test_flipped_chunk_drops_that_chunk_only(bag_bytes: bytes) -> None:
    layout = chunk_layout(bag_bytes)
    off, length, _ = layout[2]
    bad = bytearray(bag_bytes)
    bad[off + length - 20] ^= 0xFF  # inside the compressed records
    items, err = collect(iter_raw(bytes(bad)))
    assert err is not None and err.offset == off and err.record == "Chunk"
    assert f"Chunk record at byte {off}" in str(err)
    assert "dropped" in str(err)
    assert len(items) == layout[0][2] + layout[1][2]


def test_bad_magic_and_empty_and_missing_file(tmp_path: Path, bag_bytes: bytes) -> None:
    for data, what in [
        (b"", "empty"),
        (b"PK\x03\x04" + bag_bytes[4:], "bad magic"),
        (b"\x89MCAP0\r", "bad magic"),
    ]:
        items, err = collect(iter_inputs(data, ROLES))
        assert items == [] and err is not None and what in str(err) and err.offset == 0
        with pytest.raises(BagError, match=what):
            list_topics(data)
    with pytest.raises(BagError, match="cannot open"):
        list_topics(tmp_path / "missing.mcap")


def _craft(schema_name: str, encoding: str, schema: bytes, msg_encoding: str = "cdr") -> bytes:
    good = io.BytesIO()
    with BagWriter(good) as w:
        w.add_topic("/t", "geometry_msgs/msg/TwistStamped")
        for i in range(3):
            w.write("/t", twist_msg(i), T0 + i)
    payloads = [m.data for m in iter_raw(good.getvalue())]
    out = io.BytesIO()
    w2 = Writer(out, compression=CompressionType.NONE)
    w2.start("ros2", "test")
    sid = w2.register_schema(schema_name, encoding, schema)
    cid = w2.register_channel("/t", msg_encoding, sid, {})
    for i, p in enumerate(payloads):
        w2.add_message(cid, T0 + i, p, T0 + i)
    w2.finish()
    return out.getvalue()


@pytest.mark.parametrize(
    ("name", "encoding", "schema", "msg_encoding", "pattern"),
    [
        (
            "geometry_msgs/msg/TwistStamped",
            "ros2msg",
            b"garbage\x00\xff\xfe",
            "cdr",
            "schema 'geometry_msgs/msg/TwistStamped'",
        ),
        ("geometry_msgs/msg/TwistStamped", "ros2msg", b"this is not a msg", "cdr", "schema"),
        ("geometry_msgs/msg/TwistStamped", "ros2msg", b"float64 data\n", "cdr", "schema"),
        ("geometry_msgs/msg/TwistStamped", "jsonschema", b"{}", "cdr", "'jsonschema', not ros2msg"),
        ("geometry_msgs/msg/TwistStamped", "", b"", "cdr", "not ros2msg"),
        ("geometry_msgs/msg/TwistStamped", "ros2msg", b"", "json", "'json', not cdr"),
        ("no such type", "ros2msg", b"float64 x\n", "cdr", "decodes only|schema"),
    ],
)
def test_bad_schemas_and_encodings(
    name: str, encoding: str, schema: bytes, msg_encoding: str, pattern: str
) -> None:
    data = _craft(name, encoding, schema, msg_encoding)
    items, err = collect(iter_inputs(data, {"speed": "/t"}))
    assert items == [] and err is not None, name
    assert err.topic == "/t" and "\n" not in str(err)
    assert __import__("re").search(pattern, str(err)), str(err)
    if schema != b"float64 data\n" and name != "no such type":
        dec, err2 = collect(iter_decoded(data))
        assert dec == [] and err2 is not None and "'/t'" in str(err2), str(err2)


def test_wrong_schema_without_summary_stops_there() -> None:
    data = _craft("geometry_msgs/msg/TwistStamped", "ros2msg", b"garbage")
    items, err = collect(iter_inputs(data[:-40], {"speed": "/t"}))
    assert items == [] and err is not None and "schema" in str(err)


@pytest.mark.timeout(120)
def test_streaming_memory_is_flat() -> None:
    def make(n: int) -> bytes:
        buf = io.BytesIO()
        frame = b"imu\x00"
        with BagWriter(buf) as w:
            w.add_topic("/imu", "sensor_msgs/msg/Imu")
            for i in range(n):
                t = T0 + i * 10_000_000
                head = struct.pack("<iII", t // NS, t % NS, len(frame)) + frame
                body = struct.pack(
                    "<4d9d3d9d3d9d",
                    0,
                    0,
                    0,
                    1,
                    *[0.0] * 9,
                    0,
                    0,
                    i * 1e-3,
                    *[0.0] * 9,
                    0,
                    0,
                    9.81,
                    *[0.0] * 9,
                )
                w.write_raw("/imu", b"\x00\x01\x00\x00" + head + body, t)
        return buf.getvalue()

    peaks = []
    for n in (20_000, 80_000):
        data = make(n)
        tracemalloc.start()
        total = 0
        last = None
        for b in iter_inputs(data, {"imu": "/imu"}):
            total += len(b)
            last = b.values[-1, 7]
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert total == n and last == pytest.approx((n - 1) * 1e-3)
    # four times the messages, about the same peak (a couple of chunks in flight)
    assert peaks[1] < peaks[0] * 1.5 + 2_000_000, peaks
    assert peaks[1] < 20_000_000, peaks


# ===================================================== rclpy cross-check (opt.)
def test_rclpy_deserializes_our_cdr_and_we_read_theirs() -> None:
    ser = pytest.importorskip("rclpy.serialization")
    geometry_msgs = pytest.importorskip("geometry_msgs.msg")
    sensor_msgs = pytest.importorskip("sensor_msgs.msg")
    buf = io.BytesIO()
    with BagWriter(buf) as w:
        w.add_topic("/vehicle/twist", "geometry_msgs/msg/TwistStamped")
        w.add_topic("/imu/data", "sensor_msgs/msg/Imu")
        w.add_topic("/rclpy/twist", "geometry_msgs/msg/TwistStamped")
        for i in range(12):
            w.write("/vehicle/twist", twist_msg(i), T0 + i)
            w.write("/imu/data", imu_msg(i), T0 + i)
            m = geometry_msgs.TwistStamped()
            m.header.frame_id = FRAMES[i % len(FRAMES)]
            m.header.stamp.sec, m.header.stamp.nanosec = 100 + i, 7
            m.twist.linear.x = 1.0 + i
            w.write_raw("/rclpy/twist", ser.serialize_message(m), T0 + i)
            w.write("/imu/data", sensor_msgs.Imu(), T0 + i)  # rclpy object (numpy fields)
    data = buf.getvalue()
    for i, r in enumerate(iter_raw(data, ["/vehicle/twist"])):
        m = ser.deserialize_message(r.data, geometry_msgs.TwistStamped)
        assert m.header.frame_id == twist_msg(i)["header"]["frame_id"]
        assert m.twist.linear.x == twist_msg(i)["twist"]["linear"]["x"]
    imus = list(iter_raw(data, ["/imu/data"]))
    for i, r in enumerate(imus[::2]):
        m = ser.deserialize_message(r.data, sensor_msgs.Imu)
        assert m.angular_velocity.z == imu_msg(i)["angular_velocity"]["z"]
        assert list(m.orientation_covariance) == list(np.arange(9.0) * i)
    recs = list(iter_input_records(data, {"speed": "/rclpy/twist"}))
    assert [(r[2], r[3]) for r in recs] == [((100 + i) * NS + 7, (1.0 + i,)) for i in range(12)]


# ============================================================ property (fuzz)
def test_fast_reader_matches_mcap_ros2_on_arbitrary_messages() -> None:
    hypothesis = pytest.importorskip("hypothesis")
    st = pytest.importorskip("hypothesis.strategies")
    floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
    msg = st.tuples(
        st.text(max_size=24),
        st.integers(-(2**31), 2**31 - 1),
        st.integers(0, NS - 1),
        st.lists(floats, min_size=7, max_size=7),
        st.integers(0, 2**62),
    )

    @hypothesis.settings(derandomize=True, max_examples=60, deadline=None, database=None)
    @hypothesis.given(st.lists(msg, min_size=1, max_size=8))
    def check(msgs: list[tuple]) -> None:
        buf = io.BytesIO()
        with BagWriter(buf) as w:
            w.add_topic("/t", "geometry_msgs/msg/TwistStamped")
            w.add_topic("/i", "sensor_msgs/msg/Imu")
            for frame, sec, nsec, v, t in msgs:
                hdr = {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": frame}
                w.write("/t", {"header": hdr, "twist": {"linear": {"x": v[0]}}}, t)
                w.write(
                    "/i",
                    {
                        "header": hdr,
                        "orientation": dict(zip("xyzw", v[:4], strict=True)),
                        "angular_velocity": dict(zip("xyz", v[4:], strict=True)),
                    },
                    t,
                )
        data = buf.getvalue()
        got = list(iter_input_records(data, {"s": "/t", "i": "/i"}))
        ref = mcap_ros2_decode(data)
        assert len(got) == len(ref) == 2 * len(msgs)
        for g, (topic, t, m) in zip(got, ref, strict=True):
            assert g[0] == t
            assert g[2] == m.header.stamp.sec * NS + m.header.stamp.nanosec
            if topic == "/t":
                want = (m.twist.linear.x,)
            else:
                o, a, f = m.orientation, m.angular_velocity, m.linear_acceleration
                want = (o.x, o.y, o.z, o.w, m.orientation_covariance[0], a.x, a.y, a.z)
                want += (m.angular_velocity_covariance[0], f.x, f.y, f.z)
                want += (m.linear_acceleration_covariance[0],)
            np.testing.assert_array_equal(np.array(g[3]), np.array(want))

    check()


# ======================================================= chunk skipping, misc
def _bag_with_camera() -> bytes:
    buf = io.BytesIO()
    with BagWriter(buf, chunk_size=64 * 1024, compression="none") as w:
        w.add_topic("/vehicle/twist", "geometry_msgs/msg/TwistStamped")
        w.add_topic("/camera", "sensor_msgs/msg/Image")
        for i in range(40):
            t = T0 + i * 10_000_000
            if i % 10 == 0:
                w.write("/vehicle/twist", twist_msg(i), t)
            img = {
                "height": 100,
                "width": 100,
                "encoding": "mono8",
                "step": 100,
                "data": bytes([i % 256]) * 10_000,
            }
            w.write("/camera", img, t + 1)
    return buf.getvalue()


def test_chunks_without_requested_topics_are_not_inflated(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from liftoff_warning.bagio import _scan

    data = _bag_with_camera()
    calls = []
    real = _scan._decompress
    monkeypatch.setattr(_scan, "_decompress", lambda *a: calls.append(1) or real(*a))
    recs = list(iter_input_records(data, {"speed": "/vehicle/twist"}))
    assert [r[3][0] for r in recs] == [
        twist_msg(i)["twist"]["linear"]["x"] for i in (0, 10, 20, 30)
    ]
    n_chunks = len(make_reader(io.BytesIO(data)).get_summary().chunk_indexes)
    assert n_chunks > 5 and 0 < len(calls) <= 4
    calls.clear()
    assert len(list(iter_raw(data, ["/vehicle/twist"]))) == 4 and len(calls) <= 4
    calls.clear()
    assert len(list(iter_raw(data))) == 44 and len(calls) == n_chunks
    # a flipped byte in a skipped chunk is still caught by the data-section CRC, at the end
    summary = make_reader(io.BytesIO(data)).get_summary()
    twist_id = next(c.id for c in summary.channels.values() if c.topic == "/vehicle/twist")
    camera_only = [c for c in summary.chunk_indexes if twist_id not in c.message_index_offsets]
    off, length = camera_only[-1].chunk_start_offset, camera_only[-1].chunk_length
    bad = bytearray(data)
    bad[off + length // 2] ^= 1
    items, err = collect(iter_input_records(bytes(bad), {"speed": "/vehicle/twist"}))
    assert err is not None and "data section CRC mismatch" in str(err)
    assert len(items) == 4


def test_exception_inside_writer_still_leaves_a_valid_bag(tmp_path: Path) -> None:
    p = tmp_path / "crash_0.mcap"
    with pytest.raises(RuntimeError, match="boom"), BagWriter(p) as w:
        w.add_topic("/steer", "std_msgs/msg/Float64")
        for i in range(5):
            w.write("/steer", {"data": float(i)}, T0 + i)
        raise RuntimeError("boom")
    assert [m.message.data for m in iter_decoded(p)] == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_topic_without_messages_is_not_missing() -> None:
    buf = io.BytesIO()
    with BagWriter(buf) as w:
        w.add_topic("/vehicle/twist", "geometry_msgs/msg/TwistStamped")
        w.add_topic("/imu/data", "sensor_msgs/msg/Imu")
        w.write("/vehicle/twist", twist_msg(1), T0)
    data = buf.getvalue()
    assert list(iter_decoded(data, ["/imu/data"])) == []
    d = read_inputs(data, ROLES)
    assert len(d["speed"]) == 1 and len(d["imu"]) == 0 and d["imu"].values.shape == (0, 13)


# ======================================================= without ROS
_NO_ROS = r"""
import importlib.abc, json, sys, warnings

BLOCKED = ("rclpy", "liftoff_msgs", "sensor_msgs", "geometry_msgs", "std_msgs",
           "builtin_interfaces")
tried = []


class Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        top = name.split(".")[0]
        if top in BLOCKED or top.startswith("rosidl"):
            tried.append(name)
            raise ImportError(f"blocked for this test: {name}")
        return None


sys.meta_path.insert(0, Blocker())
from liftoff_warning.bagio import BagWriter, iter_decoded, list_topics, read_inputs

src, out = sys.argv[1], sys.argv[2]
infos = {t.topic: t for t in list_topics(src)}
warnings.simplefilter("error")  # no BagWarning: every type hash is known
t0 = 1_700_000_000_000_000_000
with BagWriter(out, share_dirs=[]) as w:  # no ROS share/ dirs either
    for topic in ("/vehicle/speed", "/trailer/imu"):
        i = infos[topic]
        w.add_topic(topic, i.type_name, i.qos, schema_text=i.schema_text, type_hash=i.type_hash)
    w.add_topic("/liftoff/margin", "liftoff_msgs/msg/LiftoffMargin", "reliable")
    for k in range(3):
        t = t0 + k * 10_000_000
        hdr = {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9 + 1}, "frame_id": "base_link"}
        w.write("/vehicle/speed", {"header": hdr, "twist": {"linear": {"x": 10.0 + k}}}, t)
        w.write("/trailer/imu", {
            "header": hdr,
            "orientation": {"x": 0.01 * k, "w": 1.0},
            "orientation_covariance": [-1.0] + [0.0] * 8,
            "angular_velocity": {"z": 0.1 * k},
            "linear_acceleration": {"y": 0.5 * k, "z": 9.81},
        }, t)
        w.write("/liftoff/margin", {"header": hdr, "valid": True, "speed": 10.0 + k,
                                    "roll_ratio": 0.25 * k, "turn_direction": -1}, t)
d = read_inputs(out, {"speed": "/vehicle/speed", "imu": "/trailer/imu"})
margins = [m.message for m in iter_decoded(out, ["/liftoff/margin"])]
print(json.dumps({
    "speed": d["speed"].values.tolist(),
    "speed_stamps": d["speed"].stamp_ns.tolist(),
    "imu": d["imu"].values.tolist(),
    "imu_fields": list(d["imu"].fields),
    "margins": [[m.valid, m.speed, m.roll_ratio, m.turn_direction, m.level, m.header.frame_id]
                for m in margins],
    "topics": {t.topic: [t.type_name, t.type_hash, t.schema_text] for t in list_topics(out)},
    "tried": tried,
    "loaded": sorted(n for n in sys.modules
                     if n.split(".")[0] in BLOCKED or n.startswith("rosidl")),
}))
"""


def test_write_and_read_without_rclpy_or_message_packages(tmp_path: Path) -> None:
    """BagWriter and the readers need neither rclpy, nor the generated message packages,
    nor their share/ .msg files: std types from the input bag's schema text, liftoff_msgs
    (and Header, Time) from bagio's package data."""
    import os
    import subprocess

    src = Path(__file__).resolve().parents[2] / "bags" / "double-lane-change-loaded-left.mcap"
    out = tmp_path / "no_ros.mcap"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("AMENT", "_ROS", "PYTHON"))}
    proc = subprocess.run(
        [sys.executable, "-I", "-c", _NO_ROS, str(src), str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    assert r["loaded"] == [] and r["tried"] == []
    assert r["speed"] == [[10.0], [11.0], [12.0]]
    assert r["speed_stamps"][0] % NS == 1
    assert r["imu_fields"][:5] == [
        "orientation.x",
        "orientation.y",
        "orientation.z",
        "orientation.w",
        "orientation_covariance[0]",
    ]
    assert r["imu"][2][:5] == [0.02, 0.0, 0.0, 1.0, -1.0]
    assert r["imu"][2][9:12] == [0.0, 1.0, 9.81]
    assert r["margins"] == [
        [True, 10.0 + k, 0.25 * k, -1, 255, "base_link"] for k in range(3)
    ]  # level: the .msg default 255
    src_topics = {t.topic: t for t in list_topics(src)}
    for topic in ("/vehicle/speed", "/trailer/imu"):
        type_name, type_hash, text = r["topics"][topic]
        assert (type_name, type_hash, text) == (
            src_topics[topic].type_name,
            src_topics[topic].type_hash,
            src_topics[topic].schema_text,
        )
    margin_type, margin_hash, margin_text = r["topics"]["/liftoff/margin"]
    assert margin_type == "liftoff_msgs/msg/LiftoffMargin"
    if (SHARE / "liftoff_msgs/msg/LiftoffMargin.json").is_file():  # same as with ROS
        with_ros = DefinitionLibrary().get(margin_type)
        assert (margin_hash, margin_text) == (with_ros.type_hash, with_ros.text)
    assert margin_hash.startswith("RIHS01_")


def test_bundled_msg_files_match_their_sources() -> None:
    from liftoff_warning.bagio._msgdefs import BUNDLED_SHARE

    repo = Path(__file__).resolve().parents[2]
    for f in sorted((repo / "msg_schemas" / "msg").glob("*.msg")):
        assert (BUNDLED_SHARE / "liftoff_msgs" / "msg" / f.name).read_bytes() == f.read_bytes()
    bundled = sorted(BUNDLED_SHARE.glob("*/msg/*.msg"))
    assert len(bundled) == len(list((repo / "msg_schemas" / "msg").glob("*.msg"))) + 2
    for f in bundled:
        installed = SHARE / f.relative_to(BUNDLED_SHARE)
        if installed.is_file():
            assert f.read_bytes() == installed.read_bytes(), f


def test_every_installed_type_encodes_to_what_rclpy_decodes_field_for_field() -> None:
    """Defaults from the .msg (Quaternion w 1, level 255, ...) and every field kind, against
    rclpy: rclpy's own bytes carry uninitialised (and trailing) padding, ours zeros, so the
    comparison is through rclpy's decoding."""
    import importlib

    ser = pytest.importorskip("rclpy.serialization")
    from liftoff_warning.bagio.writer import CdrEncoder, to_plain

    lib = DefinitionLibrary()
    pkgs = ("builtin_interfaces", "std_msgs", "geometry_msgs", "sensor_msgs", "nav_msgs")
    pkgs += ("diagnostic_msgs", "rosgraph_msgs", "liftoff_msgs")
    n = 0
    for pkg in pkgs:
        for f in sorted((SHARE / pkg / "msg").glob("*.msg")):
            cls = getattr(importlib.import_module(f"{pkg}.msg"), f.stem, None)
            if cls is None:
                continue
            d = lib.get(f"{pkg}/msg/{f.stem}")
            data = CdrEncoder(d.type_name, d.text)(to_plain(cls()))
            assert ser.deserialize_message(data, cls) == cls(), d.type_name
            n += 1
    assert n > 100

"""The bundled drives in bags/: readable by independent readers; regeneration is checked."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from liftoff_warning.tools.make_bags import BUNDLED, IMU_TOPIC, SPEED_TOPIC, TRUTH_TOPIC, main

BAGS = Path(__file__).resolve().parents[2] / "bags"


def test_every_bundled_bag_is_present():
    assert sorted(p.stem for p in BAGS.glob("*.mcap")) == sorted(s.name for s in BUNDLED)
    readme = (BAGS / "README.md").read_text()
    for s in BUNDLED:
        assert f"`{s.name}.mcap`" in readme


@pytest.mark.parametrize("spec", BUNDLED, ids=lambda s: s.name)
def test_bag_reads_with_mcap_crc_validation_and_rosbags(spec):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    path = BAGS / f"{spec.name}.mcap"
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {SPEED_TOPIC, IMU_TOPIC, TRUTH_TOPIC}
        for ch in topics.values():
            assert ch.message_encoding == "cdr"
            assert {"offered_qos_profiles", "topic_type_hash"} <= set(ch.metadata)
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
            schema = summary.schemas[ch.schema_id]
            assert schema.encoding == "ros2msg"
        imu_schema = summary.schemas[topics[IMU_TOPIC].schema_id].data.decode()
        assert "MSG: std_msgs/Header" in imu_schema and "=" * 80 in imu_schema
        n = sum(1 for _ in reader.iter_messages())
        meta = {m.name: m for m in reader.iter_metadata()}
    info = yaml.safe_load(meta["rosbag2"].metadata["serialized_metadata"])
    assert info["storage_identifier"] == "mcap" and info["message_count"] == n
    assert info["custom_data"]["scenario"] == spec.scenario
    with AnyReader([path]) as ar:
        counts = {c.topic: c.msgcount for c in ar.connections}
        assert sum(counts.values()) == n
        conn = next(c for c in ar.connections if c.topic == TRUTH_TOPIC)
        for con, _, raw in ar.messages(connections=[conn]):
            msg = ar.deserialize(raw, con.msgtype)
            assert msg.inner_wheel_load > 0  # starts with all wheels down
            break


# Regeneration is compared through decoding, not byte for byte: the drive synthesiser's floats
# go through libm (sin, cos, exp, ...) and numpy/BLAS kernels whose last bits differ between
# CPUs and builds (vectorised vs scalar paths, FMA). Seen on real machines: 5202 of 6503
# messages of double-lane-change-loaded-left differ, e.g. a quaternion x of
# 0.0016932725993920802 against ...918617 - about 1e-16 relative, i.e. one or two ulps. The
# compressed chunks (and so CRCs, chunk lengths and every offset in the summary) then differ
# too. Everything that does not depend on float arithmetic must still be identical: record
# kinds in order (chunks expanded), header, schemas, channels with their metadata, message
# counts, log/publish times, CDR sizes, header stamps and frame ids, the message indexes and
# statistics. Floats must agree to rtol 1e-9 (a genuine change to the model or the noise
# is many orders of magnitude larger), with atol 1e-12 only so that values that are zero up
# to rounding (e.g. a roll of ~1e-20 rad on the straight) do not fail a relative test.
RTOL = 1e-9
ATOL = 1e-12


def _records(path: Path) -> list:
    from mcap.stream_reader import StreamReader

    with open(path, "rb") as fh:
        return list(StreamReader(fh, emit_chunks=False, validate_crcs=True).records)


def _flatten(msg, prefix: str = "") -> dict[str, object]:
    """Decoded message -> {dotted field: value} (sequences element-wise)."""
    out: dict[str, object] = {}
    slots = getattr(msg, "__slots__", None)
    if slots is not None:
        for name in slots:
            out.update(_flatten(getattr(msg, name), f"{prefix}{name}."))
    elif isinstance(msg, list | tuple):
        for i, v in enumerate(msg):
            out.update(_flatten(v, f"{prefix}{i}."))
    else:
        out[prefix.rstrip(".")] = msg
    return out


def _float_or_text(v: object) -> object:
    try:
        return float(v)  # custom_data numbers are repr() strings
    except (TypeError, ValueError):
        return v


def _assert_close_tree(got: object, want: object, where: str) -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict) and sorted(got) == sorted(want), where
        for k in want:
            _assert_close_tree(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _assert_close_tree(g, w, f"{where}[{i}]")
    else:
        g, w = _float_or_text(got), _float_or_text(want)
        if isinstance(w, float) and not isinstance(want, bool | int):
            assert isinstance(g, float), where
            np.testing.assert_allclose(g, w, rtol=RTOL, atol=ATOL, err_msg=where)
        else:
            assert got == want, where


def _assert_same_bag(new: Path, old: Path) -> int:
    from mcap.records import (
        ChunkIndex,
        DataEnd,
        Footer,
        Message,
        Metadata,
        MetadataIndex,
        SummaryOffset,
    )
    from mcap_ros2.decoder import DecoderFactory

    got, want = _records(new), _records(old)
    assert [type(r).__name__ for r in got] == [type(r).__name__ for r in want]
    decoders = {}
    schemas = {r.id: r for r in want if type(r).__name__ == "Schema"}
    channels = {r.id: r for r in want if type(r).__name__ == "Channel"}
    factory = DecoderFactory()
    floats: dict[str, tuple[list[float], list[float]]] = {}
    n_msgs = 0
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        where = f"record {i} ({type(w).__name__})"
        if isinstance(w, Message):
            n_msgs += 1
            key = (w.channel_id, w.sequence, w.log_time, w.publish_time, len(w.data))
            assert (g.channel_id, g.sequence, g.log_time, g.publish_time, len(g.data)) == key, where
            assert g.data[:4] == w.data[:4], where  # CDR encapsulation
            dec = decoders.get(w.channel_id)
            if dec is None:
                ch = channels[w.channel_id]
                dec = decoders[w.channel_id] = factory.decoder_for(
                    ch.message_encoding, schemas[ch.schema_id]
                )
            topic = channels[w.channel_id].topic
            fg, fw = _flatten(dec(g.data)), _flatten(dec(w.data))
            assert list(fg) == list(fw), where
            for name, vw in fw.items():
                vg = fg[name]
                if isinstance(vw, float):
                    a, b = floats.setdefault(f"{topic} {name}", ([], []))
                    a.append(vg)
                    b.append(vw)
                else:  # stamps, frame ids, flags, counts: exact
                    assert vg == vw, f"{where} {topic} {name}: {vg!r} != {vw!r}"
        elif isinstance(w, Metadata):
            assert g.name == w.name and sorted(g.metadata) == sorted(w.metadata), where
            for k, v in w.metadata.items():
                _assert_close_tree(yaml.safe_load(g.metadata[k]), yaml.safe_load(v), where)
        elif isinstance(w, ChunkIndex):  # offsets/sizes of compressed bytes may differ
            for f in ("message_start_time", "message_end_time", "uncompressed_size"):
                assert getattr(g, f) == getattr(w, f), f"{where} {f}"
            assert g.compression == w.compression, where
            assert sorted(g.message_index_offsets) == sorted(w.message_index_offsets), where
        elif isinstance(w, MetadataIndex):
            assert g.name == w.name, where
        elif isinstance(w, SummaryOffset):
            assert g.group_opcode == w.group_opcode, where
        elif isinstance(w, DataEnd | Footer):
            pass  # CRC / offsets of the compressed data
        else:  # Header, Schema, Channel (with metadata), MessageIndex, Statistics
            assert g == w, where
    assert n_msgs > 0
    for name, (a, b) in floats.items():
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=ATOL, err_msg=name)
    return n_msgs


def test_regenerated_equal_through_decoding(tmp_path):
    name = "double-lane-change-loaded-left"
    assert main([str(tmp_path), "--only", name]) == 0
    assert _assert_same_bag(tmp_path / f"{name}.mcap", BAGS / f"{name}.mcap") > 6000


def test_regeneration_check_can_fail(tmp_path):
    """The comparison above notices a change of 1e-8 relative in one float of one message."""
    name = "double-lane-change-loaded-left"
    src = BAGS / f"{name}.mcap"
    for bump, ok in ((1 + 1e-14, True), (1 + 1e-8, False)):
        out = tmp_path / f"{bump!r}.mcap"
        _rewrite(src, out, bump)
        if ok:
            _assert_same_bag(out, src)
        else:
            with pytest.raises(AssertionError):
                _assert_same_bag(out, src)


def _rewrite(src: Path, out: Path, bump: float) -> None:
    """Copy ``src`` with ``imu.orientation.x`` of the 100th IMU message multiplied by ``bump``."""
    from mcap.reader import make_reader

    import liftoff_warning.tools.make_bags as mb
    from liftoff_warning.bagio import BagWriter, iter_decoded

    with open(src, "rb") as fh:
        r = make_reader(fh)
        meta = {m.name: m for m in r.iter_metadata()}["rosbag2"]
    custom = yaml.safe_load(meta.metadata["serialized_metadata"])["custom_data"]
    with BagWriter(out, msg_dirs=mb.MSG_DIRS, custom_data=custom, file_name=src.name) as bag:
        bag.add_topic(SPEED_TOPIC, "geometry_msgs/msg/TwistStamped", qos="sensor")
        bag.add_topic(IMU_TOPIC, "sensor_msgs/msg/Imu", qos="sensor")
        bag.add_topic(TRUTH_TOPIC, "liftoff_msgs/msg/DriveTruth", qos="reliable")
        n_imu = 0
        for m in iter_decoded(src):
            msg = m.message
            if m.topic == IMU_TOPIC:
                n_imu += 1
                if n_imu == 100:
                    msg.orientation.x = msg.orientation.x * bump
            bag.write(m.topic, _plain(msg), m.log_time_ns, m.publish_time_ns)


def _plain(msg):
    slots = getattr(msg, "__slots__", None)
    if slots is not None:
        return {k: _plain(getattr(msg, k)) for k in slots}
    if isinstance(msg, list | tuple):
        return [_plain(v) for v in msg]
    return msg


def test_truth_metadata_matches_scenario_intent():
    from mcap.reader import make_reader

    for spec in BUNDLED:
        with open(BAGS / f"{spec.name}.mcap", "rb") as fh:
            meta = {m.name: m for m in make_reader(fh).iter_metadata()}
        custom = yaml.safe_load(meta["rosbag2"].metadata["serialized_metadata"])["custom_data"]
        lifts = custom["liftoff_time_s"] != "none"
        assert lifts == (spec.scenario == "ramp-too-fast" and spec.preset == "thesis-loaded")
        json.dumps(custom)

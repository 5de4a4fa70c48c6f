"""rosbag2-compatible MCAP writing and fast, fault-tolerant reading, without rclpy.

Writing
    :class:`BagWriter` writes the rosbag2 Jazzy MCAP layout (profile ``ros2``, ``ros2msg``
    schemas with dependencies, ``cdr`` channels with ``offered_qos_profiles`` and
    ``topic_type_hash``, a ``rosbag2`` metadata record, optional ``metadata.yaml``), chunked
    with zstd (default), lz4 or no compression, with chunk and data-section CRCs. The same
    calls give the same bytes. CDR comes from ``rosbags``' public typestore, YAML from
    PyYAML. Neither rclpy nor the generated message packages are needed: liftoff_msgs (with
    Header and Time) ship as package data, other types come from an installed ``share/`` or
    from ``add_topic(..., schema_text=...)`` (e.g. :attr:`TopicInfo.schema_text` of the input).

Reading
    :func:`read_inputs` (numpy arrays per role), :func:`iter_inputs` (column batches) and
    :func:`iter_input_records` (tuples) decode only stamp + ``twist.linear.x``
    (TwistStamped) and stamp + orientation, angular velocity, linear acceleration and the
    three covariance[0] flags (Imu; :data:`FAST_LAYOUTS`) straight from CDR.
    :func:`iter_decoded` decodes any ros2msg type with mcap_ros2's public ``DecoderFactory``
    (lazily, as messages are yielded), :func:`iter_raw` yields CDR bytes, :func:`list_topics`
    lists topics, types and counts. All yield log-time order.

Faults
    Every read fault raises :class:`BagError` (one line: what, byte offset, record kind,
    topic) after everything read before it has been delivered: iterators yield first, then
    raise; ``read_inputs``/``list_topics`` attach what they read as ``BagError.partial``
    (``read_inputs(strict=False)`` returns it with ``.error``). A chunk that fails to inflate
    or fails its CRC is dropped whole. Data-section CRC, summary, footer and closing-magic
    faults are raised after the last message. A requested topic that is missing is reported
    before anything is read when the summary is intact, else at the end.

Why hand-written (issue 8)
    Baseline: the ``mcap`` library doing the same job with the same output
    (``make_reader(f, validate_crcs=True).iter_messages(topics=...)`` + the same struct
    decode into the same columns; ``benchmarks/bench_bagio.py``, ``lib_*``), same run,
    ratio = library time / hand-written time, bundled bags (15) | 60 min drive (540,000
    messages), range of two runs on a shared 2-core machine:

    ============  =====================  ==============================================
    component     ratio                  decision
    ============  =====================  ==============================================
    iter_inputs   4.1-4.4x | 6.7-9.1x    keep (>= 2x; and the faults below)
    iter_raw      2.5-4.4x | 3.6-5.9x    keep (>= 2x; and the faults below)
    list_topics   1.3-1.6x | 2.8-3.0x    keep: damaged or missing summary -> full scan
                                         (the library raises); shares the scanner's
                                         summary reader
    iter_decoded  1.8x | 1.8x            keep the scanner under it (faults: on 21
                                         truncated copies it delivers 75,851 messages,
                                         the library 0); the decoding is the library's
    ============  =====================  ==============================================

    Faults (``python -m benchmarks.bench_bagio --fuzz``: the fuzz suite's cases through
    the replay on each path): truncations 78/78 handled as the suite requires vs 26/78 on
    the library (52 lose every input read before the cut: the seeking reader needs the
    footer), byte offset named 78 vs 0; bit flips 131/131 vs 77/131 (53 undetected: no
    data-section CRC or closing-magic check, a flip after the data loses inputs once).
    Replaced by libraries: the YAML emitter/regex parser (PyYAML, output byte-identical),
    the ``.msg`` signature parser (rosbags ``get_types_from_msg``), the private
    ``mcap_ros2._dynamic`` decoder/encoder (``DecoderFactory``; rosbags ``serialize_cdr``).
    Still hand-written because no library keeps it: ``.msg`` default values
    (:func:`~._msgdefs.field_defaults`; rosbags parses and drops them).
"""

from ._errors import BagError, BagWarning
from ._fast import FAST_LAYOUTS
from ._msgdefs import DefinitionLibrary, MessageDefinition
from ._yaml import QOS_PRESETS, QosProfile
from .reader import (
    DecodedMessage,
    InputBatch,
    InputData,
    RawMessage,
    TopicInfo,
    TopicSeries,
    format_topics,
    iter_decoded,
    iter_input_records,
    iter_inputs,
    iter_raw,
    list_topics,
    read_inputs,
)
from .writer import LIBRARY, BagSummary, BagWriter, TopicCount, to_plain

__all__ = [
    "FAST_LAYOUTS",
    "LIBRARY",
    "QOS_PRESETS",
    "BagError",
    "BagSummary",
    "BagWarning",
    "BagWriter",
    "DecodedMessage",
    "DefinitionLibrary",
    "InputBatch",
    "InputData",
    "MessageDefinition",
    "QosProfile",
    "RawMessage",
    "TopicCount",
    "TopicInfo",
    "TopicSeries",
    "format_topics",
    "iter_decoded",
    "iter_input_records",
    "iter_inputs",
    "iter_raw",
    "list_topics",
    "read_inputs",
    "to_plain",
]

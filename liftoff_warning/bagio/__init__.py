"""rosbag2-compatible MCAP writing and fast, fault-tolerant reading, without rclpy.

Writing
    :class:`BagWriter` writes the rosbag2 Jazzy MCAP layout (profile ``ros2``, ``ros2msg``
    schemas with dependencies, ``cdr`` channels with ``offered_qos_profiles`` and
    ``topic_type_hash``, a ``rosbag2`` metadata record, optional ``metadata.yaml``), chunked
    with zstd (default), lz4 or no compression, with chunk and data-section CRCs. The same
    calls give the same bytes.

Reading
    :func:`read_inputs` (numpy arrays per role), :func:`iter_inputs` (column batches) and
    :func:`iter_input_records` (tuples) decode only stamp + ``twist.linear.x``
    (TwistStamped) and stamp + orientation + angular velocity (Imu) straight from CDR.
    :func:`iter_decoded` decodes any ros2msg type with mcap_ros2, :func:`iter_raw` yields CDR
    bytes, :func:`list_topics` lists topics, types and counts. All yield log-time order.

Faults
    Every read fault raises :class:`BagError` (one line: what, byte offset, record kind,
    topic) after everything read before it has been delivered: iterators yield first, then
    raise; ``read_inputs``/``list_topics`` attach what they read as ``BagError.partial``
    (``read_inputs(strict=False)`` returns it with ``.error``). A chunk that fails to inflate
    or fails its CRC is dropped whole. Data-section CRC, summary, footer and closing-magic
    faults are raised after the last message. A requested topic that is missing is reported
    before anything is read when the summary is intact, else at the end.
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

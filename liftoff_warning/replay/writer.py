"""The replay's output MCAP: inputs copied through, the margins and warnings the node publishes.

No ROS needed: the margins and warnings are the node's own CDR bytes
(:mod:`liftoff_warning.outputs`), written raw; the inputs' CDR is copied as recorded.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from liftoff_warning import outputs
from liftoff_warning.bagio import BagError, BagWriter, TopicInfo
from liftoff_warning.monitor import Evaluation

from ._common import MARGIN_TOPIC, MARGIN_TYPE, WARNING_TOPIC, WARNING_TYPE, ReplayError, norm_type


class Outputs:
    """Writes ``/liftoff/margin`` and ``/liftoff/warning`` for evaluations, as the node would."""

    def __init__(self, writer: BagWriter, frame_id: str) -> None:
        self.writer = writer
        self.frame_id = frame_id
        self.margins = 0
        self.warnings = 0

    def margin(self, ev: Evaluation, log_ns: int) -> None:
        """Write the LiftoffMargin the node publishes for ``ev``."""
        self.writer.write_raw(MARGIN_TOPIC, outputs.margin_cdr(ev, self.frame_id), log_ns)
        self.margins += 1

    def warning(self, ev: Evaluation, log_ns: int) -> None:
        """Write the LiftoffWarning the node publishes for ``ev``."""
        self.writer.write_raw(WARNING_TOPIC, outputs.warning_cdr(ev, self.frame_id), log_ns)
        self.warnings += 1


def open_output(
    output: str | os.PathLike[str], bag: str, infos: Sequence[TopicInfo], topics: Sequence[str]
) -> BagWriter:
    """A :class:`BagWriter` for ``output`` with the copied topics and the two outputs."""
    out = Path(output)
    try:
        if out.resolve() == Path(bag).resolve():
            raise ReplayError(f"-o {output}: refusing to overwrite the input bag")
        w = BagWriter(out)
    except OSError as exc:
        raise ReplayError(f"cannot write {output}: {exc.strerror or exc}") from None
    by_topic = {t.topic: t for t in infos}
    try:
        for t in topics:
            info = by_topic[t]
            # the input bag's own definitions: no ROS installation needed to copy them
            w.add_topic(
                t,
                norm_type(info.type_name),
                info.qos or "sensor",
                schema_text=info.schema_text or None,
                type_hash=info.type_hash or None,
            )
        w.add_topic(MARGIN_TOPIC, MARGIN_TYPE, "reliable")
        w.add_topic(WARNING_TOPIC, WARNING_TYPE, "latched")
    except (LookupError, ValueError) as exc:
        w.close()
        raise ReplayError(f"cannot write {output}: {exc}") from None
    return w


@dataclass
class RawCopier:
    """Copies the bag's input (and truth) messages through, in step with the inputs."""

    it: Iterator[Any] | None
    writer: BagWriter
    inputs: frozenset[str]
    written: int = 0
    skipped: int = 0

    def _next(self) -> Any | None:
        """The next raw message, or None at the end (or at a bag fault: reported elsewhere)."""
        if self.it is not None:
            try:
                return next(self.it)
            except (StopIteration, BagError):
                self.it = None
        return None

    def next_input(self) -> None:
        """Write raw messages up to and including the next input message."""
        while (rm := self._next()) is not None:
            if self._write(rm) and rm.topic in self.inputs:
                self.written += 1
                return

    def drain(self) -> None:
        """Write the messages after the last input (e.g. truth)."""
        while (rm := self._next()) is not None:
            if self._write(rm):
                self.written += rm.topic in self.inputs

    def _write(self, rm: Any) -> bool:
        """Copy one record; a record that is not CDR (corrupt bag) is skipped and counted."""
        try:
            self.writer.write_raw(rm.topic, rm.data, rm.log_time_ns, rm.publish_time_ns)
        except ValueError:
            self.skipped += 1
            return False
        return True

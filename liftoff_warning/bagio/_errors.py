"""The one exception type every bag reader raises, and the writer's warning category."""

from __future__ import annotations

from typing import Any

from liftoff_model.errors import LiftoffError

__all__ = ["BagError", "BagWarning"]


class BagError(LiftoffError):
    """A bag could not be read completely: truncated, corrupt, unsupported or missing topic.

    The message is one line and says what went wrong and where (byte offset, record kind,
    topic). Readers raise it only after they have delivered everything they read before the
    fault (iterators: yielded; functions returning data: attached as ``partial``).

    Attributes
    ----------
    path : str
        The bag (file name) that was being read.
    offset : int or None
        Byte offset in the file of the record where the fault was found.
    record : str or None
        Kind of that record (``"Chunk"``, ``"Message"``, ``"Schema"``, ...).
    topic : str or None
        Topic concerned, if any.
    partial : Any
        What a non-iterator reader had read before the fault (e.g. ``InputData`` for
        ``read_inputs``, a list of ``TopicInfo`` for ``list_topics``); ``None`` otherwise.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str = "",
        offset: int | None = None,
        record: str | None = None,
        topic: str | None = None,
        partial: Any = None,
    ) -> None:
        one_line = " ".join(str(message).split())
        super().__init__(f"{path}: {one_line}" if path else one_line)
        self.path = path
        self.offset = offset
        self.record = record
        self.topic = topic
        self.partial = partial

    def with_partial(self, partial: Any) -> BagError:
        """Return this error with ``partial`` set (same object, for chaining)."""
        self.partial = partial
        return self


class BagWarning(UserWarning):
    """Non-fatal issue while writing a bag (e.g. a type with no installed type hash)."""

"""Reason codes: every decision of the monitor travels as a code, with the human text beside it.

Nothing in the project parses the human reason strings; code that needs to know *why* reads
the code.  :class:`Reason` is a bit set (a level can have several causes at once, e.g. speed
and roll); :class:`InputFault` says why one input sample was refused.  Both are carried in
``liftoff_msgs/msg/LiftoffWarning.reason_code`` / the replay's JSON as plain integers and
names.
"""

from __future__ import annotations

import enum

__all__ = ["InputFault", "Reason"]


class Reason(enum.IntFlag):
    """Why the monitor is at its level (bits; 0 = margins comfortable)."""

    MARGINS_OK = 0
    #: speed at or above a speed-ratio threshold of the level
    SPEED_RATIO = 1 << 0
    #: measured roll at or above a roll-ratio threshold
    ROLL_RATIO = 1 << 1
    #: predicted time to liftoff at or below a threshold
    TIME_TO_LIFTOFF = 1 << 2
    #: measured roll well above the model's (trailer heavier or higher than configured)
    ROLL_EXCESS = 1 << 3
    #: holding a higher level for the hold time while the margins recover
    HOLDING = 1 << 4
    #: ``bank_source`` topic or estimate has no usable road bank (never received, stale,
    #: refused, no lateral acceleration): the bank is taken as 0 (no level of its own)
    BANK_UNKNOWN = 1 << 5
    #: the road bank lies outside the table's bank range (or the table is flat): the roll is
    #: bank-corrected, the liftoff limits are those of the nearest tabulated bank
    BANK_OUTSIDE_TABLE = 1 << 6
    #: an input has never been received
    WAITING_FOR_INPUT = 1 << 8
    #: an input's latest sample was refused (see :class:`InputFault`)
    INPUT_FAULT = 1 << 9
    #: an input has been silent for longer than the stale timeout
    INPUT_STALE = 1 << 10
    #: inputs present but the filters have no value yet
    WARMING_UP = 1 << 11
    #: the state is outside the model's table
    OUTSIDE_MODEL = 1 << 12
    #: the node is shutting down
    SHUTDOWN = 1 << 13

    @property
    def names(self) -> list[str]:
        """Names of the bits set (``["MARGINS_OK"]`` for 0)."""
        if not self:
            return ["MARGINS_OK"]
        return [m.name for m in Reason if m and m in self and m.name]


class InputFault(enum.IntEnum):
    """Why an input sample was refused (``NONE``: accepted)."""

    NONE = 0
    NOT_A_NUMBER = 1
    STAMP_NOT_FINITE = 2
    #: header stamp 0 (an unstamped driver): refused in the node and offline alike, since
    #: offline there is no node clock to substitute
    ZERO_STAMP = 3
    DUPLICATED_STAMP = 4
    STAMP_BACKWARDS = 5
    VALUE_NOT_FINITE = 6
    IMPLAUSIBLE_VALUE = 7
    #: the message marks the field as not provided (REP 145: covariance[0] = -1)
    NOT_PROVIDED = 8

    @property
    def label(self) -> str:
        """Short human label (the replay's per-kind rejection counts use it)."""
        return _LABELS[self]


_LABELS = {
    InputFault.NONE: "accepted",
    InputFault.NOT_A_NUMBER: "not a number",
    InputFault.STAMP_NOT_FINITE: "stamp is not finite",
    InputFault.ZERO_STAMP: "zero stamp",
    InputFault.DUPLICATED_STAMP: "duplicated stamp",
    InputFault.STAMP_BACKWARDS: "stamp went back",
    InputFault.VALUE_NOT_FINITE: "value is not finite",
    InputFault.IMPLAUSIBLE_VALUE: "implausible value",
    InputFault.NOT_PROVIDED: "not provided",
}

"""Warning-quality definitions on level sequences (pure; plain ints, no core import).

A level sequence is ``(times, levels)``: the level from each time until the next (the
evaluations, or only the level changes: same result).  Levels are the ints of
``liftoff_warning.monitor.Level``: OK 0, ADVISORY 1, WARNING 2, CRITICAL 3, UNAVAILABLE 255.

Definitions (issue 9):

- an *interval at or above* a level is a run of samples at or above it; UNAVAILABLE counts
  as neither: it neither opens nor closes an interval;
- **lead** = liftoff time - the start of the WARNING-or-higher interval still open at the
  liftoff (samples at or before the liftoff time); none open = no warning (``None``);
- **available lead** = liftoff time - the last time before the liftoff at which |curvature|
  rose through 1/2000 1/m (the drive's start if it never did);
- **timely**: lead >= min(2.5 s, available lead - 1.5 s);
- **missed**: no CRITICAL interval open at the liftoff;
- **false warning**: a benign drive with at least one WARNING-or-higher interval.
"""

from __future__ import annotations

from collections.abc import Sequence

OK, ADVISORY, WARNING, CRITICAL, UNAVAILABLE = 0, 1, 2, 3, 255
#: The lead a driver needs (perception-reaction) (s).
NEEDED_LEAD_S = 2.5
#: Margin taken off the available lead for the timely rule (s).
AVAILABLE_MARGIN_S = 1.5


def open_since(
    times: Sequence[float], levels: Sequence[int], at_s: float, min_level: int = WARNING
) -> float | None:
    """Start of the interval at or above ``min_level`` still open at ``at_s``, or None."""
    start: float | None = None
    for t, lv in zip(times, levels, strict=True):
        if t > at_s:
            break
        if lv == UNAVAILABLE:
            continue
        if lv >= min_level:
            if start is None:
                start = float(t)
        else:
            start = None
    return start


def lead_s(
    times: Sequence[float], levels: Sequence[int], liftoff_s: float, min_level: int = WARNING
) -> float | None:
    """Liftoff time minus the start of the open interval at or above ``min_level``."""
    start = open_since(times, levels, liftoff_s, min_level)
    return None if start is None else liftoff_s - start


def available_lead_s(liftoff_s: float, onsets_s: Sequence[float], start_s: float = 0.0) -> float:
    """Liftoff time minus the last curvature onset before it (or minus the drive start)."""
    before = [t for t in onsets_s if t < liftoff_s]
    return liftoff_s - (max(before) if before else start_s)


def needed_lead_s(available_s: float) -> float:
    """The lead a timely warning needs: ``min(2.5 s, available - 1.5 s)``."""
    return min(NEEDED_LEAD_S, available_s - AVAILABLE_MARGIN_S)


def timely(lead: float | None, available_s: float) -> bool:
    """Whether a WARNING lead is timely (no warning is never timely)."""
    return lead is not None and lead >= needed_lead_s(available_s)


def missed(times: Sequence[float], levels: Sequence[int], liftoff_s: float) -> bool:
    """No CRITICAL interval open at the liftoff."""
    return open_since(times, levels, liftoff_s, CRITICAL) is None


def ever_at_least(levels: Sequence[int], min_level: int) -> bool:
    """Whether any interval at or above ``min_level`` exists (UNAVAILABLE is not a level)."""
    return any(min_level <= lv != UNAVAILABLE for lv in levels)


def false_warning(levels: Sequence[int]) -> bool:
    """A benign drive with at least one WARNING-or-higher interval."""
    return ever_at_least(levels, WARNING)


def percent(n: int, d: int) -> float:
    """``100 n / d`` (NaN for ``d = 0``)."""
    return 100.0 * n / d if d else float("nan")


__all__ = [
    "ADVISORY",
    "AVAILABLE_MARGIN_S",
    "CRITICAL",
    "NEEDED_LEAD_S",
    "OK",
    "UNAVAILABLE",
    "WARNING",
    "available_lead_s",
    "ever_at_least",
    "false_warning",
    "lead_s",
    "missed",
    "needed_lead_s",
    "open_since",
    "percent",
    "timely",
]

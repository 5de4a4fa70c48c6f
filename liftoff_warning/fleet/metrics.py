"""Per-drive fleet metrics from a replay's per-evaluation series (pure numpy, no I/O).

Definitions (README "Fleet replay"; the report repeats them):

* **Lateral-acceleration ratio** ``|a_y| / a_lift``: at a fixed curvature the lateral
  acceleration goes with speed squared and the liftoff speed is ``sqrt(a_lift / |kappa|)``,
  so ``|a_y| / a_lift = speed_ratio ** 2`` exactly (the monitor's own ``speed_ratio``).  Only
  valid evaluations in a turn count (on a straight the monitor reports no liftoff speed).
* **Direction** of an evaluation: the sign of the model's liftoff roll (``+`` = left turn:
  the trailer rolls right side down, REP 103).
* **Distance**: the trapezoidal integral of the monitor's (low-pass filtered) speed over the
  evaluation stamps; gaps longer than :data:`MAX_GAP_S` are not bridged, non-finite speeds
  are skipped.  No extra read of the bag.
* **Near miss**: an episode of valid turning evaluations with ``|a_y| >= 0.8 a_lift`` (speed
  ratio ``>= sqrt(0.8)``); episodes less than :data:`NEAR_MISS_MERGE_S` apart are one.
* **Warning lead** (``warning_lead_s``): truth liftoff minus the start of the WARNING-or-higher
  interval still open at the liftoff; UNAVAILABLE evaluations neither open nor close the
  interval (they count as neither a warning nor OK); ``None`` = no warning open at liftoff.
  ``critical_lead_s`` is the same for CRITICAL.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from liftoff_warning.monitor import Level

#: Histogram of |a_y| / a_lift: bins of 0.05 from 0 to 1.5, the last bin open (>= 1.5).
RATIO_EDGES: tuple[float, ...] = tuple(round(0.05 * i, 2) for i in range(31))
NEAR_MISS_RATIO = 0.8
NEAR_MISS_MERGE_S = 1.0
MAX_GAP_S = 1.0
TIMELINE_POINTS = 400
DIRECTIONS = ("left", "right")
_UNAV = int(Level.UNAVAILABLE)


def distance_km(stamp_s: np.ndarray, speed_mps: np.ndarray) -> float:
    """Trapezoidal distance (km) over the evaluation stamps, gaps > MAX_GAP_S skipped."""
    if stamp_s.size < 2:
        return 0.0
    dt = np.diff(stamp_s)
    v = np.abs(speed_mps)
    vm = 0.5 * (v[1:] + v[:-1])
    ok = (dt > 0) & (dt <= MAX_GAP_S) & np.isfinite(vm)
    return float(np.sum(vm[ok] * dt[ok]) / 1000.0)


def _durations(stamp_s: np.ndarray) -> np.ndarray:
    """Time each evaluation's state lasts (to the next evaluation; gaps capped at 0)."""
    if stamp_s.size == 0:
        return stamp_s.copy()
    dt = np.diff(stamp_s, append=stamp_s[-1])
    return np.where((dt > 0) & (dt <= MAX_GAP_S), dt, 0.0)


def turning_mask(valid: np.ndarray, liftoff_speed_mps: np.ndarray) -> np.ndarray:
    """Valid evaluations in a turn (a finite liftoff speed)."""
    return valid & np.isfinite(liftoff_speed_mps)


def lat_accel_ratio(speed_ratio: np.ndarray, turning: np.ndarray) -> np.ndarray:
    """``|a_y| / a_lift`` (= speed_ratio^2) where turning, NaN elsewhere."""
    out = np.full(speed_ratio.shape, np.nan)
    out[turning] = speed_ratio[turning] ** 2
    return out


def direction_of(liftoff_roll_rad: np.ndarray) -> np.ndarray:
    """+1 left turn, -1 right turn (sign of the liftoff roll), 0 undefined."""
    return np.sign(np.nan_to_num(liftoff_roll_rad)).astype(np.int8)


def histograms(ratio: np.ndarray, direction: np.ndarray, dur: np.ndarray) -> dict[str, list[float]]:
    """Seconds spent in each ratio bin, per turn direction (``left``/``right``)."""
    edges = np.asarray(RATIO_EDGES)
    out: dict[str, list[float]] = {}
    fin = np.isfinite(ratio)
    for name, sgn in (("left", 1), ("right", -1)):
        m = fin & (direction == sgn)
        idx = np.clip(np.searchsorted(edges, ratio[m], side="right") - 1, 0, len(edges) - 1)
        out[name] = np.bincount(idx, weights=dur[m], minlength=len(edges)).tolist()
    return out


def near_miss_episodes(stamp_s: np.ndarray, ratio: np.ndarray, t0: float) -> list[dict[str, float]]:
    """Episodes with ``ratio >= NEAR_MISS_RATIO``: start, end (s from t0), peak ratio."""
    hit = np.isfinite(ratio) & (ratio >= NEAR_MISS_RATIO)
    idx = np.flatnonzero(hit)
    eps: list[dict[str, float]] = []
    for i in idx.tolist():
        t = float(stamp_s[i]) - t0
        r = float(ratio[i])
        if eps and t - eps[-1]["end_s"] < NEAR_MISS_MERGE_S:
            eps[-1]["end_s"] = t
            eps[-1]["peak_ratio"] = max(eps[-1]["peak_ratio"], r)
        else:
            eps.append({"start_s": t, "end_s": t, "peak_ratio": r})
    return eps


def open_interval_lead(
    stamp_s: np.ndarray, level: np.ndarray, truth_abs: float, min_level: int
) -> float | None:
    """Truth minus the start of the ``>= min_level`` interval open at ``truth_abs``.

    UNAVAILABLE evaluations neither open nor close an interval; a lower known level closes
    it.  ``None`` when no such interval is open at the liftoff.
    """
    n = int(np.searchsorted(stamp_s, truth_abs, side="right"))  # evaluations at or before
    start: float | None = None
    for i in range(n - 1, -1, -1):
        lv = int(level[i])
        if lv == _UNAV:
            continue
        if lv >= min_level:
            start = float(stamp_s[i])
        else:
            break
    return None if start is None else truth_abs - start


def level_events(result: Any, series: Any) -> list[dict[str, Any]]:
    """Each level change of the replay with the monitor's own reason (code and text).

    From :attr:`ReplayResult.level_changes` (what the node publishes on ``liftoff/warning``);
    the margins at the change come from the series.
    """
    out: list[dict[str, Any]] = []
    prev = Level.UNAVAILABLE.name
    for ch in result.level_changes:
        i = ch.index
        sp, sl = float(series.speed_mps[i]), float(series.liftoff_speed_mps[i])
        sr, rr = float(series.speed_ratio[i]), float(series.roll_ratio[i])
        turning = math.isfinite(sl)
        out.append(
            {
                "stamp_s": ch.stamp_s,
                "t_s": ch.t_s,
                "level": ch.level,
                "previous_level": prev,
                "heartbeat": ch.heartbeat,
                "reason_code": "+".join(ch.reason_names),
                "reason": ch.reason,
                "speed_mps": _fin(sp),
                "liftoff_speed_mps": _fin(sl),
                "speed_margin_mps": _fin(sl - sp),
                "speed_ratio": _fin(sr),
                "lat_accel_ratio": _fin(sr * sr) if turning else None,
                "roll_ratio": _fin(rr),
                "roll_deg": _fin(math.degrees(float(series.roll_rad[i]))),
                "liftoff_roll_deg": _fin(math.degrees(float(series.liftoff_roll_rad[i]))),
            }
        )
        prev = ch.level
    return out


def timeline(
    stamp_s: np.ndarray, ratio: np.ndarray, roll_ratio: np.ndarray, level: np.ndarray, t0: float
) -> dict[str, list[Any]]:
    """At most :data:`TIMELINE_POINTS` buckets: time, max |a_y|/a_lift, max roll ratio, level.

    Level per bucket: the highest known level in it, -1 if only UNAVAILABLE.
    """
    n = int(stamp_s.size)
    if n == 0:
        return {"t_s": [], "ratio": [], "roll_ratio": [], "level": []}
    nb = min(TIMELINE_POINTS, n)
    bounds = np.linspace(0, n, nb + 1).astype(np.int64)
    starts = bounds[:-1]
    lv = np.where(level == _UNAV, -1, level.astype(np.int64))
    rr = np.where(np.isfinite(roll_ratio), roll_ratio, np.nan)
    with np.errstate(all="ignore"):
        r_max = _reduce_nanmax(ratio, starts)
        roll_max = _reduce_nanmax(rr, starts)
    lv_max = np.maximum.reduceat(lv, starts)
    return {
        "t_s": [round(float(x) - t0, 3) for x in stamp_s[starts]],
        "ratio": [None if not math.isfinite(x) else round(x, 4) for x in r_max.tolist()],
        "roll_ratio": [None if not math.isfinite(x) else round(x, 4) for x in roll_max.tolist()],
        "level": [int(x) for x in lv_max.tolist()],
    }


def _reduce_nanmax(x: np.ndarray, starts: np.ndarray) -> np.ndarray:
    filled = np.where(np.isfinite(x), x, -np.inf)
    m = np.maximum.reduceat(filled, starts)
    return np.where(np.isfinite(m), m, np.nan)


def _fin(x: float) -> float | None:
    return x if math.isfinite(x) else None

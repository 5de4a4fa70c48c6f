"""The replay's plot: speed, roll and level over time (PNG, matplotlib)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from liftoff_warning.monitor import Level

from ._common import ReplayError
from .result import ReplayResult


def plot_result(result: ReplayResult, path: str | os.PathLike[str]) -> None:
    """Speed vs liftoff speed, roll vs liftoff and expected roll, level over time (PNG).

    Raises
    ------
    ReplayError
        Without a series (``keep_series=False``) or if the file cannot be written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = result.series
    if s is None:
        raise ReplayError("no series to plot (replayed with keep_series=False)")
    n = len(s)
    t = s.stamp_s - (result.start_stamp_s if n else 0.0)
    idx = np.arange(n)
    if n > 20000:  # decimate the lines, but keep every level change
        change = np.flatnonzero(np.diff(s.level.astype(np.int16))) if n > 1 else idx[:0]
        idx = np.unique(np.concatenate([idx[:: n // 10000], change, change + 1, [n - 1]]))
    t = t[idx]
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, sharex=True, figsize=(11, 8.5))
    v = s.speed_mps[idx]
    vl = np.where(np.isfinite(s.liftoff_speed_mps[idx]), s.liftoff_speed_mps[idx], np.nan)
    ax1.plot(t, v, label="speed", lw=1.2)
    ax1.plot(t, vl, label="liftoff speed at this radius", lw=1.2)
    finite_v = v[np.isfinite(v)]
    top = 1.6 * float(finite_v.max()) if finite_v.size else 1.0
    ax1.set_ylim(0.0, max(top, 1.0))
    ax1.set_ylabel("m/s")
    ax1.legend(loc="upper left")
    deg = np.degrees
    ax2.plot(t, deg(s.roll_rad[idx]), label="roll (measured)", lw=1.2)
    turning = np.isfinite(s.liftoff_speed_mps[idx])  # on a straight the side is undefined
    roll_lift = np.where(turning, s.liftoff_roll_rad[idx], np.nan)
    ax2.plot(t, deg(roll_lift), label="liftoff roll (in turns)", lw=1.2)
    ax2.plot(t, deg(s.expected_roll_rad[idx]), label="expected roll (model)", lw=1.0, ls="--")
    ax2.set_ylabel("deg (+ = right side down)")
    ax2.legend(loc="upper left")
    lv = s.level[idx].astype(float)
    lv[lv == Level.UNAVAILABLE] = -1.0
    ax3.step(t, lv, where="post", lw=1.4, color="tab:red")
    ax3.set_yticks([-1, 0, 1, 2, 3], ["UNAVAILABLE", "OK", "ADVISORY", "WARNING", "CRITICAL"])
    ax3.set_ylim(-1.5, 3.5)
    ax3.set_xlabel("time from bag start (s)")
    if result.truth_liftoff_s is not None:
        for ax in (ax1, ax2, ax3):
            ax.axvline(result.truth_liftoff_s, color="k", ls=":", lw=1.2)
        ax1.text(result.truth_liftoff_s, ax1.get_ylim()[1] * 0.95, " truth liftoff", va="top")
    for ax in (ax1, ax2, ax3):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{Path(result.bag).name} ({result.mode}), trailer {result.trailer}")
    fig.tight_layout()
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise ReplayError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)

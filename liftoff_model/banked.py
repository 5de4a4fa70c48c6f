"""Liftoff lookup over curvature x road bank: one :class:`LiftoffTable` per bank node.

The bank axis is ordered and the lookup interpolates bilinearly: linearly in curvature inside
each bank's table, then linearly in bank between the two neighbouring tables (lateral
acceleration and roll; the speed is recovered as ``sqrt(a / |kappa|)``).  Beyond the bank range
the nearest bank is used and ``in_table`` is False.  JSON format ``liftoff-table/2``
(:data:`~liftoff_model.table.BANKED_TABLE_FORMAT`); a single-bank ``liftoff-table/1`` file is
read as a one-node table at its own bank, so old files stay loadable.
"""

from __future__ import annotations

import bisect
import functools
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import MODEL_VERSION, __version__
from .config import ConfigError, trailer_to_dict
from .table import (
    BANKED_TABLE_FORMAT,
    DEFAULT_ACCEL_FRACTIONS,
    DEFAULT_INTERVALS,
    DEFAULT_MIN_RADIUS_M,
    TABLE_FORMAT,
    LiftoffLookup,
    LiftoffTable,
    Limits,
    build_table,
    load_table,
    table_from_document,
)
from .trailer import Trailer


@dataclass(frozen=True)
class BankedTable:
    """Liftoff tables at increasing road banks (rad, + = falls toward the curve centre)."""

    bank_rad: np.ndarray
    tables: tuple[LiftoffTable, ...]

    @property
    def trailer(self) -> Trailer:
        """The trailer (the same in every table)."""
        return self.tables[0].trailer

    @property
    def max_curvature_per_m(self) -> float:
        """Largest tabulated curvature (1/m; the same grid at every bank)."""
        return self.tables[0].max_curvature_per_m

    @property
    def min_radius_m(self) -> float:
        """Smallest tabulated radius (m)."""
        return self.tables[0].min_radius_m

    def clamp_bank(self, bank_rad: float) -> float:
        """The bank the lookup actually uses: ``bank_rad`` held to the tabulated range (rad)."""
        b = self.bank_rad
        return min(max(float(bank_rad), float(b[0])), float(b[-1]))

    def accel_limit(
        self, curvature_abs_per_m: float, direction: int, bank_rad: float = 0.0
    ) -> float:
        """Liftoff lateral acceleration at ``|kappa|``, a direction and a bank (m/s^2; nan if
        none), linear in bank between the neighbouring tables."""
        return self._in_bank(bank_rad, lambda t: t.accel_limit(curvature_abs_per_m, direction))

    def _in_bank(self, bank_rad: float, value: Callable[[LiftoffTable], float]) -> float:
        """``value`` of the neighbouring bank tables, linear in bank (one table on a node)."""
        j, u, _ = self._bracket(float(bank_rad))
        if u == 1.0:
            j, u = j + 1, 0.0
        lo = value(self.tables[j])
        if self.bank_rad.size == 1 or math.isnan(u) or u == 0.0:
            return lo
        return (1 - u) * lo + u * value(self.tables[j + 1])

    @functools.cached_property
    def _banks(self) -> tuple[float, ...]:
        return tuple(float(x) for x in self.bank_rad)

    def _bracket(self, bank: float) -> tuple[int, float, bool]:
        b = self._banks
        n = len(b)
        if n == 1:
            return 0, 0.0, bank == b[0]
        if not math.isfinite(bank):
            return 0, math.nan, False
        if bank <= b[0]:
            return 0, 0.0, bank == b[0]
        if bank >= b[-1]:
            return n - 2, 1.0, bank == b[-1]
        j = bisect.bisect_right(b, bank) - 1
        return j, (bank - b[j]) / (b[j + 1] - b[j]), True

    def limits(self, curvature_per_m: float, bank_rad: float = 0.0) -> Limits:
        """Bilinear lookup at a signed curvature and a road bank (fast path)."""
        j, u, inside_b = self._bracket(float(bank_rad))
        if math.isnan(u):
            return Limits(math.nan, math.nan, math.nan, 0, False, False)
        if u == 1.0:  # at (or held at) the last node: one table (fast path of the monitor)
            j, u = j + 1, 0.0
        lo = self.tables[j].limits(curvature_per_m)
        if self.bank_rad.size == 1 or u == 0.0:
            return lo if inside_b or not lo.in_table else lo._replace(in_table=False)
        hi = self.tables[j + 1].limits(curvature_per_m)
        a = (1 - u) * lo.lateral_accel_mps2 + u * hi.lateral_accel_mps2
        psi = (1 - u) * lo.roll_rad + u * hi.roll_rad
        k = abs(float(curvature_per_m))
        valid = lo.valid and hi.valid
        if valid:
            speed = math.sqrt(a / k) if k > 0 else math.inf
        else:
            speed = math.inf if math.isinf(lo.speed_mps) and math.isinf(hi.speed_mps) else math.nan
        inside = lo.in_table and hi.in_table and inside_b
        return Limits(speed, a, psi, lo.direction, inside, valid)

    def lookup(self, curvature_per_m: float, bank_rad: float = 0.0) -> LiftoffLookup:
        """:meth:`limits` as a :class:`~liftoff_model.table.LiftoffLookup`."""
        speed, a, psi, side, inside, ok = self.limits(curvature_per_m, bank_rad)
        return LiftoffLookup(float(curvature_per_m), side, speed, a, psi, inside, ok)

    def expected_roll_rad(
        self, curvature_per_m: float, lateral_accel_mps2: float, bank_rad: float = 0.0
    ) -> float:
        """Steady suspension roll (REP 103 sign), interpolated in bank too (rad)."""
        return self._in_bank(
            bank_rad, lambda t: t.expected_roll_rad(curvature_per_m, lateral_accel_mps2)
        )

    def to_document(self) -> dict[str, Any]:
        """JSON-ready document, format ``liftoff-table/2``."""
        subs = []
        for t in self.tables:
            d = t.to_document()
            d.pop("trailer")
            d["road_bank_rad"] = t.road_bank_rad
            subs.append(d)
        return {
            "format": BANKED_TABLE_FORMAT,
            "model_version": MODEL_VERSION,
            "generator": f"liftoff_model {__version__}",
            "trailer": trailer_to_dict(self.trailer),
            "bank_rad": [float(b) for b in self.bank_rad],
            "tables": subs,
        }

    def save(self, path: str | Path) -> None:
        """Write the table as JSON."""
        Path(path).write_text(json.dumps(self.to_document(), indent=1, allow_nan=False) + "\n")


def build_banked_table(
    trailer: Trailer,
    banks_rad: Sequence[float],
    *,
    min_radius_m: float = DEFAULT_MIN_RADIUS_M,
    intervals: int = DEFAULT_INTERVALS,
    fractions: int = DEFAULT_ACCEL_FRACTIONS,
) -> BankedTable:
    """One lookup table per bank (sorted, distinct)."""
    banks = np.unique(np.asarray(banks_rad, dtype=float))
    if banks.size == 0 or not np.all(np.isfinite(banks)):
        raise ConfigError("banks_rad: need at least one finite bank angle")
    tables = tuple(
        build_table(
            trailer,
            min_radius_m=min_radius_m,
            intervals=intervals,
            fractions=fractions,
            road_bank_rad=float(b),
        )
        for b in banks
    )
    return BankedTable(banks, tables)


def load_banked_table(path: str | Path) -> BankedTable:
    """Read a ``liftoff-table/2`` file, or a ``liftoff-table/1`` file as one bank node."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read table: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{p}: not a JSON table file ({exc})") from None
    if isinstance(doc, dict) and doc.get("format") == TABLE_FORMAT:
        t = load_table(p)
        return BankedTable(np.array([t.road_bank_rad]), (t,))
    if not isinstance(doc, dict) or doc.get("format") != BANKED_TABLE_FORMAT:
        raise ConfigError(f"{p}: not a liftoff table ({BANKED_TABLE_FORMAT!r} expected)")
    if doc.get("model_version") != MODEL_VERSION:
        raise ConfigError(f"{p}: made by model version {doc.get('model_version')!r}")
    tables = tuple(
        table_from_document({**sub, "trailer": doc["trailer"]}, f"{p} (bank {i})")
        for i, sub in enumerate(doc["tables"])
    )
    return BankedTable(np.array(doc["bank_rad"], dtype=float), tables)

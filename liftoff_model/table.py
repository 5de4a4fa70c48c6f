"""Precomputed liftoff lookup table: what the on-board node interpolates at run time.

The table is uniform in **curvature** ``kappa = 1/R`` from 0 (straight road) to
``1 / min_radius_m``, for both turn directions.  It stores the liftoff lateral acceleration
and roll (both smooth and finite down to ``kappa = 0``) rather than the speed, which is
recovered exactly as ``v = sqrt(a / kappa)``; linear interpolation on this grid is accurate
to about 1e-5 % in speed (tests/test_table.py measures it).  A second grid holds the steady
sub-liftoff roll of eq. (3.20) at fractions of the liftoff lateral acceleration.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, overload

import numpy as np

from . import MODEL_VERSION, __version__
from .config import ConfigError, trailer_from_dict, trailer_to_dict
from .road import Road
from .solve import LiftoffSolution, Status, solve_liftoff, solve_steady
from .trailer import Trailer

if TYPE_CHECKING:
    from .banked import BankedTable

TABLE_FORMAT = "liftoff-table/1"
#: A table over curvature x road bank (liftoff_model.banked); /1 files stay loadable.
BANKED_TABLE_FORMAT = "liftoff-table/2"
DEFAULT_MIN_RADIUS_M = 10.0
DEFAULT_INTERVALS = 256
DEFAULT_ACCEL_FRACTIONS = 31  # 0, 0.05, ..., 1.5 of the liftoff lateral acceleration
MAX_ACCEL_FRACTION = 1.5

UNITS = {
    "radius_m": "m",
    "curvature_per_m": "1/m",
    "liftoff_speed_mps": "m/s",
    "liftoff_speed_kmh": "km/h",
    "liftoff_roll_deg": "deg (outward roll of the cargo box about the A-P axis)",
    "lateral_accel_g": "g (9.80665 m/s^2)",
    "lateral_accel_mps2": "m/s^2",
    "swing_deg": "deg (cord vs the cargo box's downward axis)",
    "azimuth_deg": "deg (from outboard toward the rear; + = backward)",
}

G0 = 9.80665


@dataclass(frozen=True)
class DirectionTable:
    """Liftoff and steady-roll grids for one turn direction."""

    direction: int
    """+1 left, -1 right."""
    lateral_accel_mps2: np.ndarray
    """Liftoff lateral acceleration at each curvature node (m/s^2)."""
    roll_rad: np.ndarray
    """Outward liftoff roll at each curvature node (rad)."""
    status: np.ndarray
    """:class:`~liftoff_model.solve.Status` per node."""
    swing_rad: np.ndarray
    """Hung-cargo swing at liftoff, shape (n_cargo, n_nodes) (rad)."""
    azimuth_rad: np.ndarray
    """Hung-cargo azimuth at liftoff, shape (n_cargo, n_nodes) (rad)."""
    steady_roll_rad: np.ndarray
    """Steady outward roll, shape (n_nodes, n_fractions) (rad), eq. (3.20)."""


class Limits(NamedTuple):
    """The monitor's fast-path lookup: :class:`LiftoffLookup` without the curvature."""

    speed_mps: float
    lateral_accel_mps2: float
    roll_rad: float
    direction: int
    in_table: bool
    valid: bool


_NO_LIMITS = Limits(math.nan, math.nan, math.nan, 0, False, False)
#: Limits from a plain tuple without the NamedTuple constructor's argument handling (hot path)
_limits = functools.partial(tuple.__new__, Limits)


@dataclass(frozen=True)
class LiftoffLookup:
    """Liftoff figures interpolated at a signed curvature."""

    curvature_per_m: float
    """Signed curvature (1/m, + = left)."""
    direction: int
    """+1 left, -1 right, 0 straight."""
    speed_mps: float
    """Liftoff speed (m/s); inf on a straight road."""
    lateral_accel_mps2: float
    """Liftoff lateral acceleration magnitude (m/s^2)."""
    roll_rad: float
    """Liftoff roll with the sign of this turn's outward roll (REP 103, rad)."""
    in_table: bool
    """False when the curvature lay beyond the table (figures held at the last node)."""
    valid: bool
    """False when the model has no liftoff solution here."""


@dataclass(frozen=True)
class LiftoffTable:
    """Liftoff lookup table for one trailer (build with :func:`build_table`)."""

    trailer: Trailer
    curvature_per_m: np.ndarray
    accel_fraction: np.ndarray
    left: DirectionTable
    right: DirectionTable
    model_version: str = MODEL_VERSION
    road_bank_rad: float = 0.0
    """Road bank the table was solved for (rad, + = falls toward the curve centre)."""

    # -- derived --------------------------------------------------------------------------
    @property
    def max_curvature_per_m(self) -> float:
        """Largest tabulated curvature (1/m)."""
        return float(self.curvature_per_m[-1])

    @property
    def min_radius_m(self) -> float:
        """Smallest tabulated radius (m)."""
        return 1.0 / self.max_curvature_per_m

    def side(self, direction: int) -> DirectionTable:
        """The table of one direction (+1 left, -1 right)."""
        return self.left if direction > 0 else self.right

    @functools.cached_property
    def _fast(self) -> _FastTable:
        return _FastTable.of(self)

    def limits(self, curvature_per_m: float) -> Limits:
        """:meth:`lookup` as a :class:`Limits` named tuple (fast path for the monitor)."""
        return self._fast.limits(float(curvature_per_m))

    def lookup(self, curvature_per_m: float) -> LiftoffLookup:
        """Liftoff speed, lateral acceleration and roll at a signed curvature.

        On a straight road (curvature 0) the direction is not defined: the more critical
        side (lower liftoff lateral acceleration) is reported.
        """
        k = float(curvature_per_m)
        speed, a, psi, side, inside, ok = self._fast.limits(k)
        return LiftoffLookup(k, side, speed, a, psi, inside, ok)

    def accel_limit(self, curvature_abs_per_m: float, direction: int) -> float:
        """Liftoff lateral acceleration at ``|kappa|`` for a direction (m/s^2; nan if none)."""
        return self._fast.accel(curvature_abs_per_m, direction)

    def expected_roll_rad(self, curvature_per_m: float, lateral_accel_mps2: float) -> float:
        """Steady roll (REP 103 sign) for a signed curvature and lateral acceleration (rad).

        ``lateral_accel_mps2`` is the magnitude ``v * |omega|``; the result is the model's
        steady roll of (3.20) below liftoff, clamped at 1.5x the liftoff acceleration.
        """
        return self._fast.expected_roll(float(curvature_per_m), abs(float(lateral_accel_mps2)))

    # -- rows for people ----------------------------------------------------------------
    def rows(self) -> list[dict[str, Any]]:
        """One row per curvature node and direction (see :func:`solution_rows`)."""
        out: list[dict[str, Any]] = []
        for tab in (self.left, self.right):
            sol = _as_solution(self.curvature_per_m, tab)
            out.extend(solution_rows(sol))
        return out

    # -- persistence ----------------------------------------------------------------------
    def to_document(self) -> dict[str, Any]:
        """JSON-ready document: trailer, units, model version, rows and the lookup grid."""
        doc = self._document()
        if self.road_bank_rad != 0.0:
            doc["road_bank_rad"] = self.road_bank_rad
        return doc

    def _document(self) -> dict[str, Any]:
        return {
            "format": TABLE_FORMAT,
            "model_version": self.model_version,
            "generator": f"liftoff_model {__version__}",
            "trailer": trailer_to_dict(self.trailer),
            "units": UNITS,
            "rows": self.rows(),
            "grid": {
                "curvature_per_m": _floats(self.curvature_per_m),
                "accel_fraction": _floats(self.accel_fraction),
                "left": _dir_doc(self.left),
                "right": _dir_doc(self.right),
            },
        }

    def save(self, path: str | Path) -> None:
        """Write the table as JSON (exact float round-trip)."""
        Path(path).write_text(json.dumps(self.to_document(), indent=1, allow_nan=False) + "\n")


def _floats(a: np.ndarray) -> list[Any]:
    return [float(x) if math.isfinite(x) else None for x in np.asarray(a, float).ravel()]


def _unfloats(a: list[Any], shape: tuple[int, ...] | None = None) -> np.ndarray:
    arr = np.array([math.nan if x is None else float(x) for x in a], dtype=float)
    return arr.reshape(shape) if shape is not None else arr


def _dir_doc(t: DirectionTable) -> dict[str, Any]:
    return {
        "direction": t.direction,
        "lateral_accel_mps2": _floats(t.lateral_accel_mps2),
        "roll_rad": _floats(t.roll_rad),
        "status": [int(s) for s in t.status],
        "swing_rad": [_floats(r) for r in t.swing_rad],
        "azimuth_rad": [_floats(r) for r in t.azimuth_rad],
        "steady_roll_rad": [_floats(r) for r in t.steady_roll_rad],
    }


def _dir_from_doc(d: dict[str, Any], n: int, nf: int) -> DirectionTable:
    n_cargo = len(d["swing_rad"])
    return DirectionTable(
        direction=int(d["direction"]),
        lateral_accel_mps2=_unfloats(d["lateral_accel_mps2"]),
        roll_rad=_unfloats(d["roll_rad"]),
        status=np.array(d["status"], dtype=np.int8),
        swing_rad=np.array([_unfloats(r) for r in d["swing_rad"]]).reshape(n_cargo, n),
        azimuth_rad=np.array([_unfloats(r) for r in d["azimuth_rad"]]).reshape(n_cargo, n),
        steady_roll_rad=np.array([_unfloats(r) for r in d["steady_roll_rad"]]).reshape(n, nf),
    )


def load_table(path: str | Path) -> LiftoffTable:
    """Read a table written by :meth:`LiftoffTable.save` (or ``liftoff-table -o``).

    Raises
    ------
    ConfigError
        For a file that is not a table of this format and model version.
    """
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read table: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{p}: not a JSON table file ({exc})") from None
    return table_from_document(doc, str(p))


def table_from_document(doc: Any, where: str) -> LiftoffTable:
    """A :class:`LiftoffTable` from a parsed ``liftoff-table/1`` document (``where``: errors)."""
    p = where
    if isinstance(doc, dict) and doc.get("format") == BANKED_TABLE_FORMAT:
        raise ConfigError(
            f"{p}: a table over curvature x road bank ({BANKED_TABLE_FORMAT}); load it with "
            "liftoff_model.banked.load_banked_table"
        )
    if not isinstance(doc, dict) or doc.get("format") != TABLE_FORMAT:
        raise ConfigError(f"{p}: not a liftoff table (format {TABLE_FORMAT!r} expected)")
    if doc.get("model_version") != MODEL_VERSION:
        raise ConfigError(
            f"{p}: made by model version {doc.get('model_version')!r}, this is "
            f"{MODEL_VERSION!r}; regenerate it with liftoff-table -o"
        )
    if "grid" not in doc:
        raise ConfigError(
            f"{p}: has rows for chosen radii only, no lookup grid; make the "
            "node's table without --radius"
        )
    trailer = trailer_from_dict(doc["trailer"], name=doc["trailer"].get("name", Path(p).stem))
    g = doc["grid"]
    k = _unfloats(g["curvature_per_m"])
    f = _unfloats(g["accel_fraction"])
    return LiftoffTable(
        trailer=trailer,
        curvature_per_m=k,
        accel_fraction=f,
        left=_dir_from_doc(g["left"], k.size, f.size),
        right=_dir_from_doc(g["right"], k.size, f.size),
        model_version=doc["model_version"],
        road_bank_rad=float(doc.get("road_bank_rad", 0.0)),
    )


def _as_solution(kappa: np.ndarray, t: DirectionTable) -> LiftoffSolution:
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(
            kappa > 0, np.sqrt(t.lateral_accel_mps2 / np.where(kappa > 0, kappa, 1)), np.inf
        )
    speed = np.where(
        t.status == Status.CONVERGED, speed, np.where(t.status == Status.NO_LIFTOFF, np.inf, np.nan)
    )
    return LiftoffSolution(
        kappa,
        t.direction,
        speed,
        t.roll_rad,
        t.lateral_accel_mps2,
        t.status,
        np.zeros(kappa.shape, np.int32),
        t.swing_rad,
        t.azimuth_rad,
    )


def solution_rows(sol: LiftoffSolution) -> list[dict[str, Any]]:
    """Rows for people and tools: one dict per curvature of a solution."""
    rows = []
    name = "left" if sol.direction > 0 else "right"
    for i, k in enumerate(np.asarray(sol.curvature_per_m).ravel()):
        st = Status(int(np.ravel(sol.status)[i]))
        v = float(np.ravel(sol.speed_mps)[i])
        a = float(np.ravel(sol.lateral_accel_mps2)[i])
        psi = float(np.ravel(sol.roll_rad)[i])
        row: dict[str, Any] = {
            "radius_m": (1.0 / float(k)) if k > 0 else None,
            "curvature_per_m": float(k),
            "direction": name,
            "liftoff_speed_mps": v if math.isfinite(v) else None,
            "liftoff_speed_kmh": v * 3.6 if math.isfinite(v) else None,
            "liftoff_roll_deg": math.degrees(psi) if math.isfinite(psi) else None,
            "lateral_accel_mps2": a if math.isfinite(a) else None,
            "lateral_accel_g": a / G0 if math.isfinite(a) else None,
            "converged": st == Status.CONVERGED,
            "status": st.name.lower(),
        }
        if sol.swing_rad.shape[0]:
            row["cargos"] = [
                {
                    "swing_deg": _deg(sol.swing_rad[j].ravel()[i]),
                    "azimuth_deg": _deg(sol.azimuth_rad[j].ravel()[i]),
                }
                for j in range(sol.swing_rad.shape[0])
            ]
        rows.append(row)
    return rows


def _deg(x: float) -> float | None:
    return math.degrees(float(x)) if math.isfinite(x) else None


class _FastTable:
    """Plain-Python copies of the grids for O(1) scalar lookups (no numpy per call)."""

    __slots__ = ("accel_", "kmax", "n", "nf", "nolift", "ok", "roll", "steady", "straight")

    def __init__(self) -> None:
        self.accel_: dict[int, list[float]] = {}
        self.roll: dict[int, list[float]] = {}
        self.ok: dict[int, list[bool]] = {}
        self.nolift: dict[int, list[bool]] = {}
        self.steady: dict[int, list[list[float]]] = {}
        self.kmax = 0.0
        self.n = 0
        self.nf = 0
        self.straight = _NO_LIMITS

    @classmethod
    def of(cls, t: LiftoffTable) -> _FastTable:
        f = cls()
        f.kmax = float(t.curvature_per_m[-1])
        f.n = t.curvature_per_m.size - 1
        f.nf = t.accel_fraction.size - 1
        for d, tab in ((1, t.left), (-1, t.right)):
            conv = [int(x) == Status.CONVERGED for x in tab.status]
            nol = [int(x) == Status.NO_LIFTOFF for x in tab.status]
            f.accel_[d] = [float(x) for x in tab.lateral_accel_mps2]
            f.roll[d] = [float(x) for x in tab.roll_rad]
            f.ok[d] = [conv[i] and conv[i + 1] for i in range(f.n)]
            f.nolift[d] = [nol[i] and nol[i + 1] for i in range(f.n)]
            f.steady[d] = [[float(x) for x in row] for row in tab.steady_roll_rad]
        side = 1 if f.accel_[1][0] <= f.accel_[-1][0] else -1
        f.straight = Limits(
            math.inf,
            f.accel_[side][0],
            side * f.roll[side][0],
            0,
            True,
            int(t.side(side).status[0]) == Status.CONVERGED,
        )
        return f

    def _locate(self, kappa_abs: float) -> tuple[int, float, bool]:
        n = self.n
        x = kappa_abs / self.kmax * n
        if x >= n:
            return n - 1, 1.0, x <= n * (1 + 1e-12)
        i = int(x)
        return i, x - i, True

    def limits(self, k: float) -> Limits:
        if k == 0.0:
            return self.straight
        if not math.isfinite(k):
            return _NO_LIMITS
        side = 1 if k > 0 else -1
        ka = k if k > 0 else -k
        i, w, inside = self._locate(ka)
        aa = self.accel_[side]
        rr = self.roll[side]
        a = aa[i] + w * (aa[i + 1] - aa[i])
        psi = rr[i] + w * (rr[i + 1] - rr[i])
        if self.ok[side][i]:
            return _limits((math.sqrt(a / ka), a, side * psi, side, inside, True))
        speed = math.inf if self.nolift[side][i] else math.nan
        return _limits((speed, a, side * psi, side, inside, False))

    def accel(self, ka: float, side: int) -> float:
        i, w, _ = self._locate(ka)
        if not self.ok[side][i]:
            return math.nan
        aa = self.accel_[side]
        return aa[i] + w * (aa[i + 1] - aa[i])

    def expected_roll(self, k: float, a: float) -> float:
        if not (math.isfinite(k) and math.isfinite(a)):
            return math.nan
        if k == 0.0 and a > 0.0:
            return math.nan  # straight road with lateral acceleration: not a steady turn
        side = 1 if k >= 0 else -1
        i, w, _ = self._locate(k if k >= 0 else -k)
        aa = self.accel_[side]
        a_lift = aa[i] + w * (aa[i + 1] - aa[i])
        if not math.isfinite(a_lift) or a_lift <= 0:
            return math.nan
        nf = self.nf
        u = min(a / a_lift, MAX_ACCEL_FRACTION) / MAX_ACCEL_FRACTION * nf
        j = min(int(u), nf - 1)
        v = u - j
        g0 = self.steady[side][i]
        g1 = self.steady[side][i + 1]
        psi = (1 - w) * ((1 - v) * g0[j] + v * g0[j + 1]) + w * ((1 - v) * g1[j] + v * g1[j + 1])
        return side * psi


def curvature_grid(
    min_radius_m: float = DEFAULT_MIN_RADIUS_M, intervals: int = DEFAULT_INTERVALS
) -> np.ndarray:
    """Uniform curvature grid ``0 .. 1/min_radius_m`` with ``intervals`` steps (1/m)."""
    return np.linspace(0.0, 1.0 / min_radius_m, intervals + 1)


@overload
def build_table(
    trailer: Trailer,
    *,
    min_radius_m: float = ...,
    intervals: int = ...,
    fractions: int = ...,
    road_bank_rad: float | None = ...,
    banks_rad: None = None,
) -> LiftoffTable: ...


@overload
def build_table(
    trailer: Trailer,
    *,
    min_radius_m: float = ...,
    intervals: int = ...,
    fractions: int = ...,
    road_bank_rad: float | None = ...,
    banks_rad: Sequence[float],
) -> BankedTable: ...


def build_table(
    trailer: Trailer,
    *,
    min_radius_m: float = DEFAULT_MIN_RADIUS_M,
    intervals: int = DEFAULT_INTERVALS,
    fractions: int = DEFAULT_ACCEL_FRACTIONS,
    road_bank_rad: float | None = None,
    banks_rad: Sequence[float] | None = None,
) -> LiftoffTable | BankedTable:
    """Solve the model on the lookup grid for both directions (vectorised; ~10 ms).

    ``road_bank_rad`` solves one table on a banked road with the extended model (roll
    relative to gravity; ``0.0`` too, so that banks compare); ``banks_rad`` (a sequence of
    banks, rad) gives a :class:`~liftoff_model.banked.BankedTable` over curvature x bank.
    """
    if banks_rad is not None:
        from .banked import build_banked_table

        return build_banked_table(
            trailer, banks_rad, min_radius_m=min_radius_m, intervals=intervals, fractions=fractions
        )
    if not min_radius_m > trailer.min_radius_m:
        raise ConfigError(
            f"min radius {min_radius_m:g} m: must exceed L/2 = {trailer.min_radius_m:g} m"
        )
    road = None if road_bank_rad is None else Road(bank_rad=road_bank_rad)
    bank = 0.0 if road_bank_rad is None else road_bank_rad
    kappa = curvature_grid(min_radius_m, intervals)
    frac = np.linspace(0.0, MAX_ACCEL_FRACTION, fractions)
    tabs = []
    for side in (1, -1):
        sol = solve_liftoff(trailer, curvature_per_m=kappa, direction=side, road=road)
        a_lift = np.where(sol.converged, sol.lateral_accel_mps2, np.nan)
        acc = a_lift[:, None] * frac[None, :]
        kk = np.broadcast_to(kappa[:, None], acc.shape)
        # Start the roll at the fraction of the liftoff roll; on a bank the table's roll is
        # relative to gravity, the suspension roll psi ~ relative to the road: + bank.
        roll0 = np.where(np.isfinite(sol.roll_rad), sol.roll_rad, 0.0) + bank
        guess = roll0[:, None] * frac[None, :]
        ok = np.isfinite(acc)
        steady = np.full(acc.shape, np.nan)
        if ok.any():
            st = solve_steady(
                trailer,
                lateral_accel_mps2=acc[ok],
                curvature_per_m=kk[ok],
                direction=side,
                roll_guess_rad=guess[ok],
                road=road,
            )
            steady[ok] = np.where(st.status != Status.NOT_CONVERGED, st.roll_rad, np.nan)
        tabs.append(
            DirectionTable(
                side,
                sol.lateral_accel_mps2,
                sol.roll_rad,
                sol.status,
                sol.swing_rad,
                sol.azimuth_rad,
                steady,
            )
        )
    return LiftoffTable(trailer, kappa, frac, tabs[0], tabs[1], road_bank_rad=bank)

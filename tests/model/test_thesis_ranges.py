"""Every parameter's allowed range contains the ranges the thesis states (issue 8, defect 2).

Source: [Li2001] Appendix, "Range if changed" column, and the sweeps of chapters 4-5 (the
path radius 100-1000 m of sections 4.1.1 and 5.x).  Each range end is set with ``--set``
on the preset the thesis sweeps it on, and must load and solve.
"""

from __future__ import annotations

import numpy as np
import pytest

from liftoff_model import liftoff, load_trailer, solve_liftoff
from liftoff_model.config import CARGO_FIELDS, TRAILER_FIELDS, _ureg

#: (symbol, low, high, thesis unit, preset swept on)
THESIS_RANGES = [
    ("a", 143, 343, "in", "thesis-unloaded"),
    ("T", 62, 82, "in", "thesis-loaded"),
    ("t", -10, 10, "in", "thesis-loaded"),
    ("d", 10, 30, "in", "thesis-loaded"),
    ("h", 12, 32, "in", "thesis-loaded"),
    ("q", 19, 39, "in", "thesis-loaded"),
    ("k0", 90_000, 190_000, "in*lbf/deg", "thesis-loaded"),
    ("b", 143, 343, "in", "thesis-hung-cargo"),
    ("f", -10, 10, "in", "thesis-hung-cargo"),
    ("l", 20, 60, "in", "thesis-hung-cargo"),
    ("H", 44, 244, "in", "thesis-hung-cargo"),
    ("W_E", 100, 1000, "lbf", "thesis-hung-cargo"),
]
SPECS = {s.symbol: s for s in (*TRAILER_FIELDS, *CARGO_FIELDS)}


@pytest.mark.parametrize(("sym", "lo", "hi", "unit", "preset"), THESIS_RANGES, ids=lambda x: str(x))
def test_allowed_range_contains_the_thesis_range(
    sym: str, lo: float, hi: float, unit: str, preset: str
) -> None:
    spec = SPECS[sym]
    ureg = _ureg()
    for v in (lo, hi):
        si = ureg.Quantity(v, unit).to(spec.unit).magnitude
        assert spec.low <= si <= spec.high, f"{sym}={v} {unit} outside {spec.describe_range()}"
        tr = load_trailer(preset, [f"{sym}={v} {unit}"])
        for radius_m in (100.0, 1000.0):
            assert np.isfinite(liftoff(tr, radius_m).speed_mps), (sym, v, radius_m)


def test_the_thesis_radius_sweep_solves() -> None:
    """Sections 4.1.1 and 5: R = 100 .. 1000 m on every preset."""
    for preset in ("thesis-loaded", "thesis-unloaded", "thesis-partial", "thesis-hung-cargo"):
        sol = solve_liftoff(load_trailer(preset), radius_m=np.linspace(100.0, 1000.0, 10))
        assert np.all(np.isfinite(sol.speed_mps)), preset

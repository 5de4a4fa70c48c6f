"""Table generation speed: vectorised Newton vs a warm-started scipy fsolve per radius.

Run: ``python -m benchmarks.bench_model`` (or ``make bench``).  Both are measured in the same
run on the same machine; the ratio is what to quote (shared machines are noisy).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np
from scipy.optimize import fsolve

from liftoff_model import build_table, load_trailer, solve_liftoff
from liftoff_model.equations import residuals


def fsolve_loop(trailer, radii: np.ndarray, side: int) -> tuple[np.ndarray, np.ndarray]:
    """Baseline: scipy fsolve on (3.19), (3.20) in (v, psi) per radius, warm-started."""
    speeds = np.empty(radii.size)
    rolls = np.empty(radii.size)
    guess = np.array([math.sqrt(3.7 * radii[0]), 0.12])
    for i, r in enumerate(radii):

        def eqs(x, r=r):
            v, psi = x
            res = residuals(trailer, psi, v * v / r, 1.0 / r, side)
            return [res.roll * 1e-6, res.lift * 1e-6]

        if i:
            guess = np.array([speeds[i - 1] * math.sqrt(r / radii[i - 1]), rolls[i - 1]])
        sol = fsolve(eqs, guess, xtol=1e-12)
        speeds[i], rolls[i] = sol
    return speeds, rolls


def _best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def run(n_radii: int = 10_000, preset: str = "thesis-loaded") -> dict[str, float]:
    trailer = load_trailer(preset)
    radii = np.geomspace(15.0, 5000.0, n_radii)

    def ours() -> None:
        for side in (1, -1):
            solve_liftoff(trailer, radius_m=radii, direction=side)

    t_ours = _best(ours, 5)
    t0 = time.perf_counter()
    base = {side: fsolve_loop(trailer, radii, side) for side in (1, -1)}
    t_base = time.perf_counter() - t0
    ref = solve_liftoff(trailer, radius_m=radii, direction=1)
    agree = float(np.max(np.abs(base[1][0] / ref.speed_mps - 1)))
    t_table = _best(lambda: build_table(trailer), 7)
    t_table_hung = _best(lambda: build_table(load_trailer("thesis-hung-cargo")), 3)
    samples = [_best(lambda: build_table(trailer), 1) for _ in range(9)]
    # Beyond the rigid idealisation (liftoff_model.extended): compliant tyres, a liquid tank.
    van, tanker = load_trailer("van-loaded-real-tyres"), load_trailer("tanker-partial")
    t_table_van = _best(lambda: build_table(van), 3)
    t_table_tanker = _best(lambda: build_table(tanker), 1)
    return {
        "radii_x_directions": 2 * n_radii,
        "ours_s": t_ours,
        "fsolve_loop_s": t_base,
        "speedup": t_base / t_ours,
        "max_rel_speed_difference": agree,
        "default_table_build_ms": 1e3 * t_table,
        "default_table_build_median_ms": 1e3 * statistics.median(samples),
        "hung_cargo_table_build_ms": 1e3 * t_table_hung,
        "real_tyres_table_build_ms": 1e3 * t_table_van,
        "tanker_table_build_ms": 1e3 * t_table_tanker,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--radii", type=int, default=10_000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = run(args.radii)
    if args.json:
        print(json.dumps(res, indent=1))
        return
    print(f"liftoff solve, {res['radii_x_directions']} radius x direction points:")
    print(f"  vectorised Newton     {res['ours_s'] * 1e3:9.1f} ms")
    print(f"  fsolve per radius     {res['fsolve_loop_s'] * 1e3:9.1f} ms  (warm-started loop)")
    print(f"  speed-up              {res['speedup']:9.0f} x   (target >= 200 x)")
    print(f"  agreement             {res['max_rel_speed_difference']:.1e} (max rel. speed diff)")
    print(
        f"default node table build {res['default_table_build_ms']:.1f} ms best, "
        f"{res['default_table_build_median_ms']:.1f} ms median (target < 100 ms); "
        f"hung-cargo preset {res['hung_cargo_table_build_ms']:.1f} ms"
    )
    print(
        f"extended model tables: van-loaded-real-tyres {res['real_tyres_table_build_ms']:.0f} ms, "
        f"tanker-partial {res['tanker_table_build_ms']:.0f} ms"
    )


if __name__ == "__main__":
    main()

"""Table generation speed: vectorised Newton vs a warm-started scipy fsolve per radius, and
the lookup-table builds (flat rigid, flat compliant, curvature x bank) against the previous
extended solver.

Run: ``python -m benchmarks.bench_model`` (or ``make bench``); ``--tables`` for the table
builds only.  Everything is measured in the same run on the same machine; the ratios are what
to quote (shared machines are noisy).

The table baseline (:func:`baseline_build`) is the extended solver as it was before the
table builds were made fast: Newton on all four (three) unknowns of every point with a fresh
complex-step Jacobian at every iteration, from the flat rigid start solved again for every
bank, the banked thesis presets included; it runs on the same moment balances
(:func:`liftoff_model.equations.moment_balances`), so the ratio is the solver's alone.
Caches (reduced forms, the flat rigid start) are cleared before every timed build: each
build is a trailer seen for the first time.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np
from scipy.optimize import fsolve

from liftoff_model import Trailer, build_table, load_trailer, solve_liftoff
from liftoff_model import extended as ext
from liftoff_model import solve as slv
from liftoff_model.compliance import extended_residuals
from liftoff_model.equations import residuals
from liftoff_model.reduced import reduce_model
from liftoff_model.road import Road, rigid_bank_ratio
from liftoff_model.table import DEFAULT_ACCEL_FRACTIONS, MAX_ACCEL_FRACTION, curvature_grid

#: Seven road banks (rad), -2 % .. +8 % superelevation.
BANKS_RAD = tuple(math.atan(x) for x in (-0.02, -0.01, 0.0, 0.02, 0.04, 0.06, 0.08))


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


def _clear_caches() -> None:
    """Forget every per-trailer cache: the next build is a first build."""
    reduce_model.cache_clear()
    slv._bracket_root.cache_clear()
    slv.static_roll_rad.cache_clear()
    ext._rigid_liftoff.cache_clear()


def _old_equations(tr: Trailer, x: list, kappa, side: int, road: Road, accel):
    """The extended equations with every unknown an array (rigid directions included)."""
    a = x[3] if accel is None else accel
    res = extended_residuals(tr, x[0], x[1], x[2], a, kappa, side, road)
    eqs = [res.roll / slv._residual_scale(tr), res.compatibility, res.lateral]
    if accel is None:
        eqs.append(res.inner_load_n / tr.total_weight_n)
    return eqs, res


def _old_newton(tr: Trailer, x0: list, kappa, side: int, road: Road, accel):
    """Baseline Newton: all unknowns, a fresh complex-step Jacobian at every iteration."""
    h = 1e-30
    x = [np.array(v, dtype=float) for v in x0]
    n_u = len(x)
    done = np.zeros(x[0].shape, dtype=bool)
    limits = (0.05, 0.05, 0.05, None)
    for _ in range(60):
        act = ~done
        if not act.any():
            break
        xa = [v[act] for v in x]
        k = kappa[act]
        acc_a = None if accel is None else accel[act]
        jac = np.empty((int(act.sum()), n_u, n_u))
        f0 = np.empty((int(act.sum()), n_u))
        for j in range(n_u):
            xc = [v + (1j * h if i == j else 0.0) for i, v in enumerate(xa)]
            eqs, _ = _old_equations(tr, xc, k, side, road, acc_a)
            for i in range(n_u):
                jac[:, i, j] = np.imag(eqs[i]) / h
                f0[:, i] = np.real(eqs[i])
        with np.errstate(all="ignore"):
            step = np.linalg.solve(jac, f0[..., None])[..., 0]
        step = np.where(np.isfinite(step), step, 0.0)
        for i in range(n_u):
            lim = limits[i]
            s = np.clip(step[:, i], -lim, lim) if lim else step[:, i]
            if lim is None:
                s = np.clip(s, -0.2 * np.abs(xa[i]) - 1e-3, 0.2 * np.abs(xa[i]) + 1e-3)
            x[i][act] = xa[i] - s
            step[:, i] = s
        tol = 1e-14 * np.maximum(1.0, np.abs(np.stack(xa, axis=1)))
        done[np.flatnonzero(act)[np.all(np.abs(step) <= tol, axis=1)]] = True
    return x, done


def baseline_build(trailer: Trailer, banks_rad) -> dict[tuple[float, int], tuple]:
    """The table grid by the previous extended solver: (liftoff accel, steady psi) per node."""
    kappa = curvature_grid()
    frac = np.linspace(0.0, MAX_ACCEL_FRACTION, DEFAULT_ACCEL_FRACTIONS)
    rigid_tr = ext.rigid_counterpart(trailer)
    g = trailer.gravity_mps2
    out = {}
    for b in banks_rad:
        road = Road(bank_rad=b)
        for side in (1, -1):
            rigid = solve_liftoff(rigid_tr, curvature_per_m=kappa, direction=side)
            a0 = g * rigid_bank_ratio(rigid.lateral_accel_mps2 / g, b)
            z = np.zeros(kappa.size)
            x, _ = _old_newton(
                trailer,
                [rigid.roll_rad + trailer.lash_rad, z, z.copy(), a0],
                kappa,
                side,
                road,
                None,
            )
            acc = (x[3][:, None] * frac[None, :]).ravel()
            kk = np.repeat(kappa, frac.size)
            st = slv.solve_steady(
                rigid_tr, lateral_accel_mps2=acc, curvature_per_m=kk, direction=side
            )
            z = np.zeros(acc.size)
            xs, _ = _old_newton(trailer, [st.roll_rad, z, z.copy()], kk, side, road, acc)
            out[(b, side)] = (x[3], xs[0].reshape(kappa.size, frac.size))
    return out


def _max_rel(a: np.ndarray, b: np.ndarray, atol: float = 1e-12) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.max(np.abs(a[ok] - b[ok]) / (np.abs(b[ok]) + atol / 1e-9)))


def run_tables(repeat: int = 3) -> dict[str, float]:
    """The three table builds, cold caches, each against the previous solver (same run)."""
    from liftoff_model.extended import solve_steady_extended

    res: dict[str, float] = {}

    def cold(fn) -> float:
        def once() -> None:
            _clear_caches()
            fn()

        return _best(once, repeat)

    loaded, van = load_trailer("thesis-loaded"), load_trailer("van-loaded-real-tyres")
    res["flat_rigid_ms"] = 1e3 * cold(lambda: build_table(loaded))
    res["flat_compliant_ms"] = 1e3 * cold(lambda: build_table(van))
    res["flat_compliant_baseline_ms"] = 1e3 * cold(lambda: baseline_build(van, (0.0,)))
    for name, tr in (("rigid", loaded), ("compliant", van)):
        res[f"banked_{name}_ms"] = 1e3 * cold(lambda tr=tr: build_table(tr, banks_rad=BANKS_RAD))
        res[f"banked_{name}_warm_ms"] = 1e3 * _best(
            lambda tr=tr: build_table(tr, banks_rad=BANKS_RAD), repeat
        )
        t0 = time.perf_counter()
        base = baseline_build(tr, BANKS_RAD)
        res[f"banked_{name}_baseline_ms"] = 1e3 * (time.perf_counter() - t0)
        # Same numbers: the table's liftoff accel, and the steady psi on its own grid.
        tab = build_table(tr, banks_rad=BANKS_RAD)
        worst = 0.0
        for b, t in zip(BANKS_RAD, tab.tables, strict=True):
            for side in (1, -1):
                a_base, psi_base = base[(b, side)]
                d = t.side(side)
                worst = max(worst, _max_rel(d.lateral_accel_mps2, a_base))
                acc = d.lateral_accel_mps2[:, None] * t.accel_fraction[None, :]
                kk = np.broadcast_to(t.curvature_per_m[:, None], acc.shape)
                st = solve_steady_extended(
                    tr, lateral_accel_mps2=acc, curvature_per_m=kk, direction=side, road=Road(b)
                )
                worst = max(worst, _max_rel(st.suspension_roll_rad, psi_base))
        res[f"banked_{name}_max_rel_difference"] = worst
    return res


def print_tables(res: dict[str, float]) -> None:
    n = len(BANKS_RAD)
    print("lookup-table builds (257 curvatures x 31 steady fractions x 2 directions, cold caches):")
    print(
        f"  flat, rigid (thesis-loaded)              {res['flat_rigid_ms']:8.1f} ms"
        "   (target < 100 ms)"
    )
    print(
        f"  flat, compliant (van-loaded-real-tyres)  {res['flat_compliant_ms']:8.1f} ms"
        f"   previous solver {res['flat_compliant_baseline_ms']:8.1f} ms  "
        f"{res['flat_compliant_baseline_ms'] / res['flat_compliant_ms']:5.1f}x"
    )
    for name, label in (("rigid", "thesis-loaded"), ("compliant", "van-loaded-real-tyres")):
        ours, base = res[f"banked_{name}_ms"], res[f"banked_{name}_baseline_ms"]
        print(
            f"  {n} banks, {label:22s}      {ours:8.1f} ms   previous solver {base:8.1f} ms  "
            f"{base / ours:5.1f}x; {ours / res['flat_rigid_ms']:4.1f}x the flat rigid build; "
            f"warm caches {res[f'banked_{name}_warm_ms']:.1f} ms; "
            f"max rel. difference {res[f'banked_{name}_max_rel_difference']:.1e}"
        )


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
    ap.add_argument("--tables", action="store_true", help="only the table builds")
    args = ap.parse_args()
    if args.tables:
        tables = run_tables()
        if args.json:
            print(json.dumps(tables, indent=1))
        else:
            print_tables(tables)
        return
    res = run(args.radii)
    res.update(run_tables())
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
    print_tables(res)


if __name__ == "__main__":
    main()

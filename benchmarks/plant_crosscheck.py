"""Cross-check: the MuJoCo plant's quasi-static liftoff speed against the thesis model.

Run: ``.venv/bin/python -m benchmarks.plant_crosscheck [--quick]``

For each preset (loaded, unloaded, hung cargo), radius (100, 300, 1000 m) and direction,
the plant ramps the speed very slowly on a circle (:func:`quasi_static_liftoff_speed`) and
the model (:func:`liftoff_model.liftoff`, eqs. (3.19)-(3.20) / (5.15)-(5.17) [Li2001]) is
evaluated at the radius the plant's roll centre P actually ran on.  Two tables:

* stiff tyres (``tyre_vertical_stiffness_n_per_m=None``): the plant should agree within 1 %;
* realistic tyres, 0.9 MN/m per tyre x 4 per side: the error is the rigid model's cost of
  the idealisation (tyre compliance lowers the threshold).
"""

from __future__ import annotations

import argparse
import time

import liftoff_model as lm
from liftoff_sim.plant import PlantConfig, quasi_static_liftoff_speed

PRESETS = ("thesis-loaded", "thesis-unloaded", "thesis-hung-cargo")
RADII_M = (100.0, 300.0, 1000.0)
DIRECTIONS = ("left", "right")


def _table(config: PlantConfig, label: str, radii: tuple[float, ...]) -> float:
    print(f"\n{label}")
    print(
        f"{'preset':<18} {'R (m)':>7} {'dir':>5} {'R_P (m)':>9} {'model (m/s)':>12} "
        f"{'plant (m/s)':>12} {'error %':>8} {'wall s':>7}"
    )
    worst = 0.0
    for name in PRESETS:
        trailer = lm.load_trailer(name)
        for radius in radii:
            for direction in DIRECTIONS:
                t0 = time.perf_counter()
                res = quasi_static_liftoff_speed(trailer, radius, direction, config)
                wall = time.perf_counter() - t0
                model = lm.liftoff(trailer, res.measured_radius_m, direction)
                err = 100.0 * (res.speed_mps / model.speed_mps - 1.0)
                worst = max(worst, abs(err))
                print(
                    f"{name:<18} {radius:7.0f} {direction:>5} {res.measured_radius_m:9.2f} "
                    f"{model.speed_mps:12.4f} {res.speed_mps:12.4f} {err:8.3f} {wall:7.1f}",
                    flush=True,
                )
    print(f"max |error| {worst:.3f} %")
    return worst


def main() -> None:
    """Print both tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="R = 100 m only")
    args = ap.parse_args()
    radii = (100.0,) if args.quick else RADII_M
    _table(PlantConfig(), "Stiff tyres (rigid undercarriage as in the thesis)", radii)
    _table(
        PlantConfig.realistic(),
        "Realistic tyres: 0.9 MN/m per tyre x 4 per side (error = cost of the idealisation)",
        radii,
    )


if __name__ == "__main__":
    main()

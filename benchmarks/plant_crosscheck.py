"""Cross-check: the MuJoCo plant's quasi-static liftoff speed against the thesis model.

Run: ``.venv/bin/python -m benchmarks.plant_crosscheck [--quick]``

For each preset (loaded, unloaded, hung cargo; and the loaded box offset 0.1 m laterally),
radius (100, 300, 1000 m) and direction, the plant ramps the speed very slowly on a
circle (:func:`quasi_static_liftoff_speed`) and the model (:func:`liftoff_model.liftoff`,
eqs. (3.19)-(3.20) / (5.15)-(5.17) [Li2001]) is evaluated at the radius the plant's roll
centre P actually ran on.  Two tables:

* stiff tyres (``tyre_vertical_stiffness_n_per_m=None``): the plant should agree within 1 %;
* realistic tyres, 0.9 MN/m per tyre x 4 per side: the error is the rigid model's cost of
  the idealisation (tyre compliance lowers the threshold).

Measured (2026-12-17, mujoco 4.0.0, 1 ms step; left and right identical to the digits shown
for the mirror-symmetric presets; ~9 min on one shared core)::

    preset             R (m)  R_P (m)  model (m/s)  plant (m/s)  error %   (stiff tyres)
    thesis-loaded        100   100.64      19.2908      19.2833   -0.039
    thesis-loaded        300   300.63      33.3214      33.3568   +0.106
    thesis-loaded       1000  1000.63      60.7904      60.8730   +0.136
    thesis-unloaded      100   101.03      23.2166      23.2402   +0.102
    thesis-unloaded      300   301.02      40.0471      40.1351   +0.220
    thesis-unloaded     1000  1001.02      73.0252      73.2009   +0.241
    thesis-hung-cargo    100   100.88      21.9761      21.9864   +0.047
    thesis-hung-cargo    300   300.87      37.9329      37.9997   +0.176
    thesis-hung-cargo   1000  1000.87      69.1862      69.3269   +0.203
    loaded t=+0.1m  100 L / R   100.80 / 100.49    21.1789 / 17.1869   +0.018 / -0.090
    loaded t=+0.1m  300 L / R   300.79 / 300.49    36.5515 / 29.7111   +0.146 / +0.069
    loaded t=+0.1m 1000 L / R  1000.79 / 1000.49   66.6634 / 54.2191   +0.172 / +0.104

    realistic tyres (3.6 MN/m per side): cost of the rigid idealisation
    thesis-loaded        100 / 300 / 1000 m:  -2.74 / -2.59 / -2.56 %
    thesis-unloaded      100 / 300 / 1000 m:  -0.34 / -0.22 / -0.20 %
    thesis-hung-cargo    100 / 300 / 1000 m:  -0.48 / -0.35 / -0.32 %
    loaded t=+0.1m, left 100 / 300 / 1000 m:  -2.34 / -2.21 / -2.18 %
    loaded t=+0.1m, right                  :  -3.38 / -3.22 / -3.15 %

Sensitivity (loaded, R = 100 m, stiff): step 0.5 or 2 ms, contact time constant 2 ms, roll
damping ratio 0.15, friction 1.0 all within 0.01 % of the above; the tyre cornering
coefficient moves it by +0.24 % (4 /rad) and -0.13 % (16 /rad): the axle's slip angle sets
where P runs relative to the trailer's axis, the one geometric difference from the thesis,
which puts A and P on one circle.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import liftoff_model as lm
from liftoff_sim.plant import PlantConfig, quasi_static_liftoff_speed

PRESETS = ("thesis-loaded", "thesis-unloaded", "thesis-hung-cargo")
RADII_M = (100.0, 300.0, 1000.0)
DIRECTIONS = ("left", "right")


def _trailers() -> list[lm.Trailer]:
    """The presets, plus the loaded box offset 0.1 m to the left (thesis ``t``)."""
    out = [lm.load_trailer(name) for name in PRESETS]
    offset = dataclasses.replace(out[0], cg_lat_m=0.1, name="loaded t=+0.1m")
    return [*out, offset]


def _table(config: PlantConfig, label: str, radii: tuple[float, ...]) -> float:
    print(f"\n{label}")
    print(
        f"{'preset':<18} {'R (m)':>7} {'dir':>5} {'R_P (m)':>9} {'model (m/s)':>12} "
        f"{'plant (m/s)':>12} {'error %':>8} {'wall s':>7}"
    )
    worst = 0.0
    for trailer in _trailers():
        name = trailer.name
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

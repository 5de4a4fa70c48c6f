"""Independent MuJoCo plant of a tractor-semitrailer, to measure the warning against.

Physics the project did not derive: a multibody model (prescribed tractor, ball joint at the
fifth wheel A, cargo box and undercarriage joined by a hinge about the A-P axis with the
thesis's roll stiffness ``k0``, compliant or stiff tyres with contact normal loads and
load-proportional lateral forces, hung cargo as pendulums, banked circles) whose inner-wheel
liftoff is *measured* from the contact forces.  ``mujoco`` is imported only here (and by
tests and benchmarks); nothing here imports rclpy.

Modules: :mod:`.config` (settings, drive input), :mod:`.build` (MJCF), :mod:`.tyre`
(lateral tyre force), :mod:`.road` (banked road surfaces), :mod:`.run` (stepping,
:func:`simulate_plant`), :mod:`.truth` (loads, liftoff detection, :class:`PlantResult`),
:mod:`.steady` (:func:`quasi_static_liftoff_speed`), :mod:`.sensors` (bag-like sample
streams).  Cross-check against the thesis model: ``benchmarks/plant_crosscheck.py``
(stiff tyres within 0.25 % for the loaded, unloaded and hung-cargo presets, R = 100-1000 m,
both directions).

References
----------
[Li2001] J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis,
    University of Tennessee, Knoxville, 2001.
"""

from .config import TRUCK_TYRE_STIFFNESS_N_PER_M, TYRES_PER_SIDE, DriveInput, PlantConfig
from .run import simulate_plant, static_wheel_loads
from .sensors import plant_sensor_samples
from .steady import QuasiStaticResult, SettledRoll, quasi_static_liftoff_speed, settled_roll
from .truth import LIFTOFF_HOLD_S, PlantResult, PlantStatus, first_liftoff

__all__ = [
    "LIFTOFF_HOLD_S",
    "TRUCK_TYRE_STIFFNESS_N_PER_M",
    "TYRES_PER_SIDE",
    "DriveInput",
    "PlantConfig",
    "PlantResult",
    "PlantStatus",
    "QuasiStaticResult",
    "SettledRoll",
    "first_liftoff",
    "plant_sensor_samples",
    "quasi_static_liftoff_speed",
    "settled_roll",
    "simulate_plant",
    "static_wheel_loads",
]

"""Plant settings and drive inputs (pure data, SI units, no MuJoCo).

Frames follow REP 103: x forward, y left, z up; a left turn has a positive yaw rate and a
positive signed curvature.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Vertical stiffness of one truck tyre (N/m), the typical 0.8-1.0 MN/m of
#: /work/shared/notes/fidelity-references.md ([M], unverified; a reference to check).
TRUCK_TYRE_STIFFNESS_N_PER_M = 0.9e6
#: Tyres per side of the thesis trailer's axle group taken for the "realistic" case: a
#: tandem axle with dual tyres (2 axles x 2 tyres per side).
TYRES_PER_SIDE = 4


@dataclass(frozen=True)
class PlantConfig:
    """Settings of the MuJoCo plant.

    Parameters
    ----------
    tyre_vertical_stiffness_n_per_m
        Vertical stiffness of all tyres of one side together (N/m), or ``None`` for tyres
        as stiff as the contact solver makes them (a rigid undercarriage as in [Li2001]).
        Modelled as a spring-damper slide joint between the undercarriage and the wheel of
        each side (``stiffness`` = this value, exactly N/m); the wheel-road contact itself
        is then kept stiff (``contact_timeconst_s``).
    tyre_damping_ns_per_m
        Vertical damping of the tyres of one side (N s/m); 3e4 is a damping ratio of about
        0.1 for the loaded thesis trailer on 3.6 MN/m per side.
    friction
        Tyre-road friction coefficient, the saturation of the lateral tyre force (-).
    cornering_coefficient_per_rad
        Tyre cornering stiffness over load (1/rad), see :mod:`liftoff_sim.plant.tyre`.
    bank_rad
        Superelevation (rad): positive tilts the road down toward the centre of the curve
        (outer edge raised), for :func:`~liftoff_sim.plant.steady.quasi_static_liftoff_speed`
        and for constant-curvature drives (the road is a cone around the curve's centre).
        Banked roads want ``timestep_s = 0.0005`` (at 1 ms the banked liftoff speed is
        0.3 % low; see :meth:`liftoff_sim.plant.run.Plant.move_road`).
    timestep_s
        MuJoCo time step (s); the record period must be a multiple of it.
    record_rate_hz
        Rate of the recorded :class:`~liftoff_sim.plant.truth.PlantResult` arrays (Hz).
    roll_damping_ratio
        Damping ratio of the cargo-box roll about the A-P axis at rest (-); the hinge damping
        is ``c = 2 zeta sqrt(k0 J_n)`` with ``J_n`` the box's inertia about the A-P axis.
    cord_damping_nms_per_rad
        Viscous damping of each hung cargo's swing at S (N m s/rad); ``None`` = a damping
        ratio of 0.3 of the pendulum.
    contact_timeconst_s
        MuJoCo contact ``solref`` time constant (s), damping ratio 1; small = stiff.
    wheel_radius_m
        Radius of the (spherical) wheel of each side (m).
    imu_position_m
        IMU point relative to the fifth wheel A in the cargo-box frame (m); ``None`` = the
        box's centre of gravity ``(-a, t, h)``.
    run_after_liftoff_s
        Simulated time kept after a confirmed liftoff before stopping (s).
    """

    tyre_vertical_stiffness_n_per_m: float | None = None
    tyre_damping_ns_per_m: float = 3.0e4
    friction: float = 0.8
    cornering_coefficient_per_rad: float = 8.0
    bank_rad: float = 0.0
    timestep_s: float = 0.001
    record_rate_hz: float = 200.0
    roll_damping_ratio: float = 0.3
    cord_damping_nms_per_rad: float | None = None
    contact_timeconst_s: float = 0.004
    wheel_radius_m: float = 0.5
    imu_position_m: tuple[float, float, float] | None = None
    run_after_liftoff_s: float = 0.5

    def __post_init__(self) -> None:
        k = self.tyre_vertical_stiffness_n_per_m
        if k is not None and not k > 0:
            raise ValueError("tyre_vertical_stiffness_n_per_m must be > 0 or None")
        if not self.timestep_s > 0 or not self.contact_timeconst_s >= 2 * self.timestep_s:
            raise ValueError("need timestep_s > 0 and contact_timeconst_s >= 2 timestep_s")
        stride = 1.0 / (self.record_rate_hz * self.timestep_s)
        if abs(stride - round(stride)) > 1e-9 or round(stride) < 1:
            raise ValueError("record period must be a multiple of timestep_s")
        if not self.friction > 0:
            raise ValueError("friction must be > 0")

    @classmethod
    def realistic(cls, **changes: object) -> PlantConfig:
        """Compliant tyres: 0.9 MN/m per tyre x 4 tyres per side (tandem, duals)."""
        base: dict[str, object] = {
            "tyre_vertical_stiffness_n_per_m": TRUCK_TYRE_STIFFNESS_N_PER_M * TYRES_PER_SIDE
        }
        base.update(changes)
        return cls(**base)  # type: ignore[arg-type]

    @property
    def record_stride(self) -> int:
        """Simulation steps per recorded sample."""
        return round(1.0 / (self.record_rate_hz * self.timestep_s))


Curve = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class DriveInput:
    """Prescribed tractor motion: the fifth wheel A's path and speed.

    Parameters
    ----------
    curvature_per_m
        Signed curvature of A's path as a function of A's distance travelled ``s`` (m), > 0
        turning left; vectorised (array in, array out).
    speed_mps
        A's speed as a function of time ``t`` (s), >= 0; vectorised.
    duration_s
        Length of the drive (s).
    settle_s
        Time at rest before ``t = 0`` on which contacts and springs settle (not recorded).
        The drive starts with the trailer straight behind the tractor, or, if the path starts
        curved, in the zero-slip steady pose on that curvature.
    bank_rad
        Optional road bank (superelevation) as a function of A's distance ``s`` (rad);
        positive lowers the road's left edge (favourable in a left turn, adverse in a right
        turn); the road's centreline is A's path.  ``None`` = level (or
        :attr:`PlantConfig.bank_rad` for a constant-radius turn).  Use a 0.5 ms step.
    """

    curvature_per_m: Curve
    speed_mps: Curve
    duration_s: float
    settle_s: float = 1.0
    bank_rad: Curve | None = None

    @classmethod
    def from_samples(
        cls,
        distance_m: np.ndarray,
        curvature_per_m: np.ndarray,
        time_s: np.ndarray,
        speed_mps: np.ndarray,
        settle_s: float = 1.0,
    ) -> DriveInput:
        """Piecewise-linear curvature of distance and speed of time from sampled arrays.

        ``time_s`` must start at 0 and increase; the drive lasts until its last sample.
        Beyond the samples the end values are held.
        """
        s_k = np.asarray(distance_m, float)
        k_k = np.asarray(curvature_per_m, float)
        t_v = np.asarray(time_s, float)
        v_v = np.asarray(speed_mps, float)
        if t_v.size < 2 or t_v[0] != 0.0 or np.any(np.diff(t_v) <= 0):
            raise ValueError("time_s must start at 0 and increase")
        if s_k.size < 1 or np.any(np.diff(s_k) <= 0):
            raise ValueError("distance_m must increase")

        def kappa(s: np.ndarray) -> np.ndarray:
            return np.interp(s, s_k, k_k)

        def speed(t: np.ndarray) -> np.ndarray:
            return np.interp(t, t_v, v_v)

        return cls(kappa, speed, float(t_v[-1]), settle_s)

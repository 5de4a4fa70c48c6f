"""Trailer description in SI units: the parameters of the two-rigid-body model of [Li2001].

Every length is measured in the thesis's frames (Fig 3.4 and Fig 5.3 in [Li2001]):
``(U1, U2, U3)`` = (forward, left, up) fixed to the undercarriage, origin at the rear
roll centre P; the cargo-box body frame ``(u1, u2, u3)`` coincides with it when upright.

References
----------
[Li2001] J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis,
    University of Tennessee, Knoxville, 2001.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .liquid import Tank

#: Standard gravity (m/s^2), the thesis's ``g`` in eq. (3.23).
STANDARD_GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class HungCargo:
    """A point-mass cargo hanging on a cord from the cargo-box ceiling (chapter 5 in [Li2001]).

    Parameters
    ----------
    weight_n
        Weight of the hung cargo, ``W_E`` (N).
    long_pos_m
        Longitudinal distance from the fifth wheel A back to the hanging point S, ``b`` (m).
    lat_pos_m
        Lateral position of S, positive to the left, ``f`` (m).
    cord_length_m
        Length from S to the cargo's centre of gravity E, ``l`` (m).
    height_m
        Height of S over the fifth wheel (the cargo-box height), ``H`` (m).
    """

    weight_n: float
    long_pos_m: float
    lat_pos_m: float
    cord_length_m: float
    height_m: float


@dataclass(frozen=True)
class Trailer:
    """Geometry, stiffness and mass properties of a semi-trailer (Appendix of [Li2001]).

    Parameters
    ----------
    kingpin_to_roll_centre_m
        Horizontal distance from the fifth wheel A to the rear roll centre P, ``L`` (m).
    cg_long_m
        Distance from A back to the cargo-box centre of gravity C, ``a`` (m).
    track_width_m
        Trailer axle track width, ``T`` (m).
    cg_lat_m
        Lateral position of C, positive to the left, ``t`` (m).
    fifth_wheel_over_roll_centre_m
        Height of A over P, ``d`` (m).
    roll_centre_over_undercarriage_cg_m
        Height of P over the undercarriage centre of gravity Q, ``p`` (m).
    cg_height_m
        Height of C over the fifth wheel A, ``h`` (m).
    roll_centre_height_m
        Height of P over the ground, ``q`` (m).
    roll_stiffness_nm_per_rad
        Trailer axle roll stiffness, ``k0`` (N m/rad), eq. (3.24).
    box_weight_n
        Cargo-box weight including fixed cargo, ``W_C`` (N).
    undercarriage_weight_n
        Undercarriage weight, ``W_U`` (``W_Q`` in the Appendix) (N).
    box_inertia_kgm2
        Inertia tensor of the cargo box about C in its body frame before roll, ``I_C^0``
        (3x3, kg m^2), eq. (3.26); rows ``(I_C11, I_C12, I_C13), ...``.
    undercarriage_inertia_kgm2
        ``(I_Q11, I_Q22, I_Q33, I_Q13)`` of the undercarriage about Q (kg m^2), eq. (3.25).
    hung_cargos
        Cargos hanging from the ceiling (chapter 5 and section 7.1 in [Li2001]).
    gravity_mps2
        Gravitational acceleration ``g`` (m/s^2), eq. (3.23).
    name
        Human-readable label (preset name or file).
    tyre_vertical_stiffness_npm
        Vertical stiffness of the rear axle group's tyres on one side, ``k_t`` (N/m);
        ``inf`` = rigid tyres, the thesis's idealisation (see :mod:`liftoff_model.compliance`).
    tyre_lateral_stiffness_npm
        Lateral stiffness of the rear axle group's tyres on one side at the static load,
        ``k_y`` (N/m); ``inf`` = rigid.
    tyre_crown_radius_m
        Radius of the rear tyres' cross-section at the tread, ``r_c`` (m): as the tyres roll
        by ``phi_t`` the contact points move outward by ``r_c sin(phi_t)`` (the contact stays
        under the crown's centre); 0 = a flat (thin-disc) contact that stays in the wheel
        plane, the wheel radius for a round (spherical) wheel.  No effect on rigid tyres.
    suspension_lash_rad
        Free roll of the cargo box about the A-P axis before the roll spring engages (rad).
    fifth_wheel_lash_rad
        Fifth-wheel free play (rad); A transmits no roll moment in [Li2001], so it acts as an
        extra free roll of the box about the A-P axis, added to ``suspension_lash_rad``.
    tanks
        Partly filled liquid tanks on the cargo box (:mod:`liftoff_model.liquid`).
    """

    kingpin_to_roll_centre_m: float
    cg_long_m: float
    track_width_m: float
    cg_lat_m: float
    fifth_wheel_over_roll_centre_m: float
    roll_centre_over_undercarriage_cg_m: float
    cg_height_m: float
    roll_centre_height_m: float
    roll_stiffness_nm_per_rad: float
    box_weight_n: float
    undercarriage_weight_n: float
    box_inertia_kgm2: tuple[tuple[float, float, float], ...]
    undercarriage_inertia_kgm2: tuple[float, float, float, float]
    hung_cargos: tuple[HungCargo, ...] = field(default_factory=tuple)
    gravity_mps2: float = STANDARD_GRAVITY_MPS2
    name: str = "custom"
    tyre_vertical_stiffness_npm: float = math.inf
    tyre_lateral_stiffness_npm: float = math.inf
    tyre_crown_radius_m: float = 0.0
    suspension_lash_rad: float = 0.0
    fifth_wheel_lash_rad: float = 0.0
    tanks: tuple[Tank, ...] = field(default_factory=tuple)

    # -- derived quantities -------------------------------------------------------------
    @property
    def box_mass_kg(self) -> float:
        """Cargo-box mass ``m_C = W_C / g`` (kg)."""
        return self.box_weight_n / self.gravity_mps2

    @property
    def idealised(self) -> bool:
        """True for the thesis's idealisation: rigid tyres, no lash, no liquid cargo."""
        return (
            math.isinf(self.tyre_vertical_stiffness_npm)
            and math.isinf(self.tyre_lateral_stiffness_npm)
            and self.suspension_lash_rad == 0.0
            and self.fifth_wheel_lash_rad == 0.0
            and not self.tanks
        )

    @property
    def lash_rad(self) -> float:
        """Total free roll of the box before the roll spring engages (rad)."""
        return self.suspension_lash_rad + self.fifth_wheel_lash_rad

    @property
    def undercarriage_mass_kg(self) -> float:
        """Undercarriage mass ``m_U = W_U / g`` (kg)."""
        return self.undercarriage_weight_n / self.gravity_mps2

    @property
    def roll_axis(self) -> tuple[float, float, float]:
        """Unit vector of the roll axis from P to A in ``(U1, U2, U3)``, eq. (3.26).

        The thesis writes the roll as ``R_u2(-(90 - delta))^T R_u1(psi) R_u2(-(90 - delta))``,
        i.e. a rotation about ``(sin delta, 0, cos delta)``; with the axis through P and A this
        is ``(L, 0, d) / |AP|``.
        """
        length = math.hypot(self.kingpin_to_roll_centre_m, self.fifth_wheel_over_roll_centre_m)
        return (
            self.kingpin_to_roll_centre_m / length,
            0.0,
            self.fifth_wheel_over_roll_centre_m / length,
        )

    @property
    def roll_axis_inclination_rad(self) -> float:
        """Inclination of the A-P axis above the horizontal, ``90 deg - delta`` (rad)."""
        return math.atan2(self.fifth_wheel_over_roll_centre_m, self.kingpin_to_roll_centre_m)

    @property
    def min_radius_m(self) -> float:
        """Smallest path radius the geometry admits, ``L / 2`` (m), eq. (3.29)."""
        return 0.5 * self.kingpin_to_roll_centre_m

    @property
    def total_weight_n(self) -> float:
        """Weight of box, undercarriage and hung cargos (N)."""
        return (
            self.box_weight_n
            + self.undercarriage_weight_n
            + sum(c.weight_n for c in self.hung_cargos)
            + sum(k.liquid_weight_n for k in self.tanks)
        )

    def box_inertia_matrix(self) -> np.ndarray:
        """``I_C^0`` as a 3x3 array (kg m^2)."""
        return np.array(self.box_inertia_kgm2, dtype=float)

    def mirrored(self) -> Trailer:
        """The mirror image in the ``U1-U3`` plane (left and right swapped).

        A right turn of this trailer is physically a left turn of its mirror image: lateral
        offsets ``t`` and ``f`` and the products of inertia ``I_C12``, ``I_C23`` change sign.
        Used only to test the two-direction solver, never to compute a right turn.
        """
        i = self.box_inertia_matrix()
        flip = np.diag([1.0, -1.0, 1.0])
        im = flip @ i @ flip
        return replace(
            self,
            cg_lat_m=-self.cg_lat_m,
            box_inertia_kgm2=tuple((float(r[0]), float(r[1]), float(r[2])) for r in im),
            hung_cargos=tuple(replace(c, lat_pos_m=-c.lat_pos_m) for c in self.hung_cargos),
            tanks=tuple(replace(k, lat_pos_m=-k.lat_pos_m) for k in self.tanks),
            name=f"{self.name} (mirrored)",
        )

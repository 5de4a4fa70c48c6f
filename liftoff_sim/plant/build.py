"""The MuJoCo model of the tractor-semitrailer (MJCF text built from a :class:`Trailer`).

Kinematic tree (all frames REP 103, SI units):

``tractor``
    The fifth wheel A, moved in the road plane by two world-axis slide joints with a huge
    armature (1e9 kg); :mod:`.run` applies ``armature * (prescribed acceleration + PD)`` so
    that A follows the path within 0.2 mm (measured) whatever the trailer's reaction.
    A has no yaw joint: the ball joint at A transmits no moment, so the tractor's own yaw is
    irrelevant to the trailer and is reported as the path heading.
``box``
    The cargo box (weight ``W_C``, inertia ``I_C^0`` about ``C = A + (-a, t, h)``, eq. (3.26)
    [Li2001]), body frame at A aligned with the thesis's ``(u1, u2, u3)``; joined to the
    tractor by a ball joint at A (the fifth wheel).
``undercarriage``
    Body frame at the roll centre ``P = A + (-L, 0, -d)``, centre of gravity
    ``Q = P + (0, 0, -p)`` (weight ``W_U`` incl. the wheels, ``I_Q`` eq. (3.25)); joined to the
    box by a hinge about the A-P axis ``n = (L, 0, d)/|AP|`` through P with the roll stiffness
    ``k0`` of eq. (3.24) as joint stiffness and a viscous damping (see :func:`roll_damping`).
``wheel_left`` / ``wheel_right``
    One spherical wheel per side under P, at ``y = +-T/2``, contact point ``q`` below P;
    with compliant tyres a vertical slide joint with the per-side tyre stiffness (N/m) and
    damping (N s/m) as joint ``stiffness``/``damping``, spring length chosen so that P is at
    height ``q`` under the static load (the thesis's geometry at rest).  The MuJoCo contact
    is frictionless (``condim=1``, the normal load only); the tyre's lateral force is applied
    at the contact point by :mod:`.tyre` from that contact's normal load and slip (a
    free-rolling wheel: no longitudinal force, so no spin joint is needed).  The axle's
    lateral force and its off-tracking are therefore the contacts' (P is not put on a
    circle).  Why not MuJoCo's Coulomb friction: it splits the (statically indeterminate)
    lateral force about equally between two sticking contacts, so the lightly loaded inner
    tyre saturates (``|F| = mu N``) well before liftoff and stick-slips; measured on the
    loaded preset at R = 100 m, the inner load chattered by +-4 kN from ``a_y ~ 3.0 m/s^2``
    and a 50 ms zero-load dip came at 0.95 of the model's liftoff ``a_y`` (speed -2.5 %).
``cargo<i>``
    Each hung cargo of chapter 5: a point mass ``W_E`` at the end of a cord of length ``l``
    from ``S = A + (-b, f, H)``, a ball joint at S with a viscous damping.

Tyre stiffness mapping: the slide joint's ``stiffness`` is exactly the per-side vertical
stiffness in N/m (MuJoCo joint springs are ``-k (q - q_ref)`` in joint units, here metres);
the contact in series with it is made stiff with ``solref = (contact_timeconst_s, 1)``
(default 4 ms: static penetration ~0.1 mm, i.e. > 1e9 N/m equivalent), so the series
stiffness equals the tyre's within 0.3 %.  With ``tyre_vertical_stiffness_n_per_m=None``
there is no slide joint: the tyres are the stiff contact alone.

Road: the plane ``z = 0``, or for a banked road a mocap plane that :mod:`.run` re-poses
every step tangent to the surface along the cross-section through P (:mod:`.road`).
"""

from __future__ import annotations

import math

import numpy as np

from liftoff_model import Trailer

from .config import PlantConfig

#: Armature of the tractor's slide joints (kg): makes A's motion effectively prescribed.
TRACTOR_ARMATURE_KG = 1.0e9
#: Mass of each side's lumped wheel set (kg), taken out of the undercarriage's mass.
WHEEL_MASS_KG = 40.0
#: Damping ratio of a hung cargo's swing when no cord damping is given (-).
CORD_DAMPING_RATIO = 0.3


def _f(v: float) -> str:
    return f"{v:.12g}"


def _vec(v: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(_f(float(x)) for x in v)


def box_inertia_about_axis(trailer: Trailer) -> float:
    """Inertia of the cargo box about the A-P axis, ``J_n = n . I_A n`` (kg m^2).

    ``I_A = I_C + m_C (|r|^2 1 - r r^T)`` with ``r = r_AC^0 = (-a, t, h)`` (parallel axes).
    """
    n = np.array(trailer.roll_axis)
    r = np.array([-trailer.cg_long_m, trailer.cg_lat_m, trailer.cg_height_m])
    i_a = trailer.box_inertia_matrix() + trailer.box_mass_kg * (
        np.dot(r, r) * np.eye(3) - np.outer(r, r)
    )
    return float(n @ i_a @ n)


def roll_damping(trailer: Trailer, config: PlantConfig) -> float:
    """Viscous damping of the A-P hinge, ``c = 2 zeta sqrt(k0 J_n)`` (N m s/rad)."""
    return (
        2.0
        * config.roll_damping_ratio
        * math.sqrt(trailer.roll_stiffness_nm_per_rad * box_inertia_about_axis(trailer))
    )


def static_rear_side_load_n(trailer: Trailer) -> float:
    """Rigid-model static load per wheel side, ``(W_C a + sum W_E b) / (2 L) + W_U / 2`` (N)."""
    L = trailer.kingpin_to_roll_centre_m
    moment = trailer.box_weight_n * trailer.cg_long_m
    moment += sum(c.weight_n * c.long_pos_m for c in trailer.hung_cargos)
    return 0.5 * (moment / L + trailer.undercarriage_weight_n)


def _full_inertia(i: np.ndarray) -> str:
    return _vec((i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]))


def build_mjcf(trailer: Trailer, config: PlantConfig, moving_road: bool = False) -> str:
    """MJCF text of the plant for ``trailer`` (see the module docstring).

    ``moving_road``: the road is a mocap plane re-posed every step (banked roads,
    :mod:`.road`) instead of the static plane ``z = 0``.
    """
    tr = trailer
    L, d, q, p = (
        tr.kingpin_to_roll_centre_m,
        tr.fifth_wheel_over_roll_centre_m,
        tr.roll_centre_height_m,
        tr.roll_centre_over_undercarriage_cg_m,
    )
    half_t = 0.5 * tr.track_width_m
    rw = config.wheel_radius_m
    g = tr.gravity_mps2
    k_tyre = config.tyre_vertical_stiffness_n_per_m
    tau = config.contact_timeconst_s

    # Undercarriage body without the two wheel sets, combined CG kept at Q.
    m_u = tr.undercarriage_mass_kg
    m_w = min(WHEEL_MASS_KG, 0.1 * m_u)
    m_body = m_u - 2 * m_w
    z_wheel = rw - q  # wheel centre relative to P at the static load
    z_body = (m_u * (-p) - 2 * m_w * z_wheel) / m_body
    iq11, iq22, iq33, iq13 = tr.undercarriage_inertia_kgm2
    i_u = np.array([[iq11, 0.0, iq13], [0.0, iq22, 0.0], [iq13, 0.0, iq33]])
    i_w = 0.4 * m_w * rw * rw

    n = np.array(tr.roll_axis)
    c_roll = roll_damping(tr, config)

    def wheel(side_name: str, y: float) -> str:
        if k_tyre is None:
            slide = ""
            z0 = z_wheel
        else:
            # Spring unstretched where the static load compresses it back to z_wheel.
            deflection = (static_rear_side_load_n(tr) - m_w * g) / k_tyre
            z0 = z_wheel - deflection
            slide = (
                f'<joint name="tyre_{side_name}" type="slide" axis="0 0 1" '
                f'stiffness="{_f(k_tyre)}" damping="{_f(config.tyre_damping_ns_per_m)}"/>'
            )
        return (
            f'<body name="wheel_{side_name}" pos="0 {_f(y)} {_f(z0)}">'
            f"{slide}"
            f'<inertial pos="0 0 0" mass="{_f(m_w)}" diaginertia="{_vec((i_w, i_w, i_w))}"/>'
            f'<geom name="tyre_{side_name}" class="tyre" type="sphere" size="{_f(rw)}"/>'
            "</body>"
        )

    cargos = []
    for j, c in enumerate(tr.hung_cargos):
        m_e = c.weight_n / g
        l_c = c.cord_length_m
        c_cord = config.cord_damping_nms_per_rad
        if c_cord is None:
            c_cord = 2.0 * CORD_DAMPING_RATIO * m_e * l_c * l_c * math.sqrt(g / l_c)
        i_e = 0.4 * m_e * 0.25**2
        cargos.append(
            f'<body name="cargo{j}" pos="{_vec((-c.long_pos_m, c.lat_pos_m, c.height_m))}">'
            f'<joint name="cord{j}" type="ball" damping="{_f(c_cord)}"/>'
            f'<inertial pos="0 0 {_f(-l_c)}" mass="{_f(m_e)}" '
            f'diaginertia="{_vec((i_e, i_e, i_e))}"/>'
            f'<geom class="visual" type="capsule" fromto="0 0 0 0 0 {_f(-l_c)}" size="0.02"/>'
            "</body>"
        )

    imu = (
        (-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m)
        if config.imu_position_m is None
        else config.imu_position_m
    )
    road = (
        '<geom name="road" class="road" type="plane" size="0 0 1"/>'
        if not moving_road
        else '<body name="road" mocap="true"><geom name="road" class="road" type="plane" '
        'size="0 0 1"/></body>'
    )
    r_ac0 = (-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m)
    return f"""<mujoco model="tractor-semitrailer {tr.name}">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_f(config.timestep_s)}" gravity="0 0 {_f(-g)}" integrator="implicitfast"
          cone="elliptic" impratio="1"/>
  <size memory="64M"/>
  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="road">
      <geom contype="1" conaffinity="0" condim="1" solref="{_f(tau)} 1"/>
    </default>
    <default class="tyre">
      <geom contype="0" conaffinity="1" condim="1" solref="{_f(tau)} 1"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <worldbody>
    {road}
    <body name="tractor" pos="0 0 0">
      <joint name="tractor_x" type="slide" axis="1 0 0" armature="{_f(TRACTOR_ARMATURE_KG)}"/>
      <joint name="tractor_y" type="slide" axis="0 1 0" armature="{_f(TRACTOR_ARMATURE_KG)}"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="box" pos="0 0 0">
        <joint name="fifth_wheel" type="ball"/>
        <inertial pos="{_vec(r_ac0)}" mass="{_f(tr.box_mass_kg)}"
                  fullinertia="{_full_inertia(tr.box_inertia_matrix())}"/>
        <geom class="visual" type="box" pos="{_f(-0.5 * L)} 0 {_f(tr.cg_height_m)}"
              size="{_f(0.6 * L)} {_f(half_t + 0.3)} 0.1"/>
        <site name="imu" pos="{_vec(imu)}"/>
        {"".join(cargos)}
        <body name="undercarriage" pos="{_f(-L)} 0 {_f(-d)}">
          <joint name="roll" type="hinge" axis="{_vec(n)}"
                 stiffness="{_f(tr.roll_stiffness_nm_per_rad)}" damping="{_f(c_roll)}"/>
          <inertial pos="0 0 {_f(z_body)}" mass="{_f(m_body)}" fullinertia="{_full_inertia(i_u)}"/>
          {wheel("left", half_t)}
          {wheel("right", -half_t)}
        </body>
      </body>
    </body>
  </worldbody>
  <sensor>
    <accelerometer name="imu_accel" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>
  </sensor>
</mujoco>
"""

"""Lateral tyre force at each wheel's contact point: load-proportional, slip-angle driven.

Each side's lateral force acts at its MuJoCo contact point, along the wheel's axle direction
projected onto the contact plane, with the magnitude

    ``F = -mu N tanh(c_alpha alpha / mu)``,  ``alpha = v_lat / max(|v_x|, v_floor)``,

``N`` the contact's normal load (from ``mj_contactForce``), ``v_lat``/``v_x`` the contact
point's velocity across/along the wheel, ``c_alpha`` the cornering coefficient (cornering
stiffness over load, 1/rad) and ``mu`` the friction coefficient (the saturation).  This is
the textbook linear-then-saturating tyre with cornering stiffness proportional to load: the
two sides of a rigid axle run at one slip angle, so their lateral forces split in proportion
to their loads, and the inner tyre's force vanishes smoothly as its load does.  No force
acts along the wheel (free rolling, no rolling resistance).  Lateral forces at the contacts
along the axle line have no moment about the outer contact line A-B, so they do not enter
the liftoff condition (3.19) [Li2001]; they set the trailer's slip and off-tracking.

The force is explicit (computed from the previous step's contact forces and the current
velocities); its damping ``mu N c_alpha / v_floor`` over the axle's effective mass is well
inside the step's stability limit for the presets at 1 ms.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

#: Cornering coefficient of a truck tyre, cornering stiffness / load (1/rad): about 0.14
#: per degree ([M], typical values 0.1-0.2 /deg; a reference to check).
CORNERING_COEFFICIENT_PER_RAD = 8.0
#: Speed below which the slip angle is taken as ``v_lat / v_floor`` (m/s).
SLIP_SPEED_FLOOR_MPS = 1.0


def apply_tyre_forces(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    wheel_geoms: tuple[int, int],
    wheel_bodies: tuple[int, int],
    axle_body: int,
    friction: float,
    qfrc: np.ndarray,
    cornering_per_rad: float = CORNERING_COEFFICIENT_PER_RAD,
) -> None:
    """Add the lateral tyre forces of the current contacts to ``qfrc`` (generalised forces)."""
    rot = data.xmat[axle_body].reshape(3, 3)
    fwd, lat_axis = rot[:, 0], rot[:, 1]
    f6 = np.zeros(6)
    vel = np.zeros(6)
    zero = np.zeros(3)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.geom1 in wheel_geoms:
            geom = con.geom1
        elif con.geom2 in wheel_geoms:
            geom = con.geom2
        else:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        normal_load = f6[0]
        if normal_load <= 0.0:
            continue
        body = wheel_bodies[wheel_geoms.index(geom)]
        nrm = con.frame[:3]
        lat = lat_axis - np.dot(lat_axis, nrm) * nrm
        lat /= np.linalg.norm(lat)
        lon = fwd - np.dot(fwd, nrm) * nrm
        lon /= np.linalg.norm(lon)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, body, vel, 0)
        v_pt = vel[3:] + np.cross(vel[:3], con.pos - data.xpos[body])
        alpha = float(np.dot(v_pt, lat)) / max(abs(float(np.dot(v_pt, lon))), SLIP_SPEED_FLOOR_MPS)
        force = -friction * normal_load * math.tanh(cornering_per_rad * alpha / friction) * lat
        mujoco.mj_applyFT(model, data, force, zero, con.pos, body, qfrc)

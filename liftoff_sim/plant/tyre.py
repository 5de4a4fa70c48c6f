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


class TyreForces:
    """Lateral tyre forces on the two wheel bodies, written to ``xfrc_applied`` each step."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        wheel_geoms: tuple[int, int],
        wheel_bodies: tuple[int, int],
        axle_body: int,
        friction: float,
        cornering_per_rad: float = CORNERING_COEFFICIENT_PER_RAD,
    ):
        self.model, self.data = model, data
        self.wheel_geoms, self.wheel_bodies, self.axle = wheel_geoms, wheel_bodies, axle_body
        self.friction, self.cornering = friction, cornering_per_rad
        # Views of fixed-size MjData buffers (the efc and contact arrays are re-read).
        self.xpos, self.xipos, self.xmat = data.xpos, data.xipos, data.xmat
        self.xfrc = data.xfrc_applied
        self.cvel = np.zeros(6)

    def apply(self) -> None:
        """Set the wheel bodies' ``xfrc_applied`` from the current contacts and velocities.

        Normal loads are the frictionless (``condim=1``) contacts' constraint forces
        ``efc_force[efc_address]``, what ``mj_contactForce`` returns for them.
        """
        data, xfrc = self.data, self.xfrc
        wheel_geoms, wheel_bodies = self.wheel_geoms, self.wheel_bodies
        xfrc[wheel_bodies[0]] = 0.0
        xfrc[wheel_bodies[1]] = 0.0
        if data.ncon == 0:
            return
        con = data.contact
        geoms = con.geom.tolist()
        efc = con.efc_address.tolist()
        frames = con.frame.tolist()
        points = con.pos.tolist()
        efc_force = data.efc_force
        rot = self.xmat[self.axle].tolist()
        fx, fy, fz = rot[0], rot[3], rot[6]  # forward axis (world)
        lx, ly, lz = rot[1], rot[4], rot[7]  # axle (left) axis (world)
        vel = self.cvel
        mu, c_alpha = self.friction, self.cornering
        for i, (g1, g2) in enumerate(geoms):
            if g1 in wheel_geoms:
                body = wheel_bodies[wheel_geoms.index(g1)]
            elif g2 in wheel_geoms:
                body = wheel_bodies[wheel_geoms.index(g2)]
            else:
                continue
            n_load = float(efc_force[efc[i]]) if efc[i] >= 0 else 0.0
            if n_load <= 0.0:
                continue
            nx, ny, nz = frames[i][:3]
            # Axle and forward directions projected onto the contact plane.
            dl = lx * nx + ly * ny + lz * nz
            ax_, ay_, az_ = lx - dl * nx, ly - dl * ny, lz - dl * nz
            inv = 1.0 / math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
            ax_, ay_, az_ = ax_ * inv, ay_ * inv, az_ * inv
            df = fx * nx + fy * ny + fz * nz
            bx, by, bz = fx - df * nx, fy - df * ny, fz - df * nz
            # Velocity of the wheel's material point at the contact.
            mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_XBODY, body, vel, 0)
            px, py, pz = points[i]
            ox, oy, oz = self.xpos[body].tolist()
            rx, ry, rz = px - ox, py - oy, pz - oz
            wx, wy, wz, vx, vy, vz = vel.tolist()
            vx += wy * rz - wz * ry
            vy += wz * rx - wx * rz
            vz += wx * ry - wy * rx
            v_lat = vx * ax_ + vy * ay_ + vz * az_
            v_lon = abs(vx * bx + vy * by + vz * bz) / math.sqrt(bx * bx + by * by + bz * bz)
            alpha = v_lat / max(v_lon, SLIP_SPEED_FLOOR_MPS)
            mag = -mu * n_load * math.tanh(c_alpha * alpha / mu)
            fxw, fyw, fzw = mag * ax_, mag * ay_, mag * az_
            # Force at the contact point = force at the centre of mass plus a torque.
            cx, cy, cz = self.xipos[body].tolist()
            sx, sy, sz = px - cx, py - cy, pz - cz
            row = xfrc[body]
            row[0] += fxw
            row[1] += fyw
            row[2] += fzw
            row[3] += sy * fzw - sz * fyw
            row[4] += sz * fxw - sx * fzw
            row[5] += sx * fyw - sy * fxw

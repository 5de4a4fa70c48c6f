"""Stepping the plant: the prescribed tractor, settling, recording (see :func:`simulate_plant`).

The tractor is the fifth wheel A moved along a planar path: :func:`path_arrays` integrates
the path (curvature of distance) and the speed (of time) on the step grid, exactly for
piecewise-constant curvature; each step applies ``armature * (a + kv (v_ref - v) +
kp (x_ref - x))`` to A's two slide joints (huge armature: prescribed motion).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from liftoff_model import Trailer

from .build import (
    TRACTOR_ARMATURE_KG,
    WHEEL_MASS_KG,
    build_mjcf,
    static_rear_side_load_n,
)
from .config import DriveInput, PlantConfig
from .road import BankedPathRoad, ConeRoad, Road
from .truth import PlantResult, PlantStatus, liftoff_summary, wheel_normal_loads
from .tyre import TyreForces

#: Tracking gains of the prescribed tractor (1/s^2, 1/s): critically damped at 20 rad/s.
KP_PER_S2 = 400.0
KV_PER_S = 40.0


@dataclass(frozen=True)
class PathArrays:
    """A's prescribed motion on the step grid (index 0 = t 0)."""

    t: np.ndarray
    s: np.ndarray
    v: np.ndarray
    kappa: np.ndarray
    heading: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    ax: np.ndarray
    ay: np.ndarray


def path_arrays(drive: DriveInput, dt: float, x0: float = 0.0, y0: float = 0.0) -> PathArrays:
    """Integrate A's path and speed on the grid ``t = 0, dt, ..., duration``.

    Distance by the trapezoid rule; heading and position per step as a circular arc with
    the step's mean curvature (exact for constant curvature); acceleration
    ``dv/dt`` along and ``v^2 kappa`` across the heading.
    """
    n = max(1, round(drive.duration_s / dt))
    t = np.arange(n + 1) * dt
    v = np.asarray(drive.speed_mps(t), float) * np.ones(t.shape)
    if np.any(v < 0) or not np.all(np.isfinite(v)):
        raise ValueError("speed must be finite and >= 0")
    vdot = np.gradient(v, dt)
    ds = 0.5 * (v[1:] + v[:-1]) * dt
    s = np.concatenate(([0.0], np.cumsum(ds)))
    kappa = np.asarray(drive.curvature_per_m(s), float) * np.ones(t.shape)
    dpsi = 0.5 * (kappa[1:] + kappa[:-1]) * ds
    heading = np.concatenate(([0.0], np.cumsum(dpsi)))
    mid = heading[:-1] + 0.5 * dpsi
    chord = ds * np.sinc(dpsi / (2 * np.pi))  # 2 sin(dpsi/2)/dpsi * ds
    x = x0 + np.concatenate(([0.0], np.cumsum(chord * np.cos(mid))))
    y = y0 + np.concatenate(([0.0], np.cumsum(chord * np.sin(mid))))
    c, sn = np.cos(heading), np.sin(heading)
    lat = v * v * kappa
    return PathArrays(
        t, s, v, kappa, heading, x, y, v * c, v * sn, vdot * c - lat * sn, vdot * sn + lat * c
    )


def _quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, p, q)
    return out


def _axis_quat(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_axisAngle2Quat(out, np.array(axis, float), angle)
    return out


class Plant:
    """A compiled plant with its indices (one MuJoCo model and data)."""

    def __init__(self, trailer: Trailer, config: PlantConfig, road: Road | None = None):
        self.trailer = trailer
        self.config = config
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(trailer, config, road is not None))
        self.data = mujoco.MjData(self.model)
        m = self.model

        def jnt(name: str) -> int:
            return int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name))

        def body(name: str) -> int:
            return int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name))

        self.qx = int(m.jnt_qposadr[jnt("tractor_x")])
        self.dx = int(m.jnt_dofadr[jnt("tractor_x")])
        self.q_ball = int(m.jnt_qposadr[jnt("fifth_wheel")])
        self.d_ball = int(m.jnt_dofadr[jnt("fifth_wheel")])
        self.q_roll = int(m.jnt_qposadr[jnt("roll")])
        self.tyre_q = (
            [int(m.jnt_qposadr[jnt(f"tyre_{s}")]) for s in ("left", "right")]
            if config.tyre_vertical_stiffness_n_per_m is not None
            else []
        )
        self.b_tractor = body("tractor")
        self.road = road
        self.mocap_id = int(m.body_mocapid[body("road")]) if road is not None else -1
        self.b_box = body("box")
        self.b_under = body("undercarriage")
        self.b_wheels = [body("wheel_left"), body("wheel_right")]
        geom = mujoco.mjtObj.mjOBJ_GEOM
        self.g_left = int(mujoco.mj_name2id(m, geom, "tyre_left"))
        self.g_right = int(mujoco.mj_name2id(m, geom, "tyre_right"))
        s_acc = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "imu_accel"))
        s_gyr = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "imu_gyro"))
        self.acc_adr = int(m.sensor_adr[s_acc])
        self.gyr_adr = int(m.sensor_adr[s_gyr])
        tr = trailer
        self.imu_position_m: tuple[float, float, float] = (
            (-tr.cg_long_m, tr.cg_lat_m, tr.cg_height_m)
            if config.imu_position_m is None
            else config.imu_position_m
        )
        d = self.data
        self.qpos, self.qvel, self.qfrc = d.qpos, d.qvel, d.qfrc_applied
        self.tyres = TyreForces(
            m,
            d,
            (self.g_left, self.g_right),
            (self.b_wheels[0], self.b_wheels[1]),
            self.b_under,
            config.friction,
            config.cornering_coefficient_per_rad,
        )

    # -- pose -------------------------------------------------------------------------
    def place(self, x: float, y: float, z: float, yaw: float, roll: float) -> None:
        """Trailer at rest with A at ``(x, y, z)``, yawed ``yaw``, rolled ``roll`` (rad)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.body_pos[self.b_tractor] = (0.0, 0.0, z)
        d.qpos[self.qx] = x
        d.qpos[self.qx + 1] = y
        q = _quat_mul(_axis_quat((0, 0, 1), yaw), _axis_quat((1, 0, 0), roll))
        d.qpos[self.q_ball : self.q_ball + 4] = q
        k = self.config.tyre_vertical_stiffness_n_per_m
        if k is not None:
            m_w = min(WHEEL_MASS_KG, 0.1 * self.trailer.undercarriage_mass_kg)
            defl = (static_rear_side_load_n(self.trailer) - m_w * self.trailer.gravity_mps2) / k
            for qa in self.tyre_q:
                d.qpos[qa] = defl
        mujoco.mj_forward(m, d)
        self.move_road()
        mujoco.mj_forward(m, d)

    def set_rigid_velocity(self, vx: float, vy: float, yaw_rate: float) -> None:
        """Give the whole vehicle A's velocity and a yaw rate about the vertical (rigid motion)."""
        m, d = self.model, self.data
        d.qvel[:] = 0.0
        d.qvel[self.dx] = vx
        d.qvel[self.dx + 1] = vy
        rot = d.xmat[self.b_box].reshape(3, 3)
        d.qvel[self.d_ball : self.d_ball + 3] = rot.T @ np.array([0.0, 0.0, yaw_rate])
        mujoco.mj_forward(m, d)

    # -- stepping ---------------------------------------------------------------------
    def drive_force(
        self, xr: float, yr: float, vxr: float, vyr: float, axr: float, ayr: float
    ) -> None:
        """Set the generalised forces: tyres (:mod:`.tyre`) and A's prescribed motion."""
        self.tyres.apply()
        qpos, qvel, qfrc, i, j = self.qpos, self.qvel, self.qfrc, self.qx, self.dx
        qfrc[j] = TRACTOR_ARMATURE_KG * (
            axr + KV_PER_S * (vxr - qvel[j]) + KP_PER_S2 * (xr - qpos[i])
        )
        qfrc[j + 1] = TRACTOR_ARMATURE_KG * (
            ayr + KV_PER_S * (vyr - qvel[j + 1]) + KP_PER_S2 * (yr - qpos[i + 1])
        )

    def move_road(self) -> None:
        """Banked road: re-pose the road plane under P (:mod:`.road`).

        P's position must be the current one (``mj_kinematics`` first: ``xpos`` after
        ``mj_step`` is one step old): a plane turned by that lag (2e-4 rad at 20 m/s on
        R = 100 m) lifts one wheel's surface against the other's by ~1e-6 m, which the stiff
        contacts (~1.6e9 N/m) turned into ~1 kN of load transfer (-0.5 % in the banked
        liftoff speed).  One plane per wheel, each tangent along its own wheel's
        cross-section, was tried too and converged more slowly with the step (error ~ dt).

        The plane is re-posed once per step, a first-order discretisation of the surface's
        curvature along the path: the banked liftoff speed (loaded, R = 100 m, b = 0.06) is
        20.893 / 20.951 / 20.956 m/s at 1 / 0.5 / 0.25 ms, so banked runs want a 0.5 ms
        step (level roads are step-independent to 1e-4).
        """
        if self.road is None:
            return
        mujoco.mj_kinematics(self.model, self.data)
        px, py, _ = self.data.xpos[self.b_under].tolist()
        pos, quat = self.road.plane(px, py)
        self.data.mocap_pos[self.mocap_id] = pos
        self.data.mocap_quat[self.mocap_id] = quat

    def hold(self, duration_s: float) -> None:
        """Keep A still for ``duration_s`` (settling)."""
        x, y = float(self.data.qpos[self.qx]), float(self.data.qpos[self.qx + 1])
        for _ in range(round(duration_s / self.config.timestep_s)):
            self.drive_force(x, y, 0.0, 0.0, 0.0, 0.0)
            self.move_road()
            mujoco.mj_step(self.model, self.data)

    def loads(self) -> tuple[float, float]:
        """Left and right wheel normal loads now (N)."""
        return wheel_normal_loads(self.model, self.data, self.g_left, self.g_right)

    def run(
        self, path: PathArrays, stop_after_liftoff_s: float | None
    ) -> tuple[dict[str, np.ndarray], bool]:
        """Step through ``path``; record every ``record_stride`` steps.

        Returns the records and whether the run diverged.  Stops ``stop_after_liftoff_s``
        after a side's load has stayed <= 0 for 50 ms (if not None).
        """
        m, d, cfg = self.model, self.data, self.config
        stride = cfg.record_stride
        rec: dict[str, list] = {k: [] for k in _RECORD_KEYS}
        vel = np.zeros(6)
        t0 = d.time
        zero_since: float | None = None
        stop_at = math.inf
        diverged = False
        n = path.t.size
        xs, ys, vxs, vys = path.x.tolist(), path.y.tolist(), path.vx.tolist(), path.vy.tolist()
        axs, ays = path.ax.tolist(), path.ay.tolist()
        for i in range(n):
            if i % stride == 0:
                # Contact forces and sensors of the current state (mj_step left those of
                # the state one step earlier); changes nothing in the integration.
                mujoco.mj_forward(m, d)
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, self.b_under, vel, 1)
                v_fwd = float(vel[3])
                v_lat = float(vel[4])
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, self.b_under, vel, 0)
                left, right = self.loads()
                q = d.xquat[self.b_box]
                rec["t"].append(d.time - t0)
                rec["x"].append(d.qpos[self.qx])
                rec["y"].append(d.qpos[self.qx + 1])
                rec["yaw"].append(path.heading[i])
                rec["s"].append(path.s[i])
                rec["kappa"].append(path.kappa[i])
                rec["v"].append(v_fwd)
                rec["vlat"].append(v_lat)
                rec["r"].append(float(vel[2]))
                rec["quat"].append((q[1], q[2], q[3], q[0]))
                rec["theta"].append(-d.qpos[self.q_roll])
                rec["acc"].append(d.sensordata[self.acc_adr : self.acc_adr + 3].copy())
                rec["gyr"].append(d.sensordata[self.gyr_adr : self.gyr_adr + 3].copy())
                rec["left"].append(left)
                rec["p"].append(d.xpos[self.b_under].copy())
                rec["right"].append(right)
                if (
                    not np.all(np.isfinite(d.qpos))
                    or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
                ):
                    diverged = True
                    break
                tt = d.time - t0
                if min(left, right) <= 0.0:
                    zero_since = tt if zero_since is None else zero_since
                    if stop_after_liftoff_s is not None and tt - zero_since >= 0.05:
                        stop_at = min(stop_at, tt + stop_after_liftoff_s)
                else:
                    zero_since = None
                if tt >= stop_at:
                    break
            if i == n - 1:
                break
            # Reference at this step's time: PD on the state error, feedforward acceleration.
            self.drive_force(xs[i], ys[i], vxs[i], vys[i], axs[i], ays[i])
            self.move_road()
            mujoco.mj_step(m, d)
        out = {k: np.asarray(v, float) for k, v in rec.items()}
        return out, diverged


_RECORD_KEYS = (
    "t",
    "x",
    "y",
    "yaw",
    "s",
    "kappa",
    "v",
    "vlat",
    "r",
    "quat",
    "theta",
    "acc",
    "gyr",
    "left",
    "right",
    "p",
)


def roll_from_quat_xyzw(q: np.ndarray) -> np.ndarray:
    """REP 103 (ZYX) roll of ``(N, 4)`` quaternions (x, y, z, w) relative to the world z."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


@functools.lru_cache(maxsize=32)
def static_wheel_loads(
    trailer: Trailer, config: PlantConfig, settle_s: float = 3.0
) -> tuple[float, float]:
    """Per-side wheel loads at rest on a level road (N), averaged over the last 0.5 s."""
    plant = Plant(trailer, config)
    plant.place(0.0, 0.0, fifth_wheel_height_m(trailer), 0.0, 0.0)
    plant.hold(settle_s - 0.5)
    samples = []
    for _ in range(round(0.5 / config.timestep_s)):
        plant.hold(config.timestep_s)
        samples.append(plant.loads())
    arr = np.asarray(samples)
    return float(arr[:, 0].mean()), float(arr[:, 1].mean())


def initial_pose(trailer: Trailer, kappa0: float) -> float:
    """Trailer yaw relative to A's heading in the zero-slip steady pose on ``kappa0`` (rad).

    P on the circle of radius ``sqrt(R_A^2 - L^2)`` with the trailer tangent to it.
    """
    L = trailer.kingpin_to_roll_centre_m
    if kappa0 == 0.0:
        return 0.0
    return -math.copysign(math.asin(min(1.0, L * abs(kappa0))), kappa0)


def fifth_wheel_height_m(trailer: Trailer) -> float:
    """Height of A over the road at rest, ``q + d`` (m)."""
    return trailer.roll_centre_height_m + trailer.fifth_wheel_over_roll_centre_m


def banked_circle(trailer: Trailer, kappa_a: float, bank_rad: float) -> ConeRoad:
    """The cone road for A's circle of curvature ``kappa_a`` (A starts at the origin, +x).

    The cone's reference radius is P's zero-slip radius on the bank,
    ``R_P = sqrt(R_A^2 - L^2) + (q + d) sin(bank)`` (A sits ``(q + d) sin(bank)`` inward
    of the contact line's midpoint when the trailer leans with the road).
    """
    r_a = 1.0 / abs(kappa_a)
    L = trailer.kingpin_to_roll_centre_m
    if not r_a > L:
        raise ValueError("A's circle must be wider than L")
    r_p = math.sqrt(r_a * r_a - L * L) + fifth_wheel_height_m(trailer) * math.sin(bank_rad)
    return ConeRoad((0.0, math.copysign(r_a, kappa_a)), r_p, bank_rad)


def simulate_plant(
    trailer: Trailer,
    drive: DriveInput,
    config: PlantConfig | None = None,
) -> PlantResult:
    """Drive the MuJoCo plant of ``trailer`` along ``drive`` and record the truth.

    A starts at the origin heading +x; the trailer starts at rest in the zero-slip pose of
    the path's initial curvature, settles for ``drive.settle_s``, then (if the initial speed
    is > 0) gets the rigid-body velocity of the initial motion at ``t = 0`` (exact for a
    straight start; on a curve the roll then settles from upright).

    The road is level; or banked along the path by ``drive.bank_rad`` (a
    :class:`~liftoff_sim.plant.road.BankedPathRoad`: centreline = A's path, A kept at
    ``q + d`` over it, exact ``(q + d) / cos b``: 2 mm higher at b = 0.06); or, with
    ``config.bank_rad != 0``, the cone banked toward the centre of A's circle (a
    :class:`~liftoff_sim.plant.road.ConeRoad`, for paths of constant nonzero curvature; A's
    circle then runs at ``(q + d) cos b`` height, leaning with the road).

    Raises
    ------
    ValueError
        ``config.bank_rad`` on a path whose curvature is not constant, both bank inputs, or
        A's circle tighter than L.
    """
    cfg = PlantConfig() if config is None else config
    path = path_arrays(drive, cfg.timestep_s)
    kappa0 = float(path.kappa[0])
    road: Road | None = None
    z_a = fifth_wheel_height_m(trailer)
    roll0 = 0.0
    if cfg.bank_rad != 0.0:
        if drive.bank_rad is not None:
            raise ValueError("give the bank either in PlantConfig or in DriveInput, not both")
        if kappa0 == 0.0 or not np.allclose(path.kappa, kappa0, rtol=1e-12, atol=0.0):
            raise ValueError("config.bank_rad needs a path of constant nonzero curvature")
        road = banked_circle(trailer, kappa0, cfg.bank_rad)
        z_a *= math.cos(cfg.bank_rad)
        roll0 = -math.copysign(cfg.bank_rad, kappa0)
    elif drive.bank_rad is not None:
        bank = np.asarray(drive.bank_rad(path.s), float) * np.ones(path.s.shape)
        road = BankedPathRoad(path.x, path.y, path.heading, bank)
        roll0 = -float(bank[0])
    plant = Plant(trailer, cfg, road)
    plant.place(0.0, 0.0, z_a, initial_pose(trailer, kappa0), roll0)
    plant.hold(drive.settle_s)
    plant.set_rigid_velocity(float(path.vx[0]), float(path.vy[0]), float(path.v[0] * kappa0))
    return finish(plant, path, static_wheel_loads(trailer, cfg))


def finish(plant: Plant, path: PathArrays, static: tuple[float, float]) -> PlantResult:
    """Run ``path`` on a placed plant and package the :class:`PlantResult`."""
    rec, diverged = plant.run(path, plant.config.run_after_liftoff_s)
    t_lift, side, frac = liftoff_summary(rec["t"], rec["left"], rec["right"], static)
    status = (
        PlantStatus.DIVERGED
        if diverged
        else (PlantStatus.LIFTOFF if t_lift is not None else PlantStatus.OK)
    )
    quat = rec["quat"].reshape(-1, 4)
    return PlantResult(
        t_s=rec["t"],
        tractor_x_m=rec["x"],
        tractor_y_m=rec["y"],
        tractor_yaw_rad=rec["yaw"],
        roll_centre_xyz_m=rec["p"].reshape(-1, 3),
        distance_m=rec["s"],
        curvature_per_m=rec["kappa"],
        speed_mps=rec["v"],
        lateral_speed_mps=rec["vlat"],
        yaw_rate_rps=rec["r"],
        roll_rad=roll_from_quat_xyzw(quat),
        axis_roll_rad=rec["theta"],
        imu_specific_force_mps2=rec["acc"].reshape(-1, 3),
        imu_angular_velocity_rps=rec["gyr"].reshape(-1, 3),
        box_quat_xyzw=quat,
        left_wheel_load_n=rec["left"],
        right_wheel_load_n=rec["right"],
        static_left_load_n=static[0],
        static_right_load_n=static[1],
        liftoff_time_s=t_lift,
        liftoff_side=side,
        min_load_fraction=frac,
        status=status,
        imu_position_m=plant.imu_position_m,
    )

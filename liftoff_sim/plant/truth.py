"""Truth from the plant: wheel normal loads from the contact forces, liftoff detection.

Liftoff is *measured*, not predicted: a wheel side has lifted off when its total contact
normal force stays <= 0 for at least :data:`LIFTOFF_HOLD_S`; the liftoff time is the start
of that interval (linearly interpolated zero crossing between records).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import mujoco
import numpy as np

#: A wheel side counts as lifted when its load stays <= 0 this long (s).
LIFTOFF_HOLD_S = 0.05


class PlantStatus(enum.Enum):
    """Outcome of a plant run."""

    OK = "ok"
    """Ran to the end, no liftoff."""
    LIFTOFF = "liftoff"
    """A wheel side lifted off (stopped ``run_after_liftoff_s`` later)."""
    DIVERGED = "diverged"
    """The integration produced non-finite values or MuJoCo warned of instability."""
    NO_LIFTOFF = "no-liftoff"
    """(Quasi-static search) no liftoff within the speed limit."""


def wheel_normal_loads(
    model: mujoco.MjModel, data: mujoco.MjData, left_geom: int, right_geom: int
) -> tuple[float, float]:
    """Sum of contact normal forces on the left and right tyre geoms (N).

    The tyre contacts are frictionless (``condim=1``): the normal force is the contact's
    constraint force ``efc_force[efc_address]``, the first component of ``mj_contactForce``.
    """
    del model
    left = right = 0.0
    ncon = data.ncon
    if ncon == 0:
        return left, right
    con = data.contact
    efc_force = data.efc_force
    for (g1, g2), adr in zip(con.geom.tolist(), con.efc_address.tolist(), strict=True):
        if adr < 0:
            continue  # contact not in the constraint set (beyond its margin)
        if left_geom in (g1, g2):
            left += float(efc_force[adr])
        elif right_geom in (g1, g2):
            right += float(efc_force[adr])
    return left, right


def first_liftoff(
    time_s: np.ndarray, load_n: np.ndarray, hold_s: float = LIFTOFF_HOLD_S
) -> float | None:
    """Start of the first interval of length >= ``hold_s`` with ``load_n <= 0`` (s), or None.

    The start is the linearly interpolated zero crossing before the first sample <= 0.
    """
    off = load_n <= 0.0
    if not off.any():
        return None
    # Starts and ends of runs of True.
    edges = np.diff(np.concatenate(([0], off.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # exclusive
    for a, b in zip(starts, ends, strict=True):
        t_end = time_s[b] if b < time_s.size else time_s[-1]
        if b == time_s.size and t_end - time_s[a] < hold_s:
            return None  # still lifted at the end, but not yet for hold_s
        if t_end - time_s[a] >= hold_s:
            if a == 0:
                return float(time_s[0])
            y0, y1 = load_n[a - 1], load_n[a]
            frac = y0 / (y0 - y1) if y0 != y1 else 1.0
            return float(time_s[a - 1] + frac * (time_s[a] - time_s[a - 1]))
    return None


@dataclass(frozen=True)
class PlantResult:
    """One plant run (arrays at ``PlantConfig.record_rate_hz``; REP 103 signs, SI).

    Attributes
    ----------
    t_s
        Time (s), 0 at the end of the settling phase.
    tractor_x_m, tractor_y_m, tractor_yaw_rad
        Fifth wheel A's position and the path heading (the prescribed tractor).
    roll_centre_xyz_m
        ``(N, 3)`` position of the undercarriage's roll centre P (m), for off-tracking.
    distance_m
        A's distance travelled along the path (m).
    curvature_per_m
        Signed curvature of A's path at ``distance_m`` (1/m).
    speed_mps
        Trailer speed: forward velocity of the undercarriage at P (m/s).
    lateral_speed_mps
        Sideways velocity of P along the undercarriage's y axis (m/s); its ratio to
        ``speed_mps`` is the axle's slip angle.
    yaw_rate_rps
        Yaw rate of the undercarriage (rad/s).
    roll_rad
        Cargo-box roll relative to gravity (REP 103 ZYX roll; > 0 right side down).
    axis_roll_rad
        Box rotation relative to the undercarriage about the A-P axis (rad, > 0 leaning
        right), the thesis's ``psi`` times the turn side.
    imu_specific_force_mps2
        ``(N, 3)`` specific force (acceleration minus gravity) at the IMU point, box frame.
    imu_angular_velocity_rps
        ``(N, 3)`` box angular velocity in the box frame (rad/s).
    box_quat_xyzw
        ``(N, 4)`` box orientation in the world (road) frame (x, y, z, w).
    left_wheel_load_n, right_wheel_load_n
        Contact normal load of each wheel side (N).
    static_left_load_n, static_right_load_n
        Per-side load at rest on a level road (N), same plant settings.
    liftoff_time_s
        First liftoff of either side (start of a >= 50 ms zero-load interval) or None.
    liftoff_side
        +1 left wheels lifted, -1 right, 0 none.
    min_load_fraction
        Minimum over the run of each side's load over its static load (-); <= 0 at liftoff.
    status
        :class:`PlantStatus`.
    imu_position_m
        The IMU point relative to A in the box frame (m).
    """

    t_s: np.ndarray
    tractor_x_m: np.ndarray
    tractor_y_m: np.ndarray
    tractor_yaw_rad: np.ndarray
    roll_centre_xyz_m: np.ndarray
    distance_m: np.ndarray
    curvature_per_m: np.ndarray
    speed_mps: np.ndarray
    lateral_speed_mps: np.ndarray
    yaw_rate_rps: np.ndarray
    roll_rad: np.ndarray
    axis_roll_rad: np.ndarray
    imu_specific_force_mps2: np.ndarray
    imu_angular_velocity_rps: np.ndarray
    box_quat_xyzw: np.ndarray
    left_wheel_load_n: np.ndarray
    right_wheel_load_n: np.ndarray
    static_left_load_n: float
    static_right_load_n: float
    liftoff_time_s: float | None
    liftoff_side: int
    min_load_fraction: float
    status: PlantStatus
    imu_position_m: tuple[float, float, float]

    @property
    def inner_wheel_load_n(self) -> np.ndarray:
        """Load on the inner side of the current curve of A's path (N); straight: lighter."""
        k = self.curvature_per_m
        lighter = np.minimum(self.left_wheel_load_n, self.right_wheel_load_n)
        return np.where(
            k > 0, self.left_wheel_load_n, np.where(k < 0, self.right_wheel_load_n, lighter)
        )

    @property
    def outer_wheel_load_n(self) -> np.ndarray:
        """Load on the outer side of the current curve (N); straight: heavier."""
        k = self.curvature_per_m
        heavier = np.maximum(self.left_wheel_load_n, self.right_wheel_load_n)
        return np.where(
            k > 0, self.right_wheel_load_n, np.where(k < 0, self.left_wheel_load_n, heavier)
        )

    @property
    def lateral_accel_mps2(self) -> np.ndarray:
        """P's centripetal acceleration ``|v| * yaw rate`` (m/s^2, > 0 toward the left)."""
        return np.hypot(self.speed_mps, self.lateral_speed_mps) * self.yaw_rate_rps


def liftoff_summary(
    t: np.ndarray, left: np.ndarray, right: np.ndarray, static: tuple[float, float]
) -> tuple[float | None, int, float]:
    """``(liftoff_time_s, liftoff_side, min_load_fraction)`` of recorded loads."""
    t_left = first_liftoff(t, left)
    t_right = first_liftoff(t, right)
    side = 0
    t_lift: float | None = None
    if t_left is not None and (t_right is None or t_left <= t_right):
        t_lift, side = t_left, 1
    elif t_right is not None:
        t_lift, side = t_right, -1
    frac = min(float(np.min(left)) / static[0], float(np.min(right)) / static[1])
    return t_lift, side, frac

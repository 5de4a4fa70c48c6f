"""Simulation of drives: roads, speed profiles, scenarios, sensors, and independent plants.

``liftoff_sim`` writes the drives the warning is tested on; it never imports rclpy.  The
roll dynamics of the rigid model (eq. 3.13 [Li2001]) belong to the model:
:mod:`liftoff_model.dynamics`.

- :mod:`.road`: curvature against arc length; :mod:`.profile`: speed against time;
- :mod:`.scenarios`: the named drives of ``bags/``; :mod:`.sensors`: speed and IMU models;
- :mod:`.drive`: :func:`simulate`, the rigid-model drive with its wheel-load truth.
"""

from .drive import DriveResult, TruthSamples, simulate
from .profile import SpeedChange, SpeedProfile, kinematics
from .road import Road, arc, clothoid, lane_change, spiral, straight
from .scenarios import SCENARIOS, ScenarioSpec
from .sensors import ImuSamples, SensorSpec, SpeedSamples

__all__ = [
    "SCENARIOS",
    "DriveResult",
    "ImuSamples",
    "Road",
    "ScenarioSpec",
    "SensorSpec",
    "SpeedChange",
    "SpeedProfile",
    "SpeedSamples",
    "TruthSamples",
    "arc",
    "clothoid",
    "kinematics",
    "lane_change",
    "simulate",
    "spiral",
    "straight",
]

"""Online calibration of the trailer from its own roll response (issue 11; pure, no ROS).

:mod:`.segments` finds quasi-steady segments in the monitor's evaluations,
:mod:`.estimator` fits the model's steady roll to them, :mod:`.store` persists them per
trailer id, :mod:`.runner` ties them together for the node and the offline replay.
"""

from .estimator import (
    CalibrationError,
    CalibrationEstimate,
    CalibrationParams,
    CalibrationState,
    LiftoffFigure,
    estimate,
    trailer_with,
)
from .segments import Segment, SegmentDetector, SegmentKind, SegmentParams

__all__ = [
    "CalibrationError",
    "CalibrationEstimate",
    "CalibrationParams",
    "CalibrationState",
    "LiftoffFigure",
    "Segment",
    "SegmentDetector",
    "SegmentKind",
    "SegmentParams",
    "estimate",
    "trailer_with",
]

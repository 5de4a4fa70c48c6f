"""JSON-ready form of a :class:`~liftoff_warning.calibration.CalibrationEstimate`."""

from __future__ import annotations

import math
from typing import Any

from liftoff_model.config import trailer_to_dict

from .estimator import CalibrationEstimate

__all__ = ["estimate_to_dict"]


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def estimate_to_dict(est: CalibrationEstimate, applied: bool = False) -> dict[str, Any]:
    """Every figure in SI (names carry the unit); ``trailer`` loads with ``--trailer``."""
    return {
        "state": est.state.name.lower(),
        "applied": applied,
        "cg_height_m": _num(est.cg_height_m),
        "cg_height_sigma_m": _num(est.cg_height_sigma_m),
        "cg_lat_m": _num(est.cg_lat_m),
        "cg_lat_sigma_m": _num(est.cg_lat_sigma_m),
        "box_weight_n": _num(est.box_weight_n),
        "weight_measured": est.weight_measured,
        "curves_used": est.curves_used,
        "segments_used": est.segments_used,
        "segments_rejected": est.segments_rejected,
        "roll_rms_rad": _num(est.roll_rms_rad),
        "max_half_width_ratio": _num(est.max_half_width_ratio),
        "liftoff": [
            {
                "radius_m": f.radius_m,
                "direction": "left" if f.direction > 0 else "right",
                "speed_mps": _num(f.speed_mps),
                "low_mps": _num(f.low_mps),
                "high_mps": _num(f.high_mps),
                "configured_mps": _num(f.configured_mps),
            }
            for f in est.figures
        ],
        "notes": list(est.notes),
        "trailer": trailer_to_dict(est.trailer),
    }

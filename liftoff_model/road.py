"""Road bank (superelevation) and grade in the steady-turn equations.

Sign convention: **positive bank = the road falls toward the centre of the curve** (ordinary
superelevation), for either turn direction; a negative bank is an adverse slope (a crown on
the outside of a curve).  Positive grade = uphill in the direction of travel.

The undercarriage frame ``(U1, U2, U3)`` of [Li2001] is fixed to the road: ``U3`` is the
road's normal.  The yaw rate of the steady turn is about the true vertical ``z``; in road
components (a rotation by the grade about the lateral axis, then by the bank about ``U1``)

    z = (sin(grade), -side sin(bank) cos(grade), cos(bank) cos(grade))

and gravity is ``-g z``.  With zero bank and grade this is ``U3`` and everything reduces to
the thesis's eq. (3.23) exactly.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from .errors import LiftoffError


class RoadError(LiftoffError, ValueError):
    """A road-bank or grade value cannot be parsed or is out of range."""


#: Largest bank or grade accepted (rad): 30 deg, far beyond any road (AASHTO e_max 12 %).
MAX_ANGLE_RAD = math.radians(30.0)


@dataclass(frozen=True)
class Road:
    """The road under the trailer: bank and grade angles (rad)."""

    bank_rad: float = 0.0
    """Superelevation, + = falls toward the curve centre (rad)."""
    grade_rad: float = 0.0
    """Longitudinal grade, + = uphill (rad)."""

    @property
    def flat(self) -> bool:
        """True for the thesis's flat road."""
        return self.bank_rad == 0.0 and self.grade_rad == 0.0


FLAT = Road()


def vertical_in_road(road: Road, side: int) -> tuple[float, float, float]:
    """The true vertical ``z`` in the road frame ``(U1, U2, U3)`` for turn direction ``side``."""
    sb, cb = math.sin(road.bank_rad), math.cos(road.bank_rad)
    sg, cg = math.sin(road.grade_rad), math.cos(road.grade_rad)
    return (sg, -side * sb * cg, cb * cg)


def parse_angle(text: str | float) -> float:
    """Parse a bank or grade: degrees (``"3.4"``, ``"3.4 deg"``) or a slope (``"6%"``) (rad).

    A percentage is a slope, rise over run, converted with ``atan``: ``6%`` = 3.43 deg.
    """
    if isinstance(text, int | float):
        value = math.radians(float(text))
    else:
        s = text.strip().lower()
        m = re.fullmatch(r"([+-]?\d+(?:\.\d*)?|[+-]?\.\d+)\s*(%|deg|°|rad)?", s)
        if not m:
            raise RoadError(f"road angle {text!r}: expected degrees (3.4, 3.4deg) or a slope (6%)")
        num, unit = float(m.group(1)), m.group(2)
        if unit == "%":
            value = math.atan(num / 100.0)
        elif unit == "rad":
            value = num
        else:
            value = math.radians(num)
    if not abs(value) <= MAX_ANGLE_RAD:
        raise RoadError(f"road angle {text!r}: beyond +-30 deg")
    return value


def rigid_bank_ratio(static_threshold_g: Any, bank_rad: float) -> Any:
    """Single-plane rigid reference ``v^2 / (g R) = (S + tan b) / (1 - S tan b)``.

    ``static_threshold_g`` may be a float or a numpy array (elementwise).
    """
    tb = math.tan(bank_rad)
    return (static_threshold_g + tb) / (1.0 - static_threshold_g * tb)

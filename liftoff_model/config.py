"""Trailer configuration files (TOML) with explicit units, parsed with Pint into SI.

A config file names every physical value with its unit::

    name = "my-trailer"
    [trailer]
    track_width = "72 in"            # or  T = "1.83 m"
    roll_stiffness = "140000 in*lbf/deg"
    ...
    [[hung_cargo]]                   # optional, any number (section 7.1 in [Li2001])
    W_E = "500 lbf"
    b = "300 in"

Every field answers to a descriptive name and to its thesis symbol.  Weights accept a
force (``lbf``, ``N``) or a mass (``kg``, ``lb``; multiplied by ``g``).  Errors are
:class:`ConfigError` and name the field, the value and the allowed range.
"""

from __future__ import annotations

import difflib
import functools
import math
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import LiftoffError
from .liquid import Tank
from .solve import Status, solve_steady
from .trailer import STANDARD_GRAVITY_MPS2, HungCargo, Trailer

PRESETS = (
    "thesis-loaded",
    "thesis-unloaded",
    "thesis-partial",
    "thesis-hung-cargo",
    "van-loaded-real-tyres",
    "tanker-partial",
)
DEFAULT_PRESET = "thesis-loaded"


class ConfigError(LiftoffError, ValueError):
    """A trailer configuration value is missing, malformed or out of range."""


@dataclass(frozen=True)
class FieldSpec:
    """One configurable physical parameter."""

    name: str
    symbol: str
    unit: str  # SI unit used internally (Pint syntax)
    low: float
    high: float
    meaning: str
    aliases: tuple[str, ...] = ()
    allow_low: bool = True
    weight: bool = False  # accepts a mass too (times g)
    #: attribute of :class:`Trailer` / :class:`HungCargo` that holds the value
    attr: str = ""
    #: positions inside a tuple-valued attribute (an inertia matrix), else ()
    at: tuple[tuple[int, ...], ...] = ()
    #: the word ``rigid`` is accepted and means an infinite stiffness
    rigid: bool = False
    #: a documented typical value, a quantity as a config file would give it (the default
    #: when absent is the thesis idealisation), and where it comes from
    typical: str = ""
    typical_note: str = ""

    def describe_range(self) -> str:
        lo = "[" if self.allow_low else "("
        return f"{lo}{self.low:g}, {self.high:g}] {self.unit}"


def _f(
    name: str,
    symbol: str,
    unit: str,
    low: float,
    high: float,
    meaning: str,
    aliases: tuple[str, ...] = (),
    allow_low: bool = True,
    weight: bool = False,
    rigid: bool = False,
    typical: str = "",
    typical_note: str = "",
) -> FieldSpec:
    attr, at = _ATTRS[symbol]
    return FieldSpec(
        name,
        symbol,
        unit,
        low,
        high,
        meaning,
        aliases,
        allow_low,
        weight,
        attr,
        at,
        rigid,
        typical,
        typical_note,
    )


# Where each thesis symbol lives in the dataclasses (trailer.py); the only such mapping.
_ATTRS: dict[str, tuple[str, tuple[tuple[int, ...], ...]]] = {
    "L": ("kingpin_to_roll_centre_m", ()),
    "a": ("cg_long_m", ()),
    "T": ("track_width_m", ()),
    "t": ("cg_lat_m", ()),
    "d": ("fifth_wheel_over_roll_centre_m", ()),
    "p": ("roll_centre_over_undercarriage_cg_m", ()),
    "h": ("cg_height_m", ()),
    "q": ("roll_centre_height_m", ()),
    "k0": ("roll_stiffness_nm_per_rad", ()),
    "W_C": ("box_weight_n", ()),
    "W_U": ("undercarriage_weight_n", ()),
    "I_C11": ("box_inertia_kgm2", ((0, 0),)),
    "I_C22": ("box_inertia_kgm2", ((1, 1),)),
    "I_C33": ("box_inertia_kgm2", ((2, 2),)),
    "I_C12": ("box_inertia_kgm2", ((0, 1), (1, 0))),
    "I_C13": ("box_inertia_kgm2", ((0, 2), (2, 0))),
    "I_C23": ("box_inertia_kgm2", ((1, 2), (2, 1))),
    "I_Q11": ("undercarriage_inertia_kgm2", ((0,),)),
    "I_Q22": ("undercarriage_inertia_kgm2", ((1,),)),
    "I_Q33": ("undercarriage_inertia_kgm2", ((2,),)),
    "I_Q13": ("undercarriage_inertia_kgm2", ((3,),)),
    "g": ("gravity_mps2", ()),
    "W_E": ("weight_n", ()),
    "b": ("long_pos_m", ()),
    "f": ("lat_pos_m", ()),
    "l": ("cord_length_m", ()),
    "H": ("height_m", ()),
    # beyond the rigid idealisation (liftoff_model.compliance, liftoff_model.liquid)
    "k_t": ("tyre_vertical_stiffness_npm", ()),
    "k_y": ("tyre_lateral_stiffness_npm", ()),
    "r_c": ("tyre_crown_radius_m", ()),
    "phi_lash": ("suspension_lash_rad", ()),
    "phi_fw": ("fifth_wheel_lash_rad", ()),
    "x_T": ("long_pos_m", ()),
    "y_T": ("lat_pos_m", ()),
    "H_T": ("axis_height_m", ()),
    "R_T": ("", ()),  # sets both semi-axes
    "a_T": ("semi_axis_lat_m", ()),
    "b_T": ("semi_axis_vert_m", ()),
    "l_T": ("length_m", ()),
    "f_T": ("fill_ratio", ()),
    "W_L": ("liquid_weight_n", ()),
    "rho_L": ("", ()),  # converted to W_L = rho g f pi a b l
    "n_T": ("compartments", ()),
}


#: Trailer fields: descriptive name, thesis symbol, SI unit, allowed range, meaning.
TRAILER_FIELDS: tuple[FieldSpec, ...] = (
    _f(
        "kingpin_to_roll_centre",
        "L",
        "m",
        1.0,
        25.0,
        "distance from the fifth wheel A to the rear roll centre P",
    ),
    _f(
        "cg_long",
        "a",
        "m",
        0.0,
        25.0,
        "distance from the fifth wheel back to the cargo-box centre of gravity",
    ),
    _f("track_width", "T", "m", 0.5, 4.0, "trailer axle track width", allow_low=False),
    _f(
        "cg_lat",
        "t",
        "m",
        -1.5,
        1.5,
        "lateral position of the cargo-box centre of gravity (+ = left)",
    ),
    _f(
        "fifth_wheel_over_roll_centre",
        "d",
        "m",
        -1.0,
        3.0,
        "height of the fifth wheel over the rear roll centre",
    ),
    _f(
        "roll_centre_over_undercarriage_cg",
        "p",
        "m",
        -1.0,
        2.0,
        "height of the roll centre over the undercarriage centre of gravity",
    ),
    _f(
        "cg_height",
        "h",
        "m",
        -1.0,
        5.0,
        "height of the cargo-box centre of gravity over the fifth wheel",
    ),
    _f(
        "roll_centre_height",
        "q",
        "m",
        0.0,
        3.0,
        "height of the roll centre over the ground",
        allow_low=False,
    ),
    _f(
        "roll_stiffness",
        "k0",
        "N*m/rad",
        1.0e4,
        1.0e8,
        "trailer axle roll stiffness",
        aliases=("k",),
    ),
    _f(
        "box_weight",
        "W_C",
        "N",
        0.0,
        2.0e6,
        "cargo-box weight including fixed cargo",
        allow_low=False,
        weight=True,
    ),
    _f(
        "undercarriage_weight",
        "W_U",
        "N",
        0.0,
        5.0e5,
        "undercarriage weight",
        aliases=("W_Q",),
        allow_low=False,
        weight=True,
    ),
    _f(
        "box_roll_inertia",
        "I_C11",
        "kg*m^2",
        0.0,
        1.0e8,
        "cargo-box roll moment of inertia about its centre of gravity",
        allow_low=False,
    ),
    _f(
        "box_pitch_inertia",
        "I_C22",
        "kg*m^2",
        0.0,
        1.0e9,
        "cargo-box pitch moment of inertia",
        allow_low=False,
    ),
    _f(
        "box_yaw_inertia",
        "I_C33",
        "kg*m^2",
        0.0,
        1.0e9,
        "cargo-box yaw moment of inertia",
        allow_low=False,
    ),
    _f(
        "box_inertia_12",
        "I_C12",
        "kg*m^2",
        -1.0e8,
        1.0e8,
        "cargo-box product of inertia 12",
        aliases=("I_C21",),
    ),
    _f(
        "box_inertia_13",
        "I_C13",
        "kg*m^2",
        -1.0e8,
        1.0e8,
        "cargo-box product of inertia 13",
        aliases=("I_C31",),
    ),
    _f(
        "box_inertia_23",
        "I_C23",
        "kg*m^2",
        -1.0e8,
        1.0e8,
        "cargo-box product of inertia 23",
        aliases=("I_C32",),
    ),
    _f(
        "undercarriage_roll_inertia",
        "I_Q11",
        "kg*m^2",
        0.0,
        1.0e7,
        "undercarriage roll moment of inertia",
        allow_low=False,
    ),
    _f(
        "undercarriage_pitch_inertia",
        "I_Q22",
        "kg*m^2",
        0.0,
        1.0e7,
        "undercarriage pitch moment of inertia",
        allow_low=False,
    ),
    _f(
        "undercarriage_yaw_inertia",
        "I_Q33",
        "kg*m^2",
        0.0,
        1.0e7,
        "undercarriage yaw moment of inertia",
        allow_low=False,
    ),
    _f(
        "undercarriage_inertia_13",
        "I_Q13",
        "kg*m^2",
        -1.0e7,
        1.0e7,
        "undercarriage product of inertia 13",
        aliases=("I_Q31",),
    ),
    _f("gravity", "g", "m/s^2", 1.0, 30.0, "gravitational acceleration"),
)

#: Hung-cargo fields (chapter 5 in [Li2001]).
CARGO_FIELDS: tuple[FieldSpec, ...] = (
    _f("weight", "W_E", "N", 0.0, 5.0e5, "hung cargo weight", weight=True),
    _f("long_pos", "b", "m", 0.0, 25.0, "distance from the fifth wheel back to the hanging point"),
    _f("lat_pos", "f", "m", -1.5, 1.5, "lateral position of the hanging point (+ = left)"),
    _f(
        "cord_length",
        "l",
        "m",
        0.0,
        5.0,
        "length from the hanging point to the cargo's centre of gravity",
    ),
    _f("height", "H", "m", -1.0, 10.0, "height of the hanging point over the fifth wheel"),
)

#: Trailer fields beyond the thesis's idealisation (optional; absent = the thesis's value).
EXTENSION_FIELDS: tuple[FieldSpec, ...] = (
    _f(
        "tyre_vertical_stiffness",
        "k_t",
        "N/m",
        1.0e4,
        1.0e9,
        "vertical stiffness of the rear axle group's tyres on one side, all tyres of that side "
        "together ('rigid' or absent = rigid, the thesis)",
        allow_low=False,
        rigid=True,
        typical="3.6e6 N/m",
        typical_note="tandem, 4 tyres per side x ~0.9 MN/m",
    ),
    _f(
        "tyre_lateral_stiffness",
        "k_y",
        "N/m",
        1.0e4,
        1.0e9,
        "lateral stiffness of the rear axle group's tyres on one side at the static load "
        "('rigid' or absent = rigid)",
        allow_low=False,
        rigid=True,
        typical="2.0e6 N/m",
        typical_note="tandem, 4 tyres per side x ~0.5 MN/m",
    ),
    _f(
        "tyre_crown_radius",
        "r_c",
        "m",
        0.0,
        3.0,
        "effective crown radius of the tyres of one side: their centre of pressure moves "
        "outward by r_c sin(phi_t) as the tyres roll (absent = 0, a contact that stays in the "
        "wheel plane: the conservative choice; the wheel radius for a round wheel; no effect "
        "on rigid tyres)",
        typical="1.0 m",
        typical_note="duals s = 0.35 m apart at a 25 mm static deflection, linear foundation: "
        "s^2 / (4 delta) = 1.2 m; one tyre of tread width w: w^2 / (12 delta) ~ 0.3 m",
    ),
    _f(
        "suspension_lash",
        "phi_lash",
        "rad",
        0.0,
        0.1,
        "free roll of the cargo box before the roll spring engages (absent = 0)",
        typical="0.5 deg",
    ),
    _f(
        "fifth_wheel_lash",
        "phi_fw",
        "rad",
        0.0,
        0.1,
        "fifth-wheel free play, an extra free roll of the box about the A-P axis (absent = 0)",
        typical="0.5 deg",
    ),
)

#: Liquid tank fields, ``[[tank]]`` tables (liftoff_model.liquid).
TANK_FIELDS: tuple[FieldSpec, ...] = (
    _f("long_pos", "x_T", "m", 0.0, 25.0, "distance from the fifth wheel back to the tank middle"),
    _f("lat_pos", "y_T", "m", -1.5, 1.5, "lateral position of the tank axis (+ = left)"),
    _f("axis_height", "H_T", "m", -1.0, 5.0, "height of the tank axis over the fifth wheel A"),
    _f("radius", "R_T", "m", 0.0, 2.0, "radius of a circular tank", allow_low=False),
    _f("semi_axis_lat", "a_T", "m", 0.0, 2.0, "lateral semi-axis (elliptical)", allow_low=False),
    _f("semi_axis_vert", "b_T", "m", 0.0, 2.0, "vertical semi-axis (elliptical)", allow_low=False),
    _f("length", "l_T", "m", 0.0, 20.0, "length of the tank (all compartments)", allow_low=False),
    _f("fill_ratio", "f_T", "", 0.0, 1.0, "liquid volume over tank volume", allow_low=False),
    _f("liquid_weight", "W_L", "N", 0.0, 5.0e5, "weight of all the liquid", weight=True),
    _f("liquid_density", "rho_L", "kg/m^3", 0.0, 3000.0, "liquid density", allow_low=False),
    _f("compartments", "n_T", "", 1.0, 20.0, "number of equal compartments (absent = 1)"),
)

_OPTIONAL_DEFAULTS = {
    "I_C12": 0.0,
    "I_C13": 0.0,
    "I_C23": 0.0,
    "I_Q13": 0.0,
    "g": STANDARD_GRAVITY_MPS2,
    "t": 0.0,
}
_CARGO_DEFAULTS = {"f": 0.0}
_EXTENSION_DEFAULTS = {
    "k_t": math.inf,
    "k_y": math.inf,
    "r_c": 0.0,
    "phi_lash": 0.0,
    "phi_fw": 0.0,
}
_TANK_DEFAULTS = {"y_T": 0.0, "n_T": 1.0}


@functools.lru_cache(maxsize=1)
def _ureg() -> Any:
    import pint

    return pint.UnitRegistry()


def _lookup(specs: Iterable[FieldSpec]) -> dict[str, FieldSpec]:
    table: dict[str, FieldSpec] = {}
    for s in specs:
        for key in (s.name, s.symbol, *s.aliases):
            table[key] = s
    return table


_TRAILER_KEYS = _lookup((*TRAILER_FIELDS, *EXTENSION_FIELDS))
_CARGO_KEYS = _lookup(CARGO_FIELDS)
_TANK_KEYS = _lookup(TANK_FIELDS)


def parse_quantity(spec: FieldSpec, raw: Any, where: str) -> float:
    """Convert ``raw`` (a string such as ``"72 in"``) into the SI value of ``spec``."""
    label = f"{where}{spec.name} ({spec.symbol})"
    if spec.rigid and isinstance(raw, str) and raw.strip().lower() == "rigid":
        return math.inf
    if not spec.unit and isinstance(raw, int | float) and not isinstance(raw, bool):
        return _check_range(spec, float(raw), raw, label)  # a pure number needs no unit
    if isinstance(raw, bool) or not isinstance(raw, str | int | float):
        raise ConfigError(
            f'{label}: expected a string with a unit, e.g. "1.5 {spec.unit}"; got {raw!r}'
        )
    if isinstance(raw, int | float):
        if raw == 0:
            return _check_range(spec, 0.0, raw, label)  # zero needs no unit
        raise ConfigError(f'{label} = {raw!r}: missing unit (write e.g. "{raw} {spec.unit}")')
    ureg = _ureg()
    try:
        q = ureg.Quantity(raw.strip())
    except Exception as exc:  # pint raises several error types for bad syntax
        raise ConfigError(f"{label} = {raw!r}: cannot parse quantity ({exc})") from None
    if not hasattr(q, "to"):
        raise ConfigError(f"{label} = {raw!r}: cannot parse quantity")
    target = ureg.Quantity(1.0, spec.unit)
    if q.dimensionless and not target.dimensionless:
        if float(q.magnitude) == 0.0:
            return _check_range(spec, 0.0, raw, label)
        raise ConfigError(f"{label} = {raw!r}: missing unit (expected {spec.unit} or compatible)")
    try:
        value = float(q.to(spec.unit).magnitude)
    except Exception:
        if spec.weight:
            try:
                value = float((q * ureg.Quantity(STANDARD_GRAVITY_MPS2, "m/s^2")).to("N").magnitude)
            except Exception:
                value = math.nan
            if not math.isnan(value):
                return _check_range(spec, value, raw, label)
        raise ConfigError(
            f"{label} = {raw!r}: wrong dimension {q.dimensionality}; expected {spec.unit} "
            f"({target.dimensionality})" + (" or a mass" if spec.weight else "")
        ) from None
    return _check_range(spec, value, raw, label)


def _check_range(spec: FieldSpec, value: float, raw: Any, label: str) -> float:
    ok = math.isfinite(value) and (
        (spec.low <= value if spec.allow_low else spec.low < value) and value <= spec.high
    )
    if not ok:
        raise ConfigError(
            f"{label} = {raw!r} ({value:g} {spec.unit}): out of range, allowed "
            f"{spec.describe_range()} -- {spec.meaning}"
        )
    return value


def _unknown(key: str, known: Mapping[str, FieldSpec], where: str) -> ConfigError:
    close = difflib.get_close_matches(key, list(known), n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    names = sorted({s.name for s in known.values()})
    return ConfigError(f"{where}unknown key {key!r}{hint} (allowed: {', '.join(names)})")


def _resolve(
    section: Mapping[str, Any], known: dict[str, FieldSpec], where: str
) -> dict[str, float]:
    out: dict[str, float] = {}
    given_as: dict[str, str] = {}
    for key, raw in section.items():
        spec = known.get(key)
        if spec is None:
            raise _unknown(key, known, where)
        if spec.symbol in out:
            raise ConfigError(
                f"{where}{spec.name} given twice (as {given_as[spec.symbol]!r} and {key!r})"
            )
        out[spec.symbol] = parse_quantity(spec, raw, where)
        given_as[spec.symbol] = key
    return out


def _build(specs: Iterable[FieldSpec], values: Mapping[str, float]) -> dict[str, Any]:
    """Dataclass keyword arguments from SI values by symbol, through each spec's ``attr``."""
    kw: dict[str, Any] = {}
    nested: dict[str, dict[tuple[int, ...], float]] = {}
    for spec in specs:
        if spec.at:
            for pos in spec.at:
                nested.setdefault(spec.attr, {})[pos] = values[spec.symbol]
        else:
            kw[spec.attr] = values[spec.symbol]
    for attr, cells in nested.items():
        if len(next(iter(cells))) == 1:
            kw[attr] = tuple(cells[(i,)] for i in range(len(cells)))
        else:
            n = 1 + max(p[0] for p in cells)
            kw[attr] = tuple(tuple(cells[(i, j)] for j in range(n)) for i in range(n))
    return kw


def _read(spec: FieldSpec, obj: Any) -> float:
    """The SI value of ``spec`` in a :class:`Trailer` or :class:`HungCargo`."""
    v = getattr(obj, spec.attr)
    for i in spec.at[0] if spec.at else ():
        v = v[i]
    return float(v)


def trailer_from_dict(data: Mapping[str, Any], name: str = "custom") -> Trailer:
    """Build and validate a :class:`Trailer` from a parsed TOML document."""
    allowed_top = {"name", "description", "source", "trailer", "hung_cargo", "tank"}
    for key in data:
        if key not in allowed_top:
            raise ConfigError(
                f"unknown top-level key {key!r} (allowed: {', '.join(sorted(allowed_top))})"
            )
    section = data.get("trailer")
    if not isinstance(section, Mapping):
        raise ConfigError("missing [trailer] table")
    values = dict(_OPTIONAL_DEFAULTS)
    values.update(_resolve(section, _TRAILER_KEYS, ""))
    missing = [s for s in TRAILER_FIELDS if s.symbol not in values]
    if missing:
        m = ", ".join(f"{s.name} ({s.symbol})" for s in missing)
        raise ConfigError(f"missing field(s): {m}")
    cargos = []
    for where, cv in _array_of_tables(data, "hung_cargo", _CARGO_DEFAULTS, _CARGO_KEYS):
        _require(where, CARGO_FIELDS, cv, [s.symbol for s in CARGO_FIELDS])
        cargos.append(HungCargo(**_build(CARGO_FIELDS, cv)))
    extension = dict(_EXTENSION_DEFAULTS)
    extension.update({k: v for k, v in values.items() if k in _EXTENSION_DEFAULTS})
    trailer = Trailer(
        **_build(TRAILER_FIELDS, values),
        **_build(EXTENSION_FIELDS, extension),
        hung_cargos=tuple(cargos),
        tanks=_tanks(data, values.get("g", STANDARD_GRAVITY_MPS2)),
        name=str(data.get("name", name)),
    )
    validate_trailer(trailer)
    return trailer


def _array_of_tables(
    data: Mapping[str, Any], key: str, defaults: Mapping[str, float], keys: Any
) -> list[tuple[str, dict[str, float]]]:
    """The ``[[key]]`` tables resolved against the spec, each as ``("key[i].", values)``."""
    raw = data.get(key, [])
    if not isinstance(raw, list):
        raise ConfigError(f"{key} must be an array of tables ([[{key}]])")
    out = []
    for i, t in enumerate(raw, start=1):
        where = f"{key}[{i}]."
        if not isinstance(t, Mapping):
            raise ConfigError(f"{where[:-1]} must be a table")
        values = dict(defaults)
        values.update(_resolve(t, keys, where))
        out.append((where, values))
    return out


def _require(where: str, fields: Any, values: Mapping[str, float], need: Sequence[str]) -> None:
    """Refuse a table that lacks any of the symbols ``need`` (named as in the spec)."""
    miss = [s for s in fields if s.symbol in need and s.symbol not in values]
    if miss:
        raise ConfigError(
            f"{where[:-1]}: missing field(s): " + ", ".join(f"{s.name} ({s.symbol})" for s in miss)
        )


def _tanks(data: Mapping[str, Any], gravity: float) -> tuple[Tank, ...]:
    """``[[tank]]`` tables: a radius or both semi-axes; a liquid weight or a density."""
    out = []
    for where, v in _array_of_tables(data, "tank", _TANK_DEFAULTS, _TANK_KEYS):
        if ("R_T" in v) == ("a_T" in v or "b_T" in v):
            raise ConfigError(
                f"{where[:-1]}: give radius (R_T) or semi_axis_lat and semi_axis_vert"
            )
        if "R_T" in v:
            v["a_T"] = v["b_T"] = v.pop("R_T")
        if ("W_L" in v) == ("rho_L" in v):
            raise ConfigError(f"{where[:-1]}: give liquid_weight (W_L) or liquid_density (rho_L)")
        _require(where, TANK_FIELDS, v, ("x_T", "H_T", "a_T", "b_T", "l_T", "f_T"))
        if "rho_L" in v:
            area = v["f_T"] * math.pi * v["a_T"] * v["b_T"]
            v["W_L"] = v.pop("rho_L") * gravity * area * v["l_T"]
        if v["n_T"] != int(v["n_T"]):
            raise ConfigError(f"{where}compartments (n_T) = {v['n_T']:g}: must be an integer")
        kw: dict[str, Any] = {s.attr: v[s.symbol] for s in TANK_FIELDS if s.attr}
        kw["compartments"] = int(v["n_T"])
        out.append(Tank(**kw))
    return tuple(out)


def validate_trailer(trailer: Trailer) -> None:
    """Cross-field checks: a physically meaningful, upright-stable trailer.

    Raises
    ------
    ConfigError
        Naming the fields involved.
    """
    tr = trailer
    half_t = 0.5 * tr.track_width_m
    if abs(tr.cg_lat_m) >= half_t:
        raise ConfigError(
            f"cg_lat (t) = {tr.cg_lat_m:g} m: must lie inside the track, |t| < T/2 = {half_t:g} m"
        )
    if tr.roll_centre_over_undercarriage_cg_m >= tr.roll_centre_height_m:
        raise ConfigError(
            "roll_centre_over_undercarriage_cg (p) must be below "
            f"roll_centre_height (q) = {tr.roll_centre_height_m:g} m "
            "(the undercarriage centre of gravity is above the ground)"
        )
    if tr.cg_long_m > 1.5 * tr.kingpin_to_roll_centre_m:
        raise ConfigError(
            f"cg_long (a) = {tr.cg_long_m:g} m: allowed up to 1.5 L = "
            f"{1.5 * tr.kingpin_to_roll_centre_m:g} m"
        )
    for i, c in enumerate(tr.hung_cargos, start=1):
        if abs(c.lat_pos_m) >= half_t:
            raise ConfigError(
                f"hung_cargo[{i}].lat_pos (f) = {c.lat_pos_m:g} m: must lie "
                f"inside the track, |f| < T/2 = {half_t:g} m"
            )
        if c.long_pos_m > 1.5 * tr.kingpin_to_roll_centre_m:
            raise ConfigError(
                f"hung_cargo[{i}].long_pos (b) = {c.long_pos_m:g} m: allowed up "
                f"to 1.5 L = {1.5 * tr.kingpin_to_roll_centre_m:g} m"
            )
    for i, k in enumerate(tr.tanks, start=1):
        if abs(k.lat_pos_m) + k.semi_axis_lat_m >= 2.0 * half_t + 1.0:
            raise ConfigError(f"tank[{i}].lat_pos (y_T) = {k.lat_pos_m:g} m: tank off the trailer")
        if k.long_pos_m > 1.5 * tr.kingpin_to_roll_centre_m:
            raise ConfigError(
                f"tank[{i}].long_pos (x_T) = {k.long_pos_m:g} m: allowed up to 1.5 L = "
                f"{1.5 * tr.kingpin_to_roll_centre_m:g} m"
            )
    if np.any(np.linalg.eigvalsh(tr.box_inertia_matrix()) <= 0):
        raise ConfigError("box inertia (I_C11..I_C33 with products) is not positive definite")
    # Static stability and positive wheel loads at rest, both sides.
    for side in (1, -1):
        st = solve_steady(tr, lateral_accel_mps2=0.0, curvature_per_m=0.0, direction=side)
        if int(st.status) == Status.STATICALLY_UNSTABLE:
            raise ConfigError(
                "roll_stiffness (k0) too low for this load: the cargo box has no upright "
                "equilibrium at rest (raise k0 or lower h / W_C)"
            )
        if not float(st.inner_wheel_load_n) > 0:
            raise ConfigError(
                "the trailer tips at rest: a wheel side carries no load "
                "(check cg_lat t, hung cargo f and weights)"
            )


# -- presets and files ----------------------------------------------------------------
def preset_path(name: str) -> Path:
    """Path of a built-in preset TOML file."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r} (presets: {', '.join(PRESETS)})")
    return Path(str(resources.files("liftoff_model") / "presets" / f"{name}.toml"))


def load_document(source: str | Path) -> dict[str, Any]:
    """Parse a preset name or a TOML file into a document (no validation)."""
    src = str(source)
    path = preset_path(src) if src in PRESETS else Path(src)
    if src not in PRESETS and not path.is_file():
        raise ConfigError(f"trailer {src!r}: not a preset ({', '.join(PRESETS)}) and no such file")
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML: {exc}") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    doc.setdefault("name", src if src in PRESETS else path.stem)
    return doc


def apply_overrides(doc: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Apply ``NAME=VALUE`` overrides (descriptive name or thesis symbol) to a document.

    Hung-cargo fields address the cargo by number, ``cargo2.b=250in``; with a single hung
    cargo the plain symbol (``W_E=600lbf``) works too.
    """
    out = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in doc.items()}
    out["trailer"] = dict(doc.get("trailer", {}))
    cargos = [dict(c) for c in doc.get("hung_cargo", [])]
    tanks = [dict(c) for c in doc.get("tank", [])]
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected NAME=VALUE, e.g. T=62in")
        key, value = (s.strip() for s in item.split("=", 1))
        index = None
        if key.startswith("tank") and "." in key:
            head, key = key.split(".", 1)
            try:
                ti = int(head[4:]) - 1
            except ValueError:
                raise ConfigError(f"--set {item!r}: expected tankN.NAME=VALUE") from None
            if key not in _TANK_KEYS or not 0 <= ti < len(tanks):
                raise ConfigError(f"--set {item!r}: no tank number {ti + 1} or unknown tank field")
            for k in list(tanks[ti]):
                if _TANK_KEYS.get(k) is _TANK_KEYS[key]:
                    del tanks[ti][k]
            tanks[ti][key] = value
            continue
        if key.startswith("cargo") and "." in key:
            head, key = key.split(".", 1)
            try:
                index = int(head[5:]) - 1
            except ValueError:
                raise ConfigError(f"--set {item!r}: expected cargoN.NAME=VALUE") from None
        if index is None and key in _TRAILER_KEYS:
            spec = _TRAILER_KEYS[key]
            for k in list(out["trailer"]):
                if _TRAILER_KEYS.get(k) is spec:
                    del out["trailer"][k]
            out["trailer"][key] = value
            continue
        if key in _CARGO_KEYS:
            if index is None:
                if len(cargos) != 1:
                    raise ConfigError(
                        f"--set {item!r}: the trailer has {len(cargos)} hung "
                        "cargos; address one as cargoN.NAME=VALUE"
                    )
                index = 0
            if not 0 <= index < len(cargos):
                raise ConfigError(
                    f"--set {item!r}: no hung cargo number {index + 1} "
                    f"(the trailer has {len(cargos)})"
                )
            spec = _CARGO_KEYS[key]
            for k in list(cargos[index]):
                if _CARGO_KEYS.get(k) is spec:
                    del cargos[index][k]
            cargos[index][key] = value
            continue
        raise _unknown(key, {**_TRAILER_KEYS, **_CARGO_KEYS}, "--set: ")
    out["hung_cargo"] = cargos
    if tanks:
        out["tank"] = tanks
    if overrides:
        out["name"] = f"{doc.get('name', 'custom')} (modified)"
    return out


def load_trailer(source: str | Path = DEFAULT_PRESET, overrides: Iterable[str] = ()) -> Trailer:
    """Load a preset or TOML file, apply ``--set`` overrides, validate, return SI trailer."""
    doc = apply_overrides(load_document(source), list(overrides))
    return trailer_from_dict(doc, name=str(doc.get("name", source)))


def trailer_to_dict(trailer: Trailer) -> dict[str, Any]:
    """A TOML/JSON-ready document in SI units that :func:`trailer_from_dict` reads back."""
    trailer_sec = {s.name: f"{_read(s, trailer)!r} {s.unit}" for s in TRAILER_FIELDS}
    cargos = [
        {s.name: f"{_read(s, c)!r} {s.unit}" for s in CARGO_FIELDS} for c in trailer.hung_cargos
    ]
    for s in EXTENSION_FIELDS:  # only where it leaves the thesis idealisation
        v = _read(s, trailer)
        if v != _EXTENSION_DEFAULTS[s.symbol]:
            trailer_sec[s.name] = "rigid" if math.isinf(v) else f"{v!r} {s.unit}"
    doc: dict[str, Any] = {"name": trailer.name, "trailer": trailer_sec}
    if cargos:
        doc["hung_cargo"] = cargos
    if trailer.tanks:
        doc["tank"] = [
            {
                **{s.name: f"{_read(s, k)!r} {s.unit}".strip() for s in TANK_FIELDS if s.attr},
            }
            for k in trailer.tanks
        ]
    return doc


def with_values(trailer: Trailer, **changes: Any) -> Trailer:
    """Copy of ``trailer`` with SI fields replaced, validated (for sweeps)."""
    out = replace(trailer, **changes)
    validate_trailer(out)
    return out


def typical_value(name: str) -> float:
    """The SI value of an extension field's documented typical value.

    ``typical_value("tyre_vertical_stiffness")`` = 3.6e6 (N/m): what a user who knows only
    "real tyres" would configure; the spec's ``typical`` quantity is the one place it is said,
    parsed as a config file's value is.
    """
    spec = _lookup(EXTENSION_FIELDS).get(name)
    if spec is None or not spec.typical:
        known = ", ".join(s.name for s in EXTENSION_FIELDS if s.typical)
        raise ConfigError(f"no typical value for {name!r} (fields with one: {known})")
    return parse_quantity(spec, spec.typical, "typical ")


def with_typical(trailer: Trailer, *names: str) -> Trailer:
    """``trailer`` with the named extension fields set to their typical values, validated."""
    specs = _lookup(EXTENSION_FIELDS)
    return with_values(trailer, **{specs[n].attr: typical_value(n) for n in names})

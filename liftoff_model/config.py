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
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import LiftoffError
from .solve import Status, solve_steady
from .trailer import STANDARD_GRAVITY_MPS2, HungCargo, Trailer

PRESETS = ("thesis-loaded", "thesis-unloaded", "thesis-partial", "thesis-hung-cargo")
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
) -> FieldSpec:
    attr, at = _ATTRS[symbol]
    return FieldSpec(name, symbol, unit, low, high, meaning, aliases, allow_low, weight, attr, at)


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

_OPTIONAL_DEFAULTS = {
    "I_C12": 0.0,
    "I_C13": 0.0,
    "I_C23": 0.0,
    "I_Q13": 0.0,
    "g": STANDARD_GRAVITY_MPS2,
    "t": 0.0,
}
_CARGO_DEFAULTS = {"f": 0.0}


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


_TRAILER_KEYS = _lookup(TRAILER_FIELDS)
_CARGO_KEYS = _lookup(CARGO_FIELDS)


def parse_quantity(spec: FieldSpec, raw: Any, where: str) -> float:
    """Convert ``raw`` (a string such as ``"72 in"``) into the SI value of ``spec``."""
    label = f"{where}{spec.name} ({spec.symbol})"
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
    allowed_top = {"name", "description", "source", "trailer", "hung_cargo"}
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
    cargos_raw = data.get("hung_cargo", [])
    if not isinstance(cargos_raw, list):
        raise ConfigError("hung_cargo must be an array of tables ([[hung_cargo]])")
    cargos = []
    for i, c in enumerate(cargos_raw, start=1):
        where = f"hung_cargo[{i}]."
        if not isinstance(c, Mapping):
            raise ConfigError(f"{where[:-1]} must be a table")
        cv = dict(_CARGO_DEFAULTS)
        cv.update(_resolve(c, _CARGO_KEYS, where))
        miss = [s for s in CARGO_FIELDS if s.symbol not in cv]
        if miss:
            raise ConfigError(
                f"{where[:-1]}: missing field(s): "
                + ", ".join(f"{s.name} ({s.symbol})" for s in miss)
            )
        cargos.append(HungCargo(**_build(CARGO_FIELDS, cv)))
    trailer = Trailer(
        **_build(TRAILER_FIELDS, values),
        hung_cargos=tuple(cargos),
        name=str(data.get("name", name)),
    )
    validate_trailer(trailer)
    return trailer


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
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected NAME=VALUE, e.g. T=62in")
        key, value = (s.strip() for s in item.split("=", 1))
        index = None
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
    doc: dict[str, Any] = {"name": trailer.name, "trailer": trailer_sec}
    if cargos:
        doc["hung_cargo"] = cargos
    return doc


def with_values(trailer: Trailer, **changes: Any) -> Trailer:
    """Copy of ``trailer`` with SI fields replaced, validated (for sweeps)."""
    out = replace(trailer, **changes)
    validate_trailer(out)
    return out

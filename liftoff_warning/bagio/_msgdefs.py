"""Find ROS 2 ``.msg`` definitions and type hashes on disk, without rclpy.

The concatenated definition text is built exactly as rosbag2 (Jazzy)
``LocalMessageDefinitionSource::get_full_text`` builds it: the root ``.msg`` file verbatim,
then, depth first, for each dependency (sorted, each once) a newline, a line of 80 ``=``,
``MSG: pkg/Type`` and that file's text.
"""

from __future__ import annotations

import ast
import json
import os
import re
import sys
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._errors import BagWarning

__all__ = [
    "BUNDLED_SHARE",
    "DefinitionLibrary",
    "MessageDefinition",
    "field_defaults",
    "rihs01_hash",
    "split_type_name",
]

# Same expressions as rosbag2_cpp/message_definitions/local_message_definition_source.cpp.
_PACKAGE_TYPENAME = re.compile(r"^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$")
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
    }
)
_DELIMITER = "=" * 80 + "\n"
_MAX_DEPTH = 50


def split_type_name(type_name: str) -> tuple[str, str]:
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, Type)``.

    Raises
    ------
    ValueError
        If the name does not look like a ROS 2 message type.
    """
    m = _PACKAGE_TYPENAME.match(type_name)
    if m is None:
        raise ValueError(f"not a ROS 2 message type name: {type_name!r} (want pkg/msg/Type)")
    return m.group(1), m.group(2)


def _dependencies(text: str, package: str) -> list[str]:
    deps: set[str] = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


@dataclass(frozen=True)
class MessageDefinition:
    """A message type's schema as rosbag2 stores it.

    Attributes
    ----------
    type_name : str
        ``pkg/msg/Type``.
    text : str
        Concatenated ``.msg`` text (MCAP schema data, encoding ``ros2msg``).
    type_hash : str
        ``RIHS01_...`` from the installed type-description JSON, or ``""`` if none.
    files : tuple of str
        The ``.msg`` files used, root first.
    """

    type_name: str
    text: str
    type_hash: str
    files: tuple[str, ...]


#: ``.msg`` files shipped with bagio (package data), searched after everything else so that
#: the writer works without a ROS install: ``share/liftoff_msgs/msg/*.msg`` (copies of
#: ``msg_schemas/msg``) and the two types they use, ``std_msgs/Header`` and
#: ``builtin_interfaces/Time`` (verbatim from ROS 2 Jazzy, Apache-2.0); tests keep them
#: identical to their sources.
BUNDLED_SHARE = Path(__file__).resolve().parent / "share"


def rihs01_hash(type_name: str, text: str) -> str:
    """``RIHS01_...`` type hash of ``type_name`` computed from its concatenated ros2msg text.

    Uses ``rosbags`` (``Typestore.hash_rihs01``), which gives rosidl's hash (tested against
    the installed type-description JSON). Returns ``""`` if the text does not parse.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    try:
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, type_name))
        return str(store.hash_rihs01(type_name))
    except Exception:  # rosbags raises TypesysError, KeyError, ... on bad text
        return ""


def _default_share_dirs() -> list[Path]:
    dirs = [Path(sys.prefix) / "share"]
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share")
    out: list[Path] = []
    for d in dirs:
        if d not in out:
            out.append(d)
    return out


class DefinitionLibrary:
    """Look up ``.msg`` texts and type hashes.

    Parameters
    ----------
    msg_dirs : mapping of str to path, optional
        Package name -> directory holding that package's ``<Type>.msg`` files (for example
        ``{"liftoff_msgs": "msg_schemas/msg"}``). Searched before the installed packages.
    share_dirs : sequence of path, optional
        ``share`` directories laid out as ``<share>/<pkg>/msg/<Type>.msg``. Default:
        ``sys.prefix/share`` (where the ``ros-*`` wheels install) and
        ``$AMENT_PREFIX_PATH/*/share``.

    Lookup order: ``msg_dirs``, then ``share_dirs``, then :data:`BUNDLED_SHARE` (liftoff_msgs,
    std_msgs/Header, builtin_interfaces/Time). Type hashes come from the ``<Type>.json``
    rosidl installs next to the ``.msg``; a bundled ``.msg`` without one gets the hash
    computed by :func:`rihs01_hash`. Standard
    types (std_msgs, geometry_msgs, sensor_msgs, ...) need a ROS install, or their schema
    text passed to :meth:`BagWriter.add_topic` (``schema_text=``, e.g. from the input bag).
    """

    def __init__(
        self,
        msg_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
        share_dirs: Sequence[str | os.PathLike[str]] | None = None,
    ) -> None:
        self._msg_dirs = {k: Path(v) for k, v in (msg_dirs or {}).items()}
        self._share_dirs = (
            [Path(d) for d in share_dirs] if share_dirs is not None else _default_share_dirs()
        )
        self._texts: dict[tuple[str, str], tuple[str, Path]] = {}
        self._cache: dict[str, MessageDefinition] = {}

    def _installed_msg(self, pkg: str, name: str) -> Path | None:
        for share in self._share_dirs:
            p = share / pkg / "msg" / f"{name}.msg"
            if p.is_file():
                return p
        return None

    def _bundled_msg(self, pkg: str, name: str) -> Path | None:
        p = BUNDLED_SHARE / pkg / "msg" / f"{name}.msg"
        return p if p.is_file() else None

    def _find_msg(self, pkg: str, name: str) -> Path | None:
        d = self._msg_dirs.get(pkg)
        if d is not None and (d / f"{name}.msg").is_file():
            return d / f"{name}.msg"
        return self._installed_msg(pkg, name) or self._bundled_msg(pkg, name)

    def _load(self, dep: str) -> tuple[str, Path, str]:
        pkg, name = split_type_name(dep)
        key = (pkg, name)
        if key not in self._texts:
            path = self._find_msg(pkg, name)
            if path is None:
                where = [str(self._msg_dirs[pkg])] if pkg in self._msg_dirs else []
                where += [str(s / pkg / "msg") for s in [*self._share_dirs, BUNDLED_SHARE]]
                raise LookupError(
                    f"no definition for {pkg}/msg/{name}: {name}.msg not found in "
                    + ", ".join(where)
                )
            # newline="" keeps the file's bytes as they are, like rosbag2's ifstream read.
            with open(path, encoding="utf-8", newline="") as fh:
                self._texts[key] = (fh.read(), path)
        text, path = self._texts[key]
        return text, path, pkg

    def full_text(self, type_name: str) -> tuple[str, tuple[str, ...]]:
        """Return the concatenated definition text and the files used.

        Raises
        ------
        LookupError
            If the type or one of its dependencies has no ``.msg`` file.
        """
        seen: set[str] = set()
        files: list[str] = []

        def append(dep: str, depth: int) -> str:
            if depth <= 0:
                raise LookupError(f"reached max recursion depth resolving {type_name}")
            text, path, pkg = self._load(dep)
            files.append(str(path))
            out = text
            for d in _dependencies(text, pkg):
                if d not in seen:
                    seen.add(d)
                    out += "\n" + _DELIMITER + "MSG: " + d + "\n" + append(d, depth - 1)
            return out

        return append(type_name, _MAX_DEPTH), tuple(files)

    def _hash_from_json(self, json_path: Path, full_name: str) -> str:
        try:
            with open(json_path, encoding="utf-8") as fh:
                doc = json.load(fh)
            for entry in doc.get("type_hashes", []):
                if entry.get("type_name") == full_name:
                    return str(entry.get("hash_string", ""))
        except (OSError, ValueError, AttributeError):
            return ""
        return ""

    def type_hash(self, type_name: str) -> str:
        """Return the ``RIHS01_...`` hash of an installed type, or ``""``.

        The hash comes from ``<Type>.json`` next to the ``.msg`` that was used. A ``.msg`` from
        ``msg_dirs`` without a JSON next to it borrows the installed package's hash only if the
        installed ``.msg`` text is identical (otherwise the hash would describe another type).
        """
        pkg, name = split_type_name(type_name)
        full_name = f"{pkg}/msg/{name}"
        used = self._find_msg(pkg, name)
        if used is None:
            return ""
        h = self._hash_from_json(used.with_suffix(".json"), full_name)
        if h:
            return h
        installed = self._installed_msg(pkg, name)
        if installed is not None and installed != used:
            try:
                same = installed.read_bytes() == used.read_bytes()
            except OSError:
                same = False
            if same:
                return self._hash_from_json(installed.with_suffix(".json"), full_name)
        if used == self._bundled_msg(pkg, name):
            return rihs01_hash(full_name, self.full_text(full_name)[0])
        return ""

    def get(self, type_name: str) -> MessageDefinition:
        """Return the definition of ``type_name`` (``pkg/msg/Type``), cached.

        Warns with :class:`BagWarning` (once per type) when no type hash is installed.
        """
        pkg, name = split_type_name(type_name)
        full_name = f"{pkg}/msg/{name}"
        if full_name in self._cache:
            return self._cache[full_name]
        text, files = self.full_text(full_name)
        h = self.type_hash(full_name)
        if not h:
            warnings.warn(
                f"no type description hash installed for {full_name} (no {name}.json); "
                "writing an empty topic_type_hash",
                BagWarning,
                stacklevel=3,
            )
        d = MessageDefinition(full_name, text, h, files)
        self._cache[full_name] = d
        return d


_SECTION = re.compile(r"^={80}\n", re.MULTILINE)
_DEFAULT_LINE = re.compile(
    r"^\s*([A-Za-z][\w/]*(?:<=\d+)?(?:\[[^\]]*\])?)\s+([A-Za-z]\w*)\s+(\S.*)$"
)
_FLOATS = ("float32", "float64")


def _default_value(typ: str, raw: str) -> Any:
    base = typ.split("[", 1)[0].split("<=", 1)[0]
    if "[" in typ:  # array default: [a, b, ...]
        inner = raw.strip()
        if not (inner.startswith("[") and inner.endswith("]")):
            raise ValueError(f"array default {raw!r} is not [...]")
        items = [x.strip() for x in inner[1:-1].split(",") if x.strip()]
        return [_default_value(base, x) for x in items]
    if base == "bool":
        return raw.strip().lower() in ("true", "1")
    if base in _FLOATS:
        return float(raw)
    if base in ("string", "wstring"):
        text = raw.strip()
        return ast.literal_eval(text) if text[:1] in ("'", '"') else text
    if base in _PRIMITIVES or base == "wstring":
        return int(raw, 0)
    raise ValueError(f"default value for non-primitive type {typ!r}")


def field_defaults(type_name: str, text: str) -> dict[str, dict[str, Any]]:
    """Default values declared in concatenated ros2msg text: ``{pkg/msg/Type: {field: value}}``.

    ``.msg`` fields may carry a default after the name (``float64 w 1`` in
    geometry_msgs/Quaternion, ``uint8 level 255``); rosidl and rclpy fill them in, so the
    writer must too. ``rosbags`` parses but does not keep them, hence this small reader of
    that one thing (constants ``NAME=value`` and comments are skipped).
    """
    out: dict[str, dict[str, Any]] = {}
    for i, part in enumerate(_SECTION.split(text)):
        if i == 0:
            name, body = type_name, part
        else:
            head, _, body = part.partition("\n")
            name = head.strip().removeprefix("MSG:").strip()
        pkg, short = split_type_name(name)
        found: dict[str, Any] = {}
        for raw in body.splitlines():
            line = raw.split("#", 1)[0] if "'" not in raw and '"' not in raw else raw
            m = _DEFAULT_LINE.match(line.rstrip())
            if m is None or "=" in m.group(2) or m.group(3).startswith("="):
                continue
            value = m.group(3).strip()
            if "#" in value and value[:1] not in ("'", '"'):
                value = value.split("#", 1)[0].strip()
            found[m.group(2)] = _default_value(m.group(1), value)
        out.setdefault(f"{pkg}/msg/{short}", found)
    return out

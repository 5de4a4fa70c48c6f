"""Part files and cache keys: a killed run loses nothing, a rerun skips what is done.

Each finished drive is one JSON file ``OUTDIR/parts/<key>.json``, written by the client as
soon as its task returns (write to a temporary name, then ``os.replace``: a part file is
whole or absent).  The key is a SHA-256 over everything the result depends on: the drive's
path, size and modification time, the trailer (and, for a trailer file, its size and
modification time), every monitor parameter, the heartbeat period, the topic map, the
model version (``liftoff_model.MODEL_VERSION``) and :data:`FORMAT` (this package's result
layout).  A changed threshold or trailer therefore recomputes; an unchanged drive is read
back.  Results that may be transient (I/O errors, a lost worker) are not cached.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from liftoff_warning.fleet.adapter import MODEL_VERSION

#: Version of the part-file layout and of the metric definitions.
FORMAT = "liftoff-fleet/1"


def file_identity(source: str) -> dict[str, Any]:
    """Size and mtime of a trailer/table file (so an edited file recomputes); {} otherwise."""
    try:
        st = os.stat(source)
    except OSError:
        return {}
    return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}


def cache_key(
    path: str,
    size: int,
    mtime: float,
    trailer: str,
    params: Mapping[str, Any],
    *,
    topic_map: str | None,
    heartbeat_period_s: float,
) -> str:
    """The part-file key of one drive (hex SHA-256, 32 characters)."""
    doc = {
        "format": FORMAT,
        "model": MODEL_VERSION,
        "path": path,
        "size": size,
        "mtime": repr(float(mtime)),
        "trailer": trailer,
        "trailer_file": file_identity(trailer),
        "params": {k: repr(v) for k, v in sorted(params.items())},
        "topic_map": topic_map or "",
        "heartbeat": repr(float(heartbeat_period_s)),
    }
    blob = json.dumps(doc, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:32]


class PartStore:
    """``OUTDIR/parts/``: one JSON per finished drive."""

    def __init__(self, outdir: str | os.PathLike[str]) -> None:
        self.dir = Path(outdir) / "parts"
        self.dir.mkdir(parents=True, exist_ok=True)

    def path(self, key: str) -> Path:
        return self.dir / f"{key}.json"

    def has(self, key: str) -> bool:
        """A complete, non-transient part exists for ``key`` (the drive need not run)."""
        return self.load(key, include_transient=False) is not None

    def load(self, key: str, *, include_transient: bool = True) -> dict[str, Any] | None:
        """The stored result, or None (missing, unreadable, or transient if excluded)."""
        try:
            with open(self.path(key), encoding="utf-8") as f:
                doc = json.load(f)
        except (OSError, ValueError):
            return None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            return None
        if doc.get("transient") and not include_transient:
            return None
        return doc

    def save(self, result: Mapping[str, Any]) -> None:
        """Write one drive's result atomically (NaN/inf stored as null)."""
        key = str(result["key"])
        doc = dict(result)
        doc["format"] = FORMAT
        tmp = self.dir / f".{key}.{os.getpid()}.tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(_clean(doc), f, allow_nan=False, separators=(",", ":"))
        os.replace(tmp, self.path(key))

    def iter_loaded(self, keys: list[str]) -> Iterator[dict[str, Any] | None]:
        """The stored results for ``keys``, in order (None where missing)."""
        for k in keys:
            yield self.load(k)


def _clean(v: Any) -> Any:
    if isinstance(v, float):
        return v if v == v and v not in (float("inf"), float("-inf")) else None
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    return v

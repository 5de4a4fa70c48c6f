"""Persistence of the calibration's segments per trailer id (JSON, atomic writes).

The store keeps the *segments* (not only the estimate), so a restart refits exactly what it
had.  An entry is keyed by ``trailer_id`` and carries a fingerprint of the configured
trailer: a different configuration under the same id starts afresh.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

from liftoff_model.config import trailer_to_dict
from liftoff_model.trailer import Trailer

from .estimator import CalibrationError
from .segments import Segment, SegmentKind

__all__ = ["CalibrationStore", "default_store_path", "trailer_fingerprint"]

STORE_VERSION = 1


def default_store_path() -> Path:
    """``$XDG_STATE_HOME/liftoff_warning/calibration.json`` (``~/.local/state`` if unset)."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(
        os.path.expanduser("~"), ".local", "state"
    )
    return Path(base) / "liftoff_warning" / "calibration.json"


def trailer_fingerprint(trailer: Trailer) -> str:
    doc = trailer_to_dict(trailer)
    doc.pop("name", None)
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def _seg_to_dict(s: Segment) -> dict[str, Any]:
    d = asdict(s)
    d["kind"] = s.kind.name.lower()
    return d


def _seg_from_dict(d: dict[str, Any], where: str) -> Segment:
    try:
        kind = SegmentKind[str(d["kind"]).upper()]
        vals = {
            k: float(d[k])
            for k in (
                "start_s",
                "end_s",
                "speed_mps",
                "curvature_per_m",
                "lateral_accel_mps2",
                "roll_rad",
                "roll_std_rad",
            )
        }
        return Segment(kind=kind, bins=int(d["bins"]), **vals)
    except (KeyError, TypeError, ValueError) as exc:
        raise CalibrationError(f"{where}: bad segment record ({exc})") from None


class CalibrationStore:
    """A JSON file of ``{trailer_id: {fingerprint, segments}}``; ``path=None``: memory only."""

    def __init__(self, path: str | os.PathLike[str] | None) -> None:
        self.path = None if path is None else Path(path)
        self._data: dict[str, Any] = {"version": STORE_VERSION, "trailers": {}}
        if self.path is not None and self.path.exists():
            try:
                data = json.loads(self.path.read_text())
            except (OSError, ValueError) as exc:
                raise CalibrationError(
                    f"calibration_store {self.path}: unreadable ({exc})"
                ) from None
            if (
                not isinstance(data, dict)
                or data.get("version") != STORE_VERSION
                or not isinstance(data.get("trailers"), dict)
            ):
                raise CalibrationError(
                    f"calibration_store {self.path}: not a calibration store (version "
                    f"{STORE_VERSION})"
                )
            self._data = data

    def load(self, trailer_id: str, fingerprint: str) -> list[Segment]:
        """The stored segments of ``trailer_id`` if its fingerprint matches, else []."""
        entry = self._data["trailers"].get(trailer_id)
        if not isinstance(entry, dict) or entry.get("fingerprint") != fingerprint:
            return []
        where = f"calibration_store {self.path}, trailer_id {trailer_id!r}"
        return [_seg_from_dict(d, where) for d in entry.get("segments", [])]

    def save(self, trailer_id: str, fingerprint: str, segments: list[Segment]) -> None:
        self._data["trailers"][trailer_id] = {
            "fingerprint": fingerprint,
            "segments": [_seg_to_dict(s) for s in segments],
        }
        if self.path is None:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=".calibration-")
            with os.fdopen(fd, "w") as f:
                json.dump(self._data, f, indent=1)
            os.replace(tmp, self.path)
        except OSError as exc:
            raise CalibrationError(f"calibration_store {self.path}: cannot write ({exc})") from None

"""Which drives: expand PATH_OR_GLOB arguments, stat them, pick each drive's trailer.

* A local directory means its ``*.mcap`` files; a glob (``*``, ``?``, ``[``, ``**``) is
  expanded here (not by the shell), recursively for ``**``; a plain path must exist.
* A URL (``s3://``, ``gs://``, ``http(s)://``, ``memory://`` ... anything fsspec knows) is
  listed and globbed with fsspec; workers fetch it to a temporary file to replay it.
* ``--trailer-map FILE.csv``: columns ``glob,trailer``; the first row whose glob matches the
  drive's path or its file name wins; a drive no row matches becomes an error row.
"""

from __future__ import annotations

import csv
import fnmatch
import glob as globmod
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from liftoff_warning.fleet.adapter import FleetUserError
from liftoff_warning.fleet.tasks import is_url, local_path

_MAGIC = set("*?[")


@dataclass(frozen=True)
class Found:
    """A listed drive: path as given/expanded, file name, size, mtime (s)."""

    path: str
    name: str
    size: int
    mtime: float


def _is_glob(s: str) -> bool:
    return any(c in s for c in _MAGIC)


def expand_inputs(args: Sequence[str]) -> list[Found]:
    """Every drive the arguments name, sorted and without duplicates.

    Raises
    ------
    FleetUserError
        An argument that names no file (a glob with no match, an empty directory, a missing
        path or an unreachable URL).
    """
    seen: dict[str, Found] = {}
    for arg in args:
        found = _expand_url(arg) if is_url(arg) else _expand_local(local_path(arg))
        if not found:
            raise FleetUserError(f"{arg}: no drive found (no .mcap file matches)")
        for f in found:
            seen.setdefault(f.path, f)
    return [seen[k] for k in sorted(seen)]


def _expand_local(arg: str) -> list[Found]:
    p = Path(arg)
    if _is_glob(arg):
        names = [n for n in globmod.glob(arg, recursive=True) if os.path.isfile(n)]
        names += [
            str(q)
            for n in globmod.glob(arg, recursive=True)
            if os.path.isdir(n)
            for q in Path(n).glob("*.mcap")
            if q.is_file()
        ]
    elif p.is_dir():
        names = [str(q) for q in p.glob("*.mcap") if q.is_file()]
    elif p.is_file():
        names = [arg]
    else:
        raise FleetUserError(f"{arg}: no such file or directory")
    out = []
    for n in sorted(set(names)):
        st = os.stat(n)
        out.append(Found(os.path.abspath(n), os.path.basename(n), st.st_size, st.st_mtime))
    return out


def _expand_url(arg: str) -> list[Found]:
    try:
        import fsspec

        fs, _, paths = fsspec.get_fs_token_paths(arg)
        out = []
        for p in paths:
            info = fs.info(p)
            if info.get("type") == "directory":
                infos = [fs.info(q) for q in fs.glob(p.rstrip("/") + "/*.mcap")]
            else:
                infos = [info]
            for inf in infos:
                url = fs.unstrip_protocol(str(inf["name"]))
                name = url.rstrip("/").rsplit("/", 1)[-1]
                out.append(Found(url, name, int(inf.get("size") or 0), _mtime(inf)))
        return out
    except (ImportError, ValueError) as exc:
        raise FleetUserError(f"{arg}: {exc}") from None
    except OSError as exc:
        raise FleetUserError(f"{arg}: {exc.strerror or exc}") from None


def _mtime(info: dict[str, Any]) -> float:
    for k in ("mtime", "LastModified", "last_modified", "updated", "created"):
        v = info.get(k)
        if v is None:
            continue
        if isinstance(v, int | float):
            return float(v)
        ts = getattr(v, "timestamp", None)
        if callable(ts):
            return float(ts())
        try:
            from datetime import datetime

            return datetime.fromisoformat(str(v).replace("Z", "+00:00")).timestamp()
        except ValueError:
            continue
    etag = info.get("ETag") or info.get("etag") or info.get("md5Hash")
    return float(int.from_bytes(str(etag).encode()[:6], "big")) if etag else 0.0


def read_trailer_map(path: str) -> list[tuple[str, str]]:
    """``glob,trailer`` rows of a CSV file (a header row ``glob,trailer`` is required).

    Raises
    ------
    FleetUserError
        Naming the file and line of the first bad row.
    """
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except OSError as exc:
        raise FleetUserError(f"--trailer-map {path}: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise FleetUserError(f"--trailer-map {path}: not a CSV file ({exc})") from None
    out: list[tuple[str, str]] = []
    header_seen = False
    for lineno, raw in enumerate(rows, start=1):
        cells = [c.strip() for c in raw]
        if not any(cells) or cells[0].startswith("#"):
            continue
        if not header_seen:
            if [c.lower() for c in cells] != ["glob", "trailer"]:
                raise FleetUserError(
                    f"--trailer-map {path}:{lineno}: expected the header 'glob,trailer', "
                    f"got {','.join(raw)!r}"
                )
            header_seen = True
            continue
        if len(cells) != 2 or not cells[0] or not cells[1]:
            raise FleetUserError(
                f"--trailer-map {path}:{lineno}: expected 2 non-empty columns glob,trailer, "
                f"got {','.join(raw)!r}"
            )
        out.append((cells[0], cells[1]))
    if not header_seen:
        raise FleetUserError(f"--trailer-map {path}: empty (expected a 'glob,trailer' header)")
    if not out:
        raise FleetUserError(f"--trailer-map {path}: no rows after the header")
    return out


def match_trailer(found: Found, rows: Sequence[tuple[str, str]]) -> str | None:
    """The trailer of the first row whose glob matches the path or the file name."""
    for pattern, trailer in rows:
        if fnmatch.fnmatchcase(found.path, pattern) or fnmatch.fnmatchcase(found.name, pattern):
            return trailer
    return None

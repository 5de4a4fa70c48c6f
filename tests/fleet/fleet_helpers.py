"""Shared by tests/test_fleet*.py: a loopback Dask cluster and a drive directory."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

BAGS = Path(__file__).resolve().parents[2] / "bags"
TRAILER_MAP = "glob,trailer\n*unloaded*,thesis-unloaded\n*,thesis-loaded\n"
TRUNCATED = "truncated-ramp.mcap"
GARBAGE = "garbage.mcap"


def bundled() -> list[Path]:
    return sorted(BAGS.glob("*.mcap"))


def make_drive_dir(root: Path, *, corrupt: bool = True) -> Path:
    """The bundled bags (hard links, else copies) plus a truncated and a garbage file."""
    d = root / "drives"
    d.mkdir()
    for p in bundled():
        try:
            os.link(p, d / p.name)
        except OSError:
            shutil.copy2(p, d / p.name)
    if corrupt:
        data = (BAGS / "ramp-too-fast-loaded-left.mcap").read_bytes()
        (d / TRUNCATED).write_bytes(data[: int(len(data) * 0.6)])
        (d / GARBAGE).write_bytes(bytes((i * 7919 + 13) % 251 for i in range(50_000)))
    return d


def local_client(n_workers: int = 2):  # -> (client, cluster)
    """The tool's own LocalCluster (loopback only, processes, 1 thread per worker)."""
    from liftoff_warning.fleet.runner import make_client

    return make_client(None, n_workers)

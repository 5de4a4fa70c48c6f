"""report.html of liftoff-fleet, opened in headless Chromium: not blank, every drive in it.

Chromium is the Debian package ``chromium`` (``make venv`` installs it where missing, as
root); without it these tests are skipped, saying so.  The browser gets no network use:
the page is self-contained and the flags switch off background networking.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fleet_helpers import TRAILER_MAP, make_drive_dir

from liftoff_warning.fleet.cli import main

pytestmark = pytest.mark.timeout(600)

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    pytest.skip("chromium not installed (make venv installs the Debian package as root)")


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    root = tmp_path_factory.mktemp("fleet-report")
    drives = make_drive_dir(root)
    tmap = root / "trailers.csv"
    tmap.write_text(TRAILER_MAP)
    out = root / "out"
    rc = main(
        [str(drives), "--trailer-map", str(tmap), "-o", str(out), "--workers", "2", "--quiet"]
    )
    assert rc == 1  # two corrupt drives are error rows
    return out / "report.html", sorted(p.name for p in drives.glob("*.mcap"))


def _browser(args: list[str], timeout: float = 120) -> subprocess.CompletedProcess[str]:
    with tempfile.TemporaryDirectory(prefix="liftoff-chromium-") as profile:
        return subprocess.run(
            [_chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            stdin=subprocess.DEVNULL,
        )


def test_report_is_self_contained(report) -> None:
    page = report[0].read_text()
    assert "<link" not in page and "<img" not in page and "@import" not in page
    assert not re.search(r"""\bsrc\s*=""", page)
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", page))
    assert urls <= {"http://www.w3.org/2000/svg"}, urls  # only the SVG namespace name


def test_screenshot_not_blank(report, tmp_path) -> None:
    from PIL import Image

    shot = tmp_path / "report.png"
    p = _browser(["--window-size=1280,2000", f"--screenshot={shot}", report[0].as_uri()])
    assert shot.is_file(), p.stderr[-2000:]
    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert img.shape == (2000, 1280)
    assert img.std() > 20, f"screenshot looks blank (std {img.std():.1f})"
    assert (img < 200).mean() > 0.03  # text, bars and plots, not an empty page
    keep = Path(__file__).resolve().parents[2] / "out" / "fleet-report.png"
    keep.parent.mkdir(exist_ok=True)
    shutil.copy(shot, keep)  # for a person to look at


def test_dom_holds_every_drive(report) -> None:
    page, names = report
    p = _browser(["--dump-dom", page.as_uri()])
    dom = p.stdout
    assert "<table" in dom, p.stderr[-2000:]
    body = dom.split('id="drives"', 1)[1]
    rows = re.findall(r'<tr[^>]*data-file="([^"]+)"', body.split("</table>", 1)[0])
    assert sorted(rows) == names
    assert dom.count("<svg") >= 15 + 2  # timelines of the closest drives + distributions
    assert "ramp-too-fast-loaded-left.mcap" in dom.split('id="timelines"', 1)[1]

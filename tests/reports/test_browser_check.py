"""The browser check (scripts/browser-check) refuses what a person would see broken, in a real Chromium."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


@pytest.fixture
def chromium():
    if not (Path(CHROMIUM).is_file() or shutil.which("chromium")):
        pytest.skip(f"needs a Chromium at {CHROMIUM} (Debian's chromium package; .ci/run installs it)")


def _run(out: Path, *pages: Path):
    argv = [sys.executable, str(ROOT / "scripts" / "browser-check"), str(out), *map(str, pages)]
    return subprocess.run(argv, capture_output=True, text=True, timeout=180)


def test_a_broken_page_is_refused_for_each_thing_broken(chromium, tmp_path):
    (tmp_path / "ok.html").write_text("<html><body><p id='here'>fine</p></body></html>")
    (tmp_path / "index.html").write_text(
        "<html><body><a href='ok.html'>ok</a> <a href='#here'>no anchor here</a> <a href='gone.html'>gone</a>"
        " <img src='missing.png'> <script>console.error('boom')</script>"
        " <a href='https://example.org/'>outside: not followed</a></body></html>"
    )
    found = _run(tmp_path / "shots", tmp_path / "index.html")
    assert found.returncode == 1, found.stdout + found.stderr
    for expected in ("console error: boom", "image did not load: missing.png", "'gone.html' goes nowhere",
                     "no element with id 'here'", "request failed"):  # fmt: skip
        assert expected in found.stderr, (expected, found.stderr)
    assert "2 pages" in found.stdout and (tmp_path / "shots" / f"{tmp_path.name}_index.png").is_file()


def test_a_whole_page_passes(chromium, tmp_path):
    (tmp_path / "index.html").write_text("<html><body><p id='a'>text</p><a href='#a'>up</a></body></html>")
    found = _run(tmp_path / "shots", tmp_path / "index.html")
    assert found.returncode == 0 and "1 pages, 0 problems" in found.stdout, found.stdout + found.stderr

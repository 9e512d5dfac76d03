"""Hostile inputs with bounds: downloads that never end, trickle or lie; parameter files with a flood of unknown
keys; a design's held-out records checked before its search; and refusals whose words must show the value as
given, the option typed and the line at fault. Each is exit 2 (or an ``InputError``) with a message naming the
input, or a clear behaviour, within a bounded time."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from mrptmd.cli import main
from mrptmd.validation.building import fetch
from mrptmd.validation.building.records import RECORDS, RecordSpec

# --- records fetch: bounded in size and time, nothing partial left, the folder's usual permissions -------------

BODY = b"".join(b"%.4f %.6f\n" % (0.01 * k, 0.001 * (k % 97)) for k in range(1000))  # a record-like 20 kB file
NAME = "bounded_record.txt"
WRONG = BODY[: len(BODY) // 3] + bytes([BODY[len(BODY) // 3] ^ 0x01]) + BODY[len(BODY) // 3 + 1 :]  # one bit off


class _Server(BaseHTTPRequestHandler):
    """Serves BODY at /NAME in the way ``mode`` says: ``whole``, ``forever`` (no length, bytes until the client
    goes), ``trickle`` (the right length, one byte every ``trickle_s``), ``wrong`` (the right length, other
    bytes), ``longer`` (announces more bytes than the record has)."""

    mode = "whole"
    trickle_s = 0.05
    announce = True  # send Content-Length
    started: threading.Event

    def log_message(self, *args):
        pass

    def do_GET(self):
        self.started.set()
        try:
            self._serve()
        except OSError:  # the client gave up: what a bounded fetch does
            pass

    def _serve(self):
        self.send_response(200)
        if self.mode == "forever":
            self.end_headers()
            while True:
                self.wfile.write(BODY)
        length = len(BODY) * 10 if self.mode == "longer" else len(BODY)
        if self.announce:
            self.send_header("Content-Length", str(length))
        self.end_headers()
        if self.mode == "trickle":
            for byte in BODY:
                self.wfile.write(bytes([byte]))
                self.wfile.flush()
                time.sleep(self.trickle_s)
        elif self.mode == "wrong":
            self.wfile.write(WRONG)
        else:
            self.wfile.write(BODY)


@pytest.fixture
def one_record(monkeypatch):
    """RECORDS holds one record, BODY under NAME (the real three are not needed to test the download)."""
    spec = RecordSpec(
        "bounded", NAME, "columns", "a test record", sha256=hashlib.sha256(BODY).hexdigest(), size=len(BODY)
    )
    for name in list(RECORDS):
        monkeypatch.delitem(RECORDS, name)
    monkeypatch.setitem(RECORDS, "bounded", spec)
    return spec


@pytest.fixture
def server():
    """server(mode) -> the base URL of a local server in a thread serving BODY that way, and its started Event."""
    servers = []

    def start(mode: str, trickle_s: float = 0.05, announce: bool = True):
        started = threading.Event()
        attributes = {"mode": mode, "trickle_s": trickle_s, "announce": announce, "started": started}
        handler = type("Handler", (_Server,), attributes)
        httpd = ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        servers.append(httpd)
        return f"http://127.0.0.1:{httpd.server_address[1]}/", started

    yield start
    for httpd in servers:
        httpd.shutdown()
        httpd.server_close()


@pytest.fixture
def short_deadlines(monkeypatch):
    monkeypatch.setattr(fetch, "DEADLINE_S", 1.0)
    monkeypatch.setattr(fetch, "TIMEOUT_S", 0.5)


def _fetch(url: str, out: Path) -> tuple[int, float]:
    start = time.monotonic()
    code = main(["records", "fetch", "--base-url", url, "--to", str(out)])
    return code, time.monotonic() - start


def test_a_server_that_streams_forever_is_cut_at_the_records_size(
    one_record, server, short_deadlines, tmp_path, capsys
):
    url, _ = server("forever")
    code, seconds = _fetch(url, tmp_path / "out")
    assert code == 2 and seconds < 5
    err = capsys.readouterr().err
    assert f"record file {NAME}: download from {url}{NAME} failed" in err
    assert f"sent more than the record's {len(BODY)} bytes" in err
    assert list((tmp_path / "out").iterdir()) == []


def test_a_server_announcing_more_bytes_is_refused_before_its_body(one_record, server, tmp_path, capsys):
    url, _ = server("longer")
    code, seconds = _fetch(url, tmp_path / "out")
    assert code == 2 and seconds < 5
    assert f"the server announces {len(BODY) * 10} bytes, not the record's {len(BODY)}" in capsys.readouterr().err
    assert list((tmp_path / "out").iterdir()) == []


def test_a_trickling_server_fails_within_the_deadline_per_file(one_record, server, short_deadlines, tmp_path, capsys):
    """One byte every 50 ms never trips the per-read timeout (0.5 s); the file's deadline (1 s) stops it."""
    url, _ = server("trickle")
    code, seconds = _fetch(url, tmp_path / "out")
    assert code == 2
    assert 0.9 < seconds < fetch.DEADLINE_S + fetch.TIMEOUT_S + 1.5
    err = capsys.readouterr().err
    assert f"record file {NAME}: download from {url}{NAME} failed (not complete after 1 s" in err
    assert f"of {len(BODY)} bytes came" in err
    assert list((tmp_path / "out").iterdir()) == []


def test_wrong_bytes_are_refused_naming_both_hashes(one_record, server, tmp_path, capsys):
    url, _ = server("wrong")
    code, _ = _fetch(url, tmp_path / "out")
    assert code == 2
    err = capsys.readouterr().err
    assert f"its sha256 is {hashlib.sha256(WRONG).hexdigest()}" in err
    assert f"expected {len(BODY)} bytes with sha256 {one_record.sha256}" in err
    assert list((tmp_path / "out").iterdir()) == []


@pytest.mark.parametrize("umask", [0o022, 0o002])
def test_a_fetched_file_has_the_folders_usual_permissions(one_record, server, tmp_path, umask):
    url, _ = server("whole")
    previous = os.umask(umask)
    try:
        code, _ = _fetch(url, tmp_path / "out")
    finally:
        os.umask(previous)
    assert code == 0
    path = tmp_path / "out" / NAME
    assert path.read_bytes() == BODY
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_part_left_by_a_killed_fetch_is_removed_by_the_next(one_record, server, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = out / f".{NAME}{fetch.PART_INFIX}{dead.pid}-0000"
    stale.write_bytes(BODY[:100])
    url, _ = server("whole")
    assert _fetch(url, out)[0] == 0
    assert sorted(p.name for p in out.iterdir()) == [NAME]


def test_sigterm_mid_download_leaves_no_partial_file(server, tmp_path):
    """The command line, in its own process, terminated while a trickling server is half-way: exit 143 and the
    records folder holds nothing of the file (its partial file removed as on Ctrl-C)."""
    url, started = server("trickle", trickle_s=0.02, announce=False)  # no length: any record's name will do
    out = tmp_path / "out"
    child = subprocess.Popen(
        [sys.executable, "-m", "mrptmd", "records", "fetch", "--base-url", url, "--to", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert started.wait(60), "the fetch never reached the server"
        deadline = time.monotonic() + 30
        while not (out.is_dir() and any(out.iterdir())):  # the partial file, whatever its name
            assert time.monotonic() < deadline, "no partial file appeared"
            time.sleep(0.02)
        child.send_signal(signal.SIGTERM)
        _, err = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 143, err
    assert "terminated (SIGTERM)" in err
    assert list(out.iterdir()) == []

"""`mrptmd records fetch` against a real local HTTP server serving a copy of the shared records (in tmp_path).

The server's handler records every path asked for, so that "nothing downloaded" is seen on the wire, not only in
what the command prints.
"""

from __future__ import annotations

import functools
import hashlib
import shutil
import socket
import threading
import time
from dataclasses import replace
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from mrptmd.cli import main
from mrptmd.validation.building.records import RECORDS

FILENAMES = sorted(spec.filename for spec in RECORDS.values())


class _Handler(SimpleHTTPRequestHandler):
    requested: list[str]

    def log_message(self, *args):  # the test's output, not the server's access log
        pass

    def do_GET(self):
        self.requested.append(self.path)
        super().do_GET()


class _HalfHandler(_Handler):
    """Announces the whole file's Content-Length, sends half of its bytes and closes the connection."""

    def copyfile(self, source, outputfile):
        data = source.read()
        outputfile.write(data[: len(data) // 2])
        outputfile.flush()
        self.close_connection = True


@pytest.fixture
def served_records(records_folder, monkeypatch) -> Path:
    """The records the server serves: the real ones when here, else the project-made ones, whose hashes and sizes
    then stand in for the real files' in ``RECORDS`` (the download path is the same; only the expected bytes differ)."""
    for name, spec in list(RECORDS.items()):
        path = records_folder / spec.filename
        if _sha256(path) != spec.sha256:
            monkeypatch.setitem(RECORDS, name, replace(spec, sha256=_sha256(path), size=path.stat().st_size))
    return records_folder


@pytest.fixture
def serve(tmp_path, served_records):
    """serve(handler=_Handler, corrupt=None) -> (base URL, paths requested): a copy of the records on a local
    server, ``corrupt`` (a filename) with one byte flipped."""
    servers = []

    def start(handler=_Handler, corrupt: str | None = None):
        root = tmp_path / f"server{len(servers)}"
        root.mkdir()
        for name in FILENAMES:
            shutil.copyfile(served_records / name, root / name)
        if corrupt:
            data = bytearray((root / corrupt).read_bytes())
            data[len(data) // 3] ^= 0x01
            (root / corrupt).write_bytes(bytes(data))
        requested: list[str] = []
        handler_class = type("Handler", (handler,), {"requested": requested})
        server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(handler_class, directory=str(root)))
        threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/", requested

    yield start
    for server in servers:
        server.shutdown()
        server.server_close()


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_fetch_downloads_all_three_with_their_hashes(serve, tmp_path, served_records, capsys):
    url, requested = serve()
    out = tmp_path / "out"
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == FILENAMES
    for spec in RECORDS.values():
        assert _sha256(out / spec.filename) == spec.sha256
        assert (out / spec.filename).read_bytes() == (served_records / spec.filename).read_bytes()
    assert sorted(requested) == [f"/{name}" for name in FILENAMES]
    text = capsys.readouterr().out
    assert f"records in {out.resolve()} (3 downloaded, 0 already there)" in text
    assert f"--records {out}" in text and f"MRPTMD_RECORDS={out}" in text
    assert "PEER serves it only with an account" in text  # the source that needs a login is named


@pytest.mark.real_records("the SHA-256 and size of each real record file, as RecordSpec keeps them")
def test_the_project_records_hashes_are_the_shared_files(shared_records):
    """The SHA-256 and sizes kept in RecordSpec are those of the shared folder's files (its README's values)."""
    for spec in RECORDS.values():
        path = shared_records / spec.filename
        assert (_sha256(path), path.stat().st_size) == (spec.sha256, spec.size), spec.filename


def test_second_fetch_downloads_nothing(serve, tmp_path, capsys):
    url, requested = serve()
    out = tmp_path / "out"
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 0
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    asked = len(requested)
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 0
    assert len(requested) == asked == 3
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
    assert "(0 downloaded, 3 already there)" in capsys.readouterr().out


def test_a_present_file_with_another_hash_is_replaced(serve, tmp_path):
    url, requested = serve()
    out = tmp_path / "out"
    out.mkdir()
    stale = RECORDS["elcentro"]
    (out / stale.filename).write_text("an older, different file\n")
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 0
    assert _sha256(out / stale.filename) == stale.sha256
    assert f"/{stale.filename}" in requested


def test_corrupted_file_refused_by_name_and_not_left(serve, tmp_path, capsys):
    bad = RECORDS["mexico"]
    url, _ = serve(corrupt=bad.filename)
    out = tmp_path / "out"
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"record file {bad.filename}: download from {url}{bad.filename} failed" in err
    assert f"expected {bad.size} bytes with sha256 {bad.sha256}" in err
    # The two good files are whole and kept; of the corrupted one nothing, not even pooch's temporary file.
    assert sorted(p.name for p in out.iterdir()) == sorted(set(FILENAMES) - {bad.filename})


def test_connection_closed_halfway_refused_and_not_left(serve, tmp_path, capsys):
    url, requested = serve(handler=_HalfHandler)
    out = tmp_path / "out"
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 2
    err = capsys.readouterr().err
    for spec in RECORDS.values():
        assert f"record file {spec.filename}: download from {url}{spec.filename} failed" in err
        assert f"sha256 {spec.sha256}" in err
    assert len(requested) == 3
    assert list(out.iterdir()) == []


def _closed_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_unreachable_server_refused_quickly(tmp_path, capsys):
    url = f"http://127.0.0.1:{_closed_port()}/"
    out = tmp_path / "out"
    start = time.monotonic()
    assert main(["records", "fetch", "--base-url", url, "--to", str(out)]) == 2
    assert time.monotonic() - start < 10
    err = capsys.readouterr().err
    northridge = RECORDS["northridge"]
    assert f"record file {northridge.filename}: download from {url}{northridge.filename} failed" in err
    assert "PEER serves it only with an account" in err
    assert list(out.iterdir()) == []


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--base-url", "127.0.0.1:8000"], "--base-url 127.0.0.1:8000: not a URL"),
        (["--base-url", "file:///tmp/records"], "--base-url file:///tmp/records: not a URL"),
        (["--to", "{file}"], "records folder {file} is a file"),
    ],
)
def test_bad_input_exits_2_naming_it(tmp_path, capsys, argv, named):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    argv = [arg.format(file=a_file) for arg in argv]
    assert main(["records", "fetch", *argv]) == 2
    assert named.format(file=a_file) in capsys.readouterr().err


@pytest.mark.parametrize("with_shared", [True, False])
def test_default_folder_beside_the_project(serve, tmp_path, monkeypatch, capsys, with_shared):
    """Without --to: ../shared/records when the project's parent holds shared/, else the project's build/records."""
    url, _ = serve()
    project = tmp_path / "work" / "project"
    project.mkdir(parents=True)
    (project / "pyproject.toml").write_text('[project]\nname = "mrptmd"\n')
    if with_shared:
        (tmp_path / "work" / "shared").mkdir()
    monkeypatch.delenv("MRPTMD_PROJECT", raising=False)
    monkeypatch.chdir(project)
    assert main(["records", "fetch", "--base-url", url]) == 0
    expected = tmp_path / "work" / "shared" / "records" if with_shared else project / "build" / "records"
    assert sorted(p.name for p in expected.iterdir()) == FILENAMES
    assert f"records in {expected.resolve()}" in capsys.readouterr().out

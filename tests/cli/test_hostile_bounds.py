"""Hostile inputs with bounds: downloads that never end, trickle or lie; parameter files with a flood of unknown
keys; a design's held-out records checked before its search; and refusals whose words must show the value as
given, the option typed and the line at fault. Each is exit 2 (or an ``InputError``) with a message naming the
input, or a clear behaviour, within a bounded time."""

from __future__ import annotations

import hashlib
import math
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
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
def one_record():
    """RECORDS holds one record, BODY under NAME (the real three are not needed to test the download); the three
    come back after, in their order (monkeypatch's undo would reverse it)."""
    spec = RecordSpec(
        "bounded", NAME, "columns", "a test record", sha256=hashlib.sha256(BODY).hexdigest(), size=len(BODY)
    )
    saved = dict(RECORDS)
    RECORDS.clear()
    RECORDS["bounded"] = spec
    try:
        yield spec
    finally:
        RECORDS.clear()
        RECORDS.update(saved)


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


# --- a flood of unknown keys: the first 20 named, the rest counted, at once -----------------------------------

FLOOD = 300_000


def test_300000_unknown_keys_are_named_20_and_counted(tmp_path, capsys):
    path = tmp_path / "params.toml"
    path.write_text("[device]\nm_p = 1.0\n" + "".join(f"stray_{k} = 1\n" for k in range(FLOOD)))
    start = time.monotonic()
    assert main(["params", "--check", str(path)]) == 2
    seconds = time.monotonic() - start
    err = capsys.readouterr().err
    assert f"{path}: [device] stray_0: unknown key" in err and f"{path}: [device] stray_19: unknown key" in err
    assert "stray_20:" not in err
    assert f"{path}: [device] ... and {FLOOD - 20:,} more unknown keys" in err
    assert len(err) < 10_000 and seconds < 30  # was 57 MB in 13 s


def _study(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(f'[study]\nrecords = []\n{extra}[[families]]\nsite = "firm"\ncount = 1\nseed = 1\n')
    return path


@pytest.mark.parametrize("where", ["[study]", "[controller]", "[design]"])
def test_unknown_keys_of_every_file_kind_are_counted_past_20(tmp_path, where):
    from mrptmd.base.errors import InputError
    from mrptmd.validation.design.config import load_design
    from mrptmd.validation.ensemble.config import load_study
    from mrptmd.validation.studies.parameter_files import load_settings

    strays = "".join(f"stray_{k} = 1\n" for k in range(500))
    if where == "[study]":
        path, load = _study(tmp_path, strays), load_study
    elif where == "[controller]":
        path, load = tmp_path / "params.toml", load_settings
        path.write_text("[controller]\n" + strays)
    else:
        path, load = tmp_path / "design.toml", load_design
        path.write_text(DESIGN_FILE.replace("[constraints]", strays + "\n[constraints]"))
    with pytest.raises(InputError) as caught:
        load(path)
    lines = [line for line in str(caught.value).splitlines() if "stray_" in line]
    assert len(lines) == 20, str(caught.value)[:2000]
    assert f"{path}: {where} ... and 480 more unknown keys" in str(caught.value)


def test_unknown_tables_of_a_parameter_file_are_counted_past_20(tmp_path):
    from mrptmd.validation.parameters import ParameterError
    from mrptmd.validation.studies.parameter_files import load_settings

    path = tmp_path / "params.toml"
    path.write_text("".join(f"[stray_{k}]\n" for k in range(500)))
    with pytest.raises(ParameterError) as caught:
        load_settings(path)
    assert len(caught.value.problems) == 21
    assert caught.value.problems[-1] == f"{path}: ... and 480 more unknown tables (the first 20 are named above)"


# --- a design's records checked before its search --------------------------------------------------------------

DESIGN_FILE = """\
[design]
controllers = ["passive", "stft"]
objectives = ["p50:rms_disp_top", "p90:peak_drift"]
population = 2
generations = 1
seed = 1
fragility_scales = [1.0]
detuning = [1.0]

[constraints]
"max:pendulum_angle_deg" = 60.0

[baseline]
search = false

[building]

[[motions]]
site = "firm"
design = 1
held_out = 1
seed = 100
"""


def _record(path: Path, seconds: float, dt: float = 0.01, jump_at: int | None = None) -> Path:
    """A decaying 1 Hz wave in two columns (time [s], acceleration [g]); ``jump_at``: from that row on, time 5 s on."""
    rows = []
    for k in range(int(round(seconds / dt)) + 1):
        t = k * dt + (5.0 if jump_at is not None and k >= jump_at else 0.0)
        rows.append(f"{t:.4f} {0.3 * math.exp(-k * dt / 10) * math.sin(2 * math.pi * (k * dt + 0.25)):.6f}\n")
    path.write_text("".join(rows))
    return path


def test_a_held_out_record_the_controller_cannot_serve_is_refused_before_the_search(tmp_path, capsys, monkeypatch):
    """2.5 s of record is 0.625 s of model time: shorter than the STFT controller's 1 s window. Played only after
    the search (it is held out), it was refused only then."""
    from mrptmd.validation.design import run as design_run

    def searched(config, *args, **kwargs):
        raise AssertionError("the search started")

    monkeypatch.setattr(design_run, "run_design", searched)
    (tmp_path / "records").mkdir()
    _record(tmp_path / "records" / "short.txt", 2.5)
    path = tmp_path / "design.toml"
    path.write_text(DESIGN_FILE + '\n[records]\nfolder = "records"\n')
    start = time.monotonic()
    assert main(["design", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    seconds = time.monotonic() - start
    err = capsys.readouterr().err
    assert f"{path}: [records] folder" in err and "short.txt: the stft controller cannot serve it" in err
    assert "window_s = 1 s: longer than record short.txt" in err
    assert seconds < 60


# --- misleading words ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--mode", "constant_current", "--current", "3.0000001"], "--current 3.0000001: allowed [0, 3] A"),
        (["--mode", "constant_current", "--current=-1e-9"], "--current -1e-09: allowed [0, 3] A"),
        (["--mode", "passive_off", "--k-s", "0"], "--k-s 0: allowed (0, inf) N/m (every storey's stiffness)"),
        (["--mode", "passive_off", "--k-s", "nan"], "--k-s nan: allowed (0, inf) N/m"),
        (["--mode", "passive_off", "--c-s", "-1"], "--c-s -1: allowed [0, inf) N*s/m (every storey's damping)"),
    ],
)
def test_a_refused_option_is_named_with_its_value_as_given(tmp_path, capsys, argv, message):
    record = _record(tmp_path / "motion.txt", 20.0)
    assert main(["seismic", "--record", str(record), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert len(err.strip().splitlines()) == 1


def test_a_time_jump_is_reported_at_its_own_line(tmp_path, capsys):
    """Row 4001 jumps 5 s: the mean step moves off every step, and the first step (line 2) used to be blamed."""
    record = _record(tmp_path / "jump.txt", 60.0, jump_at=4000)
    assert main(["seismic", "--record", str(record), "--mode", "passive_off"]) == 2
    err = capsys.readouterr().err
    assert f"{record}, line 4001: non-uniform time step: time 45 s after 39.99 s on line 4000" in err, err
    assert "where the record's step is 0.01 s" in err


def test_a_band_of_only_the_0_hz_bin_is_refused_without_a_warning(tmp_path, capsys):
    """band_hz = [0, 0.5] with a 1 s window holds only the 0 Hz bin (the window's mean): Eq. 23 gives 0 Hz and
    the amplitude's conversion divided by it (a raw RuntimeWarning), the run went on."""
    record = _record(tmp_path / "motion.txt", 20.0)
    params = tmp_path / "dc.toml"
    params.write_text("[controller]\nband_hz = [0.0, 0.5]\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a leaked warning fails the test
        code = main(["seismic", "--record", str(record), "--params", str(params)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"{params}: [controller] band_hz = (0.0, 0.5) Hz holds only the 0 Hz bin (the window's mean)" in err
    assert "band_hz = [0, 1] or wider" in err and "at least 2 s long" in err


@pytest.fixture
def no_seismic_run(monkeypatch):
    """A seismic run that starts fails the test: the refusal must come before any work."""
    from mrptmd.validation.api.seismic_request import SeismicRequest

    def resolve(self, say=None):
        raise AssertionError("the run started")

    monkeypatch.setattr(SeismicRequest, "resolve", resolve)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("t" * 296 + ".csv", "the name tttttttttttttttttttttttt... is 300 bytes long; at most 241 bytes"),
        # 250 bytes fit a name, not its staging copy (".NAME.XXXXXXXX.tmp"), which failed after the run
        ("t" * 246 + ".csv", "is 250 bytes long; at most 241 bytes (the 14 bytes of a file written aside"),
        ("table\udcff.csv", "table\\xff.csv: not UTF-8 (byte 0xff"),
    ],
)
def test_a_seismic_table_name_it_cannot_write_is_refused_before_the_run(
    tmp_path, monkeypatch, capsys, no_seismic_run, name, message
):
    monkeypatch.chdir(tmp_path)
    record = _record(tmp_path / "motion.txt", 20.0)
    assert main(["seismic", "--record", str(record), "--mode", "passive_off", "--out", name]) == 2
    err = capsys.readouterr().err
    assert "--out " in err and message in err, err
    assert list(tmp_path.iterdir()) == [record]


@pytest.mark.parametrize("command", ["validate", "design", "bench"])
@pytest.mark.parametrize(
    ("out", "message"),
    [("o" * 300, "is 300 bytes long; at most 255 bytes: give a shorter name"), ("out\udcff", "out\\xff: not UTF-8")],
)
def test_an_output_folder_it_cannot_make_or_print_is_refused_before_any_task(
    tmp_path, monkeypatch, capsys, command, out, message
):
    monkeypatch.chdir(tmp_path)
    argv = {"validate": ["validate", "--quick"], "bench": ["bench"], "design": ["design"]}[command]
    if command == "design":
        from mrptmd.validation.design import run as design_run

        monkeypatch.setattr(design_run, "run_design", lambda *a, **k: pytest.fail("the search started"))
        (tmp_path / "design.toml").write_text(DESIGN_FILE)
        argv = [*argv, "--config", "design.toml"]
    start = time.monotonic()
    assert main([*argv, "--out", out]) == 2
    seconds = time.monotonic() - start
    err = capsys.readouterr().err
    assert err.startswith("mrptmd: --out ") and message in err, err
    assert seconds < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == (["design.toml"] if command == "design" else [])


def test_a_study_controllers_current_just_past_the_range_is_shown_as_given():
    from mrptmd.base.errors import InputError
    from mrptmd.validation.ensemble.config import parse_controller

    with pytest.raises(InputError, match=r"current 3\.0000001 A outside the damper's \[0, 3\] A"):
        parse_controller("passive:3.0000001")

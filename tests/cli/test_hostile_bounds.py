"""Hostile inputs with bounds: downloads that never end, trickle or lie; parameter files with a flood of unknown
keys; a design's held-out records checked before its search; and refusals whose words must show the value as
given, the option typed and the line at fault. Each is exit 2 (or an ``InputError``) with a message naming the
input, or a clear behaviour, within a bounded time. The exit codes and words are the catalogue's
(bad_input_cases.toml), the manual's table."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import bad_input_catalogue as catalogue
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


def _served(case, tmp_path, url: str) -> catalogue.Outcome:
    """The fetch case run against ``url``, the record's name, sizes and hashes its words name."""
    values = {"url": url, "name": NAME, "size": len(BODY), "announced": len(BODY) * 10}
    values |= {"sha256": hashlib.sha256(BODY).hexdigest(), "wrong_sha256": hashlib.sha256(WRONG).hexdigest()}
    outcome = catalogue.run(case, tmp_path, **values)
    catalogue.check(case, outcome)
    assert list((tmp_path / "out").iterdir()) == []  # nothing partial left
    return outcome


@catalogue.parametrize("fetch-streams-forever")
def test_a_server_that_streams_forever_is_cut_at_the_records_size(one_record, server, short_deadlines, tmp_path, case):
    url, _ = server("forever")
    assert _served(case, tmp_path, url).seconds < 5


@catalogue.parametrize("fetch-announces-more-bytes")
def test_a_server_announcing_more_bytes_is_refused_before_its_body(one_record, server, tmp_path, case):
    url, _ = server("longer")
    assert _served(case, tmp_path, url).seconds < 5


@catalogue.parametrize("fetch-trickles")
def test_a_trickling_server_fails_within_the_deadline_per_file(one_record, server, short_deadlines, tmp_path, case):
    """One byte every 50 ms never trips the per-read timeout (0.5 s); the file's deadline (1 s) stops it."""
    url, _ = server("trickle")
    assert 0.9 < _served(case, tmp_path, url).seconds < fetch.DEADLINE_S + fetch.TIMEOUT_S + 1.5


@catalogue.parametrize("fetch-wrong-bytes")
def test_wrong_bytes_are_refused_naming_both_hashes(one_record, server, tmp_path, case):
    url, _ = server("wrong")
    _served(case, tmp_path, url)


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


@catalogue.parametrize("fetch-sigterm")
def test_sigterm_mid_download_leaves_no_partial_file(server, tmp_path, case):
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
    assert child.returncode == case.exit, err
    assert all(piece in err for piece in case.expected({})), err
    assert list(out.iterdir()) == []


# --- a flood of unknown keys: the first 20 named, the rest counted, at once -----------------------------------


@catalogue.parametrize("params-unknown-key-flood")
def test_300000_unknown_keys_are_named_20_and_counted(tmp_path, case):
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert "stray_20:" not in outcome.err
    assert len(outcome.err) < 10_000 and outcome.seconds < 30  # was 57 MB in 13 s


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


@catalogue.parametrize("design-held-out-record-too-short")
def test_a_held_out_record_the_controller_cannot_serve_is_refused_before_the_search(tmp_path, monkeypatch, case):
    """2.5 s of record is 0.625 s of model time: shorter than the STFT controller's 1 s window. Played only after
    the search (it is held out), it was refused only then."""
    from mrptmd.validation.design import run as design_run

    def searched(config, *args, **kwargs):
        raise AssertionError("the search started")

    monkeypatch.setattr(design_run, "run_design", searched)
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert outcome.seconds < 60


# --- misleading words ------------------------------------------------------------------------------------------


@catalogue.parametrize("seismic-current-just-*", "seismic-storey-stiffness-*", "seismic-storey-damping-minus-1")
def test_a_refused_option_is_named_with_its_value_as_given(tmp_path, case):
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert len(outcome.err.strip().splitlines()) == 1, outcome.err


@catalogue.parametrize("record-time-jump")
def test_a_time_jump_is_reported_at_its_own_line(tmp_path, case):
    """Row 4001 jumps 5 s: the mean step moves off every step, and the first step (line 2) used to be blamed."""
    catalogue.check(case, catalogue.run(case, tmp_path))


@catalogue.parametrize("file-band-only-the-0-hz-bin")
def test_a_band_of_only_the_0_hz_bin_is_refused_without_a_warning(tmp_path, case):
    """band_hz = [0, 0.5] with a 1 s window holds only the 0 Hz bin (the window's mean): Eq. 23 gives 0 Hz and
    the amplitude's conversion divided by it (a raw RuntimeWarning), the run went on."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a leaked warning fails the test
        outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)


@pytest.fixture
def no_seismic_run(monkeypatch):
    """A seismic run that starts fails the test: the refusal must come before any work."""
    from mrptmd.validation.api.seismic_request import SeismicRequest

    def resolve(self, say=None):
        raise AssertionError("the run started")

    monkeypatch.setattr(SeismicRequest, "resolve", resolve)


@catalogue.parametrize("seismic-table-name-*")
def test_a_seismic_table_name_it_cannot_write_is_refused_before_the_run(tmp_path, no_seismic_run, case):
    """250 bytes fit a name, not its staging copy (".NAME.XXXXXXXX.tmp"), which failed after the run."""
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert list(tmp_path.iterdir()) == [outcome.values["record"]]


@catalogue.parametrize("validate-out-*", "design-out-*", "bench-out-*")
def test_an_output_folder_it_cannot_make_or_print_is_refused_before_any_task(tmp_path, monkeypatch, case):
    if case.command == "design":
        from mrptmd.validation.design import run as design_run

        monkeypatch.setattr(design_run, "run_design", lambda *a, **k: pytest.fail("the search started"))
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert outcome.err.startswith("mrptmd: --out ") and outcome.seconds < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == (["design.toml"] if case.command == "design" else [])


def test_a_study_controllers_current_just_past_the_range_is_shown_as_given():
    from mrptmd.base.errors import InputError
    from mrptmd.validation.ensemble.config import parse_controller

    with pytest.raises(InputError, match=r"current 3\.0000001 A outside the damper's \[0, 3\] A"):
        parse_controller("passive:3.0000001")

"""Ctrl-C during `mrptmd design` while its Dask tasks run: one line, exit 130, the finished evaluations kept and the
folder's lock released; SIGTERM the same, exit 143. Never a traceback or a word from Dask's workers or scheduler."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
STARTED_WITHIN_S = 300  # the cluster, the compiled cores and a first quarter of a generation, on a busy machine
# Stopping waits for the workers' running tasks to be cut off and the cluster closed: seconds on a quiet machine,
# past two minutes once on one at load 10 (a whole design search and a CI run beside it).
STOPPED_WITHIN_S = 300


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(log: Path, text: str, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + STARTED_WITHIN_S
    while text not in log.read_text():
        assert process.poll() is None, f"design ended before {text!r}:\n{log.read_text()}"
        assert time.monotonic() < deadline, f"no {text!r} within {STARTED_WITHIN_S} s:\n{log.read_text()}"
        time.sleep(0.2)


@pytest.mark.parametrize(
    ("how", "code", "word"),
    [
        ("SIGINT to the process group, as a terminal's Ctrl-C", 130, "interrupted"),
        ("SIGTERM to the command alone", 143, "terminated (SIGTERM)"),
    ],
)
def test_a_stopped_search_says_one_line_and_keeps_what_finished(tmp_path, how, code, word):
    from mrptmd.base.locks import output_lock

    out, log = tmp_path / "out", tmp_path / "design.log"
    # The example search with its passive controller alone: its candidates need no current law mapped on each
    # worker first, so the stop comes seconds sooner; still eight candidates of a generation on two workers.
    example = (ROOT / "examples" / "design.toml").read_text()
    both = 'controllers = ["passive", "amplitude_aware"]'
    assert example.count(both) == 1, "examples/design.toml no longer asks for these controllers: update the test"
    config = tmp_path / "design.toml"
    config.write_text(example.replace(both, 'controllers = ["passive"]'))
    argv = [sys.executable, "-m", "mrptmd", "design", "--config", str(config)]
    with log.open("w") as stream:
        # A session of its own: the signal reaches it and its workers only, as Ctrl-C reaches a terminal's job.
        process = subprocess.Popen(
            [*argv, "--out", str(out), "--workers", "2"],
            stdout=stream,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            # as a terminal's job gets it: a test run started in the background of a non-interactive shell
            # inherits SIGINT ignored, and Python then never raises KeyboardInterrupt
            preexec_fn=_default_sigint,
        )
    try:
        _wait_for(log, "evaluated,", process)  # a quarter of the first generation done, the rest running
        if how.startswith("SIGINT"):
            os.killpg(process.pid, signal.SIGINT)
        else:
            process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=STOPPED_WITHIN_S) == code, log.read_text()
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    lines = log.read_text().splitlines()
    said = f"design: {word}; the evaluations finished so far are stored in {out}, run again to resume"
    assert lines[-1] == said, lines
    assert all(line.startswith("[design] ") for line in lines[:-1]), lines  # nothing from Dask, no traceback
    # What the progress lines counted is in the store, and the folder is free for the run that resumes.
    counted = max(int(line.split(": ")[-1].split("/")[0]) for line in lines if " evaluated," in line)
    stored = sum(len(pd.read_parquet(part)) for part in (out / "evaluations").glob("part-*.parquet"))
    assert stored >= counted > 0
    with output_lock(out, "test"):
        pass

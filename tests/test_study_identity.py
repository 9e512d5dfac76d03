"""A study's results are the results of one study: task ids from content, a resume with another config refused
(or ``--fresh``), duplicates refused, a retried task's rows replacing its old ones, one writer per folder, SIGTERM
as Ctrl-C. Tiny studies: one firm synthetic motion (30 s), one scale, one or two controllers."""

from __future__ import annotations

import io
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from mrptmd.base.errors import InputError
from mrptmd.base.locks import LOCK_NAME, FolderLockedError, Terminated, output_lock, terminate_as_interrupt
from mrptmd.cli import main
from mrptmd.validation.building.synthetic_motions import SITES, write_family
from mrptmd.validation.ensemble import identity, runner
from mrptmd.validation.ensemble import tasks as ensemble_tasks
from mrptmd.validation.ensemble.config import StudyConfigError, Task, Variant, load_study, tasks
from mrptmd.validation.ensemble.dataset import parts, read_part, read_results
from mrptmd.validation.ensemble.runner import run_study

BASE = {"scales": [1.0], "controllers": ["passive_off"], "building": {}, "variant": None, "seed": 5}


def _config_text(scales, controllers, building, variant, seed, records=None) -> str:
    text = f"[study]\nscales = {json.dumps(scales)}\ncontrollers = {json.dumps(controllers)}\nchunk_size = 1\n"
    if records:
        text += f'records = "{records}"\n'
    if building:
        text += "[building]\n" + "".join(f"{k} = {v}\n" for k, v in building.items())
    text += f'[[families]]\nsite = "firm"\ncount = 1\nseed = {seed}\n'
    if variant:
        text += (
            f'[[variants]]\nname = "as derived"\n[[variants]]\nname = "damped"\nbuilding = {{ zeta_1 = {variant} }}\n'
        )
    return text


def _write(path: Path, **changes) -> Path:
    path.write_text(_config_text(**{**BASE, **changes}))
    return path


def _run(path: Path, out: Path, client, **kwargs):
    log = []
    result = run_study(load_study(path), out, client=client, log=log.append, progress_stream=io.StringIO(), **kwargs)
    return result, log


def _rows(out: Path) -> pd.DataFrame:
    frame = read_results(out)
    return frame.sort_values(["task_id", "quantity", "floor"]).reset_index(drop=True)


def _raw_rows(out: Path) -> pd.DataFrame:
    """Every row of every part file as written (no latest-row-wins)."""
    return pd.concat([read_part(p) for p in parts(out / "results")], ignore_index=True)


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    with Client(cluster) as c:
        yield c
    cluster.close()


# -- task ids ---------------------------------------------------------------------------------------------------


def test_a_task_id_hashes_everything_that_changes_its_result(monkeypatch):
    base = dict(motion=Path("m/firm_000.txt"), scale=1.0, controller="stft", variant=Variant("v"), motion_sha256="a")
    first = Task(**base).id
    assert Task(**base).id == first
    nominal = Variant("v", device={"k_t": _nominal("k_t")})
    assert Task(**{**base, "variant": nominal}).id == first  # the device as simulated, not as written
    assert Task(**base, study_building={"f_1_hz": 3}).id == Task(**base, study_building={"f_1_hz": 3.0}).id
    variants = {
        "motion bytes": {"motion_sha256": "b"},
        "motion name": {"motion": Path("m/firm_001.txt")},
        "scale": {"scale": 2.0},
        "controller": {"controller": "passive:0.3"},
        "device": {"variant": Variant("v", device={"k_t": 0.5})},
        "form": {"variant": Variant("v", form={"name": "torque_scale", "kappa": 0.2})},
        "variant building": {"variant": Variant("v", building={"zeta_1": 0.05})},
        "study building": {"study_building": {"f_1_hz": 3.0}},
        "variant name": {"variant": Variant("w")},
    }
    ids = {what: Task(**{**base, **change}).id for what, change in variants.items()}
    assert first not in ids.values() and len(set(ids.values())) == len(ids), ids
    for what, name, value in (
        ("code", "code_version", lambda: "another code version"),
        ("similitude", "_similitude", lambda: "another similitude"),
        ("controller settings", "controller_settings", lambda c: "another window"),
    ):
        with monkeypatch.context() as m:
            m.setattr(identity, name, value)
            assert Task(**base).id != first, what


def _nominal(name: str) -> float:
    from mrptmd.generated import parameters

    return dict(zip(parameters.PARAM_NAMES, parameters.NOMINAL_VALUES, strict=True))[name]


def test_the_code_version_covers_the_generated_package_and_the_simulation_core():
    files = identity.code_files()
    for name in (
        "generated/building.py",
        "generated/parameters.py",
        "validation/building/simulation.py",
        "validation/building/controllers.py",
        "validation/numerics/compiled.py",
        "validation/ensemble/tasks.py",
        "validation/published/data/published_device.csv",
        "validation/building/synthetic_motions.py",  # what makes a synthetic motion: its id is its inputs
        "validation/ensemble/config.py",  # a variant's building merged into the study's
        "validation/ensemble/runner.py",  # the map behind the amplitude-aware law
    ):
        assert name in files, name
    code = {name: digest for name, digest in files.items() if not name.startswith("library ")}
    assert all(len(digest) == 64 for digest in code.values())
    import casadi

    assert files["library casadi"] == casadi.__version__


# -- a changed config: refused, or --fresh; never mixed ---------------------------------------------------------


def test_a_rerun_with_a_changed_building_is_refused_naming_the_change(tmp_path, client, capsys):
    path, out = _write(tmp_path / "s.toml"), tmp_path / "out"
    _run(path, out, client)
    before, toml = _rows(out), (out / "study.toml").read_text()
    _write(path, building={"f_1_hz": 3.0, "zeta_1": 0.05})
    started = time.perf_counter()
    assert main(["study", "--config", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - started < 5
    assert "[building] f_1_hz: unset -> 3.0" in err and "[building] zeta_1: unset -> 0.05" in err, err
    assert "--out DIR" in err and "--fresh" in err and len(err.strip().splitlines()) == 1
    pd.testing.assert_frame_equal(_rows(out), before)  # nothing of the old study rewritten
    assert (out / "study.toml").read_text() == toml and not (out / LOCK_NAME).exists()


def test_other_changes_are_named_too(tmp_path, client):
    path, out = _write(tmp_path / "s.toml"), tmp_path / "out"
    _run(path, out, client)
    _write(path, scales=[1.0, 2.0], controllers=["passive_off", "stft"], variant=0.05)
    with pytest.raises(InputError) as caught:
        _run(path, out, client)
    text = str(caught.value)
    for piece in ("[study] scales: [1.0] -> [1.0, 2.0]", "[study] controllers", "[[variants]] 'damped' added"):
        assert piece in text, text
    _write(path, seed=6)
    with pytest.raises(InputError, match=r"\[\[families\]\] site 'firm' seed: 5 -> 6"):
        _run(path, out, client)
    path.write_text(_config_text(**BASE).replace("count = 1", "count = 2"))
    with pytest.raises(InputError, match=r"\[\[families\]\] site 'firm' count: 1 -> 2"):
        _run(path, out, client)
    _write(path)
    (out / "study_identity.json").write_text(
        json.dumps({**json.loads((out / "study_identity.json").read_text()), "sha256": "x", "code": {"a.py": "1"}})
    )
    with pytest.raises(InputError, match="code: a.py removed"):
        _run(path, out, client)
    (out / "study_identity.json").unlink()
    with pytest.raises(InputError, match="without a recorded identity"):
        _run(path, out, client)


EDITS = st.fixed_dictionaries(
    {
        "scales": st.sampled_from([[1.0], [0.5], [0.5, 1.0]]),
        "controllers": st.sampled_from([["passive_off"], ["passive_on"], ["passive_off", "passive:0.3"]]),
        "building": st.sampled_from([{}, {"f_1_hz": 3.0}, {"zeta_1": 0.05, "amplitude_factor": 0.8}]),
        "variant": st.sampled_from([None, 0.04]),
        "seed": st.sampled_from([5, 6]),
    }
)


@settings(max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edit=EDITS, done=st.integers(min_value=0, max_value=2))
@example(edit={**BASE, "building": {"f_1_hz": 3.0}}, done=1)  # the case: refused, then --fresh
@example(edit=BASE, done=1)  # no edit: an interrupted study resumes
def test_a_study_resumed_after_an_edit_equals_a_fresh_run_of_the_edited_config(client, edit, done):
    """Interrupted after ``done`` tasks, edited: into the same folder it is refused, or it resumes when the edit
    changed nothing; with --fresh it gives the rows of a fresh run of the edited config, row for row."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path, out, fresh_out = tmp / "s.toml", tmp / "out", tmp / "fresh"
        _write(path)
        if done:
            _run(path, out, client, max_tasks=done)
        _write(path, **edit)
        changed = edit != BASE
        if done and changed:
            with pytest.raises(InputError, match="different study"):
                _run(path, out, client)
            _run(path, out, client, fresh=True)
        else:
            _run(path, out, client)  # nothing to mix: an empty folder, or the same study resumed
        _run(path, fresh_out, client)
        pd.testing.assert_frame_equal(_rows(out), _rows(fresh_out))
        assert _raw_rows(out).shape == _rows(out).shape  # no row twice


def test_fresh_through_the_command_line_empties_the_study_and_runs_the_edit(tmp_path, client, capsys, monkeypatch):
    from distributed import Client, LocalCluster

    def small_cluster(scheduler, workers):
        return Client(LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None))

    monkeypatch.setattr(runner, "_client", small_cluster)
    path, out = _write(tmp_path / "s.toml"), tmp_path / "out"
    (out / "mine").mkdir(parents=True)  # not the study's: left alone
    assert main(["study", "--config", str(path), "--out", str(out)]) == 0
    _write(path, building={"f_1_hz": 3.0})
    assert main(["study", "--config", str(path), "--out", str(out)]) == 2
    assert main(["study", "--config", str(path), "--out", str(out), "--fresh"]) == 0
    assert (
        "--fresh: removed results, motions, study.toml, provenance.json, study_identity.json" in capsys.readouterr().out
    )
    _run(path, tmp_path / "again", client)
    pd.testing.assert_frame_equal(_rows(out), _rows(tmp_path / "again"))
    assert (out / "mine").is_dir() and "f_1_hz = 3.0" in (out / "study.toml").read_text()
    assert main(["study", "--config", str(path), "--out", str(out), "--fresh", "--report"]) == 2


# -- duplicates -------------------------------------------------------------------------------------------------


def test_duplicates_in_a_config_are_refused(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(
        '[study]\nscales = [1, 1.0, 2.0]\ncontrollers = ["passive:0.3", "passive:0.30", "stft", "stft"]\n'
        '[[families]]\nsite = "firm"\n[[families]]\nsite = "firm"\nseed = 9\n'
        '[[variants]]\nname = "a"\ndevice = { k_t = 0.5 }\n[[variants]]\nname = "b"\ndevice = { k_t = 0.5 }\n'
    )
    with pytest.raises(StudyConfigError) as caught:
        load_study(path)
    text = str(caught.value)
    for piece in (
        "'passive:0.3' and 'passive:0.30' are one controller twice",
        "'stft' and 'stft'",
        "scales: 1 given twice",
        "#1, #2 are all site 'firm'",
        "'a' and 'b' are the same variant",
    ):
        assert piece in text, text


def test_the_same_motion_under_two_names_is_refused(tmp_path, capsys):
    records = tmp_path / "records"
    (motion,) = write_family(records, SITES["firm"], 1, 5)
    (records / "copy.txt").write_bytes(motion.read_bytes())
    path = tmp_path / "r.toml"
    path.write_text(f'[study]\nrecords = "{records}"\ncontrollers = ["passive_off"]\n')
    assert main(["study", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "copy.txt and firm_000.txt are the same record (identical bytes)" in err, err
    config = load_study(_write(tmp_path / "s.toml"))
    with pytest.raises(InputError, match="firm_000.txt and copy.txt are the same motion"):
        tasks(config, [motion, records / "copy.txt"])
    with pytest.raises(InputError, match="listed twice: firm_000.txt"):
        tasks(config, [motion, motion])


# -- failed tasks: a retry replaces, the latest row wins ---------------------------------------------------------


def test_a_retry_on_a_still_bad_record_keeps_one_failed_row(tmp_path, client):
    records = tmp_path / "records"
    records.mkdir()
    (records / "broken.AT2").write_text("not\na\nPEER\nfile\n1 2 3\n")
    path = _write(tmp_path / "s.toml", records=records)
    out = tmp_path / "out"
    first, _ = _run(path, out, client)
    assert (first.tasks_run, first.tasks_failed) == (2, 1)
    again, _ = _run(path, out, client, retry_failed=True)
    assert (again.tasks_run, again.tasks_failed) == (1, 1)
    raw = _raw_rows(out)
    assert (raw["status"] == "failed").sum() == 1 and raw.groupby("task_id").ngroups == 2


def test_a_fixed_failure_replaces_the_failed_row(tmp_path, client, monkeypatch):
    path, out = _write(tmp_path / "s.toml", controllers=["passive_off", "passive_on"]), tmp_path / "out"
    real = ensemble_tasks.simulation.simulate

    def fails_on(record, mode, *args, **kwargs):
        if mode == "passive_on":
            raise FloatingPointError("diverged (a test)")
        return real(record, mode, *args, **kwargs)

    monkeypatch.setattr(ensemble_tasks.simulation, "simulate", fails_on)
    _run(path, out, client)
    monkeypatch.setattr(ensemble_tasks.simulation, "simulate", real)
    fixed, _ = _run(path, out, client, retry_failed=True)
    assert (fixed.tasks_run, fixed.tasks_failed) == (1, 0)
    assert (_raw_rows(out)["status"] == "ok").all() and (read_results(out)["status"] == "ok").all()


def test_the_latest_rows_of_a_task_win_when_reading(tmp_path):
    results = tmp_path / "out" / "results"
    results.mkdir(parents=True)
    row = {"task_id": "t", "quantity": "", "floor": "", "value": float("nan"), "status": "failed", "reason": "x"}
    pd.DataFrame([row]).to_parquet(results / "part-00000.parquet")
    pd.DataFrame([{**row, "quantity": "q", "value": 1.0, "status": "ok", "reason": ""}] * 2).to_parquet(
        results / "part-00001.parquet"
    )
    frame = read_results(tmp_path / "out")
    assert list(frame["status"]) == ["ok", "ok"]
    from mrptmd.validation.ensemble.dataset import finished_ids

    assert finished_ids(results, include_failed=False) == {"t"}
    assert runner._drop_superseded(results) == 1 and [p.name for p in parts(results)] == ["part-00001.parquet"]


# -- one writer per folder --------------------------------------------------------------------------------------

HOLDER = (
    "import sys, time; from mrptmd.base.locks import output_lock\n"
    "with output_lock(sys.argv[1], 'a test holding the lock'):\n"
    "    print('locked', flush=True); time.sleep(60)\n"
)


@pytest.fixture
def holder(tmp_path):
    """A child process holding ``tmp_path/out``'s lock; stopped (SIGKILL, so its lock file stays) at the end."""
    out = tmp_path / "out"
    child = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "locked"
    yield out, child
    if child.poll() is None:
        child.kill()
    child.wait()


def test_two_studies_into_one_folder_end_with_one_refused(tmp_path, holder, client, capsys, monkeypatch):
    out, child = holder
    path = _write(tmp_path / "s.toml")
    started = time.perf_counter()
    assert main(["study", "--config", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - started < 5
    assert str(out) in err and f"pid {child.pid} on {socket.gethostname()}" in err, err
    assert "a test holding the lock" in err and len(err.strip().splitlines()) == 1
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # empty: no records, not even ../shared/records
    assert main(["validate", "--quick", "--out", str(out)]) == 2
    assert f"pid {child.pid}" in capsys.readouterr().err
    assert main(["bench", "--quick", "--no-commands", "--out", str(out)]) == 2
    assert f"pid {child.pid}" in capsys.readouterr().err
    assert not (out / "results").exists() and not (out / "bench.csv").exists()
    child.kill()
    child.wait()  # killed: its lock file stays, naming a process that is gone
    assert json.loads((out / LOCK_NAME).read_text())["pid"] == child.pid
    result, log = _run(path, out, client)
    assert result.tasks_run == 1 and not (out / LOCK_NAME).exists()
    assert any(f"taking over the stale lock of pid {child.pid}" in line for line in log), log


def test_a_lock_is_refused_to_another_thread_and_a_foreign_hosts_lock_is_left_alone(tmp_path):
    out = tmp_path / "out"
    refused = []

    def second_writer():
        try:
            with output_lock(out, "second"):
                pass
        except FolderLockedError as err:
            refused.append(str(err))

    with output_lock(out, "first"):
        with output_lock(out, "the first's own work"):  # its own thread enters again
            pass
        assert (out / LOCK_NAME).exists()
        thread = threading.Thread(target=second_writer)
        thread.start()
        thread.join()
    assert len(refused) == 1 and f"pid {os.getpid()}" in refused[0] and "`first`" in refused[0], refused
    assert not (out / LOCK_NAME).exists()
    (out / LOCK_NAME).write_text(json.dumps({"pid": 1, "host": "elsewhere.invalid", "command": "study"}))
    with pytest.raises(FolderLockedError, match="another host .*elsewhere.invalid.* remove"):
        with output_lock(out, "third"):
            pass
    assert "elsewhere.invalid" in (out / LOCK_NAME).read_text()


def test_validate_removes_the_staging_folders_of_a_dead_run(tmp_path, monkeypatch, capsys):
    from mrptmd.reports import build
    from mrptmd.validation.studies import pipeline

    monkeypatch.setenv("MRPTMD_RECORDS", "")  # empty: no records, not even ../shared/records

    def pipeline_stub(results, *_args):
        results.mkdir(parents=True)
        (results / "checks.csv").write_text("a\n")

    def report_stub(results, report, log, posteriors=None):
        report.mkdir(parents=True)
        (report / "index.html").write_text("<html></html>")

    monkeypatch.setattr(pipeline, "run_pipeline", pipeline_stub)
    monkeypatch.setattr(build, "build_report", report_stub)
    out = tmp_path / "out"
    (out / ".staging-dead1234" / "results").mkdir(parents=True)  # what a `kill -9` during validate leaves
    assert main(["validate", "--quick", "--out", str(out)]) == 0
    assert ".staging-dead1234" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [".mrptmd-output.json", "report", "results"]  # and its owner


# -- SIGTERM as Ctrl-C ------------------------------------------------------------------------------------------


def test_sigterm_keeps_the_finished_chunk_and_releases_the_lock(tmp_path, client, monkeypatch):
    path, out = (
        _write(tmp_path / "s.toml", scales=[0.5, 1.0], controllers=["passive_off", "passive_on"]),
        tmp_path / "o",
    )
    real = runner._Progress.update

    def terminate_after_two(self, failed):
        real(self, failed)
        if self.done == 2:
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(runner._Progress, "update", terminate_after_two)
    with pytest.raises(Terminated), terminate_as_interrupt():
        _run(path, out, client)
    assert not (out / LOCK_NAME).exists()
    kept = read_results(out)["task_id"].nunique()
    assert kept >= 2
    monkeypatch.setattr(runner._Progress, "update", real)
    resumed, _ = _run(path, out, client)
    assert resumed.tasks_skipped == kept and resumed.tasks_run == 4 - kept
    _run(path, tmp_path / "fresh", client)
    pd.testing.assert_frame_equal(_rows(out), _rows(tmp_path / "fresh"))


def test_sigterm_during_the_study_command_exits_143(tmp_path, monkeypatch, capsys):
    def terminated(*_args, **_kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(10)

    monkeypatch.setattr(runner, "run_study", terminated)
    previous = signal.getsignal(signal.SIGTERM)
    started = time.perf_counter()
    assert main(["study", "--config", str(_write(tmp_path / "s.toml")), "--out", str(tmp_path / "o")]) == 143
    assert time.perf_counter() - started < 5 and "terminated (SIGTERM)" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) is previous and not (tmp_path / "o" / LOCK_NAME).exists()

"""Shared fixtures, each built once per test session.

In this process: the records, the identified building and the coarse resonance map. In processes of their own,
started as the session begins and running beside the tests on the machine's second core (a test that needs one
waits for it): the examples as a user runs them, `mrptmd validate --quick`, the example design search made smaller,
the report-prose test's small studies (nominal, then with the records one seismic study in the same process; a
changed parameter) and the nominal one again for the byte-identical check. A room's own fixtures are in its
folder's conftest.py (tests/derivation: the equations' comparisons; tests/generated: the derivation; tests/design:
the in-process cluster of the design searches).

Tests that need only *some* records (formats, bad input, code paths, end-to-end runs) ask for ``records_folder``:
the real records when present, else three project-made synthetic ones in the real formats
(``validation/building/fixture_records.py``); the pytest header says which. Only a test that checks a number of
the real El Centro or Mexico City motion asks for ``shared_records``; without the records it skips and says
which number and where the records were looked for.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
# Read in place, never copied into the repository: $MRPTMD_RECORDS, else ../shared/records beside the project.
RECORDS = Path(os.environ.get("MRPTMD_RECORDS") or ROOT.parent / "shared" / "records")
RECORD_NAMES = ("elcentro", "mexico", "northridge")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def _records_source() -> str:
    return "MRPTMD_RECORDS" if os.environ.get("MRPTMD_RECORDS") else "../shared/records"


def pytest_report_header(config):
    if RECORDS.is_dir():
        return f"records: the real earthquake records at {RECORDS} (from {_records_source()})"
    return (
        f"records: none at {RECORDS} (from {_records_source()}); `records_folder` is the project-made synthetic "
        "folder, and the tests of real-record numbers skip"
    )


def pytest_runtest_setup(item):
    """Without the real records, a test that uses them (``shared_records``, directly or through ``loaded_records``)
    skips saying which real-record number it checks: its ``real_records`` mark, which every such test carries."""
    if "shared_records" in getattr(item, "fixturenames", ()) and not RECORDS.is_dir():
        mark = item.get_closest_marker("real_records")
        checks = mark.args[0] if mark else "an unnamed number (a test of the real records lacks its real_records mark)"
        pytest.skip(
            f"needs the real earthquake records, it checks {checks}: no folder at {RECORDS} (from "
            f"{_records_source()}); set MRPTMD_RECORDS or put elcentro, mexico and northridge in ../shared/records"
        )


@pytest.fixture(scope="session")
def shared_records() -> Path:
    """The real earthquake records folder, for a test that checks a number of the real motions (it skips without
    them: ``pytest_runtest_setup``)."""
    if not RECORDS.is_dir():
        pytest.skip(f"needs the real earthquake records: no folder at {RECORDS} (from {_records_source()})")
    return RECORDS


@pytest.fixture(scope="session")
def records_folder(tmp_path_factory) -> Path:
    """A records folder for the tests that need some records, not the real ones' numbers: the real folder when
    present (so CI runs them on the real motions), else the project's synthetic one, written once."""
    if RECORDS.is_dir():
        return RECORDS
    from mrptmd.validation.building.fixture_records import write_records

    return write_records(tmp_path_factory.mktemp("synthetic_records"))


@pytest.fixture(scope="session")
def loaded_records(shared_records) -> dict:
    """The three real records, read once (name -> Record)."""
    from mrptmd.validation.building.records import load_record

    return {name: load_record(name, shared_records) for name in RECORD_NAMES}


@pytest.fixture(scope="session")
def some_records(records_folder) -> dict:
    """The three records of ``records_folder``, read once (name -> Record): real or synthetic."""
    from mrptmd.validation.building.records import load_record

    return {name: load_record(name, records_folder) for name in RECORD_NAMES}


@pytest.fixture(scope="session")
def building_p():
    """The identified scale building's parameter vector (first mode at Eq. 24's 1.8 A frequency)."""
    from mrptmd.validation.building import identification

    return identification.vector_of(identification.identify())


@pytest.fixture(scope="session")
def fallback_map():
    """The coarse resonance map over current and amplitude that a study without a device-study map falls back to."""
    from mrptmd.validation.device.amplitude_map import resonance_map
    from mrptmd.validation.studies.controller_study import FALLBACK_MAP

    return resonance_map(*FALLBACK_MAP, log=lambda *_: None)


class Job:
    """A command started now, its output into a log file beside ``out``; ``result()`` waits for it.

    It runs at a lower priority than the tests, so it takes the core they leave idle and never slows them."""

    def __init__(self, argv: list[str], out: Path, env: dict | None = None):
        self.out = out
        self.log = out.parent / f"{out.name}.log"
        with self.log.open("w") as log:
            self.process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env)
        with contextlib.suppress(AttributeError, OSError):  # inherited by what it starts (the examples' workers)
            os.setpriority(os.PRIO_PROCESS, self.process.pid, 10)

    def result(self, timeout: float = 300) -> tuple[int, str]:
        """(exit code, combined output); a job still running after ``timeout`` seconds is killed."""
        try:
            self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop()
        return self.process.returncode, self.log.read_text()

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def _examples(folder: Path) -> dict[str, Job]:
    """Every example as a user runs it: `python examples/X.py --small --out DIR`."""
    jobs = {}
    for script in sorted((ROOT / "examples").glob("[a-z]*.py")):
        out = folder / script.stem
        jobs[script.name] = Job([sys.executable, str(script), "--small", "--out", str(out)], out)
    return jobs


def _quick_validate(folder: Path) -> dict:
    """`mrptmd validate --quick` without records, twice into one folder that holds an earlier run's seismic table:
    here, a run whose device study fails halfway; then the command itself, complete, in its own process. Returns
    what the first left and the second's job; its results and report serve the device-report tests too."""
    from mrptmd.base.errors import DivergedError
    from mrptmd.cli import main
    from mrptmd.validation.studies import pipeline

    out = folder / "out"
    (out / "results").mkdir(parents=True)
    (out / "results" / "seismic_tables.csv").write_text("from an earlier run\n")

    def fails_halfway(results, *_args, **_kwargs):
        results.mkdir(parents=True, exist_ok=True)
        (results / "checks.csv").write_text("half written\n")
        raise DivergedError("the sweep diverged at 3 Hz")

    stdout, stderr = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        mp.setenv("MRPTMD_RECORDS", "")  # empty: no records, not even ../shared/records
        mp.setattr(pipeline, "run_device_study", fails_halfway)
        code = main(["validate", "--quick", "--out", str(out)])
    failed = {
        "code": code,
        "err": stderr.getvalue(),
        "entries": sorted(p.name for p in out.iterdir()),
        "results": sorted(p.name for p in (out / "results").iterdir()),
        "seismic_tables": (out / "results" / "seismic_tables.csv").read_text(),
    }
    env = {**os.environ, "MRPTMD_RECORDS": ""}
    complete = Job([sys.executable, "-m", "mrptmd", "validate", "--quick", "--out", str(out)], folder / "complete", env)
    return {"out": out, "failed": failed, "complete": complete}


# The report-prose test's runs: the quick device study at the nominal parameters and with a shorter pendulum
# (Section 2.1 gives 70 mm), which moves every resonance; and, with the records, one small seismic and controller
# study. The nominal one is also the byte-identical check's second process (beside `validate --quick`'s).
PROSE_CHANGE = {"l_p": 0.05}
PROSE_DEVICE_STUDY = (
    "import json, sys; from dataclasses import replace; from pathlib import Path; "
    "from mrptmd.validation.studies.device_study import DeviceStudyConfig, run_device_study; "
    "overrides = json.loads(sys.argv[2]); "
    "run_device_study(Path(sys.argv[1]), replace(DeviceStudyConfig.quick(), overrides=overrides), log=lambda *_: None)"
)
# With the records, the nominal process goes on to the seismic and controller study: the controller study's law
# comes from the nominal study's map, which that process has finished writing by then (nothing waits on a file
# another process is writing).
PROSE_SEISMIC_STUDY = """
import shutil, sys
from pathlib import Path
from mrptmd.validation.building.records import load_record
from mrptmd.validation.studies.controller_study import write_controller_study
from mrptmd.validation.studies.seismic_study import run_seismic_study
out, records, device_map = Path(sys.argv[3]), Path(sys.argv[4]), Path(sys.argv[1]) / "amplitude_map.csv"
out.mkdir(parents=True)
names = ("elcentro", "mexico")
facts = run_seismic_study(out, records, log=lambda *_: None, calibration_evaluations=5, records=names)
shutil.copy(device_map, out / "amplitude_map.csv")
loaded = {name: load_record(name, records) for name in names}
write_controller_study(out, loaded, facts["calibrated_building"], (1.0,), 1.5, log=lambda *_: None)
(out / "amplitude_map.csv").unlink()
"""


class Part:
    """What one ``Job`` writes into one of its folders: ``result()`` is the job's."""

    def __init__(self, job: Job, out: Path):
        self.job, self.out = job, out

    def result(self, timeout: float = 300) -> tuple[int, str]:
        return self.job.result(timeout)

    def stop(self) -> None:
        self.job.stop()


def _prose_runs(folder: Path) -> dict:
    runs = {"change": PROSE_CHANGE}
    for name, overrides in (("nominal", {}), ("changed", PROSE_CHANGE)):
        out = folder / name / "results"
        out.parent.mkdir(parents=True)
        argv, script = [str(out), json.dumps(overrides)], PROSE_DEVICE_STUDY
        if name == "nominal" and RECORDS.is_dir():
            argv, script = [*argv, str(folder / "seismic"), str(RECORDS)], f"{script}\n{PROSE_SEISMIC_STUDY}"
        runs[name] = Job([sys.executable, "-c", script, *argv], out)
    if RECORDS.is_dir():
        runs["seismic"] = Part(runs["nominal"], folder / "seismic")
    return runs


# The example design search made smaller for the suite: every table and choice of examples/design.toml (both
# controllers, two seeds, both levels and buildings, the fragility scales, the detuning), fewer of each thing
# counted. examples/design.toml itself runs whole in `make bench` (its design example).
SMALLER_DESIGN = (
    ("population = 8", "population = 4"),
    ("generations = 3 ", "generations = 2 "),
    ("design = 3\n", "design = 2\n"),
    ("held_out = 4\n", "held_out = 2\n"),
    ("population = 6\ngenerations = 2", "population = 4\ngenerations = 1"),
)


def smaller_design(folder: Path) -> Path:
    """examples/design.toml with SMALLER_DESIGN's sizes, written into ``folder``."""
    text = (ROOT / "examples" / "design.toml").read_text()
    for old, new in SMALLER_DESIGN:
        if text.count(old) != 1:
            raise AssertionError(f"examples/design.toml no longer holds {old!r} once: update SMALLER_DESIGN")
        text = text.replace(old, new)
    path = folder / "design.toml"
    path.write_text(text)
    return path


def _design_run(folder: Path) -> dict:
    """`mrptmd design --config design.toml --workers 2` as a user runs it, on the example made smaller
    (``smaller_design``): the command line, its local cluster of worker processes and its report."""
    out = folder / "out"
    argv = [sys.executable, "-m", "mrptmd", "design", "--config", str(smaller_design(folder))]
    return {"out": out, "job": Job([*argv, "--out", str(out), "--workers", "2"], out)}


# Fixture name -> what starts it. Each starts as the session begins when a selected test uses that fixture.
BACKGROUND = {
    "quick_validate": _quick_validate,
    "examples": _examples,
    "prose_runs": _prose_runs,
    "design_run": _design_run,
}


def _waits(item) -> bool:
    return bool(set(getattr(item, "fixturenames", ())) & set(BACKGROUND))


def pytest_collection_modifyitems(config, items):
    """The tests that wait for work in other processes run last (in their order), when that work is done."""
    items[:] = [item for item in items if not _waits(item)] + [item for item in items if _waits(item)]


def _jobs(started):
    for value in started.values():
        items = value.values() if isinstance(value, dict) else [value]
        yield from (item for item in items if isinstance(item, Job))


@pytest.fixture(scope="session", autouse=True)
def _background(request, tmp_path_factory):
    wanted = {name for item in request.session.items for name in getattr(item, "fixturenames", ())} & set(BACKGROUND)
    started = {}
    for name, start in BACKGROUND.items():
        if name in wanted:
            try:
                started[name] = start(tmp_path_factory.mktemp(name))
            except Exception as err:  # raised again in the tests that use it, not in every test
                started[name] = err
    yield started
    for job in _jobs(started):
        job.stop()


def _started(name: str, background: dict, tmp_path_factory):
    if name not in background:  # not foreseen at the start (e.g. asked for through getfixturevalue): start it now
        background[name] = BACKGROUND[name](tmp_path_factory.mktemp(name))
    if isinstance(background[name], Exception):
        raise background[name]
    return background[name]


@pytest.fixture(scope="session")
def quick_validate(_background, tmp_path_factory) -> dict:
    return _started("quick_validate", _background, tmp_path_factory)


@pytest.fixture(scope="session")
def prose_runs(_background, tmp_path_factory) -> dict:
    return _started("prose_runs", _background, tmp_path_factory)


@pytest.fixture(scope="session")
def examples(_background, tmp_path_factory) -> dict[str, Job]:
    return _started("examples", _background, tmp_path_factory)


@pytest.fixture(scope="session")
def design_run(_background, tmp_path_factory) -> dict:
    """The small example design search, run by the command line in its own process: {"out": folder, "job": Job}."""
    return _started("design_run", _background, tmp_path_factory)

"""The catalogue of bad inputs (bad_input_cases.toml), the manual's table: every case is run by a test, and the
cases no other test needs a setup for are run here, each refused (or accepted) as its row says."""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import bad_input_catalogue as catalogue
import pytest

# The cases with nothing to check beyond their row: each other case is run by the test of its subject, which checks
# more than the exit and the words (nothing touched, the time taken, the run that follows).
ROW_ONLY = (
    "params-*",
    "study-value-*",
    "encoding-*",
    "record-150-samples",
    "record-constant",
    "folder-given-as-study-config",
    "folder-records-a-file",
    "folder-validate-out-*",
    "folder-derive-out-a-file",
    "seismic-constant-current-without-current",
    "seismic-current-without-its-mode",
    "seismic-current-4",
    "seismic-set-without-a-name",
    "seismic-record-no-such-file",
    "seismic-window-and-delay-past-the-end",
    "seismic-no-tmd-with-a-device",
    "seismic-yield-torque-negative",
    "seismic-inner-drum-*",
    "seismic-frame-mount",
    "seismic-set-twice",
    "validate-device-the-event-reference-cannot-follow",
    "bench-repeat-*",
    "identify-*",
    "export-*",
)
ROW_ONLY_CASES = [p for p in catalogue.cases(*ROW_ONLY) if p.values[0].id != "params-unknown-key-flood"]


@pytest.mark.parametrize("case", ROW_ONLY_CASES)
def test_a_catalogued_input_exits_with_the_words_of_its_row(case, records_folder, tmp_path):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    assert "Traceback" not in outcome.err and "internal error" not in outcome.err, outcome.err
    if case.exit:
        assert outcome.touched == [], outcome.touched  # refused before anything is written


def _run_cases(module) -> set[str]:
    """The ids of the catalogue's cases a test module's tests are parametrized with."""
    ids = set()
    for _, function in inspect.getmembers(module, inspect.isfunction):
        for mark in getattr(function, "pytestmark", []):
            if mark.name == "parametrize":
                for value in mark.args[1]:
                    values = getattr(value, "values", (value,))
                    ids |= {v.id for v in values if isinstance(v, catalogue.Case)}
    return ids


def test_every_case_of_the_catalogue_is_run_by_a_test():
    """No row of the manual's table without a test: the ids the tests of tests/cli are parametrized with (the test
    modules read as pytest imports them, by name from their folder) are the catalogue's ids."""
    run = set()
    for path in sorted(Path(__file__).parent.glob("test_*.py")):
        run |= _run_cases(importlib.import_module(path.stem))
    assert sorted(set(catalogue.CASES) - run) == []
    assert sorted(run - set(catalogue.CASES)) == []

"""Our own formats read back as input: a chain, facts, Parquet parts and a lock that are truncated, foreign or
malformed are bad input (``InputError``, exit 2) naming the file and what is wrong, with what starts afresh; never a
bug of ours (exit 1). An interrupted first step of a chain leaves a folder the next run starts afresh."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError, read_json
from mrptmd.cli import main
from mrptmd.validation.numerics import posterior
from mrptmd.validation.studies import posterior_study

PREDICTED = 80  # the judged cells a posterior's bands are over (``cells.PREDICTED``)


@dataclass(frozen=True)
class Toy:
    """A two-constant line fit standing in for a candidate's problem (no records, no compiled code): ``best`` is
    unknown, as a real problem's, so a chain starts only from ``optimum``; ``interrupt`` makes every evaluation a
    Ctrl-C, as one pressed during the first step."""

    interrupt: bool = False
    label: str = "toy"
    zeta_free: bool = False

    def build(self) -> posterior.Problem:
        t = np.linspace(0.0, 1.0, 30)
        y = 0.3 - 0.7 * t + 0.1 * np.random.default_rng(1).standard_normal(t.size)

        def residuals(x):
            if self.interrupt:
                raise KeyboardInterrupt
            return x[0] + x[1] * t - y

        return posterior.Problem(
            names=("a", "b"),
            low=np.full(2, -5.0),
            high=np.full(2, 5.0),
            residuals=residuals,
            predictions=lambda x: np.full(PREDICTED, x[0]),
            published_predictions=np.full(PREDICTED, 0.3),
        )

    def identity(self) -> dict:
        return {"model": self.label}

    def optimum(self, log=print) -> np.ndarray:
        return np.array([0.3, -0.7])


def _chain(folder: Path, steps: int = 2) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    posterior_study.run_posterior(Toy(), folder, 4, steps, log=lambda *_: None, band_samples=5)
    return folder / posterior_study.CHAIN_FILE


def _calibrate(out: Path, records: Path) -> list[str]:
    return ["calibrate", "--family", "model_forms", "--model", "published", "--walkers", "6", "--steps", "2",
            "--out", str(out), "--records", str(records)]  # fmt: skip


# --- the chain ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("garbage", "not a chain file (HDF5) that can be read"),
        ("folder", "is a folder, not a chain file"),
        ("truncated", "truncated"),
    ],
)
def test_a_damaged_chain_is_refused_naming_it_before_any_work(records_folder, tmp_path, capsys, damage, message):
    out = tmp_path / "post"
    chain = out / posterior_study.CHAIN_FILE
    if damage == "truncated":
        whole = _chain(tmp_path / "whole").read_bytes()
        out.mkdir()
        chain.write_bytes(whole[: len(whole) // 2])
    elif damage == "folder":
        chain.mkdir(parents=True)
    else:
        out.mkdir()
        chain.write_bytes(b"\x00garbage, not HDF5\n" * 40)
    assert main(_calibrate(out, records_folder)) == 2
    err = capsys.readouterr().err
    assert f"chain file {chain}: {message}" in err and f"--out {out} --fresh" in err and f"or remove {chain}" in err
    assert "internal error" not in err and not (out / "posterior_facts.json").exists()


def test_fresh_starts_a_damaged_chain_afresh_removing_only_what_calibrate_wrote(records_folder, tmp_path, capsys):
    out = tmp_path / "post"
    out.mkdir()
    chain = out / posterior_study.CHAIN_FILE
    chain.write_bytes(b"\x00garbage, not HDF5\n" * 40)
    (out / "posterior_bands.csv").write_text("an earlier run's bands\n")
    (out / "notes.txt").write_text("mine")
    assert main(_calibrate(out, records_folder)) == 2
    assert "--fresh" in capsys.readouterr().err
    assert main([*_calibrate(out, records_folder), "--fresh"]) == 0
    err = capsys.readouterr().err
    assert "--fresh: removed posterior_chain.h5, posterior_bands.csv" in err and "continuing" not in err
    assert (
        posterior.read_chain(chain).steps == 2 and json.loads((out / "posterior_facts.json").read_text())["steps"] == 2
    )
    assert (out / "notes.txt").read_text() == "mine" and len(pd.read_csv(out / "posterior_bands.csv")) == 80


def test_a_foreign_hdf5_file_and_a_chain_of_garbled_identity_are_refused(tmp_path):
    import h5py

    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["data"] = np.arange(3)
    with pytest.raises(InputError, match="an HDF5 file, but not a chain of mrptmd"):
        posterior.sample(Toy(), 4, 2, foreign, x0=[0.3, -0.7])
    chain = _chain(tmp_path / "a")
    with h5py.File(chain, "a") as f:
        f.attrs[posterior.IDENTITY_ATTR] = "{not json"
    with pytest.raises(InputError, match="its identity .* is not a JSON object; run calibrate again with --fresh"):
        posterior_study.run_posterior(Toy(), chain.parent, 4, 3, log=lambda *_: None)
    with h5py.File(chain, "a") as f:
        del f[posterior.CHAIN_GROUP]["chain"]
        f[posterior.CHAIN_GROUP].create_dataset("chain", data=np.zeros((1, 4, 2)))  # 1 step where 2 are stored
    with pytest.raises(InputError, match=r"its chain is \(1, 4, 2\), not the 2 steps x 4 walkers"):
        posterior.read_chain(chain)


def test_a_chain_interrupted_before_its_first_step_is_started_afresh(tmp_path):
    """Ctrl-C after the chain file appears, before emcee stores step 1: the next run starts afresh from the optimum
    and says so, never "no starting point"."""
    out = tmp_path / "post"
    out.mkdir()
    with pytest.raises(KeyboardInterrupt):
        posterior_study.run_posterior(Toy(interrupt=True), out, 4, 2, log=lambda *_: None)
    chain = out / posterior_study.CHAIN_FILE
    assert chain.is_file() and posterior.read_chain(chain).steps == 0
    lines = []
    facts = posterior_study.run_posterior(Toy(), out, 4, 2, log=lines.append, band_samples=5)
    assert facts["steps"] == 2 and any("holds no stored step" in line and "starting afresh" in line for line in lines)
    lines.clear()
    assert posterior_study.run_posterior(Toy(), out, 4, 3, log=lines.append, band_samples=5)["steps"] == 3
    assert any("continuing the stored chain of 2 steps" in line for line in lines)


@pytest.mark.parametrize("left", ["no byte", "an empty HDF5 file"])
def test_a_chain_file_interrupted_as_it_was_created_is_started_afresh(tmp_path, left):
    """Ctrl-C while emcee creates the file leaves it empty, or an HDF5 file with nothing in it."""
    import h5py

    chain = tmp_path / posterior_study.CHAIN_FILE
    if left == "no byte":
        chain.write_bytes(b"")
    else:
        h5py.File(chain, "w").close()
    lines = []
    assert posterior_study.run_posterior(Toy(), tmp_path, 4, 2, log=lines.append, band_samples=5)["steps"] == 2
    assert any("holds no stored step" in line for line in lines)


# --- facts -------------------------------------------------------------------------------------------------------


MECHANISM_FACTS_CASES = [
    ("{not json", "not JSON (Expecting property name"),
    ("", "empty"),
    ("[1, 2]", "not a JSON object (it holds list)"),
    ("[" * 100_000, "nested too deeply"),
    ('{"costs": {}}', "no 'optima' in it"),
    ('{"optima": {"published": {"gain": 0.1}}, "costs": {}}', "no 'costs published' in it"),
    ('{"optima": {"published": {"gain": "x"}}, "costs": {"published": 1}}', "optima 'published' is not an object"),
    ('{"optima": {"published": {"gain": 0.1}}, "costs": {"published": true}}', "'costs published' is true, not a"),
]


@pytest.mark.parametrize(("text", "message"), MECHANISM_FACTS_CASES)
def test_a_damaged_mechanism_facts_file_is_refused_before_any_work(records_folder, tmp_path, capsys, text, message):
    results = tmp_path / "results"
    results.mkdir()
    (results / "mechanism_facts.json").write_text(text)
    argv = ["calibrate", "--model", "published", "--walkers", "8", "--steps", "2", "--out", str(tmp_path / "post")]
    assert main([*argv, "--records", str(records_folder), "--from-results", str(results)]) == 2
    err = capsys.readouterr().err
    assert f"mechanism study facts {results / 'mechanism_facts.json'}: {message}" in err
    assert "give another --from-results folder, or none to fit published alone first" in err
    assert not (tmp_path / "post").exists()


def test_a_missing_key_read_later_is_named_with_its_file(tmp_path):
    path = tmp_path / "facts.json"
    path.write_text('{"a": {"b": 1}}')
    facts = read_json(path, "some facts", "write them again")
    assert facts["a"]["b"] == 1 and facts.get("c") is None
    with pytest.raises(InputError, match=r"some facts .*facts.json: no 'c' in it .*; write them again"):
        facts["a"]["c"]
    (tmp_path / "folder.json").mkdir()
    with pytest.raises(InputError, match="is a folder, not a file"):
        read_json(tmp_path / "folder.json", "some facts", "")
    path.write_bytes(b'{"a": "\xff"}')
    with pytest.raises(InputError, match="not text"):
        read_json(path, "some facts", "")


# --- a posterior beside the results, read by validate's report ----------------------------------------------------


def _posterior_folder(folder: Path, nested: bool = False) -> Path:
    folder.mkdir(parents=True)
    facts = {"model": folder.name, "coverage": 0.5}
    if nested:
        facts |= {"sampler": "nested (nautilus)", "converged": False, "r_hat_max": 1.02, "effective_sample": 900.0}
        facts |= {"targets": {"r_hat": 1.01, "ess": 400}, "calls_per_second": 40.0}
    else:
        facts |= {"walkers": 8, "steps": 40, "discarded": 10, "acceptance": 0.4, "band_samples": 3}
        facts |= {"runs_per_second": 12.0}
    (folder / "posterior_facts.json").write_text(json.dumps(facts))
    pd.DataFrame({"constant": ["log a"], "r_hat": [1.02], "ess_bulk": [50.0]}).to_csv(
        folder / "posterior_diagnostics.csv", index=False
    )
    bands = {"published": [1.0, 2.0], "q05": [0.5, 2.5], "q50": [0.9, 3.0], "q95": [1.5, 3.5]}
    name, inside = ("posterior_predictive.csv", "inside_90") if nested else ("posterior_bands.csv", "inside")
    pd.DataFrame({**bands, inside: [True, False]}).to_csv(folder / name, index=False)
    return folder


def test_the_report_includes_a_nested_posterior_beside_the_results(tmp_path):
    from mrptmd.reports.document import Document
    from mrptmd.reports.posterior_section import add_posterior_section, posterior_folders

    (tmp_path / "results").mkdir()
    _posterior_folder(tmp_path / "posterior_nested", nested=True)
    _posterior_folder(tmp_path / "posterior_emcee")
    doc = Document("t")
    add_posterior_section(doc, posterior_folders(tmp_path / "results"), tmp_path / "figures")
    text = " ".join(t for kind, t in doc.prose() if kind == "paragraph")
    assert "posterior_nested: nested sampling, two runs; not converged (R-hat between the runs up to 1.0200" in text
    assert "posterior_emcee: 8 walkers x 40 steps" in text and "hold 50 % of the judged" in text


POSTERIOR_DAMAGE = [
    ("posterior_facts.json", '{"model": 3', "posterior facts {}: not JSON"),
    ("posterior_facts.json", '{"model": "m", "coverage": 0.5}', "posterior facts {}: no 'walkers'"),
    ("posterior_facts.json", '{"model": "m", "coverage": "most"}', "'coverage' is \"most\", not a"),
    ("posterior_bands.csv", "published,q05\n1,2\n", "{}: no column q50, q95, inside"),
    ("posterior_bands.csv", None, "{}: missing beside posterior_facts.json"),
    ("posterior_diagnostics.csv", "constant,r_hat,ess_bulk\nlog a,high,3\n", "{}: column r_hat holds values that are"),
    ("posterior_diagnostics.csv", "\xff\xfe", "{}: not a table calibrate writes"),
]


@pytest.mark.parametrize(("name", "text", "message"), POSTERIOR_DAMAGE)
def test_validate_refuses_a_damaged_posterior_beside_its_results_before_its_studies(
    tmp_path, capsys, monkeypatch, name, text, message
):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # no records: nothing long would run even if it went on
    folder = _posterior_folder(tmp_path / "out" / "posterior_m")
    path = folder / name
    if text is None:
        path.unlink()
    else:
        path.write_bytes(text.encode("latin-1"))
    assert main(["validate", "--quick", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message.format(path) in err and f"or move {folder} away" in err and "internal error" not in err
    assert not (tmp_path / "out" / "results").exists()


# --- a design's stored parts ----------------------------------------------------------------------------------------

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "examples" / "design.toml").is_file())
RUN_ROW = {"motion": ["m"], "pga_g": [0.1], "quantity": ["q"], "floor": [1], "value": [0.2]}


def _evaluation_row(**change) -> pd.DataFrame:
    row = {"key": "k" * 64, "set": "design", "status": "ok", "reason": "", "seconds": 1.0, "tuning_0a_hz": 2.0}
    row |= {"tuning_3a_hz": 3.0, "candidate": "{}", "per_motion": '{"motions": [], "cells": {}}'}
    return pd.DataFrame([row | change])


def _truncated(frame: pd.DataFrame, path: Path) -> None:
    frame.to_parquet(path, index=False)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


DESIGN_DAMAGE = [
    ("verification/part-00000.parquet", "truncated", "design verification part {}: unreadable (ArrowInvalid"),
    ("detuning/part-00000.parquet", "no columns", "design detuning part {}: no column f_ratio, level"),
    ("evaluations/part-00000.parquet", "bad json", "design evaluations part {}: row kkkkkkkkkkkk: its candidate is"),
    ("evaluations/part-00000.parquet", "bad status", "design evaluations part {}: row kkkkkkkkkkkk: status 'maybe'"),
    ("evaluations/part-0001a.parquet", "foreign name", "{}: not a part of ours (its name is not part-NUMBER"),
    ("verification/part-00003.parquet", "folder", "{}: is not a file, so not a part of ours"),
]


@pytest.mark.parametrize(("name", "damage", "message"), DESIGN_DAMAGE)
def test_a_damaged_part_of_a_design_is_refused_before_the_search(tmp_path, capsys, name, damage, message):
    out = tmp_path / "design"
    path = out / name
    path.parent.mkdir(parents=True)
    if damage == "truncated":
        _truncated(pd.DataFrame({"key": ["a"], "system": ["s"], "factor": [1.0], **RUN_ROW}), path)
    elif damage == "no columns":
        pd.DataFrame({"key": ["a"], "system": ["s"], **RUN_ROW}).to_parquet(path, index=False)
    elif damage == "bad json":
        _evaluation_row(candidate="{not json").to_parquet(path, index=False)
    elif damage == "bad status":
        _evaluation_row(status="maybe").to_parquet(path, index=False)
    elif damage == "foreign name":
        _evaluation_row().to_parquet(path, index=False)
    else:
        path.mkdir()
    config = ROOT / "examples" / "design.toml"
    assert main(["design", "--config", str(config), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert message.format(path) in captured.err and "internal error" not in captured.err
    assert f"start the search afresh: `mrptmd design --config {config} --out {out} --fresh`" in captured.err
    assert "[design] front" not in captured.out + captured.err  # refused before the search


def test_a_damaged_part_of_a_studys_results_is_refused_naming_it(tmp_path):
    from mrptmd.validation.ensemble.dataset import finished_ids, parts

    results = tmp_path / "results"
    results.mkdir()
    pd.DataFrame({"task_id": ["a"], "status": ["ok"]}).to_parquet(results / "part-00000.parquet", index=False)
    assert finished_ids(results) == {"a"}
    _truncated(pd.DataFrame({"task_id": ["b"], "status": ["ok"]}), results / "part-00001.parquet")
    with pytest.raises(InputError, match=r"study results part .*part-00001.parquet: unreadable .*start afresh with"):
        finished_ids(results)
    (results / "part-00001.parquet").unlink()
    pd.DataFrame({"other": [1]}).to_parquet(results / "part-00002.parquet", index=False)
    with pytest.raises(InputError, match=r"part-00002.parquet: (unreadable|no column)"):
        finished_ids(results)
    (results / "part-00002.parquet").unlink()
    (results / "part-old.parquet").write_bytes(b"")
    with pytest.raises(InputError, match="part-old.parquet: not a part of ours"):
        parts(results)


# --- the lock -------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("garbage", [b"[" * 60_000, bytes(range(256)) * 8, b'"a string"', b'{"pid": "x"'])
def test_a_garbage_lock_no_run_holds_is_taken_over_saying_so(tmp_path, garbage):
    from mrptmd.base.locks import LOCK_NAME, output_lock

    (tmp_path / LOCK_NAME).write_bytes(garbage)
    said = []
    with output_lock(tmp_path, "test", notice=said.append) as path:
        assert json.loads(path.read_text())["command"] == "test"
    assert said == [f"{tmp_path}: its lock file {path} names no owner (damaged, or not one of ours); taking it over"]
    assert not path.exists()


@pytest.mark.parametrize("kind", ["folder", "pipe"])
def test_a_lock_that_is_no_file_is_refused_naming_it(tmp_path, capsys, kind):
    import os

    out = tmp_path / "design"
    out.mkdir()
    lock = out / ".mrptmd.lock"
    lock.mkdir() if kind == "folder" else os.mkfifo(lock)
    assert main(["design", "--config", str(ROOT / "examples" / "design.toml"), "--out", str(out), "--report"]) == 2
    err = capsys.readouterr().err
    shown = "a folder" if kind == "folder" else "not a regular file"
    assert f"{out}: its lock file {lock} is {shown}, so no lock of ours; remove it once no mrptmd run" in err


# --- a study's identity ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{", "unreadable (Expecting property name"),
        ("[" * 100_000, "unreadable (nested too deeply"),
        ('{"sha256": "x", "study": "scales"}', "not a study's identity as mrptmd writes it (study is str, not an"),
        ('{"sha256": "x", "families": [1]}', "(families is not a list of objects)"),
        ('{"sha256": "x", "variants": {"v": {"device": 1}}}', "(variant 'v' is not an object of device, form and"),
    ],
)
def test_a_damaged_study_identity_is_refused_offering_fresh(tmp_path, text, message):
    from mrptmd.validation.ensemble.identity import IDENTITY_NAME, check_resume

    (tmp_path / "results").mkdir()
    pd.DataFrame({"task_id": ["a"], "status": ["ok"]}).to_parquet(tmp_path / "results" / "part-00000.parquet")
    (tmp_path / IDENTITY_NAME).write_text(text)
    with pytest.raises(InputError) as caught:
        check_resume(tmp_path, {"sha256": "y", "study": {"scales": [1.0]}})
    assert str(caught.value).startswith(f"{tmp_path / IDENTITY_NAME}: ") and message in str(caught.value)
    assert "--fresh empties" in str(caught.value)


# --- validate's seismic facts, read by a design's scenario and by Building.calibrated ---------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 100_000, "nested too deeply"),
        ('{"calibrated_building": [1]}', "calibrated_building"),
        ("{", "not JSON"),
    ],
)
def test_a_damaged_seismic_facts_file_is_refused_by_a_design_and_by_the_api(tmp_path, capsys, text, message):
    from mrptmd.validation.api import Building

    results = tmp_path / "results"
    results.mkdir()
    (results / "seismic_facts.json").write_text(text)
    config = tmp_path / "design.toml"
    own = (ROOT / "examples" / "design.toml").read_text()
    config.write_text(own.replace("f_1_factor = 0.9", 'facts = "results/seismic_facts.json"'))
    assert main(["design", "--config", str(config), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "facts = 'results/seismic_facts.json'" in err and message in err and "internal error" not in err
    with pytest.raises(InputError, match=f"seismic_facts.json: .*{message}.*(validate|f_1_hz)"):
        Building.calibrated(results)


def test_a_design_facts_file_nested_past_reading_or_lacking_a_key_is_named(tmp_path):
    from mrptmd.reports.design_files import _read_one

    path = tmp_path / "design_facts.json"
    path.write_text("[" * 100_000)
    with pytest.raises(InputError, match=r"design_facts.json: cannot be read as .*\(nested too deeply .*run `mrptmd"):
        _read_one(path, ())
    path.write_text('{"verdict": {}}')
    facts = _read_one(path, ())
    with pytest.raises(InputError, match=r"design_facts.json: no 'held_out' in it"):
        facts["verdict"]["held_out"]


def test_the_apis_readers_of_a_finished_folder_refuse_damaged_files_naming_them(tmp_path):
    from mrptmd.validation.api.results import DesignResult, PosteriorResult

    folder = _posterior_folder(tmp_path / "posterior")
    (folder / "posterior_facts.json").write_text("[" * 100_000)
    with pytest.raises(InputError, match=r"posterior facts .*posterior_facts.json: nested too deeply.*calibrate --out"):
        PosteriorResult.read(folder)
    design = tmp_path / "design"
    design.mkdir()
    (design / "design_facts.json").write_text("[" * 100_000)
    (design / "pareto.csv").write_text("member\n1\n")
    with pytest.raises(InputError, match="design_facts.json: not a design search's facts"):
        DesignResult.read(design)
    counts = dict.fromkeys(("evaluations_run", "evaluations_stored", "failed", "front_size"), 1)
    (design / "design_facts.json").write_text(json.dumps({**counts, "objectives": {}}))
    (design / "pareto.csv").write_bytes(b'"unclosed\n\x00')
    with pytest.raises(InputError, match="pareto.csv: not the design search's front"):
        DesignResult.read(design)

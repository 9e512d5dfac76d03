"""The chosen design's parameter file stands for the design: `params --check`, `validate` and `seismic` take it,
and seismic's run of it is the design search's own run of the chosen candidate, number for number."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest


@pytest.fixture(scope="module")
def finished(design_run):
    code, log = design_run["job"].result(timeout=900)
    assert code == 0, log
    return design_run["out"]


def test_the_search_wrote_its_files(finished):
    for name in ("pareto.csv", "search.csv", "comparators.csv", "chosen.toml", "design_facts.json", "maps.csv"):
        assert (finished / name).is_file(), name
    pareto = pd.read_csv(finished / "pareto.csv")
    assert pareto["chosen"].sum() == 1
    facts = json.loads((finished / "design_facts.json").read_text())
    chosen = pareto[pareto["chosen"]].iloc[0]
    for name in ("m_p", "l_p", "k_t", "N_S", "N_R", "current_a"):
        assert chosen[name] == pytest.approx(facts["chosen"][name], rel=1e-12), name
    # Every front member is feasible on the design motions and none dominates another there.
    objectives = [c for c in pareto.columns if c.startswith("design ") and c.split(" ", 1)[1] in facts["objectives"]]
    values = pareto[objectives].to_numpy()
    for k, row in enumerate(values):
        dominated = np.all(values <= row, axis=1) & np.any(values < row, axis=1)
        assert not dominated.any(), f"front member {k} is dominated"
    search = pd.read_csv(finished / "search.csv")
    design = search[search["search"] == "design"]
    for seed in facts["seeds"]:  # every seed's search ran its generations (the small example stops at its cap)
        ran = facts["convergence"]["design"][str(seed)]["generations"]
        assert len(design[design["seed"] == seed]) == facts["population"] * ran
    for name in ("convergence.csv", "seeds.csv", "baseline.csv", "cells.csv", "detuning.csv"):
        assert (finished / name).is_file(), name


def test_params_check_and_validate_take_the_chosen_file(finished):
    from mrptmd.validation.studies.parameter_files import load_parameter_file

    checked = subprocess.run(
        [sys.executable, "-m", "mrptmd", "params", "--check", str(finished / "chosen.toml")],
        capture_output=True,
        text=True,
    )
    assert checked.returncode == 0, checked.stderr
    notices = []
    device = load_parameter_file(finished / "chosen.toml", log=notices.append)
    facts = json.loads((finished / "design_facts.json").read_text())
    for name in ("m_p", "l_p", "k_t", "r_i", "w_i", "r_o", "w_o", "N_S", "N_R"):
        assert device[name] == facts["chosen"][name], name
    assert len(notices) == 1 and "[building] k_1" in notices[0]


def test_seismic_runs_the_chosen_file_as_the_search_ran_the_design(finished, records_folder):
    """The file read as `seismic` reads it (device, storeys, the law it names, ceiling and initial current) and run
    on El Centro gives the search's own simulation of the chosen candidate, bit for bit."""
    from mrptmd.validation.building import identification, simulation
    from mrptmd.validation.building.controllers import StftController, controller_for_law
    from mrptmd.validation.building.records import load_record
    from mrptmd.validation.design import evaluate
    from mrptmd.validation.design.config import load_design
    from mrptmd.validation.parameters import parameter_vector
    from mrptmd.validation.studies.parameter_files import load_settings

    config = load_design(finished / "design.toml")
    facts = json.loads((finished / "design_facts.json").read_text())
    chosen = facts["chosen"]
    settings = load_settings(finished / "chosen.toml")
    storeys = settings["building"]
    p = identification.building_vector(
        [storeys[f"k_{k}"] for k in range(1, 6)],
        [storeys[f"c_{k}"] for k in range(1, 6)],
        settings["device"],
        m_f=storeys["m_f"],
        h_f=storeys["h_f"],
    )
    assert np.array_equal(p, config.setting.p_building(evaluate.device_overrides(chosen)))
    similitude = simulation.Similitude(**settings["similitude"])
    record = load_record("elcentro", records_folder)
    if chosen["controller"] == "passive":
        ours = simulation.simulate(record, simulation.CONSTANT_CURRENT, p, similitude, current_a=chosen["current_a"])
    else:
        file_controller = dict(settings["controller"])
        law, ceiling = file_controller.pop("law"), file_controller.pop("ceiling_a")
        base = {**vars(StftController()), **file_controller}
        controller, _ = controller_for_law(law, ceiling, parameter_vector(settings["device"]), **base)
        ours = simulation.simulate(record, "semi_active", p, similitude, controller)
    search_run = evaluate.simulate(chosen, config.setting, _Direct(record), 1.0)
    assert np.array_equal(ours.displacement, search_run.displacement)
    assert np.array_equal(ours.current, search_run.current)


# OUT/verification.parquet's layout is known to these two helpers only (a change of its columns is adapted here).
def verification_motions(out, system: str) -> list[str]:
    """The held-out motions a system was verified on, in name order."""
    table = pd.read_parquet(out / "verification.parquet")
    return sorted(table[table["system"] == system]["motion"].unique())


def verification_value(out, system: str, motion: str, quantity: str, factor: float = 1.0) -> float:
    """One number: a system's per-motion quantity (floor 0) on a held-out motion at a factor of its scale."""
    table = pd.read_parquet(out / "verification.parquet")
    rows = table[
        (table["system"] == system)
        & (table["factor"] == factor)
        & (table["motion"] == motion)
        & (table["quantity"] == quantity)
        & (table["floor"] == 0)
    ]
    assert len(rows) == 1, rows
    return float(rows["value"].iloc[0])


def _top_rms_mm(capsys, *arguments, out) -> tuple[float, str]:
    """(5th-floor RMS displacement [mm] from the floor table seismic wrote, what it printed)."""
    from mrptmd.cli import main

    code = main(["seismic", *arguments, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    rows = pd.read_csv(out)
    assert rows["floor"].tolist() == [1, 2, 3, 4, 5]
    return float(rows["rms_disp_mm"].iloc[-1]), captured.out


def test_seismic_reproduces_a_verification_ratio_of_the_chosen_design(finished, tmp_path, capsys):
    """By hand, as docs/design.md says: the chosen design and the no-TMD building through `seismic --params chosen.toml`
    on a held-out motion file of OUT/motions; the ratio of their 5th-floor RMS displacements is the design's
    rms_disp_top of that motion at factor 1, the same simulation."""
    from mrptmd.validation.design.config import load_design

    config = load_design(finished / "design.toml")
    assert all(f.scale == 1.0 for f in config.families)  # else --amplitude amplitude_factor x scale
    chosen = json.loads((finished / "design_facts.json").read_text())["chosen"]
    motion = verification_motions(finished, "chosen design")[0]
    record = finished / "motions" / motion
    assert record.is_file(), record
    if chosen["controller"] == "passive":
        mode = ["--mode", "constant_current", "--current", repr(float(chosen["current_a"]))]
    else:
        mode = ["--mode", "semi_active"]
    common = ["--params", str(finished / "chosen.toml"), "--record", str(record)]
    design, _ = _top_rms_mm(capsys, *common, *mode, out=tmp_path / "chosen.csv")
    reference, printed = _top_rms_mm(capsys, *common, "--mode", "no_tmd", out=tmp_path / "no_tmd.csv")
    assert "reference: no TMD, the paper's device held rigid" in printed
    expected = verification_value(finished, "chosen design", motion, "rms_disp_top")
    assert design / reference == pytest.approx(expected, rel=1e-12, abs=0)
    # At another factor of the held-out scale: --amplitude, the file's amplitude_factor times the factor.
    factor = max(config.fragility_scales)
    assert factor != 1.0
    amplitude = ["--amplitude", repr(config.setting.amplitude_factor * factor)]
    design_at, _ = _top_rms_mm(capsys, *common, *mode, *amplitude, out=tmp_path / "chosen_at.csv")
    reference_at, _ = _top_rms_mm(capsys, *common, "--mode", "no_tmd", *amplitude, out=tmp_path / "no_tmd_at.csv")
    expected_at = verification_value(finished, "chosen design", motion, "rms_disp_top", factor)
    assert design_at / reference_at == pytest.approx(expected_at, rel=1e-12, abs=0)
    assert expected_at != pytest.approx(expected, rel=1e-3)  # the factor changed the run
    # The chosen device held rigid instead is another building (another top-floor mass), so another number.
    assert abs(chosen["m_p"] - 1.75) > 0.1, "the example's chosen pendulum weighs what the paper's does"
    own, _ = _top_rms_mm(capsys, *common, "--mode", "no_tmd", "--no-tmd-device", "own", out=tmp_path / "own.csv")
    assert design / own != pytest.approx(expected, rel=1e-3)


class _Direct:
    """A motion already read (the test hands the search the record seismic read)."""

    def __init__(self, record):
        self.record, self.name = record, record.name


@pytest.fixture(autouse=True)
def _direct_motions(monkeypatch):
    from mrptmd.validation.design import evaluate

    original = evaluate.motion_record
    monkeypatch.setattr(
        evaluate, "motion_record", lambda motion: motion.record if isinstance(motion, _Direct) else original(motion)
    )

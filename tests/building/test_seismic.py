"""The building model, the seismic simulation and the study's output layout."""

import numpy as np
import pandas as pd
import pytest
import scipy.linalg

from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.records import load_record
from mrptmd.validation.published import eq24
from mrptmd.validation.published.layout import TABLE_COLUMNS
from mrptmd.validation.published.registry import load_published_tables
from mrptmd.validation.studies.controller_study import write_controller_study
from mrptmd.validation.studies.seismic_study import run_seismic_study


def test_modal_frequencies_match_an_independent_eigen_solution():
    k = np.array([9.0e4, 5.0e4, 4.5e4, 4.0e4, 3.0e4])
    m_f, device = 5.0, 3.2 + 1.75
    p = identification.building_vector(k, 0.0)
    mass = np.diag([m_f] * 4 + [m_f + device])
    stiffness = np.zeros((5, 5))
    for storey in range(5):  # storey s joins floor s-1 (or the ground) and floor s
        stiffness[storey, storey] += k[storey]
        if storey:
            stiffness[storey - 1, storey - 1] += k[storey]
            stiffness[storey - 1, storey] -= k[storey]
            stiffness[storey, storey - 1] -= k[storey]
    reference = np.sqrt(scipy.linalg.eigh(stiffness, mass, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(identification.modal_frequencies_hz(p), reference, rtol=1e-10)


def test_identification_puts_the_first_mode_at_eq24_for_1p8_amps():
    identified = identification.identify()
    f_target = eq24.frequency(1.8)
    assert np.polyval([eq24.COEFFICIENTS[k] for k in (3, 2, 1, 0)], f_target) == pytest.approx(1.8)
    assert identification.modal_frequencies_hz(identification.vector_of(identified))[0] == pytest.approx(
        f_target, rel=1e-10
    )
    stiff_base = identification.design(f_target, 0.02, first_storey_ratio=2.0)
    assert identification.modal_frequencies_hz(identification.vector_of(stiff_base))[0] == pytest.approx(
        f_target, rel=1e-10
    )
    assert stiff_base["stiffness"][0] == pytest.approx(2 * stiff_base["stiffness"][1])


def test_similitude_and_modes_refuse_bad_input():
    with pytest.raises(ValueError, match="time_scale"):
        simulation.Similitude(time_scale=0).scaled(None)
    with pytest.raises(ValueError, match="stiffness"):
        identification.building_vector(-1.0, 0.0)
    with pytest.raises(ValueError, match="zeta_1"):
        identification.design(4.0, -0.1)


def test_a_huge_yield_torque_makes_every_mode_the_same(some_records):
    record = some_records["elcentro"]
    identified = identification.identify()
    p = identification.vector_of(identified, {"tau_0": 1.0e7})
    off = simulation.floor_metrics(simulation.simulate(record, "passive_off", p))
    on = simulation.floor_metrics(simulation.simulate(record, "passive_on", p))
    for q in simulation.QUANTITIES:
        np.testing.assert_allclose(off[q], on[q], rtol=1e-12)
    with pytest.raises(ValueError, match="mode must be one of"):
        simulation.simulate(record, "active", p)


def test_seismic_and_controller_studies_write_tables_in_the_published_layout(tmp_path, records_folder):
    facts = run_seismic_study(
        tmp_path,
        records_folder,
        log=lambda *_: None,
        calibration_evaluations=6,
        records=("elcentro", "mexico"),
    )
    loaded = {name: load_record(name, records_folder) for name in ("elcentro", "mexico")}
    write_controller_study(tmp_path, loaded, facts["calibrated_building"], (1.0,), 0.5, log=lambda *_: None)
    ours = pd.read_csv(tmp_path / "seismic_tables.csv")
    assert tuple(ours.columns) == TABLE_COLUMNS
    published = load_published_tables()
    assert tuple(published.columns[: len(TABLE_COLUMNS)]) == TABLE_COLUMNS
    key = ["record", "quantity", "floor"]
    assert ours[key].sort_values(key).to_numpy().tolist() == published[key].sort_values(key).to_numpy().tolist()
    np.testing.assert_allclose(
        ours["red_vs_off_pct"], 100 * (ours["passive_off"] - ours["semi_active"]) / ours["passive_off"]
    )
    claims = pd.read_csv(tmp_path / "seismic_claims.csv")
    assert set(claims["holds"]) <= {"yes", "no"} and len(claims) >= 5
    indices = pd.read_csv(tmp_path / "seismic_indices.csv")
    assert np.allclose(indices[indices["mode"] == "no_tmd"].filter(like="J_"), 1.0)
    comparison = pd.read_csv(tmp_path / "seismic_comparison.csv")
    fitted = comparison[(comparison["building"] == "calibrated") & (comparison["role"] == "fitted")]
    assert set(fitted["record"]) == {"elcentro"} and set(fitted["mode"]) == {"passive_off"}
    assert facts["seconds_per_simulation_median"] > 0
    controllers = pd.read_csv(tmp_path / "controller_comparison.csv", dtype={"floor": str})
    assert set(controllers["record"]) == {"elcentro", "mexico"} and set(controllers["scale"]) == {1.0}
    layout = pd.read_csv(tmp_path / "controller_tables.csv")
    assert set(layout["controller"]) == {"paper_stft", "amplitude_aware", "best_constant"}
    assert len(layout) == 3 * 2 * 4 * 5  # controllers x records x quantities x floors
    controller_claims = pd.read_csv(tmp_path / "controller_claims.csv")
    assert set(controller_claims["controller"]) == {"paper_stft", "amplitude_aware", "best_constant"}
    # The paper's controller in the semi-active column is the study's semi-active: the same claims, the same numbers.
    paper = controller_claims[controller_claims["controller"] == "paper_stft"].reset_index(drop=True)
    calibrated = claims[claims["claim"].str.startswith("[calibrated] ")].reset_index(drop=True)
    np.testing.assert_allclose(paper["ours"], calibrated["ours"], rtol=1e-9)


def test_published_reductions_agree_with_the_tabulated_magnitudes():
    """Tables 1-4 percentages come from unrounded data: they match the magnitudes to 0.2 points."""
    t = load_published_tables()
    red_off = 100 * (t["passive_off"] - t["semi_active"]) / t["passive_off"]
    red_on = 100 * (t["passive_on"] - t["semi_active"]) / t["passive_on"]
    assert np.max(np.abs(red_off - t["red_vs_off_pct"])) < 0.2
    assert np.max(np.abs(red_on - t["red_vs_on_pct"])) < 0.2

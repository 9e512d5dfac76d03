"""The controller study: constant currents, the best-constant search, the comparison table and the claims."""

import numpy as np
import pandas as pd
import pytest

from mrptmd.validation.building import simulation
from mrptmd.validation.device import current_law
from mrptmd.validation.published import claims
from mrptmd.validation.published.registry import load_published_tables
from mrptmd.validation.studies import controller_study

GRID_STEP_A = 0.6  # the best-constant grid 0, 0.6, ..., 3 A holds both passive settings, 0 A and 1.8 A
SCALES = (0.5, 1.0)


@pytest.fixture(scope="module")
def elcentro(some_records):
    return some_records["elcentro"]


def test_constant_current_mode_is_passive_on_at_1p8_amps_and_refuses_bad_currents(elcentro, building_p):
    p = building_p
    on = simulation.simulate(elcentro, "passive_on", p)
    same = simulation.simulate(elcentro, simulation.CONSTANT_CURRENT, p, current_a=1.8)
    np.testing.assert_array_equal(on.displacement, same.displacement)
    for bad in (-0.1, 3.5, float("nan")):
        with pytest.raises(ValueError, match="current_a"):
            simulation.simulate(elcentro, simulation.CONSTANT_CURRENT, p, current_a=bad)
    with pytest.raises(ValueError, match="current_a goes with mode"):
        simulation.simulate(elcentro, "passive_on", p, current_a=1.0)


@pytest.fixture(scope="module")
def study(elcentro, building_p, fallback_map):
    law = current_law.fit(fallback_map)  # the law a study without a device-study map uses
    result = controller_study.run_controller_study(
        {"elcentro": elcentro},
        building_p,
        simulation.Similitude(),
        law,
        scales=SCALES,
        grid_step_a=GRID_STEP_A,
        log=lambda *_: None,
    )
    return result, building_p


def test_comparison_has_every_controller_scale_and_floor(study):
    result, _ = study
    comparison = result["comparison"]
    assert tuple(comparison.columns) == controller_study.COMPARISON_COLUMNS
    per_floor = comparison[comparison["floor"] != "all"]
    counts = per_floor.groupby(["scale", "controller"]).size()
    assert set(counts.index.get_level_values("controller")) == set(controller_study.CONTROLLERS)
    assert (counts == 4 * 5).all()  # four quantities on five floors
    assert np.isfinite(comparison["value"]).all()
    no_tmd = comparison[(comparison["controller"] == "no_tmd") & comparison["quantity"].str.startswith("J_")]
    np.testing.assert_allclose(no_tmd["value"], 1.0)


def test_scale_multiplies_the_linear_building_response(study):
    result, _ = study
    c = result["comparison"]
    no_tmd = c[(c["controller"] == "no_tmd") & (c["quantity"] == "peak_disp_mm")].pivot(
        index="floor", columns="scale", values="value"
    )
    np.testing.assert_allclose(no_tmd[1.0], 2 * no_tmd[0.5], rtol=1e-9)


def test_best_constant_is_no_worse_than_any_constant_it_searched(study, elcentro):
    result, p = study
    c = result["comparison"]
    rms5 = c[(c["quantity"] == "rms_disp_mm") & (c["floor"] == "5")].pivot(
        index="scale", columns="controller", values="value"
    )
    assert list(rms5.index) == list(SCALES)
    # Both passive settings are constants on the searched grid, at every scale.
    assert (rms5["best_constant"] <= rms5["passive_off"] + 1e-12).all()
    assert (rms5["best_constant"] <= rms5["passive_on"] + 1e-12).all()
    best = result["best_constant"].set_index("scale").loc[1.0]
    assert 0.0 <= best["current_A"] <= 3.0 and best["runs"] >= 7  # six grid points and at least one polish
    for current in (0.6, 1.2, 2.4, 3.0):  # the rest of the grid
        run = simulation.simulate(elcentro, simulation.CONSTANT_CURRENT, p, current_a=current)
        assert rms5.loc[1.0, "best_constant"] <= simulation.floor_metrics(run)["rms_disp_mm"][4] + 1e-12


def test_paper_controller_column_is_the_seismic_studys_semi_active(study, elcentro):
    result, p = study
    layout = controller_study.tables_layout(result["comparison"], "paper_stft")
    semi = simulation.floor_metrics(simulation.simulate(elcentro, "semi_active", p))
    for quantity in simulation.QUANTITIES:
        rows = layout[layout["quantity"] == quantity].sort_values("floor")
        np.testing.assert_allclose(rows["semi_active"], semi[quantity], rtol=1e-12)


def test_claims_follow_from_the_table_numbers():
    published = load_published_tables()
    tables = published.copy()
    cell = (tables["record"] == "elcentro") & (tables["quantity"] == "rms_disp_mm") & (tables["floor"] == 5)
    tables.loc[cell, "semi_active"] = 2 * tables.loc[cell, "passive_off"]  # twice as bad as passive-off
    result = claims.evaluate(tables, published).set_index("claim")
    worse = result.loc["El Centro: semi-active reduces 5th-floor RMS displacement vs passive-off (%)"]
    assert worse["ours"] == pytest.approx(-100.0) and worse["holds"] == "no"
    assert worse["published"] == pytest.approx(float(published.loc[cell, "red_vs_off_pct"].iloc[0]))
    same = claims.evaluate(published, published)
    paper_holds = same.set_index("claim")["holds"]
    assert (paper_holds == "yes").all()  # the paper's own numbers make every one of its claims hold
    assert len(same) == len(claims.load_claims())


def test_claims_skip_cells_a_table_does_not_have():
    published = load_published_tables()
    only_mexico = published[published["record"] == "mexico"]
    result = claims.evaluate(only_mexico, published)
    assert len(result) and result["claim"].str.startswith("Mexico").all()
    mexico = [c["id"] for c in claims.load_claims() if c["record"] == "mexico"]
    assert sorted(result["id"]) == sorted(mexico)
    # A claim reads its own cells only: the Mexico rows are those of the evaluation on all three records.
    everything = claims.evaluate(published, published).set_index("id")
    pd.testing.assert_frame_equal(result.set_index("id"), everything.loc[result["id"]])

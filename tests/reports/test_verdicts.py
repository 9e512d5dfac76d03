"""Verdicts a reader can trust (issue 18): the scorecard split by what is compared, claims judged on sign and size,
no claim without an id, and a summary sentence that follows the verdicts."""

import json

import pandas as pd
import pytest

from mrptmd.reports.scorecard import conclusion, scorecard
from mrptmd.validation.published import claims
from mrptmd.validation.published.registry import KINDS, load_claims, load_published, load_published_tables
from mrptmd.validation.studies.seismic_study import _switch_claims

MEXICO_DISP = (
    (load_published_tables()["record"] == "mexico")
    & (load_published_tables()["quantity"] == "peak_disp_mm")
    & (load_published_tables()["floor"] == 5)
)


def _results(folder, verdicts, kinds, claim_signs, claim_sizes):
    """A small results folder: checks.csv with the given verdicts and kinds, seismic_claims.csv with the signs and
    sizes (holds when both)."""
    pd.DataFrame({"id": [f"c{k}" for k in range(len(verdicts))], "verdict": verdicts, "kind": kinds}).to_csv(
        folder / "checks.csv", index=False
    )
    holds = ["yes" if s == z == "yes" else "no" for s, z in zip(claim_signs, claim_sizes, strict=True)]
    pd.DataFrame({"id": "x", "sign": claim_signs, "size": claim_sizes, "holds": holds}).to_csv(
        folder / "seismic_claims.csv", index=False
    )
    return folder


def test_every_published_device_number_says_what_it_compares():
    published = load_published()
    assert {item.kind for item in published.values()} <= set(KINDS)
    assert all(item.kind_basis for item in published.values())
    internal = {key for key, item in published.items() if item.kind == "paper_internal"}
    assert internal == {"flux_inner_3A", "flux_outer_3A", "eq24_lower_limit", "eq24_upper_limit"}


def test_the_split_counts_add_up_and_the_rejected_reading_is_not_counted(tmp_path):
    kinds = ["paper_internal"] * 3 + ["model_vs_paper"] * 4 + ["rejected_reading"] * 2
    verdicts = ["fail", "fail", "pass", "pass", "fail", "pass", "fail", "pass", "pass"]
    card = scorecard(_results(tmp_path, verdicts, kinds, ["yes"], ["yes"])).set_index("area")
    internal = card.loc["device: the paper against itself", ["passed", "made"]].tolist()
    model = card.loc["device: our model against the paper", ["passed", "made"]].tolist()
    assert internal == [1, 3] and model == [2, 4]
    assert internal[1] + model[1] + kinds.count("rejected_reading") == len(verdicts)
    assert card.loc["device: our model against the paper", "what is missed"] == "c4, c6"


def test_a_claim_right_in_sign_and_far_off_in_size_does_not_hold():
    published = load_published_tables()
    tables = published.copy()
    tables.loc[MEXICO_DISP, "semi_active"] = 0.999 * tables.loc[MEXICO_DISP, "passive_on"]  # 0.1 % against 13.4 %
    row = claims.evaluate(tables, published).set_index("id").loc["mexico_peak_disp_vs_on"]
    assert (row["sign"], row["size"], row["holds"]) == ("yes", "no", "no")
    same = claims.evaluate(published, published)
    assert (same["size"] == "yes").all() and (same["holds"] == "yes").all()  # the paper's own sizes are in tolerance


def test_the_size_tolerance_is_stated_with_its_basis():
    for claim in load_claims():
        assert claim["size_tolerance"] > 0 and claim["size_basis"], claim["id"]


def test_no_claim_id_is_missing():
    published = load_published_tables()
    tables = published.assign(building="calibrated")
    mexico = tables[MEXICO_DISP].iloc[0]
    settings = pd.DataFrame(
        {
            "source": ["ground"],
            "window_s": [1.0],
            "delay_s": [0.0],
            "record": ["mexico"],
            "floor5_peak_disp_mm": [mexico.semi_active],
            "floor5_peak_acc_g": [0.5],
        }
    )
    switch = _switch_claims(settings, tables, published)
    assert len(switch) == 2 and switch["id"].notna().all() and switch["id"].is_unique
    assert switch["id"].str.endswith("_table_signal").all()
    assert claims.evaluate(published, published)["id"].notna().all()


@pytest.mark.parametrize("flip", ["device", "claim"])
def test_the_summary_sentence_follows_a_changed_verdict(tmp_path, flip):
    kinds = ["paper_internal", "model_vs_paper", "model_vs_paper", "rejected_reading"]
    before = tmp_path / "before"
    after = tmp_path / "after"
    before.mkdir(), after.mkdir()
    _results(before, ["fail", "pass", "pass", "pass"], kinds, ["yes", "yes"], ["yes", "yes"])
    if flip == "device":
        _results(after, ["fail", "pass", "fail", "pass"], kinds, ["yes", "yes"], ["yes", "yes"])
    else:
        _results(after, ["fail", "pass", "pass", "pass"], kinds, ["yes", "yes"], ["yes", "no"])
    first, second = conclusion(before), conclusion(after)
    assert first != second
    assert first.endswith("it reproduces the paper.")
    assert "1 of the 1 checks of the paper against itself fail" in first
    if flip == "claim":
        assert "1 of the 2 seismic headline claims in sign and size (2 in sign alone" in second


def test_the_model_form_row_shows_what_the_best_model_misses(tmp_path):
    best = "m (zeta_1 held)"
    rows = [{"id": "a", "model": best, "sign": "yes", "size": "no", "holds": "no"}]
    pd.DataFrame(rows).to_csv(tmp_path / "model_form_claims.csv", index=False)
    (tmp_path / "model_form_facts.json").write_text(json.dumps({"best_model": best, "resonance_amplitude_mm": 7}))
    forms = {"model": [best], "resonance_3A_hz": [2.67], "largest_prediction_error_pct": [41.0]}
    pd.DataFrame(forms).to_csv(tmp_path / "model_forms.csv", index=False)
    checks = {"id": ["resonance_3A"], "published": [4.6], "verdict": ["fail"], "kind": ["model_vs_paper"]}
    pd.DataFrame(checks).to_csv(tmp_path / "checks.csv", index=False)
    missed = scorecard(tmp_path).set_index("area").loc["model forms", "what is missed"]
    assert "1 right in sign, size outside the tolerance" in missed and "2.67 Hz" in missed and "4.6 Hz" in missed


@pytest.mark.parametrize("chosen_by", ["aicc", None])
def test_the_model_form_verdict_says_how_its_model_was_chosen(chosen_by):
    from mrptmd.reports.model_form_section import _verdict

    columns = {"model": ["fits (zeta_1 held)", "predicts (zeta_1 held)"], "form": ["torque_scale", "published"]}
    summary = pd.DataFrame(
        {
            **columns,
            "converged": [True, True],
            "aicc": [-150.0, -100.0],
            "calibration_misfit": [0.12, 0.25],
            "prediction_misfit": [0.8, 0.6],
            "largest_prediction_error_pct": [200.0, 150.0],
            "claims_held": ["1 of 7", "2 of 7"],
            "device_constants": ["kappa = 0.1", "none"],
            "keeps_figure_6": [False, True],
            "resonance_0A_hz": [1.8, 2.2],
            "resonance_3A_hz": [2.0, 4.7],
            "fit": ["converged", "converged"],
        }
    )
    best = "fits (zeta_1 held)" if chosen_by else "predicts (zeta_1 held)"
    facts = {"best_model": best, "fitted_numbers": 40, "predicted_numbers": 80, "resonance_amplitude_mm": 10}
    facts.update({"chosen_by": chosen_by} if chosen_by else {})
    facts["search"] = {"evaluations": 600}
    words = _verdict(summary, facts, "2.3 and 4.6 Hz")
    if chosen_by:
        assert "Chosen on the 40 fitted numbers alone" in words and "predicts (zeta_1 held)'s (0.600" in words
    else:
        assert "an earlier version's choice" in words and "Chosen on the 40" not in words

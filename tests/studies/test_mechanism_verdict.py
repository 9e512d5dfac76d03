"""The referee's verdict on the mechanism study, and the robustness check's ties within the evidence's error."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from mrptmd.reports.mechanism_section import referee_paragraph
from mrptmd.reports.robustness_part import robustness_sentence
from mrptmd.validation.numerics.calibration import Search
from mrptmd.validation.studies import robustness
from mrptmd.validation.studies.mechanism_problem import BY_NAME
from mrptmd.validation.studies.mechanism_verdict import (
    EXCLUDED,
    SUPPORTED,
    drive_gains,
    platform_flags,
    referee_verdict,
)


def _platform(stroke_el_centro, fit="converged, 3 of 5 starts reach its cost", model="table_highpass"):
    rows = []
    for record, asked, own in (
        ("elcentro", 16.8, stroke_el_centro),
        ("mexico", 26.9, 26.0),
        ("northridge", 38.9, 38.0),
    ):
        rows.append(
            {"model": model, "fit": fit, "record": record, "table": "the records as scaled", "stroke_pp_mm": asked}
        )
        rows.append(
            {"model": model, "fit": fit, "record": record, "table": "the mechanism's table", "stroke_pp_mm": own}
        )
    return pd.DataFrame(rows)


def test_a_table_that_changes_a_records_stroke_beyond_the_share_is_flagged_and_a_failed_fit_never():
    flags = platform_flags(_platform(3.1))
    assert list(flags) == ["table_highpass"]
    (only,) = flags["table_highpass"]
    assert only["record"] == "elcentro" and only["change"] == pytest.approx(3.1 / 16.8 - 1)
    assert platform_flags(_platform(15.0)) == {}  # 11 %: within the share
    assert platform_flags(_platform(3.1, fit="failed: budget")) == {}
    assert platform_flags(pd.DataFrame()) == {} and platform_flags(None) == {}


def _folds(gain_study, gain_mexico, fit="converged, 1 of 1 starts reach its cost"):
    return pd.DataFrame(
        [
            {"model": "published", "fold": "study", "fit": "converged", "gain": gain_study},
            {"model": "published", "fold": "mexico_to_elcentro", "fit": fit, "gain": gain_mexico},
            {"model": "published", "fold": "without_table_1", "fit": "converged", "gain": 9.0},
        ]
    )


def test_each_records_drive_gain_is_the_gain_of_the_fold_that_fits_it_alone():
    gains = drive_gains(_folds(1.2, 0.6))["published"]
    assert gains == {"elcentro": 1.2, "mexico": 0.6, "mexico_over_elcentro": pytest.approx(0.5)}
    assert drive_gains(_folds(1.2, 0.6, fit="failed: budget")) == {}  # a failed fold gives no gain
    assert drive_gains(None) == {}


def _summary(factors, converged=None):
    names = ["published", "torque_scale", "table_highpass", "joint_friction"]
    return pd.DataFrame(
        {
            "model": names,
            "converged": converged or [True] * len(names),
            "log_bayes_factor": factors,
        }
    )


def test_the_verdict_classes_by_bayes_factor_and_a_platform_contradiction_removes_a_survivor():
    summary = _summary([-1.0, SUPPORTED - 0.5, 0.0, EXCLUDED - 0.1])
    verdict = referee_verdict(summary, _platform(3.1), _folds(1.2, 0.6))
    classes = {m: c["class"] for m, c in verdict["candidates"].items()}
    assert classes == {
        "published": "supported",
        "torque_scale": "disfavoured",
        "table_highpass": "supported",
        "joint_friction": "excluded by the evidence",
    }
    assert verdict["order"][0] == "table_highpass" and verdict["supported"] == ["table_highpass", "published"]
    assert verdict["survivors"] == ["published"]  # the high-pass is contradicted by the platform
    # Only one survivor: the deciding measurement is between the two supported, of the one with a part.
    assert verdict["deciding"]["of"] == "table_highpass"
    assert verdict["deciding"]["measurement"] == BY_NAME["table_highpass"].decided_by
    assert verdict["drive_gain_ratio_range"] == [pytest.approx(0.5), pytest.approx(0.5)]
    prose = referee_paragraph(verdict)
    assert "table_highpass (elcentro 16.8 -> 3.1 mm (-82 %))" in prose
    assert "excluded (5 nats or more behind): joint_friction (-5.10)" in prose
    assert "Surviving both the evidence and the platform: published." in prose
    assert "0.50-0.50 across the mechanisms" in prose


def test_a_failed_fit_gets_no_class_and_is_named_as_failed():
    summary = _summary([0.0, math.nan, -1.0, -2.0], converged=[True, False, True, True])
    verdict = referee_verdict(summary, None, None)
    assert "torque_scale" not in verdict["candidates"] and verdict["failed"] == ["torque_scale"]
    assert verdict["deciding"]["between"] == ["published", "table_highpass"]
    assert verdict["deciding"]["of"] == "table_highpass"  # the reference element has no part to measure
    assert "No verdict on the fits that failed: torque_scale." in referee_paragraph(verdict)


def _evidence(values, errors):
    return pd.DataFrame(
        {
            "model": ["published", "backlash", "table_highpass"],
            "converged": [True, True, True],
            "fit": ["converged"] * 3,
            "log_evidence": values,
            "log_evidence_error": errors,
            "calibration_misfit": [0.2, 0.2, 0.2],
            "prediction_misfit": [0.6, 0.4, 0.5],
        }
    )


@pytest.mark.parametrize(
    ("second", "same_ranking", "tied"),
    [
        # backlash and table_highpass 0.1 nats apart with errors of 0.1: a tie, either order
        (_evidence([-20.0, -15.05, -15.0], [0.1, 0.1, 0.1]), True, True),
        # the same swap with errors of 0.01: beyond their errors, the ranking moved
        (_evidence([-20.0, -15.05, -15.0], [0.01, 0.01, 0.01]), False, False),
    ],
)
def test_evidences_within_twice_their_combined_error_are_a_tie_in_either_order(second, same_ranking, tied):
    errors = second["log_evidence_error"].tolist()
    first = _evidence([-20.0, -14.95, -15.0], errors)
    chosen = ("backlash", "table_highpass")
    searches = tuple(
        {**s, "evidence_seed": k} for k, s in enumerate((Search().record(), Search().robustness().record()))
    )
    _, verdict = robustness.compare(first, second, chosen, searches, "log_evidence", False, "log_evidence_error")
    assert verdict["same_ranking"] is same_ranking and verdict["tied_choice"] is tied
    assert verdict["holds"] is same_ranking
    sentence = robustness_sentence(verdict, "the defended model")
    if tied:
        assert "the data do not choose between them" in sentence
    else:
        assert verdict["swapped_beyond_error"] == [["backlash", "table_highpass"]]
        assert "backlash and table_highpass swap by more than their errors" in sentence


def test_a_mechanism_whose_sampler_stopped_is_neither_defended_nor_ranked_beside_sampled_evidence():
    from mrptmd.validation.studies import mechanism_study
    from mrptmd.validation.studies.mechanism_verdict import SAMPLED, STOPPED, UNRESOLVED

    summary = pd.DataFrame(
        {
            "model": ["published", "backlash_rate_dependent", "table_highpass"],
            "converged": [True, True, True],
            "aicc": [40.0, 30.0, 35.0],
            "log_evidence": [-20.0, -10.9, -17.5],  # the stopped one's Laplace value flatters it
            "evidence_method": [SAMPLED, STOPPED, SAMPLED],
        }
    )
    assert mechanism_study.defended(summary) == "table_highpass"
    assert "backlash_rate_dependent unranked" in mechanism_study.selection(summary)
    verdict = referee_verdict(summary.assign(log_bayes_factor=summary["log_evidence"] + 17.5), None, None)
    assert verdict["candidates"]["backlash_rate_dependent"]["class"] == UNRESOLVED
    assert (
        verdict["unresolved"] == ["backlash_rate_dependent"] and "backlash_rate_dependent" not in verdict["survivors"]
    )
    assert "Unresolved, their samplers having stopped" in referee_paragraph(verdict)
    # Where no sampler finished, the Laplace values rank as before
    laplace = summary.assign(evidence_method="Laplace")
    assert mechanism_study.defended(laplace) == "backlash_rate_dependent"

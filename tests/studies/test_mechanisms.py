"""The mechanism study: its problems fit only the fitted cells, its pieces mean what they say, it runs end to end."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError
from mrptmd.validation.building import identification
from mrptmd.validation.device import rig
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.numerics.calibration import Search, fit_status
from mrptmd.validation.numerics.evidence import EvidenceSettings
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.studies import cells, mechanism_problem, mechanism_study, robustness
from mrptmd.validation.studies.mechanism_problem import BY_NAME, MechanismProblem


@pytest.fixture(scope="module")
def problems(some_records):
    names = ("published", "table_tracking", "backlash_rate_dependent", "two_mode_damping")
    return {name: MechanismProblem(BY_NAME[name], some_records) for name in names}


CALIBRATED = {"f_1_hz": 3.27, "first_storey_ratio": 2.5, "zeta_1": 0.007, "amplitude_factor": 1.3}


@pytest.mark.parametrize(
    ("fields", "name"),
    [
        ({"gap_rad": -0.01}, "gap_rad"),
        ({"gap_rad": math.nan}, "gap_rad"),
        ({"gap_rad": math.inf}, "gap_rad"),
        ({"creep_damping_nms": 0.0}, "creep_damping_nms"),
        ({"creep_damping_nms_per_a": -1.0}, "creep_damping_nms_per_a"),
    ],
)
def test_new_device_constants_are_refused_by_name(fields, name):
    with pytest.raises(InputError, match=name):
        DeviceForm("backlash", **fields)


@pytest.mark.parametrize(
    ("form", "fields", "message"),
    [
        ("bouc_wen", {"exponent": 2.0, "gap_rad": 0.01}, "'bouc_wen' has no gap_rad"),
        ("published", {"gap_rad": 0.1}, "'published' has no gap_rad"),
        ("published", {"kappa": 0.3}, "'published' has no kappa"),
        ("backlash", {"creep_damping_nms": 1.0}, "'backlash' has no creep_damping_nms"),
        ("rate_dependent", {"creep_damping_nms_per_a": 5.0}, "without creep_damping_nms"),
    ],
)
def test_a_form_runs_as_its_name_says(form, fields, message):
    """A constant the form does not have is refused: it would otherwise run as another form."""
    with pytest.raises(InputError, match=message):
        DeviceForm(form, **fields)


def test_a_play_softens_the_3a_rig_resonance_and_the_creep_rate_follows_its_dashpot():
    p = parameter_vector()
    published, loose = (
        rig.resonances(DeviceForm(), (3.0,)),
        rig.resonances(DeviceForm("backlash", gap_rad=0.03), (3.0,)),
    )
    assert loose[0] < published[0] - 0.1  # a play of a third of the 3 A yield angle takes tenths of a Hz off
    creep = DeviceForm("rate_dependent", creep_damping_nms=2.0, creep_damping_nms_per_a=1.0)
    k = float(creep.stiffness(p))
    np.testing.assert_allclose(creep.creep_rate(np.array([0.0, 2.0]), p), [k / 2.0, k / 4.0], rtol=1e-12)
    assert np.all(DeviceForm().creep_rate(np.array([0.0, 3.0]), p) == 0.0)


def test_rig_resonance_is_the_peak_of_an_independent_fine_sweep():
    device = DeviceForm("backlash", gap_rad=0.01)
    ours = rig.resonances(device, (0.0, 3.0))
    for current, found in zip((0.0, 3.0), ours, strict=True):
        grid = np.round(np.arange(found - 0.06, found + 0.06, 0.005), 6)
        response = sine_response(grid, current, rig.RIG_AMPLITUDE_M, device=device).absolute_transmissibility
        assert abs(grid[np.argmax(response)] - found) <= 0.011, current


def test_many_devices_rig_in_one_batch_is_each_device_alone_to_the_bit():
    """One compiled call per law (a Bouc-Wen device among Jenkin ones is batched apart), each device's resonances
    those it has alone: a run's steady state is its own."""
    from mrptmd.validation.device.forms import DeviceRuns

    devices = [
        DeviceForm("backlash", gap_rad=0.01),
        DeviceForm("bouc_wen", exponent=2.0),
        DeviceForm("backlash_rate_dependent", gap_rad=0.003, creep_damping_nms=0.5, creep_damping_nms_per_a=2.0),
        DeviceForm(),
        DeviceForm("backlash", gap_rad=0.01),  # twice: the same numbers twice
    ]
    batched = rig.resonances_batch(devices, (0.0, 3.0))
    alone = np.array([rig.resonances(d, (0.0, 3.0)) for d in devices])
    assert batched.shape == (5, 2) and np.array_equal(batched, alone)
    with pytest.raises(InputError, match="different laws"):
        DeviceRuns(devices[:2])


def test_residuals_are_the_scaled_cells_then_the_rig_over_its_precision(problems):
    problem = problems["published"]
    x = problem.start(CALIBRATED)
    r = problem.residuals(x)
    assert r.size == problem.n_data == 43
    np.testing.assert_allclose(r[:40], problem.cell_residuals(x) / mechanism_problem.CELL_SCALE)
    f0, f25, f3 = rig.resonances(DeviceForm(), (0.0, 2.5, 3.0))
    np.testing.assert_allclose(r[40:], [(f0 - 2.3) / 0.05, (f3 - 4.6) / 0.05, (f3 - f25) / 0.05], rtol=1e-9)


def test_the_fit_never_sees_a_judged_cell(problems, some_records):
    """Doubling the Mexico City record changes every prediction about Mexico City and not one residual."""
    problem = problems["published"]
    x = problem.start(CALIBRATED)
    mexico = some_records["mexico"]
    louder = {**some_records, "mexico": replace(mexico, acceleration_g=2.0 * mexico.acceleration_g)}
    other = MechanismProblem(BY_NAME["published"], louder)
    np.testing.assert_array_equal(other.residuals(x), problem.residuals(x))
    moved = other.predictions(x) != problem.predictions(x)
    on_mexico = np.array([key[0] == "mexico" for key, *_ in problem.predicted])
    assert moved[on_mexico].all() and not moved[~on_mexico].any()
    fitted = {(k, q, f) for k, q, f, _ in problem.fitted}
    assert not fitted & {(k, q, f) for k, q, f, _ in problem.predicted} and len(fitted) == 40


def test_constants_reach_the_device_and_the_chain_by_name(problems):
    problem = problems["table_tracking"]
    x = problem.start(CALIBRATED)
    values = dict(zip(problem.names, np.exp(x), strict=True))
    model = problem.unpack(x)
    assert model.chain.table_hz == pytest.approx(values["table_hz"])
    assert model.chain.table_delay_s == pytest.approx(values["table_delay_s"])
    assert model.chain.table_damping == 0.7 and model.device.name == "published"
    assert model.design["f_1_hz"] == pytest.approx(values["f_factor"] * problem.nominal_f1)
    problem = problems["backlash_rate_dependent"]
    x = problem.start(CALIBRATED)
    values = dict(zip(problem.names, np.exp(x), strict=True))
    model = problem.unpack(x)
    assert model.device.gap_rad == pytest.approx(values["gap_rad"])
    assert model.device.creep_damping_nms == pytest.approx(values["creep_damping_nms"])
    assert model.device.creep_damping_nms_per_a == pytest.approx(values["creep_damping_nms_per_a"])
    assert model.chain.ideal
    # zeta_2 is fitted as a multiple of zeta_1 and reaches the building's storey dampers through the damping form
    problem = problems["two_mode_damping"]
    x = problem.start(CALIBRATED)
    model = problem.unpack(x)
    assert model.chain.damping == "two_mode" and model.chain.zeta_2 == pytest.approx(3.1 * CALIBRATED["zeta_1"])
    np.testing.assert_allclose(
        identification.damped_ratios(model.p_building), [CALIBRATED["zeta_1"], 3.1 * CALIBRATED["zeta_1"]], rtol=1e-6
    )


def test_unknown_mechanism_gets_a_suggestion():
    with pytest.raises(InputError, match="did you mean 'backlash'"):
        mechanism_problem.mechanism("bakclash")


class _Linear:
    """r = A x - b: the Gauss-Newton covariance is exact."""

    def __init__(self, rng):
        self.a, self.b = rng.normal(size=(30, 2)), rng.normal(size=30)
        self.c = rng.normal(size=(5, 2))
        self.low, self.high = np.full(2, -10.0), np.full(2, 10.0)
        self.names, self.published_predictions = ("a", "b"), np.zeros(5)  # a calibration problem's protocol

    def residuals(self, x):
        return self.a @ x - self.b

    def predictions(self, x):
        return self.c @ x


def test_laplace_covariance_and_bands_are_the_linear_ones(rng):
    toy = _Linear(rng)
    x = np.linalg.lstsq(toy.a, toy.b, rcond=None)[0]
    out = mechanism_study.laplace(toy, x, diff_step=1e-6)
    r = toy.residuals(x)
    covariance = (r @ r) / 28 * np.linalg.inv(toy.a.T @ toy.a)
    np.testing.assert_allclose(out["covariance"], covariance, rtol=1e-5)
    variance = np.einsum("ij,jk,ik->i", toy.c, covariance, toy.c)
    np.testing.assert_allclose(out["band"], 1.6448536269514722 * np.sqrt(variance), rtol=1e-5)
    # the predictive band adds the residuals' own scatter (the toy's residuals are its cells: a scale of 1)
    s2 = (r @ r) / 28
    np.testing.assert_allclose(out["predictive_band"], 1.6448536269514722 * np.sqrt(variance + s2), rtol=1e-5)


def test_profile_points_stay_inside_the_bounds_and_skip_the_optimum(rng):
    toy = _Linear(rng)
    x = np.array([9.5, 0.0])
    points = mechanism_study.profile_values(toy, x, np.array([1.0, np.inf]))
    assert all(toy.low[k] <= v <= toy.high[k] for k, v in points)
    assert (0, 10.0) in points and not any(k == 0 and math.isclose(v, 9.5) for k, v in points)
    assert sorted(v for k, v in points if k == 1) == [-1.0, -0.5, 0.5, 1.0]  # no finite error: the fallback step


def test_target_needs_the_rig_the_predictions_and_mexico_city():
    good = {
        "resonance_0A_hz": 2.35,
        "resonance_3A_hz": 4.5,
        "prediction_misfit": 0.2,
        "mexico_peak_acc_5_error_pct": 25.0,
    }
    assert mechanism_study.meets_target(good)
    for change in (
        {"resonance_3A_hz": 4.3},
        {"prediction_misfit": 0.3},
        {"mexico_peak_acc_5_error_pct": 31.0},
    ):
        assert not mechanism_study.meets_target({**good, **change})


def test_a_small_study_writes_every_file_and_its_report_section_and_ranks_no_failed_fit(records_folder, tmp_path):
    """A budget of 3 calls per start (raised to one Jacobian) stops every start: every fit failed, none is ranked,
    none defended, none meets the target, and the report says so rather than quoting a misfit."""
    from distributed import Client, LocalCluster

    from mrptmd.reports.document import Document
    from mrptmd.reports.mechanism_section import add_mechanism_section

    settings = mechanism_study.StudySettings(Search(evaluations=3, screen=2, refine=1), profile_evaluations=2, starts=1)
    chosen = [BY_NAME[name] for name in ("published", "backlash")]
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            facts = mechanism_study.write_mechanism_study(
                tmp_path, records_folder, CALIBRATED, settings, client=client, mechanisms=chosen, log=lambda *_: None
            )
            again = robustness.mechanism_robustness(
                tmp_path, records_folder, CALIBRATED, settings, client, chosen, log=lambda *_: None
            )
    summary = pd.read_csv(tmp_path / "mechanisms.csv")
    assert tuple(summary.columns[: len(mechanism_study.MECHANISM_COLUMNS)]) == mechanism_study.MECHANISM_COLUMNS
    assert list(summary["model"]) == ["published", "backlash"]
    # published: the calibrated building and one Sobol point; backlash: the published optimum twice (its new
    # constant at its start, and neutral), the building and one Sobol point, less one: with a budget of one
    # Jacobian the published fit never left the building, so its optimum extended is the building's start again.
    assert list(summary["starts"]) == [2, 3]
    assert (summary["evaluations"] <= summary["starts"] * (summary["n_fitted"] + 1) + 2).all()
    assert not summary["converged"].any() and not summary["meets_target"].any()
    assert summary["fit"].str.startswith("failed: budget").all()
    assert facts["defended"] is None and facts["failed_fits"] == ["published", "backlash"]
    assert facts["constants"] == [] and not (tmp_path / "mechanism_bands.csv").exists()
    assert len(pd.read_csv(tmp_path / "mechanism_profiles.csv")) == 0
    assert facts["convergence"]["published"]["screened"] == 2
    # The robustness run: its own folder, another seed and step, nothing to test where nothing converged.
    assert again["chosen_first"] is None and not again["holds"] and again["search_second"]["seed"] == 1
    second = json.loads((tmp_path / "mechanism_robustness" / "mechanism_facts.json").read_text())
    assert second["settings"]["diff_step"] == 10 * facts["settings"]["diff_step"]
    assert len(pd.read_csv(tmp_path / "mechanism_robustness.csv")) == 2
    doc = Document("mechanisms")
    add_mechanism_section(doc, tmp_path, tmp_path / "figures")
    prose = " ".join(text for kind, text in doc.prose() if kind == "paragraph")
    assert "No fit converged within 3 residual calls per start, so no mechanism is defended" in prose
    assert "Identifiability" not in " ".join(text for kind, text in doc.prose())
    doc.to_html()  # figures are drawn when the document is written
    assert len(list((tmp_path / "figures").glob("mechanisms_*.png"))) == 2


def test_a_converging_small_study_defends_its_model_with_profiles_bands_and_a_report(records_folder, tmp_path):
    """The published element alone, with a budget it converges within: defended, profiled, banded, reported."""
    from distributed import Client, LocalCluster

    from mrptmd.reports.document import Document
    from mrptmd.reports.mechanism_section import add_mechanism_section

    settings = mechanism_study.StudySettings(
        Search(evaluations=400, screen=2, refine=1),
        profile_evaluations=3,
        starts=1,
        evidence=EvidenceSettings(live=20, effective=40, batch=20, max_calls=4000),  # converges: 1500 calls
        predictive_draws=8,
        cross_validation=False,  # its folds are tested on their own below: five refits are minutes
    )
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            facts = mechanism_study.write_mechanism_study(
                tmp_path,
                records_folder,
                CALIBRATED,
                settings,
                client=client,
                mechanisms=[BY_NAME["published"]],
                log=lambda *_: None,
            )
    summary = pd.read_csv(tmp_path / "mechanisms.csv")
    assert summary["converged"].all() and facts["defended"] == "published" and facts["failed_fits"] == []
    assert summary["fit"].iloc[0].startswith("converged, ") and "reach its cost" in summary["fit"].iloc[0]
    assert [c["constant"] for c in facts["constants"]] == list(facts["optima"]["published"])  # the building's four
    bands = pd.read_csv(tmp_path / "mechanism_bands.csv")
    assert len(bands) == 80 and ((bands["q05"] <= bands["ours"]) & (bands["ours"] <= bands["q95"])).all()
    profiles = pd.read_csv(tmp_path / "mechanism_profiles.csv")
    assert set(profiles["model"]) == {"published"} and len(profiles) > 4
    # no profile point lies below the defended fit's end by more than the tolerance, unless it was refitted
    if facts["refit_from_profile"] is None:
        assert profiles["cost"].min() >= facts["costs"]["published"] * (1 - 1e-4)
    doc = Document("mechanisms")
    add_mechanism_section(doc, tmp_path, tmp_path / "figures")
    prose = " ".join(text for kind, text in doc.prose() if kind == "paragraph")
    assert (
        "The defended model (highest evidence of the converged fits, chosen on the fitted data only) is published"
        in prose
    )
    # The evidence: the sampler's where it finished (beside its Laplace approximation), a Bayes factor of 0 to itself
    assert summary["evidence_method"].iloc[0] in (
        "nested sampling (nautilus)",
        "Laplace (the sampler stopped at its budget)",
    )
    assert np.isfinite(summary["log_evidence"].iloc[0]) and summary["log_bayes_factor"].iloc[0] == 0.0
    # The verdict: the one candidate supported and surviving (no table part), nothing to decide between
    verdict = facts["verdict"]
    assert verdict["survivors"] == ["published"] and verdict["deciding"] is None and verdict["platform_flags"] == {}
    assert "Surviving both the evidence and the platform: published." in prose
    if summary["evidence_method"].iloc[0].startswith("nested"):
        predictive = pd.read_csv(tmp_path / "mechanism_predictive.csv")
        assert len(predictive) == 80 and (predictive["q05"] <= predictive["q25"]).all()
        assert (predictive["q25"] <= predictive["q75"]).all() and (predictive["q75"] <= predictive["q95"]).all()
        assert set(facts["predictive"]["per_table"]) == {"Table 1", "Table 2", "Table 3", "Table 4"}
        assert "Posterior-predictive" in " ".join(text for _, text in doc.prose())
    doc.to_html()
    figures = 6 if facts["predictive"] else 5  # the evidence, and the predictive bands where sampled
    assert len(list((tmp_path / "figures").glob("mechanisms_*.png"))) == figures
    # The folds' part, from a fold table as the study writes it (its own test above makes the numbers).
    folds = pd.DataFrame(
        [
            {
                "model": "published",
                "fold": fold,
                "fitted_cells": 40,
                "judged_cells": 20,
                "fit": "converged, 1 of 1",
                "calibration_misfit": 0.2,
                "judged_error": 0.3 + 0.01 * k,
            }
            for k, fold in enumerate(mechanism_study.CV_FOLDS)
        ],
        columns=list(mechanism_study.CV_COLUMNS),
    )
    folds.to_csv(tmp_path / "mechanism_cv.csv", index=False)
    summary.assign(cv_error=mechanism_study.cv_errors(folds)["published"]).to_csv(
        tmp_path / "mechanisms.csv", index=False
    )
    doc = Document("mechanisms")
    add_mechanism_section(doc, tmp_path, tmp_path / "figures")
    prose = " ".join(text for kind, text in doc.prose() if kind == "paragraph")
    assert "The lowest is published's, 0.325: the defended model too." in prose
    doc.to_html()
    assert (tmp_path / "figures" / "mechanisms_cv.png").exists()


def _summary(aicc, converged, calibration=(0.2, 0.2, 0.2), prediction=(0.6, 0.4, 0.5)):
    return pd.DataFrame(
        {
            "model": ["published", "backlash", "table_highpass"],
            "aicc": aicc,
            "converged": converged,
            "fit": ["converged" if c else "failed: budget" for c in converged],
            "calibration_misfit": calibration,
            "prediction_misfit": prediction,
        }
    )


@pytest.mark.parametrize(
    ("second", "holds", "why"),
    [
        (_summary([40.0, 35.0, 30.0], [True, True, True], prediction=(0.6, 0.4, 0.5004)), True, None),
        (_summary([40.0, 29.0, 30.0], [True, True, True]), False, "same_ranking"),
        (_summary([40.0, 35.0, 30.0], [True, False, True]), False, "same_converged_fits"),
        (_summary([40.0, 35.0, 30.0], [True, True, True], prediction=(0.6, 0.4, 0.503)), False, "misfit"),
        (_summary([40.0, 35.0, 30.0], [True, True, True], prediction=(0.6, 0.4, math.nan)), False, "nan"),
        (_summary([40.0, math.nan, 30.0], [True, True, True]), False, "nan score"),
        (_summary([40.0, 35.0, 30.0], ["True", "True", "True"]), True, None),  # the column read back as text
    ],
)
def test_the_robustness_check_holds_only_for_the_same_fits_ranking_defended_model_and_misfits(second, holds, why):
    from mrptmd.reports.robustness_part import robustness_sentence

    first = _summary([40.0, 35.0, 30.0], [True, True, True])
    as_bools = second.assign(converged=second["converged"].map({True: True, False: False, "True": True}))
    chosen = (mechanism_study.defended(first), mechanism_study.defended(as_bools))
    searches = (Search().record(), Search().robustness().record())
    table, verdict = robustness.compare(first, second, chosen, searches, "aicc")
    assert verdict["holds"] is holds and verdict["chosen_first"] == "table_highpass"
    assert list(table.columns) == list(robustness.ROBUSTNESS_COLUMNS)
    assert list(table["rank_first"]) == [3, 2, 1]
    if why == "same_ranking":
        assert not verdict["same_ranking"] and verdict["chosen_second"] == "backlash"
    if why == "same_converged_fits":
        assert verdict["converged_first_only"] == ["backlash"] and pd.isna(table["rank_second"][1])
    if why == "misfit":
        assert verdict["chosen_misfit_change"] == pytest.approx(0.003)
    if why == "nan":
        assert math.isnan(verdict["chosen_misfit_change"]) and verdict["same_ranking"]
    if why == "nan score":
        assert not verdict["scores_finite"] and not verdict["same_ranking"]
    sentence = robustness_sentence(verdict, "the defended model")
    if not holds:
        assert sentence.rstrip(".").split(": ")[-1].strip(), sentence  # a reason, never an empty list
    assert "seed 1 for 0" in sentence and "difference step of 1e-05 for 1e-06" in sentence
    assert ("The conclusions hold" in sentence) is holds
    if why == "same_converged_fits":
        assert "backlash converged in the first run only" in sentence
    if why == "same_ranking":
        assert "the defended model moved from table_highpass to backlash" in sentence
    if why == "same_converged_fits":  # the defended model stays, its misfits agree: the sentence says that part holds
        assert "The defended model is the same, table_highpass" in sentence and "ranking of the others" in sentence


def test_a_failed_fit_is_never_defended_whatever_its_aicc():
    summary = _summary([40.0, 20.0, 30.0], [True, False, True])
    assert mechanism_study.defended(summary) == "table_highpass"
    assert mechanism_study.defended(_summary([40.0, 20.0, 30.0], [False, False, False])) is None
    converged = {"converged": True, "starts_agreeing": 3, "starts": 5, "status": "x"}
    assert fit_status(converged) == "converged, 3 of 5 starts reach its cost"
    assert fit_status({**converged, "converged": False, "status": "budget"}) == "failed: budget"


def test_an_unreachable_damping_form_is_a_large_residual_as_in_residuals_batch(some_records, monkeypatch):
    """A zeta_2 no storey dampers reach is a large cell residual, never an exception that ends the fit; the rig rows
    are the device's own in both paths (the rig does not see the building)."""
    from mrptmd.validation.building import identification

    problem = MechanismProblem(BY_NAME["two_mode_damping"], some_records)
    x = problem.start(CALIBRATED)

    def unreachable(*args, **kwargs):
        raise identification.UnreachableDamping("zeta_2 unreachable (test)")

    monkeypatch.setattr(identification, "design", unreachable)
    r = problem.residuals(x)
    np.testing.assert_array_equal(r[:40], mechanism_problem.NON_FINITE_RESIDUAL / mechanism_problem.CELL_SCALE)
    f0, f25, f3 = rig.resonances(DeviceForm(), (0.0, 2.5, 3.0))
    np.testing.assert_allclose(r[40:], [(f0 - 2.3) / 0.05, (f3 - 4.6) / 0.05, (f3 - f25) / 0.05], rtol=1e-9)
    np.testing.assert_array_equal(problem.residuals_batch(x[None, :])[0], r)


def test_a_chain_part_is_searched_from_across_its_range(problems):
    """spread keeps the parent's constants and puts the new ones at 1/6, 1/2 and 5/6 of their log range."""
    problem = problems["table_tracking"]
    parent = problems["published"]
    x_parent = parent.start(CALIBRATED)
    points = problem.spread(parent.names, x_parent)
    assert len(points) == 3
    for share, x in zip((1 / 6, 1 / 2, 5 / 6), points, strict=True):
        np.testing.assert_array_equal(x[:4], x_parent)
        np.testing.assert_allclose(x[4:], problem.low[4:] + share * (problem.high[4:] - problem.low[4:]))


def test_a_fitted_high_pass_asks_the_platform_less_stroke_and_the_report_says_what_northridge_excludes(
    records_folder, problems
):
    from mrptmd.reports.mechanism_section import platform_sentence
    from mrptmd.validation.building.records import load_record

    factory = mechanism_problem.ProblemFactory("table_highpass", str(records_folder))
    problem = factory.build()
    x = problem.extend(problems["published"].names, problems["published"].start(CALIBRATED), neutral=False)
    x[-1] = math.log(3.0)  # a 3 Hz high-pass
    records = {name: load_record(name, records_folder) for name in ("elcentro", "mexico")}
    rows = pd.DataFrame(mechanism_study.platform_rows(factory, x, "converged, 2 of 8 starts agree", records))
    assert list(rows.columns) == list(mechanism_study.PLATFORM_COLUMNS)
    assert len(rows) == 4
    own = rows[rows["table"] == "the mechanism's table"].set_index("record")["stroke_pp_mm"]
    asked = rows[rows["table"] == "the records as scaled"].set_index("record")["stroke_pp_mm"]
    assert (own < asked).all()  # the high-pass takes the long periods, and with them most of the stroke
    northridge = rows[rows["record"] == "elcentro"].assign(record="northridge")
    northridge["stroke_pp_mm"] = [40.0, 5.0]  # as scaled, it asks more than Mexico City; through the table 5 mm
    sentence = platform_sentence(pd.concat([rows, northridge], ignore_index=True))
    assert "table_highpass (converged, 2 of 8 starts agree): elcentro" in sentence
    assert "a stroke limit that clipped Mexico City alone is excluded" in sentence
    assert "excluded" not in platform_sentence(rows)  # without Northridge there is nothing to exclude


def test_every_fold_judges_only_cells_it_was_not_fitted_on_and_the_passive_tables_are_each_judged_once():
    from mrptmd.validation.published.registry import load_published_tables
    from mrptmd.validation.studies.mechanism_problem import FOLDS

    published = load_published_tables()
    judged_by_table = {}
    for name, fold in FOLDS.items():
        fitted = {(key, q, floor) for key, q, floor, _ in fold.fitted(published)}
        judged = {(key, q, floor) for key, q, floor, _ in fold.judged(published)}
        assert fitted and judged and not fitted & judged, name
        assert all(mode != "semi_active" for (_, mode), *_ in fitted | judged), name  # passive columns only
        if name.startswith("without_table_"):
            judged_by_table[name] = {cells.TABLE_OF[(key[0], q)] for key, q, _ in judged}
    assert judged_by_table == {f"without_table_{k}": {f"Table {k}"} for k in (1, 2, 3, 4)}
    assert len(FOLDS["study"].fitted(published)) == 40 and len(FOLDS["mexico_to_elcentro"].judged(published)) == 40
    with pytest.raises(InputError, match="fold = 'nope'"):
        MechanismProblem(BY_NAME["published"], {"elcentro": None, "mexico": None}, fold="nope")


def test_a_fold_refits_from_the_studys_optimum_and_a_fold_stopped_at_its_budget_is_no_cv_error(some_records):
    from mrptmd.validation.studies.mechanism_problem import ProblemFactory

    factory = ProblemFactory("published", "unused")
    problems = {
        fold: MechanismProblem(BY_NAME["published"], some_records, fold=fold) for fold in ("study", "without_table_2")
    }
    x = problems["study"].start(CALIBRATED)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ProblemFactory, "build", lambda self: problems[self.fold])
        study = mechanism_study.cross_validate(factory, x, Search(evaluations=5), "converged, 1 of 1 starts")
        fold = mechanism_study.cross_validate(replace(factory, fold="without_table_2"), x, Search(evaluations=5), "-")
    assert study["fit"] == "converged, 1 of 1 starts" and study["judged_cells"] == 40 and study["fitted_cells"] == 40
    assert fold["fit"].startswith("failed") and fold["fitted_cells"] == 60 and fold["judged_cells"] == 20
    assert np.isfinite(study["judged_error"]) and np.isfinite(fold["judged_error"])
    table = pd.DataFrame([study, fold])
    assert math.isnan(mechanism_study.cv_errors(table)["published"])  # one fold failed: no CV error
    table.loc[1, "fit"] = "converged, 1 of 1 starts"
    assert mechanism_study.cv_errors(table)["published"] == pytest.approx(table["judged_error"].mean())

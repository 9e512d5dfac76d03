"""Do a study's conclusions depend on the optimiser? The model-form and mechanism studies run again under another
Sobol design and another difference step (``Search.robustness``; the mechanisms' evidence sampler with another
seed), compared model by model.

It holds when the same fits converge, the converged fits rank the same (the mechanisms by evidence, the model
forms by AICc, each as the study chooses, both on the fitted data alone), the same model is chosen, and the chosen
model's calibration and prediction misfits agree within ``MISFIT_AGREEMENT``. Anything else is a conclusion of the
optimiser, and the report says which.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mrptmd.validation.studies.mechanism_problem import MECHANISMS

MISFIT_AGREEMENT = 1e-3  # RMS log error: a thousandth, far below any difference the study reads
# Two scores closer than this many of their combined sampling errors (in both runs) are a tie: a sampled evidence
# is a random number, and two models it cannot tell apart may come in either order without the conclusion moving.
TIE_ERRORS = 2.0
ROBUSTNESS_COLUMNS = (
    "model",
    "fit_first",
    "fit_second",
    "ranked_by_first",
    "ranked_by_second",
    "rank_first",
    "rank_second",
    "calibration_misfit_first",
    "calibration_misfit_second",
    "prediction_misfit_first",
    "prediction_misfit_second",
    "largest_misfit_change",
)


def _converged(summary: pd.DataFrame) -> pd.Series:
    """The ``converged`` column as booleans, whether read back as bools or strings; a missing row has not."""
    truth = {True: True, False: False, "True": True, "False": False}
    return summary["converged"].map(truth).fillna(False).astype(bool)


def _ranks(summary: pd.DataFrame, ranked_by: str, ascending: bool = True) -> pd.Series:
    """1 = the lowest ``ranked_by`` (the highest, ``ascending`` False) among the converged fits (floats: a failed fit,
    or a non-finite score, has none)."""
    converged = summary[_converged(summary)]
    ranks = converged[ranked_by].rank(method="first", ascending=ascending)
    return pd.Series(ranks.values, index=converged["model"]).reindex(summary["model"])


def _swapped_beyond_error(a: pd.DataFrame, b: pd.DataFrame, models, ranked_by: str, error: str | None) -> list:
    """The pairs of ``models`` the two runs order differently by ``ranked_by`` though at least one run tells them
    apart by more than ``TIE_ERRORS`` of their combined ``error`` (none: every difference counts)."""

    def margin(run, m, n):
        if error is None or error not in run.columns:
            return 0.0
        e = np.nan_to_num(run.loc[[m, n], error].astype(float).to_numpy(), nan=0.0)
        return TIE_ERRORS * float(np.hypot(*e))

    swapped = []
    models = list(models)
    for i, m in enumerate(models):
        for n in models[i + 1 :]:
            da = float(a.loc[m, ranked_by] - a.loc[n, ranked_by])
            db = float(b.loc[m, ranked_by] - b.loc[n, ranked_by])
            if np.sign(da) != np.sign(db) and (abs(da) > margin(a, m, n) or abs(db) > margin(b, m, n)):
                swapped.append((m, n))
    return swapped


def compare(
    first: pd.DataFrame,
    second: pd.DataFrame,
    chosen: tuple,
    searches: tuple,
    ranked_by: str,
    ascending: bool = True,
    error: str | None = None,
) -> tuple:
    """(the per-model table, the verdict) of two runs of a study on the same data: ``chosen`` the model each run
    chose (or None), ``searches`` each run's ``Search.record()``, ``ranked_by`` the column the study ranks by (the
    best lowest, or highest with ``ascending`` False), ``error`` the column of its sampling error, if it has one:
    two models within ``TIE_ERRORS`` of it are tied, in either order."""
    a, b = first.set_index("model"), second.set_index("model").reindex(first["model"])
    ranks_a, ranks_b = _ranks(first, ranked_by, ascending), _ranks(b.reset_index(), ranked_by, ascending)
    rows = []
    for model in first["model"]:
        # np.max, not max: a NaN misfit in either run must make the change NaN, never be skipped
        change = float(
            np.max(
                np.abs(
                    [
                        a.loc[model, "calibration_misfit"] - b.loc[model, "calibration_misfit"],
                        a.loc[model, "prediction_misfit"] - b.loc[model, "prediction_misfit"],
                    ]
                )
            )
        )
        rows.append(
            {
                "model": model,
                "fit_first": a.loc[model, "fit"],
                "fit_second": b.loc[model, "fit"],
                "ranked_by_first": a.loc[model, ranked_by],
                "ranked_by_second": b.loc[model, ranked_by],
                "rank_first": ranks_a[model],
                "rank_second": ranks_b[model],
                "calibration_misfit_first": a.loc[model, "calibration_misfit"],
                "calibration_misfit_second": b.loc[model, "calibration_misfit"],
                "prediction_misfit_first": a.loc[model, "prediction_misfit"],
                "prediction_misfit_second": b.loc[model, "prediction_misfit"],
                "largest_misfit_change": change,
            }
        )
    table = pd.DataFrame(rows, columns=list(ROBUSTNESS_COLUMNS))
    converged_a = set(first.loc[_converged(first), "model"])
    converged_b = set(b.index[_converged(b.reset_index()).to_numpy()])
    same_fits = converged_a == converged_b
    scores_finite = bool(
        np.isfinite(table.loc[table["model"].isin(converged_a), ["rank_first", "rank_second"]]).all(axis=None)
    )
    swapped = _swapped_beyond_error(a, b, sorted(converged_a), ranked_by, error) if same_fits and scores_finite else []
    same_ranking = same_fits and scores_finite and not swapped
    defended, defended_second = chosen
    # A choice between two tied models is no conclusion of the data: either run's choice is the same one.
    tied_choice = (
        defended is not None
        and defended_second in converged_a
        and not _swapped_beyond_error(a, b, [defended, defended_second], ranked_by, error)
        and error is not None
    )
    same_defended = defended == defended_second or bool(same_ranking and tied_choice)
    defended_change = (
        float(table.loc[table["model"] == defended, "largest_misfit_change"].iloc[0]) if defended else None
    )
    misfits_agree = (
        defended_change is not None and math.isfinite(defended_change) and defended_change <= MISFIT_AGREEMENT
    )
    verdict = {
        "holds": bool(defended is not None and same_fits and same_ranking and same_defended and misfits_agree),
        "same_converged_fits": same_fits,
        "converged_first_only": sorted(converged_a - converged_b),
        "converged_second_only": sorted(converged_b - converged_a),
        "same_ranking": bool(same_ranking),
        "swapped_beyond_error": [list(p) for p in swapped],
        "tied_choice": bool(defended != defended_second and same_defended),
        "tie_errors": TIE_ERRORS if error is not None else None,
        "scores_finite": scores_finite,
        "chosen_first": defended,
        "chosen_second": defended_second,
        "chosen_misfit_change": defended_change,
        "misfit_agreement": MISFIT_AGREEMENT,
        "ranked_by": ranked_by,
        "search_first": searches[0],
        "search_second": searches[1],
    }
    return table, verdict


def write_verdict(results, name: str, table: pd.DataFrame, verdict: dict, log=print) -> dict:
    """``{name}_robustness.csv`` and ``.json`` into ``results``."""
    import json

    table.to_csv(results / f"{name}_robustness.csv", index=False)
    (results / f"{name}_robustness.json").write_text(json.dumps(verdict, indent=1, sort_keys=True, default=float))
    word = "holds" if verdict["holds"] else "does not hold"
    log(f"[{name}] robustness: {word if verdict['chosen_first'] else 'nothing to test (no fit converged)'}")
    return verdict


def mechanism_robustness(
    results, records_folder, calibrated, settings, client=None, mechanisms=None, log=print
) -> dict:
    """The mechanism study again under ``settings.robustness()`` into ``results/mechanism_robustness/`` (its own
    files), compared with the first run's in ``results``, which must be there."""
    from mrptmd.validation.result_files import read_results_facts
    from mrptmd.validation.studies import mechanism_study

    if not (results / "mechanisms.csv").exists():
        return {}
    folder = results / "mechanism_robustness"
    folder.mkdir(exist_ok=True)
    second = settings.robustness()
    log(
        f"[mechanisms] robustness: the study again with Sobol seed {second.search.seed}, difference step "
        f"{second.search.diff_step:g}"
    )
    second_facts = mechanism_study.write_mechanism_study(
        folder, records_folder, calibrated, second, client=client, mechanisms=mechanisms or MECHANISMS, log=log
    )
    first_facts = read_results_facts(results / "mechanism_facts.json")
    table, verdict = compare(
        pd.read_csv(results / "mechanisms.csv"),
        pd.read_csv(folder / "mechanisms.csv"),
        (first_facts["defended"], second_facts["defended"]),
        tuple(
            {**run.search.record(), "evidence_seed": None if run.evidence is None else run.evidence.seed}
            for run in (settings, second)
        ),
        "log_evidence",
        ascending=False,
        error="log_evidence_error",
    )
    return write_verdict(results, "mechanism", table, verdict, log)


def model_form_robustness(
    results, loaded, calibrated, search, client=None, candidates=None, settings=None, log=print
) -> dict:
    """The model-form study's fits again under ``search.robustness()`` (its summary into
    ``results/model_form_robustness/``), compared with the first run's in ``results``, which must be there."""
    from mrptmd.validation.published.registry import load_published_tables
    from mrptmd.validation.result_files import read_results_facts
    from mrptmd.validation.studies import model_form_study

    if not (results / "model_forms.csv").exists():  # the study needs El Centro and Mexico City
        return {}
    folder = results / "model_form_robustness"
    folder.mkdir(exist_ok=True)
    second = search.robustness()
    log(f"[model forms] robustness: the fits again with Sobol seed {second.seed}, difference step {second.diff_step:g}")
    study = model_form_study.run_model_form_study(
        loaded,
        load_published_tables(),
        calibrated,
        second,
        candidates or model_form_study.CANDIDATES,
        settings or model_form_study.SETTINGS,
        log=log,
        client=client,
    )
    study["summary"].to_csv(folder / "model_forms.csv", index=False)
    first = pd.read_csv(results / "model_forms.csv")
    first_best = read_results_facts(results / "model_form_facts.json")["best_model"]
    table, verdict = compare(
        first,
        study["summary"],
        (first_best, model_form_study.best_model(study["summary"])),
        (search.record(), second.record()),
        model_form_study.CHOSEN_BY,
    )
    return write_verdict(results, "model_form", table, verdict, log)

"""Do the mechanism study's conclusions depend on the optimiser? The study run again under another Sobol design
and another difference step (``StudySettings.robustness``), compared mechanism by mechanism.

It holds when the same fits converge, the converged fits rank the same by AICc, the same model is defended, and
the defended model's calibration and prediction misfits agree within ``MISFIT_AGREEMENT``. Anything else is a
conclusion of the optimiser, and the report says which.
"""

from __future__ import annotations

import pandas as pd

MISFIT_AGREEMENT = 1e-3  # RMS log error: a thousandth, far below any difference the study reads
ROBUSTNESS_COLUMNS = (
    "model",
    "fit_first",
    "fit_second",
    "aicc_first",
    "aicc_second",
    "rank_first",
    "rank_second",
    "calibration_misfit_first",
    "calibration_misfit_second",
    "prediction_misfit_first",
    "prediction_misfit_second",
    "largest_misfit_change",
)


def _ranks(summary: pd.DataFrame) -> pd.Series:
    """1 = the lowest AICc among the converged fits; a failed fit has no rank."""
    converged = summary[summary["converged"].astype(bool)]
    ranks = converged["aicc"].rank(method="first").astype(int)
    return pd.Series(ranks.values, index=converged["model"]).reindex(summary["model"])


def compare(first: pd.DataFrame, second: pd.DataFrame, first_facts: dict, second_facts: dict) -> tuple:
    """(the per-mechanism table, the verdict) of two runs of the study on the same data."""
    a, b = first.set_index("model"), second.set_index("model").reindex(first["model"])
    ranks_a, ranks_b = _ranks(first), _ranks(second.set_index("model").reindex(first["model"]).reset_index())
    rows = []
    for model in first["model"]:
        change = max(
            abs(a.loc[model, "calibration_misfit"] - b.loc[model, "calibration_misfit"]),
            abs(a.loc[model, "prediction_misfit"] - b.loc[model, "prediction_misfit"]),
        )
        rows.append(
            {
                "model": model,
                "fit_first": a.loc[model, "fit"],
                "fit_second": b.loc[model, "fit"],
                "aicc_first": a.loc[model, "aicc"],
                "aicc_second": b.loc[model, "aicc"],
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
    converged_a = set(first.loc[first["converged"].astype(bool), "model"])
    converged_b = set(second.loc[second["converged"].astype(bool), "model"])
    same_fits = converged_a == converged_b
    same_ranking = same_fits and all(ranks_a[m] == ranks_b[m] for m in converged_a)
    defended = first_facts["defended"]
    same_defended = defended == second_facts["defended"]
    defended_change = (
        float(table.loc[table["model"] == defended, "largest_misfit_change"].iloc[0]) if defended else None
    )
    misfits_agree = defended_change is not None and defended_change <= MISFIT_AGREEMENT
    verdict = {
        "holds": bool(defended is not None and same_fits and same_ranking and same_defended and misfits_agree),
        "same_converged_fits": same_fits,
        "converged_first_only": sorted(converged_a - converged_b),
        "converged_second_only": sorted(converged_b - converged_a),
        "same_ranking": bool(same_ranking),
        "defended_first": defended,
        "defended_second": second_facts["defended"],
        "defended_misfit_change": defended_change,
        "misfit_agreement": MISFIT_AGREEMENT,
        "settings_first": first_facts["settings"],
        "settings_second": second_facts["settings"],
    }
    return table, verdict


def write_robustness(results, records_folder, calibrated, settings, client=None, log=print) -> dict:
    """The study again under ``settings.robustness()`` into ``results/mechanism_robustness/`` (its own files), and
    ``mechanism_robustness.csv`` + ``mechanism_robustness.json`` beside the first run's, which must be there."""
    import json

    from mrptmd.validation.studies import mechanism_study

    folder = results / "mechanism_robustness"
    folder.mkdir(exist_ok=True)
    second = settings.robustness()
    log(f"[mechanisms] robustness: the study again with Sobol seed {second.seed}, difference step {second.diff_step:g}")
    second_facts = mechanism_study.write_mechanism_study(
        folder, records_folder, calibrated, second, client=client, log=log
    )
    first_facts = json.loads((results / "mechanism_facts.json").read_text())
    table, verdict = compare(
        pd.read_csv(results / "mechanisms.csv"), pd.read_csv(folder / "mechanisms.csv"), first_facts, second_facts
    )
    table.to_csv(results / "mechanism_robustness.csv", index=False)
    (results / "mechanism_robustness.json").write_text(json.dumps(verdict, indent=1, sort_keys=True, default=float))
    log(f"[mechanisms] robustness: {'holds' if verdict['holds'] else 'does not hold'}")
    return verdict

"""A study's robustness run beside its first: do its conclusions depend on the optimiser (``*_robustness.json``)?"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from mrptmd.validation.result_files import read_results_facts

RANKED_BY = {"aicc": "AICc", "prediction_misfit": "prediction misfit", "log_evidence": "evidence"}


def search_words(search: dict) -> str:
    """Where a search's refined starts come from, in words (``Search.record()``)."""
    if search.get("method", "sobol") == "differential_evolution":
        return (
            f"the {search['refine']} lowest members of a differential evolution over its bounds "
            f"({search['generations']} generations of {search['population']} members per constant, Sobol initial "
            f"population, seed {search['seed']})"
        )
    spread = (
        f", each at least {search['spread']:g} of the bounds' diagonal from the others" if search.get("spread") else ""
    )
    seed = search["seed"]
    return f"the {search['refine']} lowest of {search['screen']} Sobol points over its bounds (seed {seed}{spread})"


def _design(search: dict) -> str:
    return "differential evolution" if search.get("method", "sobol") == "differential_evolution" else "Sobol design"


def robustness_sentence(verdict: dict, chosen: str) -> str:
    """``chosen``: what the study chooses ("the defended model", "the model of the lowest AICc")."""
    first, second = verdict["search_first"], verdict["search_second"]
    design = _design(first)
    how = (
        f"The study was run again with another {design} (seed {second['seed']} for {first['seed']}) and a "
        f"difference step of {second['diff_step']:g} for {first['diff_step']:g}; the study's own starts (the "
        f"calibrated building, a parent's optimum) are the same in both runs, so this tests the starts the {design} "
        "gives and the difference step, not every start."
    )
    if first.get("evidence_seed") is not None and second.get("evidence_seed") is not None:
        how += f" The evidence sampler ran with seed {second['evidence_seed']} for {first['evidence_seed']}."
    if verdict["chosen_first"] is None:
        return f"{how} No fit converged in the first run, so there is no conclusion to test."
    found = []
    criterion = RANKED_BY.get(verdict["ranked_by"], verdict["ranked_by"])
    if not verdict["same_converged_fits"]:
        only = [
            f"{', '.join(names)} converged in the {run} run only"
            for run, names in (("first", verdict["converged_first_only"]), ("second", verdict["converged_second_only"]))
            if names
        ]
        found.append("; ".join(only))
    elif not verdict.get("scores_finite", True):
        found.append(f"a converged fit has no finite {criterion}")
    elif not verdict["same_ranking"]:
        pairs = verdict.get("swapped_beyond_error") or []
        named = f" ({'; '.join(f'{a} and {b}' for a, b in pairs)} swap by more than their errors)" if pairs else ""
        found.append(f"the converged fits rank differently by {criterion}{named}")
    tied = verdict.get("tied_choice", False)
    if verdict["chosen_first"] != verdict["chosen_second"] and not tied:
        found.append(f"{chosen} moved from {verdict['chosen_first']} to {verdict['chosen_second']}")
    change = verdict["chosen_misfit_change"]
    misfit = f"the misfits of {chosen} moved by {change:.2g} (agreement: {verdict['misfit_agreement']:g})"
    ties = (
        f" Two evidences within {verdict['tie_errors']:g} of their combined sampling errors are a tie and may come "
        "in either order"
        + (
            f"; the first run chose {verdict['chosen_first']}, the second {verdict['chosen_second']}, which the "
            "evidence cannot tell apart: the data do not choose between them."
            if tied
            else "."
        )
        if verdict.get("tie_errors")
        else ""
    )
    if verdict["holds"]:
        return f"{how} The conclusions hold: the same fits converge, they rank the same, and {misfit}.{ties}"
    same_choice = verdict["chosen_first"] == verdict["chosen_second"]
    if change is not None and not change <= verdict["misfit_agreement"]:  # a NaN change is no agreement either
        found.append(misfit)
    elif same_choice:
        # The headline survives even where the ranking below it does not: say which part moved.
        return (
            f"{how} {chosen[0].upper() + chosen[1:]} is the same, {verdict['chosen_first']}, and {misfit}; but the "
            "ranking of the others depends on the optimiser: " + "; ".join(found) + "."
        )
    return f"{how} The conclusions do not hold under it, so they depend on the optimiser: " + "; ".join(found) + "."


def robustness_clause(results: Path, name: str) -> str:
    """A sentence for the summary: whether the study's conclusions hold under another optimiser setting."""
    path = results / f"{name}_robustness.json"
    if not path.exists():
        return ""
    verdict = read_results_facts(path)
    if verdict["chosen_first"] is None:
        return ""
    design = _design(verdict["search_first"])
    if verdict["holds"]:
        return f" Its conclusions hold under another {design} seed and difference step."
    change = verdict["chosen_misfit_change"]
    if (
        verdict["chosen_first"] == verdict["chosen_second"]
        and change is not None
        and change <= verdict["misfit_agreement"]
    ):
        return (
            f" Under another {design} seed and difference step the same model is chosen with the same misfits, but "
            "the ranking of the others moves."
        )
    return (
        f" Its conclusions do not hold under another {design} seed and difference step (there "
        f"{verdict['chosen_second'] or 'no model'} is chosen): they depend on the optimiser."
    )


def robustness_part(doc, results: Path, name: str, chosen: str) -> None:
    """The heading, the sentence and the per-model table of ``{name}_robustness.*``, where the run wrote them."""
    path = results / f"{name}_robustness.json"
    if not path.exists():
        return
    verdict = read_results_facts(path)
    doc.heading("Do the conclusions depend on the optimiser?", 4)
    doc.paragraph(robustness_sentence(verdict, chosen))
    doc.table(pd.read_csv(results / f"{name}_robustness.csv"), digits=4)

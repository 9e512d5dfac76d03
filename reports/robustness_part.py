"""A study's robustness run beside its first: do its conclusions depend on the optimiser (``*_robustness.json``)?"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd


def robustness_sentence(verdict: dict, chosen: str) -> str:
    """``chosen``: what the study chooses ("the defended model", "the best model on the predictions")."""
    first, second = verdict["search_first"], verdict["search_second"]
    how = (
        f"The study was run again with another Sobol design (seed {second['seed']} for {first['seed']}) and a "
        f"difference step of {second['diff_step']:g} for {first['diff_step']:g}."
    )
    if verdict["chosen_first"] is None:
        return f"{how} No fit converged in the first run, so there is no conclusion to test."
    found = []
    if not verdict["same_converged_fits"]:
        only = [
            f"{', '.join(names)} converged in the {run} run only"
            for run, names in (("first", verdict["converged_first_only"]), ("second", verdict["converged_second_only"]))
            if names
        ]
        found.append("; ".join(only))
    elif not verdict["same_ranking"]:
        found.append(f"the converged fits rank differently by {verdict['ranked_by'].replace('_', ' ')}")
    if verdict["chosen_first"] != verdict["chosen_second"]:
        found.append(f"{chosen} moved from {verdict['chosen_first']} to {verdict['chosen_second']}")
    change = verdict["chosen_misfit_change"]
    misfit = f"{chosen}'s misfits moved by {change:.2g} (agreement: {verdict['misfit_agreement']:g})"
    if verdict["holds"]:
        return f"{how} The conclusions hold: the same fits converge, they rank the same, and {misfit}."
    if change is not None and change > verdict["misfit_agreement"]:
        found.append(misfit)
    return f"{how} The conclusions do not hold under it, so they depend on the optimiser: " + "; ".join(found) + "."


def robustness_part(doc, results: Path, name: str, chosen: str) -> None:
    """The heading, the sentence and the per-model table of ``{name}_robustness.*``, where the run wrote them."""
    path = results / f"{name}_robustness.json"
    if not path.exists():
        return
    verdict = json.loads(path.read_text())
    doc.heading("Do the conclusions depend on the optimiser?", 4)
    doc.paragraph(robustness_sentence(verdict, chosen))
    doc.table(pd.read_csv(results / f"{name}_robustness.csv"), digits=4)

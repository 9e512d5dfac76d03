"""The report's scorecard: for each area, the computed checks that pass out of those made, and what is missed
(result files only).

The device checks are split by their ``kind`` (``checks.csv``): the paper against itself, where no model of ours
enters, and our model against the paper; the rejected reading of transmissibility is listed in the check list but
not counted. A claim counts as held only when its sign and its size both hold (the claims tables' ``holds``).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mrptmd.validation.result_files import read_results_facts

COLUMNS = ["area", "passed", "made", "what is checked", "what is missed"]
KIND_AREAS = {
    "paper_internal": ("device: the paper against itself", "the paper's own numbers against each other"),
    "model_vs_paper": ("device: our model against the paper", "published device numbers reproduced by our model"),
}


def _share(passed: int, made: int, area: str, what: str, missed: str = "") -> dict:
    return {"area": area, "passed": int(passed), "made": int(made), "what is checked": what, "what is missed": missed}


def _claims_missed(table: pd.DataFrame) -> str:
    """How the claims that do not hold fail: the sign, or the size alone."""
    sign = int((table["sign"] == "no").sum())
    size = int(((table["sign"] == "yes") & (table["size"] == "no")).sum())
    return f"{sign} wrong in sign; {size} right in sign, size outside the tolerance"


def device_kinds(checks: pd.DataFrame) -> dict[str, tuple[int, int]]:
    """(passed, made) of the device checks of each counted kind."""
    return {
        kind: (int((part["verdict"] == "pass").sum()), len(part))
        for kind in KIND_AREAS
        for part in [checks[checks["kind"] == kind]]
    }


def scorecard(results: Path) -> pd.DataFrame:
    rows = []
    equations = results / "equations.json"
    if equations.exists():
        table = pd.DataFrame(json.loads(equations.read_text()))
        missed = ", ".join(table.loc[~table["agrees"].astype(bool), "equation"]) if "equation" in table else ""
        rows.append(
            _share(table["agrees"].sum(), len(table), "derivation", "derived equations equal to the paper's", missed)
        )
    checks = results / "checks.csv"
    if checks.exists():
        table = pd.read_csv(checks)
        for kind, (area, what) in KIND_AREAS.items():
            part = table[table["kind"] == kind]
            missed = ", ".join(part.loc[part["verdict"] != "pass", "id"])
            rows.append(_share((part["verdict"] == "pass").sum(), len(part), area, what, missed))
    for name, area, what in (
        (
            "seismic_claims.csv",
            "seismic",
            "headline claims, sign and size, derived device (both buildings, signal switch)",
        ),
        (
            "controller_claims.csv",
            "controllers",
            "headline claims, sign and size, per controller (paper's, amplitude-aware, best constant)",
        ),
    ):
        path = results / name
        if path.exists():
            table = pd.read_csv(path)
            rows.append(_share((table["holds"] == "yes").sum(), len(table), area, what, _claims_missed(table)))
    forms = results / "model_form_claims.csv"
    facts = results / "model_form_facts.json"
    if forms.exists() and facts.exists() and read_results_facts(facts)["best_model"] is not None:
        best = read_results_facts(facts)["best_model"]
        table = pd.read_csv(forms)
        table = table[table["model"] == best]
        missed = _claims_missed(table)
        summary = results / "model_forms.csv"
        if summary.exists() and checks.exists():
            model = pd.read_csv(summary).set_index("model").loc[best]
            published = pd.read_csv(checks).set_index("id")["published"]
            amplitude = read_results_facts(facts)["resonance_amplitude_mm"]
            missed += (
                f"; its 3 A resonance (at {amplitude:g} mm) {model['resonance_3A_hz']:.2f} Hz against the published "
                f"{published['resonance_3A']:g} Hz, largest prediction error "
                f"{model['largest_prediction_error_pct']:.0f} %"
            )
        rows.append(
            _share((table["holds"] == "yes").sum(), len(table), "model forms", f"headline claims, {best}", missed)
        )
    mechanisms = results / "mechanisms.csv"
    mechanism_facts = results / "mechanism_facts.json"
    if mechanisms.exists() and mechanism_facts.exists():
        summary = pd.read_csv(mechanisms)
        # A failed fit is no result, good or bad: it is neither counted nor missed, only named.
        converged = summary[summary["converged"].astype(bool)]
        what = "converged mechanisms meeting the target (rig kept, predictions and Mexico City floor 5 within it)"
        missed = ", ".join(converged.loc[~converged["meets_target"].astype(bool), "model"])
        failed = ", ".join(summary.loc[~summary["converged"].astype(bool), "model"])
        missed += f"{'; ' if missed and failed else ''}{'failed fits, not judged: ' + failed if failed else ''}"
        passed = int(converged["meets_target"].astype(bool).sum())
        rows.append(_share(passed, len(converged), "mechanisms", what, missed))
    for name, area in (("model_form", "model forms"), ("mechanism", "mechanisms")):
        path = results / f"{name}_robustness.json"
        if path.exists():
            verdict = read_results_facts(path)
            if verdict["chosen_first"] is None:  # no fit converged: no conclusion to test
                continue
            what = "conclusions unchanged under another Sobol design and difference step"
            missed = "" if verdict["holds"] else "they move: see the study's section"
            rows.append(_share(int(verdict["holds"]), 1, area, what, missed))
    return pd.DataFrame(rows, columns=COLUMNS)


# The share of our model's verdicts (device checks and seismic claims, sign and size) that decides the summary's
# word: at least the first, "reproduces"; at least the second, "reproduces in part"; below it, "does not reproduce".
REPRODUCES, IN_PART = 0.75, 0.4


def conclusion(results: Path) -> str:
    """The one sentence a reader should take away, computed from the counts of the scorecard's result files."""
    checks = pd.read_csv(results / "checks.csv")
    kinds = device_kinds(checks)
    internal_passed, internal_made = kinds["paper_internal"]
    model_passed, model_made = kinds["model_vs_paper"]
    text = (
        f"What to conclude: {internal_made - internal_passed} of the {internal_made} checks of the paper against "
        "itself fail, so those are gaps in the paper that no model can close and are not counted against ours; "
        f"our model reproduces {model_passed} of the {model_made} published device numbers it is checked on"
    )
    passed, made = model_passed, model_made
    claims_path = results / "seismic_claims.csv"
    if claims_path.exists():
        claims = pd.read_csv(claims_path)
        held, sign = int((claims["holds"] == "yes").sum()), int((claims["sign"] == "yes").sum())
        text += (
            f" and {held} of the {len(claims)} seismic headline claims in sign and size ({sign} in sign alone: "
            f"{sign - held} have the right sign at the wrong size)"
        )
        passed, made = passed + held, made + len(claims)
    share = passed / made if made else 0.0
    verdict = (
        "it reproduces the paper"
        if share >= REPRODUCES
        else ("it reproduces the paper only in part" if share >= IN_PART else "it does not reproduce most of the paper")
    )
    return f"{text}: {verdict}."

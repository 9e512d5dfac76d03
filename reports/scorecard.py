"""The report's scorecard: for each area, the computed checks that pass out of those made (result files only)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd


def _share(passed: int, made: int, area: str, what: str) -> dict:
    return {"area": area, "passed": int(passed), "made": int(made), "what is checked": what}


def scorecard(results: Path) -> pd.DataFrame:
    rows = []
    equations = results / "equations.json"
    if equations.exists():
        table = pd.DataFrame(json.loads(equations.read_text()))
        rows.append(_share(table["agrees"].sum(), len(table), "derivation", "derived equations equal to the paper's"))
    checks = results / "checks.csv"
    if checks.exists():
        table = pd.read_csv(checks)
        rows.append(
            _share((table["verdict"] == "pass").sum(), len(table), "device", "published device numbers reproduced")
        )
    for name, area, what in (
        ("seismic_claims.csv", "seismic", "headline claims, derived device (both buildings, signal switch)"),
        (
            "controller_claims.csv",
            "controllers",
            "headline claims per controller (paper's, amplitude-aware, best constant)",
        ),
    ):
        path = results / name
        if path.exists():
            table = pd.read_csv(path)
            rows.append(_share((table["holds"] == "yes").sum(), len(table), area, what))
    forms = results / "model_form_claims.csv"
    facts = results / "model_form_facts.json"
    if forms.exists() and facts.exists():
        best = json.loads(facts.read_text())["best_model"]
        table = pd.read_csv(forms)
        table = table[table["model"] == best]
        rows.append(_share((table["holds"] == "yes").sum(), len(table), "model forms", f"headline claims, {best}"))
    mechanisms = results / "mechanisms.csv"
    mechanism_facts = results / "mechanism_facts.json"
    if mechanisms.exists() and mechanism_facts.exists():
        summary = pd.read_csv(mechanisms)
        what = "mechanisms meeting the target (rig kept, predictions and Mexico City floor 5 within it)"
        rows.append(_share(int(summary["meets_target"].astype(bool).sum()), len(summary), "mechanisms", what))
    return pd.DataFrame(rows, columns=["area", "passed", "made", "what is checked"])

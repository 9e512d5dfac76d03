"""The paper's headline claims (``data/published_claims.csv``) evaluated on any controller's tables.

Each claim names a cell of Tables 1-4 (record, quantity, floor) and a test between the passive columns and the
semi-active one. ``evaluate`` computes the published value from the published tables and ours from ours, with
whatever controller stands in the semi-active column, so one registry serves the paper's controller, the
amplitude-aware one and the best constant current alike.
"""

from __future__ import annotations

import pandas as pd

from mrptmd.validation.published.layout import reduction_pct
from mrptmd.validation.published.registry import load_claims

CLAIM_COLUMNS = ("id", "claim", "source", "published", "ours", "size_tolerance", "sign", "size", "holds")


def uses_only(claim: dict, columns: set[tuple[str, str]]) -> bool:
    """Whether a claim is decided by the given (record, column) pairs alone, e.g. the columns a model was fitted on."""
    needed = {"beats_off": ("passive_off", "semi_active"), "beats_on": ("passive_on", "semi_active")}
    needed |= {"alike_on": ("passive_on", "semi_active"), "on_beats_off": ("passive_off", "passive_on")}
    needed |= {"on_worse_than_off": ("passive_off", "passive_on")}
    return all((claim["record"], column) in columns for column in needed[claim["test"]])


def size_holds(claim: dict, published: float, ours: float) -> bool:
    """Whether our size is within the claim's stated tolerance of the published one (``published_claims.csv``)."""
    tolerance, comparison = claim["size_tolerance"], claim["size_comparison"]
    gap = abs(ours - published)
    if comparison == "abs":
        return gap <= tolerance
    if comparison == "rel_excess":  # a ratio: its excess over 1 is the effect
        return gap <= tolerance * abs(published - 1)
    return gap <= tolerance * abs(published)


def size_tolerance_text(claim: dict) -> str:
    """The size tolerance as the claims tables print it."""
    tolerance, comparison = claim["size_tolerance"], claim["size_comparison"]
    if comparison == "abs":
        return f"±{tolerance:g}"
    share = f"±{100 * tolerance:g} % of the published"
    return share + (" excess over 1" if comparison == "rel_excess" else "")


def claim_row(claim_id: str, claim: dict, text: str, published: float, ours: float, sign: bool) -> dict:
    """One row of a claims table (``CLAIM_COLUMNS``): the sign verdict given, the size verdict computed from the
    claim's tolerance; the claim holds when both do."""
    size = size_holds(claim, published, ours)
    return {
        "id": claim_id,
        "claim": text,
        "source": claim["source"],
        "published": published,
        "ours": ours,
        "size_tolerance": size_tolerance_text(claim),
        "sign": "yes" if sign else "no",
        "size": "yes" if size else "no",
        "holds": "yes" if sign and size else "no",
    }


def _measure(test: str, off: float, on: float, semi: float, threshold_pct: float = 0.0) -> tuple[float, bool]:
    """(the number the claim is about, whether its sign holds) for one set of 5th-floor values."""
    if test == "beats_off":
        value = reduction_pct(off, semi)
        return value, value > 0
    if test == "beats_on":
        value = reduction_pct(on, semi)
        return value, value > 0
    if test == "alike_on":
        value = abs(reduction_pct(on, semi))
        return value, value < threshold_pct
    if test == "on_beats_off":
        value = reduction_pct(off, on)
        return value, value > 0
    return on / off, on > off  # on_worse_than_off


def _published_measure(test: str, ref) -> float:
    """The paper's own percentage where Tables 1-4 print one (from unrounded data), else from the magnitudes."""
    if test == "beats_off":
        return float(ref.red_vs_off_pct)
    if test in ("beats_on", "alike_on"):
        return float(ref.red_vs_on_pct) if test == "beats_on" else abs(float(ref.red_vs_on_pct))
    return _measure(test, ref.passive_off, ref.passive_on, ref.semi_active)[0]


def evaluate(
    tables: pd.DataFrame, published: pd.DataFrame, column: str = "semi_active", label: str = ""
) -> pd.DataFrame:
    """Every claim whose cell is in ``tables`` (columns record, quantity, floor, passive_off, passive_on, column)."""
    ours = tables.set_index(["record", "quantity", "floor"])
    theirs = published.set_index(["record", "quantity", "floor"])
    rows = []
    for claim in load_claims():
        key = (claim["record"], claim["quantity"], claim["floor"])
        if key not in ours.index:
            continue
        mine, ref = ours.loc[key], theirs.loc[key]
        threshold = float(claim["threshold_pct"] or 0.0)
        ours_value, holds = _measure(claim["test"], mine.passive_off, mine.passive_on, mine[column], threshold)
        published_value = _published_measure(claim["test"], ref)
        rows.append(claim_row(claim["id"], claim, f"{label}{claim['claim']}", published_value, ours_value, holds))
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))

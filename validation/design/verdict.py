"""Where, if anywhere, the chosen MR design beats the best passive TMD of its mass: per level and scenario, on the
held-out motions, beyond the scatter of the motions and of the search's seeds.

For each ratio objective and each cell, the difference of the two systems' reductions 100 (1 - statistic) in
percentage points (positive: the MR design reduces more), with a paired bootstrap interval over the held-out
motions (the same motions resampled for both, so the motions' shared difficulty cancels). A finding is "better" or
"worse" only where the interval excludes zero and the difference exceeds the seed scatter (the spread of the
seeds' own choices on the held-out motions in the same cell); "equivalent" where the interval and the seed scatter
lie within the config's equivalence margin (two one-sided tests at 5 % each, as the 90 % interval gives them: a
difference too small to matter, shown, not merely not found); else "no difference beyond the scatter".

The passive TMD a design must beat is the stronger of two in each cell: the one the same search found and
Warburton's closed form (``against_stronger``): an MR design is better only where it is better than both; "worse"
and "equivalent" are against the one that reduces more on the same held-out motions (a choice that favours the
passive TMD).
"""

from __future__ import annotations

import numpy as np

from mrptmd.validation.design import metrics
from mrptmd.validation.design.search import cell_quantities, cell_spec_values

RESAMPLES = 2000
CONFIDENCE = 0.90
BOOTSTRAP_SEED = 0


def paired_difference(ours, theirs, statistic: str, rng) -> tuple[float, float, float]:
    """(difference, low, high) [percentage points] of theirs' statistic less ours', x 100, with its interval."""
    ours, theirs = np.asarray(ours, dtype=float), np.asarray(theirs, dtype=float)
    difference = 100 * (metrics.statistic(theirs, statistic) - metrics.statistic(ours, statistic))
    picks = rng.integers(0, ours.size, size=(RESAMPLES, ours.size))
    percentile = metrics.STATISTICS[statistic]
    if percentile is None:
        samples = 100 * (theirs[picks].mean(axis=1) - ours[picks].mean(axis=1))
    else:
        samples = 100 * (
            np.percentile(theirs[picks], percentile, axis=1) - np.percentile(ours[picks], percentile, axis=1)
        )
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(samples, [tail, 100 - tail])
    return float(difference), float(low), float(high)


def seed_scatter(config, judged, spec: str) -> dict[str, float]:
    """Per cell label, the spread [percentage points] of the seeds' own choices' held-out values of a spec (0 with
    one seed): how far the search's answer moves with its random stream alone."""
    by_seed = [
        cell_spec_values(pick["held_out"], pick["entry"]["candidate"], [spec])[spec]
        for pick in judged["seeds"].values()
    ]
    out = {}
    for cell in config.cells:
        values = [v[cell.label] for v in by_seed if cell.label in v and np.isfinite(v[cell.label])]
        out[cell.label] = float(100 * (max(values) - min(values))) if len(values) > 1 else 0.0
    return out


def finding(difference: float, low: float, high: float, scatter: float, margin: float) -> str:
    if low > 0 and difference > scatter:
        return "better"
    if high < 0 and -difference > scatter:
        return "worse"
    if -margin < low and high < margin and scatter < margin:
        return "equivalent"
    return "no difference beyond the scatter"


def verdict(config, judged, ours: str, theirs: str | None) -> dict:
    """The chosen design (system ``ours``) against ``theirs`` on the held-out motions, per objective and cell."""
    if theirs is None or ours not in judged["compared"]["held_out"]:
        return {"against": theirs, "objectives": [], "summary": "no baseline to compare with"}
    rows = judged["compared"]["held_out"]
    mine, other = cell_quantities(rows[ours]), cell_quantities(rows[theirs])
    if mine is None or other is None:
        return {"against": theirs, "objectives": [], "summary": "a system failed on the held-out motions"}
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    objectives, better, worse = [], [], []
    for spec in config.objectives:
        statistic, quantity = metrics.parse(spec)
        if not statistic or quantity in metrics.DEMANDS:
            continue  # a reduction is a ratio's
        scatter = seed_scatter(config, judged, spec)
        cells = []
        for cell in config.cells:
            a, b = mine[cell.label][quantity], other[cell.label][quantity]
            difference, low, high = paired_difference(a, b, statistic, rng)
            found = finding(difference, low, high, scatter[cell.label], config.equivalence_margin)
            cells.append(
                {
                    "scenario": cell.scenario,
                    "level": cell.level,
                    "ours_reduction_pct": 100 * (1 - metrics.statistic(a, statistic)),
                    "theirs_reduction_pct": 100 * (1 - metrics.statistic(b, statistic)),
                    "difference_pp": difference,
                    "interval_pp": [low, high],
                    "seed_scatter_pp": scatter[cell.label],
                    "finding": found,
                }
            )
            place = f"{cell.level}/{cell.scenario}"
            (better if found == "better" else worse if found == "worse" else []).append(f"{spec} at {place}")
        objectives.append({"spec": spec, "seed_scatter_pp": max(scatter.values(), default=0.0), "cells": cells})
    return {
        "against": theirs,
        "confidence": CONFIDENCE,
        "resamples": RESAMPLES,
        "equivalence_margin_pp": config.equivalence_margin,
        "objectives": objectives,
        "summary": _summary(theirs, better, worse),
    }


def _summary(theirs: str, better: list[str], worse: list[str]) -> str:
    if better and not worse:
        return f"the MR design beats {theirs} beyond the scatter in {', '.join(better)}, and loses nowhere"
    if better:
        return f"the MR design beats {theirs} in {', '.join(better)}, and loses in {', '.join(worse)}"
    if worse:
        return f"the MR design beats {theirs} nowhere beyond the scatter, and loses in {', '.join(worse)}"
    return f"the MR design and {theirs} do not differ beyond the scatter of the motions and the seeds"


def against_stronger(first: dict, second: dict, name: str) -> dict:
    """Two verdicts of the same design against two passive TMDs merged cell by cell: in each cell the passive TMD
    that reduces more on the held-out motions (the smaller difference) is the one judged against, except that a cell
    is "better" only where the MR design is better than both (an intersection-union test: each at its own level, no
    correction needed), so where it is better than one only, the other is the one judged against. Each cell says which
    it was (``against``). The choice is made on the same held-out motions, so "worse" and "equivalent" are judged
    against the better-looking of the two: a selection that leans towards the passive TMD."""
    if not first.get("objectives") or not second.get("objectives"):
        return first if first.get("objectives") else second
    objectives, better, worse = [], [], []
    for a, b in zip(first["objectives"], second["objectives"], strict=True):
        if a["spec"] != b["spec"]:
            raise ValueError(f"two verdicts of different objectives merged: {a['spec']} and {b['spec']}")
        cells = []
        for cell_a, cell_b in zip(a["cells"], b["cells"], strict=True):
            if (cell_a["level"], cell_a["scenario"]) != (cell_b["level"], cell_b["scenario"]):
                raise ValueError(f"two verdicts of different cells merged in {a['spec']}")
            cell, against = _judged_against(cell_a, cell_b, first["against"], second["against"])
            cells.append({**cell, "against": against})
            place = f"{cell['level']}/{cell['scenario']}"
            if cell["finding"] == "better":
                better.append(f"{a['spec']} at {place}")
            elif cell["finding"] == "worse":
                worse.append(f"{a['spec']} at {place}")
        objectives.append({**a, "cells": cells})
    return {**first, "against": name, "objectives": objectives, "summary": _summary(name, better, worse)}


def _judged_against(cell_a: dict, cell_b: dict, name_a, name_b) -> tuple[dict, str]:
    """The cell (and its system) the MR design is judged against: the one it is not shown better than where it is
    better than the other only; else (better than both, or than neither) the one with the smaller difference, an
    unknown (NaN) difference before a known one."""
    better_a, better_b = cell_a["finding"] == "better", cell_b["finding"] == "better"
    if better_a != better_b:
        return (cell_b, name_b) if better_a else (cell_a, name_a)
    d_a, d_b = cell_a["difference_pp"], cell_b["difference_pp"]
    if not np.isnan(d_a) and (np.isnan(d_b) or d_b < d_a):
        return cell_b, name_b
    return cell_a, name_a

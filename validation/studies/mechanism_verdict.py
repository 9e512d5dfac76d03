"""What the mechanism study's data support, what they exclude, and the measurement that would decide.

A referee reads three things off the study: the evidence (Bayes factors against the defended model, on the fitted
data only), what each fitted test-chain constant implies physically (the table's motion it asks of the platform for
every record the platform ran, and the shaker gain each record asks for when fitted alone), and which survivors the
paper's own description of the tests contradicts. This module turns the study's tables into that verdict (plain data
for ``mechanism_facts.json``); the report only words it.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mrptmd.validation.studies.mechanism_problem import BY_NAME

# Log Bayes factors (natural logarithms) against the defended model: within SUPPORTED a candidate survives; at or
# below EXCLUDED the evidence excludes it (a factor of e^5, about 150, Kass and Raftery's "very strong" in halved
# natural-log units); between, it is disfavoured, not excluded.
SUPPORTED = -3.0
EXCLUDED = -5.0
# A fitted table part that changes a record's peak-to-peak stroke by more than this share is one the paper's
# account of its tests contradicts: Section 4.2 says the records were adjusted by the 1:4 time scale, nothing else,
# and the platform ran Northridge (Christie et al. 2019), the record that asks the largest stroke.
STROKE_CHANGE = 0.25
# How a mechanism's evidence was found (``mechanisms.csv`` ``evidence_method``).
SAMPLED = "nested sampling (nautilus)"
STOPPED = "Laplace (the sampler stopped at its budget)"
UNRESOLVED = "unresolved: its sampler stopped at its budget"
RECORD_WORDS = {"elcentro": "El Centro", "mexico": "Mexico City", "northridge": "Northridge"}
# Which fold fits which record alone: its shaker gain is that record's drive gain.
GAIN_FOLDS = {"elcentro": "study", "mexico": "mexico_to_elcentro"}


def _class_of(log_bayes_factor: float) -> str:
    if not math.isfinite(log_bayes_factor):
        return "no evidence"
    if log_bayes_factor >= SUPPORTED:
        return "supported"
    return "disfavoured" if log_bayes_factor > EXCLUDED else "excluded by the evidence"


def platform_flags(platform: pd.DataFrame) -> dict:
    """Per mechanism, each record whose stroke its fitted table changes by more than ``STROKE_CHANGE``:
    {model: [{"record", "asked_mm", "table_mm", "change"}]} (a failed fit's table is no reading of the lab)."""
    flags: dict = {}
    if platform is None or platform.empty:
        return flags
    platform = platform[~platform["fit"].astype(str).str.startswith("failed")]
    for model, rows in platform.groupby("model", sort=False):
        own = rows[rows["table"] == "the mechanism's table"].set_index("record")["stroke_pp_mm"]
        asked = rows[rows["table"] == "the records as scaled"].set_index("record")["stroke_pp_mm"]
        for record in own.index.intersection(asked.index):
            change = float(own[record] / asked[record] - 1)
            if abs(change) > STROKE_CHANGE:
                flags.setdefault(model, []).append(
                    {
                        "record": record,
                        "asked_mm": float(asked[record]),
                        "table_mm": float(own[record]),
                        "change": change,
                    }
                )
    return flags


def drive_gains(folds: pd.DataFrame | None) -> dict:
    """Per mechanism, the shaker gain each record asks for when fitted alone (El Centro: the study's fit; Mexico
    City: the reverse fold) and their ratio; only converged folds count."""
    if folds is None or folds.empty or "gain" not in folds:
        return {}
    out = {}
    ok = folds[folds["fit"].astype(str).str.startswith("converged")]
    for model, rows in ok.groupby("model", sort=False):
        by_fold = rows.set_index("fold")["gain"].astype(float)
        gains = {record: float(by_fold[fold]) for record, fold in GAIN_FOLDS.items() if fold in by_fold.index}
        if len(gains) == len(GAIN_FOLDS):
            out[model] = {**gains, "mexico_over_elcentro": gains["mexico"] / gains["elcentro"]}
    return out


def referee_verdict(summary: pd.DataFrame, platform: pd.DataFrame | None, folds: pd.DataFrame | None) -> dict:
    """The verdict as data: each converged candidate's class by its log Bayes factor, the platform's flags, the
    per-record drive gains, the survivors (supported and not contradicted) and the measurement that would decide
    between the first two of them."""
    flags = platform_flags(platform)
    gains = drive_gains(folds)
    candidates = {}
    converged = summary[summary["converged"].astype(bool)]
    for row in converged.itertuples():
        factor = float(getattr(row, "log_bayes_factor", math.nan))
        stopped = getattr(row, "evidence_method", "") == STOPPED
        candidates[row.model] = {
            "log_bayes_factor": factor,
            "class": UNRESOLVED if stopped else _class_of(factor),
            "contradicted_by_the_platform": bool(flags.get(row.model)),
            "decided_by": BY_NAME[row.model].decided_by if row.model in BY_NAME else "",
        }
    order = sorted(candidates, key=lambda m: -np.nan_to_num(candidates[m]["log_bayes_factor"], nan=-np.inf))
    survivors = [
        m for m in order if candidates[m]["class"] == "supported" and not candidates[m]["contradicted_by_the_platform"]
    ]
    supported = [m for m in order if candidates[m]["class"] == "supported"]
    # Between two survivors, the measurement of the one with a part the other lacks; the reference element has none.
    deciding = None
    pair = survivors[:2] if len(survivors) >= 2 else supported[:2]
    if len(pair) == 2:
        first, second = pair
        chosen = first if first != "published" else second
        deciding = {"between": pair, "measurement": candidates[chosen]["decided_by"], "of": chosen}
    return {
        "supported_within": SUPPORTED,
        "excluded_at": EXCLUDED,
        "stroke_change": STROKE_CHANGE,
        "candidates": candidates,
        "order": order,
        "supported": supported,
        "survivors": survivors,
        "platform_flags": flags,
        "drive_gains": gains,
        "drive_gain_ratio_range": (
            [
                min(g["mexico_over_elcentro"] for g in gains.values()),
                max(g["mexico_over_elcentro"] for g in gains.values()),
            ]
            if gains
            else None
        ),
        "failed": [str(m) for m in summary.loc[~summary["converged"].astype(bool), "model"]],
        "unresolved": [m for m in order if candidates[m]["class"] == UNRESOLVED],
        "deciding": deciding,
    }

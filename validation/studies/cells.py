"""The published cells a calibration is fitted on and judged on, and the verdicts computed from them.

Every study that calibrates on Tables 1-4 uses these: which (record, column) pairs are fitted (El Centro passive-off
and passive-on) and which are predictions (El Centro semi-active, all of Mexico City), the log-ratio residual of each
cell, the Tables 1-4 layout of a model's metrics, its claims held and the small-sample Akaike criterion.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mrptmd.validation.published import claims, layout
from mrptmd.validation.published.registry import load_claims

FITTED_ON = (("elcentro", "passive_off"), ("elcentro", "passive_on"))
PREDICTED = (
    ("elcentro", "semi_active"),
    ("mexico", "passive_off"),
    ("mexico", "passive_on"),
    ("mexico", "semi_active"),
)
TABLE_OF = {
    ("elcentro", "peak_disp_mm"): "Table 1",
    ("elcentro", "rms_disp_mm"): "Table 1",
    ("elcentro", "peak_acc_g"): "Table 2",
    ("elcentro", "rms_acc_g"): "Table 2",
    ("mexico", "peak_disp_mm"): "Table 3",
    ("mexico", "rms_disp_mm"): "Table 3",
    ("mexico", "peak_acc_g"): "Table 4",
    ("mexico", "rms_acc_g"): "Table 4",
}


def targets(published: pd.DataFrame, keys) -> list[tuple]:
    """((record, mode), quantity, floor index, published value) of every cell, in ``_residuals``' order."""
    out = []
    for record, mode in keys:
        for r in published[published["record"] == record].itertuples():
            out.append(((record, mode), r.quantity, r.floor - 1, float(getattr(r, mode))))
    return out


def cell_residuals(published: pd.DataFrame, metrics: dict, keys) -> tuple[np.ndarray, list[dict]]:
    rows, residuals = [], []
    for (record, mode), quantity, floor, theirs in targets(published, keys):
        ours = metrics[(record, mode)][quantity][floor]
        residuals.append(np.log(ours / theirs))
        rows.append(
            {
                "record": record,
                "mode": mode,
                "quantity": quantity,
                "floor": floor + 1,
                "table": TABLE_OF[(record, quantity)],
                "published": theirs,
                "ours": ours,
                "error_pct": 100 * (ours / theirs - 1),
            }
        )
    return np.array(residuals), rows


def tables_layout(metrics: dict) -> pd.DataFrame:
    records = sorted({record for record, _ in metrics})
    return pd.concat(
        [layout.from_metrics(r, {m: metrics[(r, m)] for m in layout.COLUMNS}) for r in records], ignore_index=True
    )


def claims_held(table: pd.DataFrame) -> str:
    """'k of n' held in sign and size, how many in sign alone, and of the held the claims that are predictions (not
    decided by the fitted columns alone)."""
    fitted_only = {c["id"] for c in load_claims() if claims.uses_only(c, set(FITTED_ON))}
    predicted = table[~table["id"].isin(fitted_only)]
    held, held_predicted = (table["holds"] == "yes").sum(), (predicted["holds"] == "yes").sum()
    sign = (table["sign"] == "yes").sum()
    return f"{held} of {len(table)}, in sign {sign} ({held_predicted} of {len(predicted)} predicted)"


def aicc(cost: float, n_data: int, n_fitted: int) -> float:
    """Akaike's criterion for Gaussian log-ratio errors, with the small-sample correction (AICc)."""
    aic = n_data * math.log(cost / n_data) + 2 * n_fitted
    return aic + 2 * n_fitted * (n_fitted + 1) / max(n_data - n_fitted - 1, 1)


def per_table_errors(rows: pd.DataFrame) -> pd.DataFrame:
    """RMS log error and the largest error of each model on each table, fitted and predicted cells apart."""
    grouped = rows.groupby(["model", "table", "role"], sort=False)
    return grouped.apply(
        lambda g: pd.Series(
            {
                "cells": len(g),
                "rms_log_error": float(np.sqrt(np.mean(np.log(g["ours"] / g["published"]) ** 2))),
                "largest_error_pct": float(g["error_pct"].abs().max()),
            }
        ),
        include_groups=False,
    ).reset_index()

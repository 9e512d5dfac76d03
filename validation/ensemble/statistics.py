"""The statistics a study's and a design's reports show, computed here once (the reports draw and tabulate them):
fragility, and a design's floor profiles (medians over the held-out motions, per floor).

Fragility, the one definition of the project: per system (a controller, a design, the no-TMD building) and record
scale factor, the share of motions whose largest peak inter-storey drift ratio over the floors exceeds a threshold,
placed at the median scaled PGA of that factor's motions. Each factor is one intensity, its motions the same records
scaled alike, so the share is an empirical probability of exceedance at that intensity (binning by each motion's own
PGA would mix records of different shapes in one bin and records of one shape across bins).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

FRAGILITY_COLUMNS = ("system", "factor", "pga_g", "motions", "exceeding", "share_exceeding")
PROFILE_QUANTITIES = ("peak_disp_mm", "peak_acc_g", "peak_drift_ratio")  # a design's floor profiles
PROFILE_COLUMNS = ("system", "quantity", "floor", "median", "motions")


def fragility(largest: pd.DataFrame, threshold: float) -> pd.DataFrame:
    """Fragility shares (``FRAGILITY_COLUMNS``) from one row per system, factor and motion: ``largest`` has the
    columns system, factor, motion, pga_g (the motion's scaled PGA [g]) and value (its largest peak drift ratio
    over the floors)."""
    if largest.empty:
        return pd.DataFrame(columns=list(FRAGILITY_COLUMNS))
    pga = largest.drop_duplicates(["factor", "motion"]).groupby("factor")["pga_g"].median()
    rows = []
    for (system, factor), group in largest.groupby(["system", "factor"], sort=False):
        exceeding = int((group["value"] > threshold).sum())
        rows.append(
            {
                "system": system,
                "factor": float(factor),
                "pga_g": float(pga[factor]),
                "motions": len(group),
                "exceeding": exceeding,
                "share_exceeding": exceeding / len(group),
            }
        )
    return pd.DataFrame(rows, columns=list(FRAGILITY_COLUMNS))


def profile_factor(verification: pd.DataFrame) -> float | None:
    """The scale a design's floor profiles are taken at: 1.0 when the verification has it, else the nearest."""
    factors = np.sort(verification["factor"].unique()) if not verification.empty else np.array([])
    if factors.size == 0:
        return None
    return float(factors[np.argmin(np.abs(factors - 1.0))])


def floor_profiles(verification: pd.DataFrame) -> pd.DataFrame:
    """Median over the held-out motions at ``profile_factor`` of each floor quantity, per system and floor
    (``PROFILE_COLUMNS``)."""
    factor = profile_factor(verification)
    if factor is None:
        return pd.DataFrame(columns=list(PROFILE_COLUMNS))
    rows = verification[
        np.isclose(verification["factor"], factor)
        & (verification["floor"] >= 1)
        & verification["quantity"].isin(PROFILE_QUANTITIES)
    ]
    grouped = rows.groupby(["system", "quantity", "floor"], sort=False)["value"]
    return pd.DataFrame({"median": grouped.median(), "motions": grouped.count()}).reset_index()

"""The two readings of verification.parquet the design report draws: the floor profiles (medians over the held-out
motions per floor) and the fragility-style shares (motions whose largest drift ratio exceeds a threshold)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from mrptmd.validation.ensemble import statistics

CHOSEN = "chosen design"
NO_TMD = "no TMD"
PROFILES = {  # verification.parquet's floor profiles (floor >= 1)
    "peak_disp_mm": "peak floor displacement [mm]",
    "peak_acc_g": "peak absolute floor acceleration [g]",
    "peak_drift_ratio": "peak inter-storey drift ratio [-]",
}


def systems_order(names) -> list[str]:
    """The chosen design first, the no-TMD building last, the others as they come."""
    names = list(dict.fromkeys(names))
    return (
        [n for n in names if n == CHOSEN]
        + [n for n in names if n not in (CHOSEN, NO_TMD)]
        + ([NO_TMD] if NO_TMD in names else [])
    )


def profile_factor(verification: pd.DataFrame) -> float | None:
    """The scale the floor profiles are drawn at: 1.0 when the verification has it, else the nearest."""
    factors = np.sort(verification["factor"].unique()) if not verification.empty else np.array([])
    if factors.size == 0:
        return None
    return float(factors[np.argmin(np.abs(factors - 1.0))])


def floor_profiles(verification: pd.DataFrame) -> pd.DataFrame:
    """Median over the held-out motions at ``profile_factor`` of each floor quantity, per system and floor."""
    factor = profile_factor(verification)
    if factor is None:
        return pd.DataFrame(columns=["system", "quantity", "floor", "median", "motions"])
    rows = verification[
        np.isclose(verification["factor"], factor)
        & (verification["floor"] >= 1)
        & verification["quantity"].isin(list(PROFILES))
    ]
    grouped = rows.groupby(["system", "quantity", "floor"], sort=False)["value"]
    return pd.DataFrame({"median": grouped.median(), "motions": grouped.count()}).reset_index()


def fragility(verification: pd.DataFrame, threshold: float) -> pd.DataFrame:
    """The fragility shares (``ensemble.statistics.fragility``) of the held-out verification, in the report's order
    of systems."""
    drift = verification[(verification["quantity"] == "peak_drift_ratio") & (verification["floor"] >= 1)]
    largest = drift.groupby(["system", "factor", "motion"], sort=False).agg(
        pga_g=("pga_g", "first"), value=("value", "max")
    )
    out = statistics.fragility(largest.reset_index(), threshold)
    order = {name: k for k, name in enumerate(systems_order(out["system"]))}
    return out.sort_values(["system", "factor"], key=lambda c: c.map(order) if c.name == "system" else c).reset_index(
        drop=True
    )

"""The two readings of verification.parquet the design report draws, computed by ``ensemble.statistics``: the floor
profiles (medians over the held-out motions per floor) and the fragility shares (motions whose largest drift ratio
exceeds a threshold); here, their systems' order and labels."""

from __future__ import annotations

import pandas as pd

from mrptmd.validation.ensemble import statistics
from mrptmd.validation.ensemble.statistics import floor_profiles as floor_profiles
from mrptmd.validation.ensemble.statistics import profile_factor as profile_factor

CHOSEN = "chosen design"
NO_TMD = "no TMD"
PROFILE_LABELS = {
    "peak_disp_mm": "peak floor displacement [mm]",
    "peak_acc_g": "peak absolute floor acceleration [g]",
    "peak_drift_ratio": "peak inter-storey drift ratio [-]",
}
PROFILES = {quantity: PROFILE_LABELS[quantity] for quantity in statistics.PROFILE_QUANTITIES}  # floors >= 1


def systems_order(names) -> list[str]:
    """The chosen design first, the no-TMD building last, the others as they come."""
    names = list(dict.fromkeys(names))
    return (
        [n for n in names if n == CHOSEN]
        + [n for n in names if n not in (CHOSEN, NO_TMD)]
        + ([NO_TMD] if NO_TMD in names else [])
    )


def fragility(verification: pd.DataFrame, threshold: float) -> pd.DataFrame:
    """The fragility shares (``ensemble.statistics.fragility``) of the held-out verification, in the report's order
    of systems."""
    out = statistics.fragility(statistics.largest_drift(verification), threshold)
    order = {name: k for k, name in enumerate(systems_order(out["system"]))}
    return out.sort_values(["system", "factor"], key=lambda c: c.map(order) if c.name == "system" else c).reset_index(
        drop=True
    )

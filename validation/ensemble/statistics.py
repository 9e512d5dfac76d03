"""The statistics a study's and a design's reports show, computed here once (the reports draw and tabulate them).

Fragility, the one definition of the project: per system (a controller, a design, the no-TMD building) and record
scale factor, the share of motions whose largest peak inter-storey drift ratio over the floors exceeds a threshold,
placed at the median scaled PGA of that factor's motions. Each factor is one intensity, its motions the same records
scaled alike, so the share is an empirical probability of exceedance at that intensity (binning by each motion's own
PGA would mix records of different shapes in one bin and records of one shape across bins).
"""

from __future__ import annotations

import pandas as pd

FRAGILITY_COLUMNS = ("system", "factor", "pga_g", "motions", "exceeding", "share_exceeding")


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

"""The statistics a study's and a design's reports show, computed here once (the reports draw and tabulate them):
a study's reductions against its baseline and their percentiles, fragility, and a design's floor profiles (medians
over the held-out motions, per floor).

A study's reductions are against the same motion, scale and variant's passive-off run when the study has one and
another controller to compare with it, else against its no-TMD building (the task's own J indices).

Fragility, the one definition of the project: per system (a controller, a design, the no-TMD building) and record
scale factor, the share of motions whose largest peak inter-storey drift ratio over the floors exceeds a threshold,
placed at the median scaled PGA of that factor's motions. Each factor is one intensity, its motions the same records
scaled alike, so the share is an empirical probability of exceedance at that intensity (binning by each motion's own
PGA would mix records of different shapes in one bin and records of one shape across bins).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mrptmd.validation.published.layout import reduction_pct

FRAGILITY_COLUMNS = ("system", "factor", "pga_g", "motions", "exceeding", "share_exceeding")
PROFILE_QUANTITIES = ("peak_disp_mm", "peak_acc_g", "peak_drift_ratio")  # a design's floor profiles
PROFILE_COLUMNS = ("system", "quantity", "floor", "median", "motions")
# A study's metrics: (quantity, floor) of its result rows -> the metric's name
METRICS = {
    ("peak_disp_mm", "5"): "5th-floor peak displacement",
    ("rms_disp_mm", "5"): "5th-floor RMS displacement",
    ("peak_acc_g", "5"): "5th-floor peak acceleration",
    ("max_peak_drift_ratio", "all"): "peak inter-storey drift ratio",
    ("peak_base_shear_N", "all"): "peak base shear",
}
KEY = ["motion", "scale", "variant"]  # one run of a study beside its baseline's
REDUCTION_PERCENTILES = (0.1, 0.5, 0.9)
SEED_GAP = 0.10  # seeds whose last hypervolumes differ by more than this share of the best have not found one front
SEED_SPREAD_COLUMNS = ("search", "seeds", "lowest", "highest", "gap", "apart")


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


def largest_drift(verification: pd.DataFrame) -> pd.DataFrame:
    """A design's held-out verification rows as :func:`fragility` takes them: per system, factor and motion, the
    largest peak inter-storey drift ratio over the floors (floor 0 is the ground: no storey below it)."""
    drift = verification[(verification["quantity"] == "peak_drift_ratio") & (verification["floor"] >= 1)]
    largest = drift.groupby(["system", "factor", "motion"], sort=False).agg(
        pga_g=("pga_g", "first"), value=("value", "max")
    )
    return largest.reset_index()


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


def metric_table(results: pd.DataFrame) -> pd.DataFrame:
    ok = results[results["status"] == "ok"]
    frames = []
    for (quantity, floor), label in METRICS.items():
        cells = ok[(ok["quantity"] == quantity) & (ok["floor"].astype(str) == floor)]
        frames.append(cells.assign(metric=label))
    return pd.concat(frames, ignore_index=True)


def grouped(frame: pd.DataFrame) -> pd.DataFrame:
    """A 'group' column: the controller, with the variant beside it when the study has several."""
    several = frame["variant"].nunique() > 1
    return frame.assign(group=frame["controller"] + (" | " + frame["variant"] if several else ""))


def reductions(results: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """Per task and metric: the reduction against the baseline [%], and which baseline ('passive_off' or 'no_tmd')."""
    red, baseline = _reductions(results)
    return grouped(red), baseline


def _reductions(results: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    table = metric_table(results)
    controllers = set(table["controller"])
    if "passive_off" in controllers and len(controllers) > 1:
        base = table[table["controller"] == "passive_off"][[*KEY, "metric", "value"]]
        merged = table[table["controller"] != "passive_off"].merge(base, on=[*KEY, "metric"], suffixes=("", "_base"))
        merged["reduction_pct"] = reduction_pct(merged["value_base"], merged["value"])
        return merged, "passive_off"
    ok = results[results["status"] == "ok"]
    index = {"peak inter-storey drift ratio": "J_peak_drift_ratio", "peak base shear": "J_peak_base_shear"}
    rows = []
    for label, quantity in index.items():
        cells = ok[ok["quantity"] == quantity].assign(metric=label)
        cells = cells.assign(reduction_pct=reduction_pct(1.0, cells["value"]))  # J indices: already over no-TMD
        rows.append(cells)
    reduced = pd.concat(rows, ignore_index=True)
    return (reduced if not reduced.empty else table.assign(reduction_pct=pd.Series(dtype=float))), "no_tmd"


def reduction_summary(red: pd.DataFrame) -> pd.DataFrame:
    """Per metric and group: the runs and the 10th, 50th and 90th percentiles of the reductions [%]."""
    percentiles = [f"{100 * q:g}%" for q in REDUCTION_PERCENTILES]
    return (
        red.groupby(["metric", "group"], sort=False)["reduction_pct"]
        .describe(percentiles=list(REDUCTION_PERCENTILES))[["count", *percentiles]]
        .reset_index()
    )


def study_fragility(results: pd.DataFrame, threshold: float) -> pd.DataFrame:
    """The fragility shares (:func:`fragility`) of a study: per controller (and variant) and scale, the share of
    motions whose largest peak drift ratio exceeds ``threshold``."""
    ok = grouped(results[(results["status"] == "ok") & (results["quantity"] == "max_peak_drift_ratio")])
    largest = ok.rename(columns={"group": "system", "scale": "factor"})
    return fragility(largest[["system", "factor", "motion", "pga_g", "value"]], threshold)


def seed_spread(convergence: pd.DataFrame) -> pd.DataFrame:
    """Per search of a design (its own, the baseline's) run with more than one seed: the lowest and highest of the
    seeds' last hypervolumes, the lowest's gap below the highest (a share) and whether it is past ``SEED_GAP``."""
    rows = []
    for search in ("design", "baseline"):
        runs = convergence[convergence["search"] == search]
        if runs.empty:
            continue
        last = runs.sort_values("generation").groupby("seed")["hypervolume"].last()
        if len(last) < 2 or not last.max() > 0:
            continue
        gap = 1 - last.min() / last.max()
        rows.append((search, len(last), float(last.min()), float(last.max()), float(gap), bool(gap > SEED_GAP)))
    return pd.DataFrame(rows, columns=SEED_SPREAD_COLUMNS)

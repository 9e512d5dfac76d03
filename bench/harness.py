"""Timing machinery for ``make bench``: warm-up, repeated runs, medians, and the results table.

Speed is measured here and only here (never asserted in unit tests). Every case is timed beside a
baseline in the same invocation, since the machine is shared and noisy: ``ratio_vs_baseline`` is the
baseline's median over the implementation's.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import pandas as pd

COLUMNS = ("case", "implementation", "size", "median_s", "min_s", "max_s", "max_error", "ratio_vs_baseline")


@dataclass
class Timing:
    median_s: float
    min_s: float
    max_s: float
    result: object


def time_call(
    function: Callable[[], object], repeat: int, warmup: int = 1, setup: Callable[[], object] | None = None
) -> Timing:
    """Median, min and max wall time of ``function()`` over ``repeat`` runs after ``warmup`` untimed ones.

    ``setup()``, when given, runs before every run (warm-up and timed alike) and is not timed: what must be undone
    between runs, such as a cache that would otherwise answer the next one."""
    result = None
    for _ in range(warmup):
        if setup is not None:
            setup()
        result = function()
    times = []
    for _ in range(repeat):
        if setup is not None:
            setup()
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return Timing(statistics.median(times), min(times), max(times), result)


class Table:
    """Rows of the bench table, with each case's ratio against the row marked as its baseline."""

    def __init__(self, log=print):
        self.rows: list[dict] = []
        self.log = log

    def add(self, case: str, implementation: str, size: str, timing: Timing, max_error=float("nan"), baseline=False):
        row = {
            "case": case,
            "implementation": implementation,
            "size": size,
            "median_s": timing.median_s,
            "min_s": timing.min_s,
            "max_s": timing.max_s,
            "max_error": max_error,
            "baseline": baseline,
        }
        self.rows.append(row)
        self.log(f"  {case:38s} {implementation:34s} median {timing.median_s:9.4f} s  error {max_error:.2e}")

    def frame(self) -> pd.DataFrame:
        frame = pd.DataFrame(self.rows)
        ratios = []
        for _, row in frame.iterrows():
            same = frame[(frame["case"] == row["case"]) & frame["baseline"]]
            ratios.append(float(same["median_s"].iloc[0] / row["median_s"]) if len(same) else float("nan"))
        frame["ratio_vs_baseline"] = ratios
        return frame[list(COLUMNS) + [c for c in frame.columns if c not in COLUMNS and c != "baseline"]]

"""The layout of Tables 1-4 for any numbers put in it, and the paper's percentage reduction.

A row is one record, quantity and floor: the passive-off, passive-on and semi-active values and the semi-active
column's reductions against the two passive ones (the columns of ``data/published_tables.csv``). Every table in
this layout (the seismic study's, each controller's in the semi-active column, each device model's) is built by
``tables``; every reduction, here and in the claims, is ``reduction_pct``.
"""

from __future__ import annotations

import pandas as pd

TABLE_COLUMNS = (
    "record",
    "quantity",
    "floor",
    "passive_off",
    "passive_on",
    "semi_active",
    "red_vs_off_pct",
    "red_vs_on_pct",
)
COLUMNS = ("passive_off", "passive_on", "semi_active")


def reduction_pct(reference, value):
    """The paper's reduction of ``value`` against ``reference``, 100 (reference - value) / reference [%]."""
    return 100 * (reference - value) / reference


def tables(cells: pd.DataFrame) -> pd.DataFrame:
    """Tables 1-4 from cells with record, quantity, floor and the three ``COLUMNS``: the reductions added."""
    out = cells[list(TABLE_COLUMNS[:6])].copy()
    out["red_vs_off_pct"] = reduction_pct(out["passive_off"], out["semi_active"])
    out["red_vs_on_pct"] = reduction_pct(out["passive_on"], out["semi_active"])
    return out


def from_metrics(record: str, metrics: dict) -> pd.DataFrame:
    """One record's tables from each column's per-floor values: {column: {quantity: values, floor 1 first}}."""
    rows = [
        (record, quantity, floor + 1, *(metrics[column][quantity][floor] for column in COLUMNS))
        for quantity, values in metrics[COLUMNS[0]].items()
        for floor in range(len(values))
    ]
    return tables(pd.DataFrame(rows, columns=list(TABLE_COLUMNS[:6])))

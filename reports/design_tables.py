"""The design report's tables, each built from one of OUT's files: the systems per cell (cells.csv) and on each
motion set (comparators.csv), the design variables, the fronts (pareto.csv, baseline.csv), the seeds (seeds.csv),
detuning, the failures, the closed-form tuning and the run. A file's columns are turned into the report's (the gear
as one column, a ratio as its reduction, headers in words, missing values as '-'); nothing is aggregated here.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .design_figures import DETUNED, detuning_rows, truthy
from .design_files import DesignFiles
from .design_labels import (
    COLUMNS,
    SETS,
    TUNING,
    column_label,
    column_spec,
    is_ratio,
    number,
    ratio_label,
    shown_value,
    spec_label,
    system_label,
)
from .design_verification import CHOSEN

VARIABLES = ("controller", "m_p", "l_p", "k_t", "c_GB", "r_i", "w_i", "r_o", "w_o", "gear", "current_a")
YES_NO = ("chosen", "feasible", "converged", "search_converged")  # the files' boolean columns


def _shown(frame: pd.DataFrame) -> pd.DataFrame:
    """Missing values as '-' (a passive TMD has no current, a failed row no values)."""
    return frame.astype(object).where(frame.notna(), "-")


def _with_gear(frame: pd.DataFrame) -> pd.DataFrame:
    """The sun and ring teeth as one column ('9/41'), where the frame has both."""
    if not {"N_S", "N_R"} <= set(frame.columns):
        return frame
    frame = frame.copy()
    gear = [
        f"{int(s)}/{int(r)}" if np.isfinite(s) and np.isfinite(r) else "-"
        for s, r in zip(
            pd.to_numeric(frame["N_S"], errors="coerce"), pd.to_numeric(frame["N_R"], errors="coerce"), strict=True
        )
    ]
    frame.insert(list(frame.columns).index("N_S"), "gear", gear)
    return frame.drop(columns=["N_S", "N_R"])


def readable(frame: pd.DataFrame) -> pd.DataFrame:
    """A file's table as the report shows it: the gear as one column, every ratio as its reduction [%], every
    header in words (``column_label``), missing values as '-'."""
    frame = _with_gear(frame.drop(columns=["key"], errors="ignore"))
    out = pd.DataFrame(index=frame.index)
    for column in frame.columns:
        spec = column_spec(column)
        values = frame[column]
        if spec is not None:
            values = pd.to_numeric(values, errors="coerce").map(lambda v, s=spec: shown_value(s, v))
        elif column in YES_NO:
            values = values.astype(str).str.lower().map({"true": "yes", "false": "no"})
        out[column_label(column)] = values
    return _shown(out)


def _written(spec: str, value) -> str:
    """A value as a table of systems writes it: a reduction to one decimal of a percent, else 3 digits."""
    shown = shown_value(spec, value)
    if not math.isfinite(shown):
        return "-"
    return f"{shown:.1f}" if is_ratio(spec) else f"{shown:.3g}"


def systems_table(values: dict[str, dict[str, float]], specs: list[str]) -> pd.DataFrame:
    """Rows the specs (in words, ratios as reductions), columns the systems."""
    frame = pd.DataFrame({"quantity": [spec_label(s) for s in specs]})
    for system, by_spec in values.items():
        frame[system_label(system)] = [_written(s, by_spec.get(s, math.nan)) for s in specs]
    return frame


def cell_table(files: DesignFiles, level: str, scenario: str, set_name: str = "held_out") -> pd.DataFrame:
    """cells.csv's values of every system in one cell."""
    rows = files.cells[
        (files.cells["set"] == set_name) & (files.cells["level"] == level) & (files.cells["scenario"] == scenario)
    ]
    specs = list(dict.fromkeys(rows["spec"]))
    values = {
        system: dict(zip(group["spec"], group["value"], strict=True))
        for system, group in rows.groupby("system", sort=False)
    }
    return systems_table(values, specs)


def set_table(files: DesignFiles, set_name: str) -> pd.DataFrame:
    """comparators.csv's values of every system on one motion set, aggregated over the cells."""
    rows = files.comparators[files.comparators["set"] == set_name]
    specs = [c for c in rows.columns if column_spec(c) is not None]
    values = {row["system"]: {s: row[s] for s in specs} for _, row in rows.iterrows()}
    table = systems_table(values, specs)
    status = {system_label(r["system"]): r["status"] for _, r in rows.iterrows()}
    if any(s != "ok" for s in status.values()):
        table.loc[len(table)] = ["status", *status.values()]
    return table


def variables_table(files: DesignFiles) -> pd.DataFrame:
    """The chosen design's variables beside each comparator's (held-out rows: the same systems)."""
    held = _with_gear(files.comparators[files.comparators["set"] == "held_out"])
    columns = {}
    for _, row in held.iterrows():
        columns[system_label(row["system"])] = [row.get(name, np.nan) for name in VARIABLES]
    if files.chosen is not None and CHOSEN not in columns:
        chosen = _with_gear(pd.DataFrame([files.chosen])).iloc[0]
        columns = {CHOSEN: [chosen.get(name, np.nan) for name in VARIABLES], **columns}
    return _shown(pd.DataFrame({"variable": [COLUMNS[n] for n in VARIABLES], **columns}))


def judged_specs(files: DesignFiles) -> list[str]:
    return list(dict.fromkeys([*files.objectives, *files.facts.get("constraints", {})]))


def front_tables(front: pd.DataFrame, judged: list[str]) -> dict[str, pd.DataFrame]:
    """A front (pareto.csv or baseline.csv) as three tables: its members' variables, their judged specs on both
    motion sets (aggregated), and the judged specs per level and building on the held-out motions."""
    head = ["member", "chosen", "seed", "generation"]
    variables = [c for c in (*head, *VARIABLES, "N_S", "N_R", "tuning_0a_hz", "tuning_3a_hz") if c in front.columns]
    specs = [f"{prefix} {s}" for prefix in ("design", "held_out") for s in judged if f"{prefix} {s}" in front.columns]
    cells = []
    for column in front.columns:
        if column.startswith("held_out ") and column.endswith("]"):
            spec, _, place = column[len("held_out ") :].partition(" [")
            level, _, scenario = place[:-1].partition("/")
            cells.append((column, spec, level, scenario))
    long = []
    for _, member in front.iterrows():
        for level, scenario in dict.fromkeys((lv, sc) for _, _, lv, sc in cells):
            row = {"member": member["member"], "level": level, "scenario": scenario}
            row.update({spec: member[c] for c, spec, lv, sc in cells if (lv, sc) == (level, scenario)})
            long.append(row)
    return {
        "variables": readable(front[variables]),
        "specs": readable(front[["member", *specs]]),
        "cells": readable(pd.DataFrame(long)) if long else pd.DataFrame(),
    }


def seeds_tables(files: DesignFiles) -> dict[str, pd.DataFrame]:
    """seeds.csv turned on its side (a column per seed, the pooled choice beside): each seed's search and its own
    choice's judged specs; its choice's variables."""
    seeds = _with_gear(files.seeds)
    pooled = _with_gear(files.pareto[truthy(files.pareto["chosen"])]) if not files.pareto.empty else pd.DataFrame()
    judged = [f"{p} {s}" for p in ("design", "held_out") for s in judged_specs(files)]
    outcome = ["generations", "converged", "hypervolume", "front_size", *judged]
    columns = {f"seed {int(row['seed'])}": row for _, row in seeds.iterrows()}
    if not pooled.empty:
        columns["the chosen design (seeds pooled)"] = pooled.iloc[0]

    def table(names):
        rows = {"item": [column_label(n) for n in names]}
        for title, row in columns.items():
            values = []
            for name in names:
                value = row.get(name, math.nan)
                spec = column_spec(name)
                if spec is not None:
                    value = shown_value(spec, pd.to_numeric(value, errors="coerce"))
                elif name in YES_NO:
                    value = {"true": "yes", "false": "no"}.get(str(value).lower(), "-")
                values.append(value)
            rows[title] = values
        return _shown(pd.DataFrame(rows))

    return {"outcome": table(outcome), "variables": table([v for v in VARIABLES if v in seeds.columns])}


def detuning_table(files: DesignFiles) -> pd.DataFrame:
    """detuning.csv's medians and 90th percentiles, a row per system and quantity, a column per f_1 ratio."""
    table = detuning_rows(files)
    table = table[table["quantity"].isin(DETUNED)]
    if table.empty:
        return pd.DataFrame()
    rows = []
    for (system, quantity), group in table.groupby(["system", "quantity"], sort=False):
        for statistic in ("p50", "p90"):
            if statistic not in group.columns:
                continue
            row = {"system": system_label(system), "quantity": ratio_label(f"{statistic}:{quantity}")}
            row.update({f"f_1 x {r:g}": v for r, v in zip(group["f_ratio"], group[statistic], strict=True)})
            rows.append(row)
    return _shown(pd.DataFrame(rows))


def failures_table(files: DesignFiles) -> pd.DataFrame:
    reasons = files.facts.get("failure_reasons") or {}
    return pd.DataFrame([{"reason": reason, "candidates": n} for reason, n in reasons.items()])


def tuning_table(files: DesignFiles) -> pd.DataFrame:
    tuning = files.facts.get("closed_form_tmd_tuning") or {}
    names = [*(n for n in TUNING if n in tuning), *(n for n in tuning if n not in TUNING)]
    words = {True: "yes", False: "no"}
    return pd.DataFrame(
        [
            {"item": TUNING.get(n, n), "value": words[tuning[n]] if isinstance(tuning[n], bool) else tuning[n]}
            for n in names
        ]
    )


def _baseline_size(size: dict | None) -> str:
    if not size:
        return "none"
    return f"population {size.get('population', '?')}, up to {size.get('generations', '?')} generations per seed"


def run_table(files: DesignFiles) -> pd.DataFrame:
    f = files.facts
    rule = f.get("stopping_rule") or {}
    rows = [
        ("config", str(f.get("config"))),
        ("seeds", ", ".join(map(str, f.get("seeds", [])))),
        ("population", str(f.get("population"))),
        ("generations at most, per seed", str(f.get("generations"))),
        ("how the design is chosen", str(f.get("choose"))),
        ("sites", ", ".join(f.get("sites", []))),
        ("records", str(f.get("records"))),
        ("records judge", SETS.get(f.get("records_set"), str(f.get("records_set")))),
        (
            "stopping rule",
            f"growth below {number(rule.get('tolerance'), 3)} over {rule.get('patience', '?')} generations, after "
            f"at least {rule.get('min_generations', '?')}",
        ),
        ("reference level (detuning)", str(f.get("reference_level"))),
        ("detuning ratios", ", ".join(f"{x:g}" for x in f.get("detuning", []))),
        ("fragility scales", ", ".join(f"{x:g}" for x in f.get("fragility_scales", []))),
        ("drift threshold", number(f.get("drift_threshold"), 4)),
        ("evaluations in the store (every search, every motion set)", str(f.get("evaluations_in_store"))),
        ("baseline search", _baseline_size(f.get("baseline_search"))),
        ("the last invocation: evaluations run", str(f.get("evaluations_run"))),
        ("the last invocation: evaluations answered from the store", str(f.get("evaluations_stored"))),
        ("the last invocation: evaluation time on the workers [s]", number(f.get("evaluation_seconds"), 4)),
        ("the last invocation: wall clock [s]", number(f.get("seconds"), 4)),
    ]
    return pd.DataFrame(rows, columns=["item", "value"])

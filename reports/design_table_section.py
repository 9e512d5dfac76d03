"""The design report's section of tables, in their order: the verdict cell by cell, every system aggregated over the
cells, the design variables, both fronts, the frequency response peaks, detuning, every candidate asked, the
failures, the closed-form tuning, fragility, the floor profiles and the run. A table wider than a screen is split
into parts that repeat its key columns.
"""

from __future__ import annotations

import pandas as pd

from .design_files import DesignFiles
from .design_labels import SETS, column_label, plural, system_label
from .design_practice import peaks_table
from .design_tables import (
    detuning_table,
    failures_table,
    front_tables,
    judged_specs,
    readable,
    run_table,
    set_table,
    tuning_table,
    variables_table,
)
from .design_verdict import verdict_rule, verdict_table
from .design_verification import PROFILES, floor_profiles, fragility, systems_order
from .document import FOLD_ROWS, Document

TABLE_WIDTH = 8  # columns a table shows beside its key columns before it is split (a laptop screen's worth)


def split(frame: pd.DataFrame, keys: list[str], width: int = TABLE_WIDTH) -> list[pd.DataFrame]:
    """A wide table as several narrower ones, each with the key columns first and up to ``width`` others."""
    rest = [c for c in frame.columns if c not in keys]
    if len(rest) <= width:
        return [frame]
    return [frame[[*keys, *rest[k : k + width]]] for k in range(0, len(rest), width)]


def _tables(doc: Document, frame: pd.DataFrame, keys: list[str], summary: str, digits: int = 4) -> None:
    parts = split(frame, keys)
    for k, part in enumerate(parts):
        note = f" (part {k + 1} of {len(parts)})" if len(parts) > 1 else ""
        # Document folds every table given a summary: only a long one gets one
        doc.table(part, digits=digits, summary=f"{summary}{note}" if len(part) > FOLD_ROWS else "")


def tables_section(doc: Document, files: DesignFiles) -> None:
    facts = files.facts
    curves = fragility(files.verification, float(facts.get("drift_threshold") or 0.0))
    doc.heading("Tables")
    doc.heading("The verdict, cell by cell", 3)
    doc.paragraph(verdict_rule(files))
    for key in ("verdict", "verdict_closed_form"):
        table = verdict_table(files, key)
        if not table.empty:
            doc.paragraph(
                f"Against the {system_label(facts[key]['against'])} (its reduction in the column after the MR "
                "design's):"
            )
            doc.table(table, digits=3)
    doc.heading("Every system, aggregated over the cells", 3)
    doc.paragraph(
        "comparators.csv: each statistic aggregated over the cells as the objectives are (the stroke and the "
        "current where they are largest); a ratio as its reduction over no TMD."
    )
    for set_name in ("held_out", "design"):
        doc.paragraph(f"On the {SETS[set_name]}:")
        doc.table(set_table(files, set_name), digits=3)
    doc.heading("Design variables", 3)
    doc.table(variables_table(files), digits=4)
    judged = judged_specs(files)
    for title, front, what in (
        ("The MR front", files.pareto, "MR front"),
        ("The baseline front (passive TMDs)", files.baseline, "baseline front"),
    ):
        doc.heading(title, 3)
        if front.empty:
            doc.paragraph(
                f"The {what} is empty" + (": no candidate was feasible." if what == "MR front" else ": no baseline.")
            )
            continue
        tables = front_tables(front, judged)
        n = plural(len(front), "member")
        _tables(doc, tables["variables"], [column_label("member")], f"The {what}: {n}, their variables")
        _tables(doc, tables["specs"], [column_label("member")], f"The {what}: {n}, aggregated over the cells")
        if not tables["cells"].empty:
            keys = [column_label(c) for c in ("member", "level", "scenario")]
            _tables(doc, tables["cells"], keys, f"The {what} per level and building, held-out motions")
    doc.heading("Frequency response peaks", 3)
    peaks = peaks_table(files)
    if peaks.empty:
        doc.paragraph("No frequency responses: no compared system's pendulum moved.")
    else:
        doc.paragraph(
            "frequency_peaks.csv: each compared system's peak per linear model of the building and per output "
            "(the largest magnitude over the drawn frequencies) and where it lies."
        )
        doc.table(peaks, digits=4)
    doc.heading("Detuning table", 3)
    doc.table(detuning_table(files), digits=4)
    doc.heading("Every candidate asked", 3)
    search = readable(files.search)
    keys = [column_label(c) for c in ("search", "seed", "generation")]
    _tables(doc, search, keys, f"search.csv: {plural(len(search), 'candidate')} asked, in order")
    doc.heading("Failures", 3)
    failures = failures_table(files)
    if failures.empty:
        doc.paragraph("No evaluation failed.")
    else:
        doc.paragraph(
            f"{plural(int(facts.get('failed', failures['candidates'].sum())), 'evaluation')} of the MR search failed; "
            "the most common reasons (a failed candidate is dominated by every other):"
        )
        doc.table(failures)
    doc.heading("The closed-form TMD's tuning", 3)
    doc.paragraph(
        "The closed-form TMD is the chosen design's pendulum (mass and length; the paper's without a chosen design) "
        "with the damper locked, on a spring and a viscous damper of Warburton's optimum for a white-noise ground "
        "acceleration at its mass ratio (Warburton 1982, Table 1)."
    )
    doc.table(tuning_table(files), digits=4)
    doc.heading("Fragility table", 3)
    doc.table(
        readable(curves.assign(system=curves["system"].map(system_label))),
        digits=3,
        summary=f"The fragility curves: {plural(len(curves), 'row')}",
    )
    doc.heading("Floor profile table", 3)
    profiles = floor_profiles(files.verification)
    if not profiles.empty:
        order = {name: k for k, name in enumerate(systems_order(profiles["system"]))}
        profiles = (
            # pivot, not pivot_table: one median per cell, and a duplicate refused rather than averaged
            profiles.pivot(index=["system", "floor"], columns="quantity", values="median")
            .reindex(columns=list(dict.fromkeys(profiles["quantity"])))
            .reset_index()
            .sort_values(["system", "floor"], key=lambda c: c.map(order) if c.name == "system" else c)
            .rename(columns={q: f"median {label}" for q, label in PROFILES.items()})
        )
        profiles.columns.name = None
        profiles["system"] = profiles["system"].map(system_label)
    doc.table(profiles, digits=4, summary=f"The floor profiles: {plural(len(profiles), 'row')}")
    doc.heading("The run", 3)
    doc.table(run_table(files))

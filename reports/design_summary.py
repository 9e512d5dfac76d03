"""The design report's summary: the verdict first, then the chosen design (its variables, mass ratio, what it asks
of the hardware, its reductions on both motion sets, whether its current moves), the cells, the search and its
convergence, the front's rank order, the objectives and constraints and what is active at the chosen design.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .design_cells import cells_paragraph
from .design_convergence import convergence_sentence, search_paragraph
from .design_figures import design_search, search_masks, truthy
from .design_files import DesignFiles
from .design_labels import COLUMNS, is_ratio, number, plural, spec_unit, spec_words, system_label
from .design_practice import demands_sentence, rank_sentence, stroke_words
from .design_verdict import headline_key, verdict_grid, verdict_sentence
from .design_verification import CHOSEN
from .document import Document


def _design_line(design: dict) -> str:
    """A design's controller and variables in one line."""
    parts = [f"{design.get('controller', '?')} controller"]
    units = {
        "m_p": "kg",
        "l_p": "m",
        "k_t": "N m/rad",
        "c_GB": "N m s/rad",
        "r_i": "m",
        "w_i": "m",
        "r_o": "m",
        "w_o": "m",
    }
    for name, unit in units.items():
        if name in design and design[name] is not None:
            parts.append(f"{name} = {number(design[name], 4)} {unit}")
    if "N_S" in design and "N_R" in design:
        parts.append(f"gear {int(design['N_S'])}/{int(design['N_R'])} teeth (sun/ring)")
    if design.get("current_a") is not None:
        word = "current" if design.get("controller") == "passive" else "current ceiling"
        parts.append(f"{word} {number(design['current_a'], 3)} A")
    return ", ".join(parts)


def _counts(search: pd.DataFrame) -> dict[str, int]:
    if search.empty:
        return {"feasible": 0, "infeasible": 0, "failed": 0}
    masks = search_masks(search)
    return {name: int(mask.sum()) for name, mask in zip(("feasible", "infeasible", "failed"), masks, strict=True)}


def chosen_paragraph(files: DesignFiles) -> str:
    f = files.facts
    counts = _counts(design_search(files))
    front = int(f.get("front_size", len(files.pareto)))
    tally = (
        f"{counts['feasible']} of the MR candidates asked were feasible, {counts['infeasible']} infeasible and "
        f"{counts['failed']} failed"
    )
    if front == 0 or files.chosen is None:
        return (
            f"No feasible design: {tally}, so there is no front, no chosen design and no chosen.toml. The figures "
            "below draw what the search has: every candidate asked, the paper's device and the closed-form TMD."
        )
    how = (
        "the knee: the member nearest the ideal point, each objective scaled to [0, 1] over the front"
        if f.get("choose") == "knee"
        else f"the lowest {spec_words(f.get('choose', '?'))}"
    )
    text = (
        f"The front: {plural(front, 'feasible non-dominated design')} ({tally}). The chosen design is {how}, on the "
        f"design motions only: {_design_line(files.chosen)}; its parameter file is chosen.toml "
        f"(`mrptmd seismic --params chosen.toml`). Its mass ratio mu = {number(f.get('chosen_mass_ratio'), 3)} "
        "(the pendulum over the first-mode modal mass of the nominal building without the pendulum). "
        + demands_sentence(files, CHOSEN)
    )
    baseline = f.get("baseline")
    if baseline and files.comparator(baseline) is not None:
        text += f" The stroke of the {system_label(baseline)}: {stroke_words(files, baseline)}."
    return text + optimism_sentence(files) + still_current(files)


def optimism_sentence(files: DesignFiles) -> str:
    """The chosen design's objectives on the motions that chose it beside the held-out ones: the first are the
    optimistic ones (the best of many candidates on few motions), the second the ones to quote."""
    chosen = files.pareto[truthy(files.pareto["chosen"])] if "chosen" in files.pareto else files.pareto.iloc[0:0]
    if chosen.empty:
        return ""
    row = chosen.iloc[0]
    parts = []
    for spec in files.facts.get("objectives", []):
        design, held = row.get(f"design {spec}"), row.get(f"held_out {spec}")
        # a reduction is a ratio's (a current or a mass objective has none); a failed set has no value
        if not is_ratio(spec) or design is None or held is None or not (np.isfinite(design) and np.isfinite(held)):
            continue
        parts.append(
            f"the {spec_words(spec)} {100 * (1 - design):.1f} % on the design motions, "
            f"{100 * (1 - held):.1f} % held out"
        )
    if not parts:
        return ""
    return (
        " Its reductions over no TMD, aggregated over the cells: " + "; ".join(parts) + ". The design motions chose "
        "it among every candidate asked, so their numbers are optimistic; the held-out ones (other motions, other "
        "sites, records) are the ones to quote."
    )


def still_current(files: DesignFiles) -> str:
    """A semi-active design whose controller never moves its current is a passive damper: say so."""
    if files.chosen is None or files.chosen.get("controller") == "passive":
        return ""
    row = files.comparator(CHOSEN)
    if row is None or "max:current_range_a" not in row.index or not np.isfinite(row["max:current_range_a"]):
        return ""
    spread = float(row["max:current_range_a"])
    if spread == 0:
        return (
            " Its controller never moves the current on any held-out motion (it stays at its starting current, at "
            f"most the {number(files.chosen['current_a'], 3)} A ceiling): it is in effect a passive damper."
        )
    return f" Its current moves over up to {number(spread, 3)} A on a held-out motion."


def objectives_paragraph(files: DesignFiles) -> str:
    f = files.facts
    objectives = "; ".join(spec_words(spec) for spec in files.objectives) or "none recorded"
    constraints = [
        f"{spec_words(spec)} <= {number(limit, 4)} {spec_unit(spec)}".strip()
        for spec, limit in f.get("constraints", {}).items()
    ]
    constraints.append("the coil's room between the drums (the geometry)")
    return (
        f"Objectives, each minimised: {objectives}, each a statistic over the motions of one cell of a ratio to the "
        "same motion through the no-TMD building (1 is no change; the report writes 100 (1 - ratio) % as the "
        f"reduction). Constraints: {'; '.join(constraints)}."
    )


def _active_name(name: str) -> str:
    """A front_activity key ('max:pendulum_angle_deg', 'm_p upper') in words."""
    if ":" in name:
        return spec_words(name)
    variable, _, bound = name.rpartition(" ")
    if variable in COLUMNS and bound in ("lower", "upper"):
        return f"{COLUMNS[variable]} at its {bound} bound"
    return name


def _constraint_text(item: dict) -> str:
    if "value_m" in item:
        return f"{item['constraint']} (gap {number(1000 * item['value_m'], 3)} mm)"
    unit = spec_unit(item["constraint"])
    return (
        f"{spec_words(item['constraint'])} <= {number(item.get('limit'), 4)} {unit} (value "
        f"{number(item.get('value'), 4)})"
    )


def activity_paragraph(files: DesignFiles) -> str:
    f = files.facts
    text = ""
    if files.chosen is not None:
        active = f.get("chosen_active", {})
        items = [_constraint_text(c) for c in active.get("constraints", [])]
        items += [
            f"{COLUMNS.get(b['variable'], b['variable'])} at its {b['bound']} bound {number(b.get('limit'), 4)} "
            f"(value {number(b.get('value'), 4)})"
            for b in active.get("bounds", [])
        ]
        text = (
            "Active at the chosen design (within a small share of its limit or of its range): " + "; ".join(items) + "."
            if items
            else "No constraint and no bound is active at the chosen design."
        )
    held = f.get("chosen_constraints", [])
    if held:
        parts = [
            f"{spec_words(c['constraint'])} <= {number(c['limit'], 4)}: {number(c['design'], 4)} on the design "
            f"motions, {number(c['held_out'], 4)} on the held-out ones" + ("" if c["held_out_met"] else " (not met)")
            for c in held
        ]
        missed = sum(not c["held_out_met"] for c in held)
        verdict = f"{missed} of {len(held)} not met on the held-out motions" if missed else "all met on both sets"
        text += f" The chosen design's constraints, in the worst cell ({verdict}): " + "; ".join(parts) + "."
    activity = f.get("front_activity", {})
    if activity:
        shares = "; ".join(f"{_active_name(name)} {100 * share:.0f} %" for name, share in activity.items())
        text += f" Share of the front each holds back: {shares}."
    elif files.chosen is not None:
        text += " None is active at any member of the front."
    return text.strip()


def summary_section(doc: Document, files: DesignFiles) -> None:
    doc.heading("Summary")
    headline = headline_key(files)
    doc.paragraph(verdict_sentence(files, headline))
    grid = verdict_grid(files, headline)
    if not grid.empty:
        doc.table(grid)
    for key in ("verdict", "verdict_closed_form"):
        # not the headline again (the stronger passive TMD is one of these where the other has no verdict)
        if key != headline and files.facts.get(key) and files.facts.get(key) != files.facts.get(headline):
            doc.paragraph(verdict_sentence(files, key))
    doc.paragraph(chosen_paragraph(files))
    doc.paragraph(cells_paragraph(files))
    doc.paragraph(search_paragraph(files))
    doc.paragraph(convergence_sentence(files, with_asked=False))
    ranks = rank_sentence(files)
    if ranks:
        doc.paragraph(ranks)
    doc.paragraph(objectives_paragraph(files))
    activity = activity_paragraph(files)
    if activity:
        doc.paragraph(activity)

"""The design report's levels and buildings: which intensity levels and buildings each candidate is judged in,
which building each first mode belongs to, and the section with a table per level and building (cells.csv's values
on the held-out motions).
"""

from __future__ import annotations

import math

from .design_files import DesignFiles
from .design_labels import cell_words, listed, number, plural, short_system
from .design_tables import cell_table
from .design_verdict import held_out_count
from .document import Document


def _levels(files: DesignFiles) -> list[dict]:
    return files.facts.get("levels") or [{"name": n, "factor": math.nan, "weight": math.nan} for n in _cells(files)[0]]


def _scenarios(files: DesignFiles) -> list[dict]:
    return files.facts.get("scenarios") or [{"name": n, "first_mode_hz": None} for n in _cells(files)[1]]


def _cells(files: DesignFiles) -> tuple[list[str], list[str]]:
    """The levels and scenarios cells.csv holds, in its order."""
    cells = files.cells
    return list(dict.fromkeys(cells["level"])), list(dict.fromkeys(cells["scenario"]))


def _level_words(level: dict) -> str:
    return f"{level['name']} (motions x {number(level.get('factor'), 3)}, weight {number(level.get('weight'), 3)})"


def _scenario_words(scenario: dict) -> str:
    return f"{scenario['name']} (first mode {number(scenario.get('first_mode_hz'), 4)} Hz)"


def cells_paragraph(files: DesignFiles) -> str:
    f = files.facts
    levels, scenarios = _levels(files), _scenarios(files)
    n = len(levels) * len(scenarios)
    return (
        f"Each candidate is judged in {plural(n, 'cell')}: {plural(len(levels), 'intensity level')} "
        f"({listed([_level_words(lv) for lv in levels])}) in {plural(len(scenarios), 'building')} "
        f"({listed([_scenario_words(s) for s in scenarios])}). Objectives are aggregated over "
        f"{f.get('aggregation', 'the cells (the rule is not recorded)')}; each constraint must hold in the worst "
        "cell, and the stroke and the current are reported where they are largest."
    )


def first_modes_paragraph(files: DesignFiles) -> str:
    """Which building each first mode in the report belongs to."""
    f = files.facts
    tuning = f.get("closed_form_tmd_tuning") or {}
    reference = f.get("reference_building", "the design's building with the paper's device held rigid")
    scenarios = _scenarios(files)
    text = (
        f"First modes. A building's first mode here is that of {reference} on its 5th floor: the no-TMD building "
        "every ratio is taken against (" + listed([_scenario_words(s) for s in scenarios]) + "). The resonance "
        f"maps mark the nominal one, {number(f.get('building_first_mode_hz'), 4)} Hz; the detuning curves scale it."
    )
    if tuning:
        mass = (files.chosen or {}).get("m_p", tuning.get("mass_kg"))
        text += (
            " The closed-form TMD and the mass ratio mu use the nominal building without the pendulum instead "
            f"(its first mode {number(tuning.get('f_1_hz'), 4)} Hz: the "
            + (f"{number(mass, 3)} kg pendulum" if mass is not None else "pendulum")
            + " taken off, its device's frame kept), as Warburton's optimum defines it."
        )
    retuned = f.get("retuned_tmd_tunings") or {}
    if retuned:
        parts = [
            f"{short_system(name).replace('closed-form TMD retuned to ', '')} (its first mode "
            f"{number(t.get('f_1_hz'), 4)} Hz, the TMD at {number(t.get('f_tmd_hz'), 4)} Hz)"
            for name, t in retuned.items()
        ]
        text += (
            " Every device is tuned to the nominal building, the one [building] gives, and meets the others as "
            "built: a building is seldom known better before it is built. What that costs is shown by the same closed "
            "form retuned to " + listed(parts) + ": a designer who knew the building. In that building's cells the "
            "retuned TMD's lead over the nominal closed form is what designing for the nominal building costs a "
            "closed-form passive TMD (not the MR design, whose controller may follow the building)."
        )
    return text


def cells_section(doc: Document, files: DesignFiles) -> None:
    doc.heading("Each level and building")
    doc.paragraph(
        f"On the {held_out_count(files)} held-out motions, each system's statistics in each cell (cells.csv): a "
        "ratio to the no-TMD building as its reduction 100 (1 - ratio) % (negative: the response grows), the stroke "
        "and the current as they are. The best passive TMD was found by the same search as the MR design; the "
        "closed-form TMD is Warburton's optimum for a white-noise ground acceleration, of the same pendulum."
    )
    doc.paragraph(first_modes_paragraph(files))
    levels = {lv["name"]: lv for lv in _levels(files)}
    scenarios = {s["name"]: s for s in _scenarios(files)}
    for scenario in _cells(files)[1]:
        for level in _cells(files)[0]:
            title = f"{cell_words(level, scenario)}"
            doc.heading(title[0].upper() + title[1:], 3)
            lv, sc = levels.get(level, {"name": level}), scenarios.get(scenario, {"name": scenario})
            doc.paragraph(f"Level {_level_words(lv)}; building {_scenario_words(sc)}.")
            doc.table(cell_table(files, level, scenario), digits=3)
    if files.cells.empty:
        doc.paragraph("cells.csv has no rows.")

"""The design report's figures, each with its caption, in their order: the front, convergence, the practitioner's
figures (frequency responses, the objectives against the mass ratio, the paper's records), detuning, each seed's
tables, the resonance maps, the floor profiles, fragility and the paper's choices. The figures are drawn by
``design_figures`` and ``design_response_figures`` when the document is written.
"""

from __future__ import annotations

import math
from pathlib import Path

from .design_convergence import convergence_sentence
from .design_figures import (
    convergence_figure,
    detuning_figure,
    fragility_figure,
    front_figure,
    maps_figure,
    paper_choices_figure,
    paper_row,
    profiles_figure,
)
from .design_files import DesignFiles
from .design_labels import spec_words
from .design_practice import linearisation_sentence, peaks_sentence, records_sentence, records_table
from .design_response_figures import frequency_figure, mass_ratio_figure
from .design_tables import seeds_tables
from .design_verification import fragility, profile_factor
from .document import Document


def _caption(text: str, name: str) -> str:
    return f"{text} (figures/{name}.png)"


def figures_section(doc: Document, files: DesignFiles, figures: Path) -> None:
    objectives, facts = files.objectives, files.facts
    threshold = float(facts.get("drift_threshold") or 0.0)
    doc.heading("The front")
    if len(objectives) >= 2:
        text = (
            "Left, on the design motions: every MR candidate asked in the plane of the first two objectives "
            f"({spec_words(objectives[0])}, {spec_words(objectives[1])}; ratios to no TMD, 1 dotted), feasible, "
            "infeasible and (counted) failed; the MR front joined and numbered, the chosen design a star; beside it, "
            "the baseline search's front of passive TMDs of the chosen mass, joined; the comparators. Right: the "
            "same members and comparators on the held-out motions."
        )
        if len(objectives) > 2:
            text += f" The search has {len(objectives)} objectives; the others are in the tables."
    elif len(objectives) == 1:
        text = (
            f"Left: every MR candidate asked, its {spec_words(objectives[0])} against its generation, both fronts "
            "and the chosen design marked, the comparators as lines. Right: the fronts and the comparators on the "
            "held-out motions against the design motions."
        )
    else:
        text = "design_facts.json names no objectives: nothing to draw the front in."
    if files.chosen is None:
        text += " No feasible design: no front and no chosen design to mark."
    doc.figure(lambda: front_figure(files, figures / "front.png"), _caption(text, "front"))

    doc.heading("Convergence")
    doc.paragraph(convergence_sentence(files))
    doc.figure(
        lambda: convergence_figure(files, figures / "convergence.png"),
        _caption(
            "Per generation and seed, the hypervolume of the feasible front of everything the seed had asked (each "
            "objective over its no-TMD reference, so 1 would be a design that removes the response), for the MR "
            "search (left) and the baseline search (right); each legend entry says whether that seed converged.",
            "convergence",
        ),
    )

    _practice_figures(doc, files, figures)

    doc.heading("Detuning")
    ratios = ", ".join(f"{x:g}" for x in facts.get("detuning", []))
    doc.figure(
        lambda: detuning_figure(files, figures / "detuning.png"),
        _caption(
            "Every system, tuned to the nominal building, on buildings whose first mode is the nominal one's times "
            f"{ratios or 'each ratio'} (the paper's device held rigid; storey stiffness scaled, damping ratios "
            f"kept), at the {facts.get('reference_level', 'reference')} level: the median over the held-out "
            "motions of the ratio to each building's own no-TMD response, the 5th-floor RMS displacement (left) "
            "and the largest peak inter-storey drift (right).",
            "detuning",
        ),
    )

    doc.heading("Each seed")
    doc.paragraph(
        "Each seed's own search and the design it would have chosen on its own (the knee of its own front, on the "
        "design motions), beside the chosen design of the pooled fronts. The spread of the seeds' held-out values "
        "is the verdict's seed scatter."
    )
    seeds = seeds_tables(files)
    doc.table(seeds["outcome"], digits=4)
    doc.table(seeds["variables"], digits=4)

    doc.heading("Resonance maps")
    doc.figure(
        lambda: maps_figure(files, figures / "resonance_maps.png"),
        _caption(
            "The resonance (absolute reading) against the current, one line per base amplitude: "
            + ("the chosen design beside the paper's device" if files.chosen is not None else "the paper's device")
            + "; dashed, the nominal building's first mode with the paper's device held rigid.",
            "resonance_maps",
        ),
    )

    doc.heading("Floor profiles")
    factor = profile_factor(files.verification)
    at = "no verification rows" if factor is None else f"at the scale factor {factor:g}"
    if factor is not None and not math.isclose(factor, 1.0):
        at += " (the verification has no factor 1.0: the nearest)"
    doc.figure(
        lambda: profiles_figure(files, figures / "floor_profiles.png"),
        _caption(
            f"Per floor of the nominal building, the median over the held-out motions {at} of the peak "
            "displacement, the peak absolute acceleration and the peak inter-storey drift ratio, for every system "
            "and the no-TMD building.",
            "floor_profiles",
        ),
    )

    doc.heading("Fragility")
    curves = fragility(files.verification, threshold)
    doc.figure(
        lambda: fragility_figure(curves, threshold, figures / "fragility.png"),
        _caption(
            f"Fragility-style curves in the nominal building: per system, the share of held-out motions whose "
            f"largest peak inter-storey drift ratio over the floors exceeds {threshold:g}, against the scaled PGA "
            "(the median over the motions at each scale factor).",
            "fragility",
        ),
    )

    doc.heading("The paper's choices")
    paper = paper_row(files)
    marks = f" (the paper's {paper['current_a']:g} A and {paper['k_t']:g} N m/rad dashed)" if paper is not None else ""
    doc.figure(
        lambda: paper_choices_figure(files, figures / "paper_choices.png"),
        _caption(
            "The paper's device on the held-out motions with its passive current varied (left) and its spring "
            f"varied (right){marks}: each objective (aggregated over the cells); dotted, the chosen design on the "
            "same motions.",
            "paper_choices",
        ),
    )


def _practice_figures(doc: Document, files: DesignFiles, figures: Path) -> None:
    """The building's frequency responses, the objectives against the mass ratio and the real records."""
    facts = files.facts
    doc.heading("Frequency responses")
    doc.paragraph(peaks_sentence(files))
    linearised = linearisation_sentence(files)
    if linearised:
        doc.paragraph(linearised)
    doc.figure(
        lambda: frequency_figure(files, figures / "frequency_responses.png"),
        _caption(
            "The nominal building's frequency response from the ground acceleration to its 5th floor's displacement "
            "(relative to the ground; times (2 pi f)^2 it is the displacement transmissibility), log-log, one panel "
            "per compared system and in each one line per linear model: without a TMD (dashed, the paper's device "
            "held rigid), with the system's damper locked (dotted) and with its MR device equivalent-linear at its "
            "median held-out stroke (solid); a passive TMD, its damper locked, has its locked model alone, solid; each "
            "peak a dot.",
            "frequency_responses",
        ),
    )
    doc.heading("Against the mass ratio")
    doc.figure(
        lambda: mass_ratio_figure(files, figures / "mass_ratio.png"),
        _caption(
            "Each objective on the design motions, aggregated over the cells, against the mass ratio mu (the "
            "pendulum over the first-mode modal mass of the nominal building without it; mass_ratio.csv): "
            "Warburton's closed-form TMD at six masses across the search's bounds, joined; in each bin of mass "
            "around them the search's best feasible MR candidate by the first objective, marked by its controller; "
            "the chosen design (star) and the best passive TMD of its mass, found by the same search (comparators.csv)"
            + ("" if facts.get("chosen_mass_ratio") is not None else "; no chosen design to mark")
            + "; 1 dotted is no change.",
            "mass_ratio",
        ),
    )
    doc.heading("The paper's records")
    doc.paragraph(records_sentence(files))
    table = records_table(files)
    if not table.empty:
        doc.table(table)

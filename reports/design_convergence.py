"""The design report's searches in words: what the MR and the baseline searches asked and on which motions, whether
each seed converged (convergence.csv, the stopping rule of design_facts.json) and how far apart the seeds' last
hypervolumes lie (``statistics.seed_spread``).
"""

from __future__ import annotations

from mrptmd.validation.ensemble import statistics

from .design_figures import convergence_lines, seed_outcome
from .design_files import DesignFiles
from .design_labels import number, plural
from .design_practice import asked_sentence


def search_paragraph(files: DesignFiles) -> str:
    """The searches as they stand in OUT (every evaluation kept), not what the last invocation had to run."""
    f, search = files.facts, files.search
    lines = convergence_lines(files)
    design, baseline = (search[search["search"] == name] for name in ("design", "baseline"))
    generations = "; ".join(f"seed {seed} ran {g}" for seed, g, _ in lines.get("design", []))
    text = (
        f"The MR search of {f.get('config', '?')}: NSGA-II over the damper's design and its controller "
        f"({', '.join(f.get('controllers', [])) or '?'}), population {f.get('population', '?')}, up to "
        f"{f.get('generations', '?')} generations per seed ({generations or 'no seed recorded'})."
    )
    if "baseline" in lines:
        runs = "; ".join(f"seed {seed} ran {g}" for seed, g, _ in lines["baseline"])
        mass = number(files.chosen["m_p"], 3) if files.chosen else "?"
        text += (
            f" The baseline search, the best passive pendulum TMD of the chosen design's {mass} kg (its spring k_t, "
            f"viscous damper c_GB and length searched, the MR damper locked), the same objectives, motions and "
            f"cells: {runs} generations."
        )
    distinct = int(search["key"].nunique()) if len(search) else 0
    text += (
        f" Together they asked {plural(len(search), 'candidate')} ({len(design)} MR, {len(baseline)} baseline), "
        f"{distinct} distinct, each evaluated on the design motions in every cell and kept in "
        f"{files.out / 'evaluations'} (where a search run again finds them): "
        f"{number(f.get('search_evaluation_seconds'), 3)} s of worker time when they ran; {f.get('failed', 0)} of "
        "the MR search's failed."
    )
    motions = f.get("motions", {})
    text += (
        f" Motions: {motions.get('design', '?')} design motions (the only ones the searches and the choice see) and "
        f"{motions.get('held_out', '?')} held-out motions (which judge the fronts and the comparators, never "
        f"choose), site {', '.join(f.get('sites', [])) or '?'}"
        + (f", records {f['records']}" if f.get("records") else "")
        + "."
    )
    return text


def convergence_sentence(files: DesignFiles, with_asked: bool = True) -> str:
    """Whether each search's seeds converged, plainly ("not converged" where one stopped at its cap); with the
    controllers asked per generation unless ``with_asked`` is False (the summary's short form)."""
    lines = convergence_lines(files)
    rule = files.facts.get("stopping_rule") or {}
    if not lines:
        return "Convergence: convergence.csv has no generations."
    parts = []
    for search, seeds in lines.items():
        what = "The MR search" if search == "design" else "The baseline search"
        outcomes = "; ".join(f"seed {seed} {seed_outcome(g, c)}" for seed, g, c in seeds)
        parts.append(f"{what}: {outcomes}.")
    every = all(c for seeds in lines.values() for _, _, c in seeds)
    none = not any(c for seeds in lines.values() for _, _, c in seeds)
    verdict = (
        "Every search converged."
        if every
        else "No search converged: a longer run (more generations) may still find better designs."
        if none
        else "Not every search converged: those that did not may still find better designs with more generations."
    )
    how = (
        f"the hypervolume of the feasible front grew by less than {number(rule.get('tolerance'), 3)} of itself over "
        f"the last {rule.get('patience', '?')} generations, after at least {rule.get('min_generations', '?')}"
    )
    asked = asked_sentence(files) if with_asked else ""
    spread = seed_spread_sentence(files)
    return (
        f"Convergence (the stopping rule: {how}). "
        + " ".join(parts)
        + " "
        + verdict
        + (f" {spread}" if spread else "")
        + (f" {asked}" if asked else "")
    )


def seed_spread_sentence(files: DesignFiles) -> str:
    """The seeds' last hypervolumes side by side; where they lie far apart, what the stopping rule does not say."""
    spreads = statistics.seed_spread(files.convergence)
    if spreads.empty:
        return ""
    parts = [
        f"{'the MR search' if row.search == 'design' else 'the baseline'} {number(row.lowest, 3)}-"
        f"{number(row.highest, 3)} (the lowest {100 * row.gap:.0f} % below)"
        for row in spreads.itertuples()
    ]
    text = "The seeds' last hypervolumes: " + "; ".join(parts) + "."
    if spreads["apart"].any():
        text += (
            f" Seeds more than {100 * statistics.SEED_GAP:.0f} % apart: a seed's stopping rule says that it stopped "
            "improving, not that it reached another seed's front; the choice is made on every seed's front together, "
            "and more seeds or a larger population is the check of whether a better front exists."
        )
    return text

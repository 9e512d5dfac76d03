"""The design report's verdict, in a sentence and in tables: where the MR design is better than, worse than or
equivalent to the passive TMD it was judged against, cell by cell, as design_facts.json's "verdict" (and its
"verdict_passive" and "verdict_closed_form") has it, with the rule by which it was found. Every number is the
facts'; only its writing (signs, intervals in words) is here.
"""

from __future__ import annotations

import math

import pandas as pd

from .design_files import DesignFiles
from .design_labels import listed, plural, short_system, spec_words, system_label

FINDING_WORDS = {
    "better": "better",
    "worse": "worse",
    "equivalent": "equivalent",
    "no difference beyond the scatter": "no difference",
}
LISTED_CELLS = 3  # a verdict sentence names at most this many cells of a finding per objective, else counts them
# The verdict the summary leads with: against the stronger passive TMD of each cell, else the searched one's.
HEADLINE_VERDICTS = ("verdict_passive", "verdict")


def held_out_count(files: DesignFiles):
    return files.facts.get("motions", {}).get("held_out", "the")


def _cell_place(cell: dict) -> str:
    return f"the {cell['level']} level in the {cell['scenario']} building"


def headline_key(files: DesignFiles) -> str:
    return next((k for k in HEADLINE_VERDICTS if (files.facts.get(k) or {}).get("objectives")), "verdict")


def verdict_sentence(files: DesignFiles, key: str = "verdict") -> str:
    """The verdict of design_facts.json's ``key`` in one sentence: where the MR design is better or worse than the
    system it was judged against, beyond the scatter of the motions and the seeds."""
    verdict = files.facts.get(key)
    if not verdict:
        if files.chosen is None:
            return "No verdict: the search found no feasible design, so there is no MR design to judge."
        return "No verdict: design_facts.json holds none."
    against = system_label(verdict["against"]) if verdict.get("against") else "a passive TMD"
    objectives = verdict.get("objectives") or []
    if not objectives:
        return f"No verdict against {against}: {verdict.get('summary', 'none given')}."
    cells = [(o["spec"], c) for o in objectives for c in o["cells"]]

    margin = verdict.get("equivalence_margin_pp")

    def place(cell: dict, finding: str) -> str:
        """A cell in words; a better or worse one with its difference, said small where the margin holds it."""
        if finding == "equivalent" or cell.get("difference_pp") is None:
            return _cell_place(cell)
        small = margin is not None and abs(cell["difference_pp"]) < margin
        return f"{_cell_place(cell)} ({cell['difference_pp']:+.1f} points{', inside the margin' if small else ''})"

    def where(finding: str) -> list[str]:
        """Per objective, the cells of a finding: 'the median ... at the design level in the nominal building', or
        how many of its cells where they are more than a sentence can list (the table names them)."""
        out = []
        for objective in objectives:
            places = [place(c, finding) for c in objective["cells"] if c["finding"] == finding]
            words = spec_words(objective["spec"])
            if len(places) > LISTED_CELLS:
                out.append(f"the {words} in {len(places)} of its {len(objective['cells'])} cells")
            elif places:
                out.append(f"the {words} at {listed(places)}")
        return out

    better, worse, equivalent = where("better"), where("worse"), where("equivalent")
    rest = sum(c["finding"] not in ("better", "worse", "equivalent") for _, c in cells)
    alike = (
        f"; equivalent (within +-{margin:g} points, the seed scatter too) in {', and in '.join(equivalent)}"
        if equivalent and margin is not None
        else ""
    )
    head = (
        f"Verdict against the {against}, on the {held_out_count(files)} held-out motions, in "
        f"{plural(len(cells), 'objective-cell')} ({plural(len(objectives), 'objective')} x "
        f"{plural(len(objectives[0]['cells']), 'level-building cell')})"
    )
    if not better and not worse:
        return (
            f"{head}: the MR design is neither better nor worse beyond the scatter of the motions and the seeds in "
            f"any of them{alike}."
        )
    found = [
        f"better beyond the scatter in {', and in '.join(better)}" if better else "better nowhere",
        f"worse beyond the scatter in {', and in '.join(worse)}" if worse else "worse nowhere",
    ]
    same = f"; no difference beyond the scatter in the other {rest}" if rest else ""
    return f"{head}: the MR design is {'; '.join(found)}{alike}{same}."


def verdict_rule(files: DesignFiles) -> str:
    verdict = files.facts.get("verdict") or {}
    confidence = 100 * float(verdict.get("confidence", 0.9))
    return (
        "How the verdict is found: per objective and cell, the difference of the two reductions over no TMD in "
        "percentage points (positive: the MR design reduces more), with a paired bootstrap interval "
        f"({confidence:.0f} %, {verdict.get('resamples', '?')} resamples of the held-out motions, the same motions "
        "for both systems). A cell is better or worse only where the interval excludes zero and the difference "
        "exceeds the seed scatter (the spread of the seeds' own choices on the held-out motions, in that cell). It is "
        "equivalent where the interval and the seed scatter both lie within "
        f"+-{verdict.get('equivalence_margin_pp', 2):g} points (equivalence_margin: two one-sided tests at "
        f"{(100 - confidence) / 2:g} % each); else there is no difference beyond the scatter, which is not the same as "
        "none. The stronger passive TMD is, in each objective and cell, whichever of the searched and the closed-form "
        "TMD reduces more on the held-out motions, except that the MR design is better only where it is better than "
        "both; as the choice is made on the same motions, its worse and equivalent cells lean towards the passive TMD."
    )


def verdict_table(files: DesignFiles, key: str = "verdict") -> pd.DataFrame:
    verdict = files.facts.get(key) or {}
    confidence = 100 * float(verdict.get("confidence", math.nan))
    rows = []
    for objective in verdict.get("objectives") or []:
        for cell in objective["cells"]:
            rows.append(
                {
                    "objective": spec_words(objective["spec"]),
                    "level": cell["level"],
                    "building": cell["scenario"],
                    **({"against": short_system(cell["against"])} if "against" in cell else {}),
                    "MR design's reduction [%]": cell["ours_reduction_pct"],
                    "its reduction [%]": cell["theirs_reduction_pct"],
                    "difference [points]": cell["difference_pp"],
                    f"{confidence:.0f} % interval [points]": _interval_words(cell),
                    "seed scatter [points]": cell.get("seed_scatter_pp", objective["seed_scatter_pp"]),
                    "finding": FINDING_WORDS.get(cell["finding"], cell["finding"]),
                }
            )
    return pd.DataFrame(rows)


def verdict_grid(files: DesignFiles, key: str) -> pd.DataFrame:
    """The verdict at a glance: a row per level and building, a column per objective holding the difference
    [points] with its interval and the finding (and which passive TMD it was judged against, where that varies by
    cell); every number is the facts' (``verdict_table`` has each in its own column)."""
    verdict = files.facts.get(key) or {}
    rows: dict[tuple[str, str], dict] = {}
    for objective in verdict.get("objectives") or []:
        for cell in objective["cells"]:
            row = rows.setdefault(
                (cell["level"], cell["scenario"]), {"level": cell["level"], "building": cell["scenario"]}
            )
            against = f", against the {short_system(cell['against'])}" if "against" in cell else ""
            row[f"{spec_words(objective['spec'])}: MR minus passive [points]"] = (
                f"{_signed(cell['difference_pp'])} ({_interval_words(cell)}): "
                f"{FINDING_WORDS.get(cell['finding'], cell['finding'])}{against}"
            )
    return pd.DataFrame(list(rows.values()))


def _signed(value) -> str:
    """A difference in points with its sign; "n/a" where a system failed (the facts hold null for NaN)."""
    return f"{value:+.1f}" if value is not None and math.isfinite(value) else "n/a"


def _interval_words(cell: dict) -> str:
    low, high = cell.get("interval_pp") or (None, None)
    return f"{_signed(low)} to {_signed(high)}" if _signed(low) != "n/a" and _signed(high) != "n/a" else "n/a"

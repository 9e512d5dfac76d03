"""The report of a design search (``mrptmd design``): OUT/report/index.html and report.md, figures in
OUT/report/figures.

Reads only the files the search leaves in OUT (``validation.design.run`` lists them): search.csv, pareto.csv,
comparators.csv, paper_choices.csv, verification.parquet, maps.csv, design_facts.json and, when the search chose a
design, chosen.toml. It imports none of the design code (import-linter forbids it): what an objective means comes
from design_facts.json's "objectives", which constraints and bounds hold the chosen design back from its
"chosen_active" and "front_activity". What is computed here are statistics of the files' numbers: medians over
motions, shares of motions, and reductions 100 (1 - ratio) % of the ratios to the no-TMD building.

A search with no feasible design (an empty pareto.csv, no chosen.toml, no "chosen" in the facts) gets a report
that says so and draws what there is: every candidate asked, the paper's device and the passive TMD.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.errors import InputError, MissingInputError  # noqa: E402
from mrptmd.validation.published.layout import reduction_pct  # noqa: E402

from .document import Document  # noqa: E402
from .figures import _save  # noqa: E402

# The files a finished search leaves and the columns this report reads of each.
FILES = {
    "design_facts.json": (),
    "search.csv": ("generation", "controller", "feasible", "status", "reason", "key"),
    "pareto.csv": ("member", "chosen", "controller", "key"),
    "comparators.csv": ("system", "set", "status", "controller"),
    "paper_choices.csv": ("sweep", "value", "controller", "status"),
    "verification.parquet": ("system", "factor", "motion", "pga_g", "quantity", "floor", "value"),
    "maps.csv": ("system", "current_A", "amplitude_mm", "definition", "resonance_hz"),
}
CHOSEN = "chosen design"
NO_TMD = "no TMD"
PAPER_MAP = "paper device"
# The ratio quantities (to the no-TMD building's response to the same motion) whose reductions the summary gives,
# in its order; their names are the search's (validation.design.metrics), these are only their labels.
RATIOS = {
    "rms_disp_top": "5th-floor RMS displacement",
    "peak_drift": "largest peak inter-storey drift ratio",
    "peak_acc": "largest peak floor acceleration",
    "peak_disp_top": "5th-floor peak displacement",
    "rms_acc_top": "5th-floor RMS acceleration",
}
OTHER_QUANTITIES = {"pendulum_angle_deg": "pendulum angle (the stroke) [deg]", "peak_current_a": "damper current [A]"}
STATISTIC_WORDS = {"p50": "median", "p90": "90th percentile", "max": "largest", "mean": "mean"}
VARIABLES = {  # the search's variables (pareto.csv, comparators.csv), labelled
    "controller": "controller",
    "m_p": "pendulum mass [kg]",
    "l_p": "pendulum length [m]",
    "k_t": "torsional spring [N m/rad]",
    "r_i": "inner drum radius [m]",
    "w_i": "inner drum length [m]",
    "r_o": "outer drum radius [m]",
    "w_o": "outer drum length [m]",
    "N_S": "sun gear teeth",
    "N_R": "ring gear teeth",
    "current_a": "current (passive) or current ceiling [A]",
}
PROFILES = {  # verification.parquet's floor profiles (floor >= 1)
    "peak_disp_mm": "peak floor displacement [mm]",
    "peak_acc_g": "peak absolute floor acceleration [g]",
    "peak_drift_ratio": "peak inter-storey drift ratio [-]",
}
TUNING = {
    "mu": "mass ratio: the pendulum over the building's first-mode modal mass [-]",
    "f_1_hz": "the building's first mode, without the pendulum [Hz]",
    "f_tmd_hz": "the passive TMD's frequency (locked pendulum on its spring) [Hz]",
    "zeta_tmd": "the passive TMD's damping ratio [-]",
}
FIGURES = ("front", "resonance_maps", "floor_profiles", "fragility", "paper_choices", "convergence")
PERCENT = "{:.1f} %"  # how the report writes a reduction


@dataclass
class DesignFiles:
    """What a design search left in OUT, read."""

    out: Path
    facts: dict
    search: pd.DataFrame
    pareto: pd.DataFrame
    comparators: pd.DataFrame
    paper_choices: pd.DataFrame
    verification: pd.DataFrame
    maps: pd.DataFrame
    chosen_toml: str | None

    @property
    def objectives(self) -> list[str]:
        return list(self.facts.get("objectives", {}))

    @property
    def chosen(self) -> dict | None:
        return self.facts.get("chosen")


def _how_to_make(out: Path) -> str:
    return f"run `mrptmd design --config FILE --out {out}` first (the report reads the files a search writes)"


def _read_one(path: Path, columns: tuple[str, ...]):
    try:
        if path.suffix == ".json":
            return json.loads(path.read_text())
        if path.suffix == ".parquet":
            frame = pd.read_parquet(path)
        else:
            try:
                frame = pd.read_csv(path)
            except pd.errors.EmptyDataError:  # a table of no rows (an empty front) is written as one blank line
                return pd.DataFrame(columns=list(columns))
    except (ValueError, OSError, UnicodeDecodeError) as err:  # JSON, CSV and Parquet errors are ValueErrors
        raise InputError(f"{path}: cannot be read as the design search's {path.name} ({err})") from None
    missing = [c for c in columns if c not in frame.columns]
    if missing and len(frame):
        raise InputError(
            f"{path}: no column {', '.join(missing)}: not a file of this version of `mrptmd design` "
            f"({_how_to_make(path.parent)})"
        )
    return frame


def read_design(out: Path) -> DesignFiles:
    """OUT's files, or an ``InputError`` naming the missing or unreadable ones."""
    out = Path(out)
    if not out.is_dir():
        raise MissingInputError(f"{out}: no such folder, so no design search to report: {_how_to_make(out)}")
    missing = [name for name in FILES if not (out / name).is_file()]
    if missing:
        names = ", ".join(str(out / name) for name in missing)
        raise MissingInputError(f"{names} {'is' if len(missing) == 1 else 'are'} missing: {_how_to_make(out)}")
    read = {name: _read_one(out / name, columns) for name, columns in FILES.items()}
    if not isinstance(read["design_facts.json"], dict):
        raise InputError(f"{out / 'design_facts.json'}: not the design search's facts (a JSON object)")
    toml_path = out / "chosen.toml"
    chosen_toml = toml_path.read_text() if toml_path.is_file() else None
    if chosen_toml is not None:
        try:
            tomllib.loads(chosen_toml)
        except tomllib.TOMLDecodeError as err:
            raise InputError(f"{toml_path}: not a parameter file ({err})") from None
    return DesignFiles(
        out,
        read["design_facts.json"],
        read["search.csv"],
        read["pareto.csv"],
        read["comparators.csv"],
        read["paper_choices.csv"],
        read["verification.parquet"],
        read["maps.csv"],
        chosen_toml,
    )


# ----------------------------------------------------------------------------------------------------- wording


def _number(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def reduction_text(ratio) -> str:
    """A ratio to the no-TMD building as the report writes its reduction: 100 (1 - ratio) in %, one decimal."""
    if ratio is None or not np.isfinite(ratio):
        return "n/a"
    return PERCENT.format(reduction_pct(1.0, float(ratio)))


def describe(spec: str, facts: dict) -> str:
    """What a spec ('p90:peak_drift') means: the facts' description of an objective, else from its parts."""
    if spec in facts.get("objectives", {}):
        return facts["objectives"][spec]
    statistic, _, quantity = spec.partition(":")
    if quantity in RATIOS:
        return f"{STATISTIC_WORDS.get(statistic, statistic)} {RATIOS[quantity]} over no TMD"
    if quantity:
        return (
            f"{STATISTIC_WORDS.get(statistic, statistic)} {OTHER_QUANTITIES.get(quantity, quantity.replace('_', ' '))}"
        )
    return spec.replace("_", " ")


def _is_ratio(spec: str) -> bool:
    return spec.partition(":")[2] in RATIOS


def _system_label(name: str) -> str:
    return name.replace("paper device, ", "paper's device, ")


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _design_line(design: dict) -> str:
    """A design's controller and variables in one line."""
    parts = [f"{design.get('controller', '?')} controller"]
    units = {"m_p": "kg", "l_p": "m", "k_t": "N m/rad", "r_i": "m", "w_i": "m", "r_o": "m", "w_o": "m"}
    for name, unit in units.items():
        if name in design and design[name] is not None:
            parts.append(f"{name} = {_number(design[name], 4)} {unit}")
    if "N_S" in design and "N_R" in design:
        parts.append(f"gear {int(design['N_S'])}/{int(design['N_R'])} teeth (sun/ring)")
    if design.get("current_a") is not None:
        word = "current" if design.get("controller") == "passive" else "current ceiling"
        parts.append(f"{word} {_number(design['current_a'], 3)} A")
    return ", ".join(parts)


def _search_masks(search: pd.DataFrame) -> tuple[pd.Series, pd.Series, pd.Series]:
    """search.csv's rows that are feasible, infeasible (evaluated, a constraint broken) and failed."""
    ok = search["status"] == "ok"
    feasible = ok & search["feasible"].astype(str).str.lower().eq("true")
    return feasible, ok & ~feasible, ~ok


def _counts(files: DesignFiles) -> dict[str, int]:
    if files.search.empty:
        return {"feasible": 0, "infeasible": 0, "failed": 0}
    masks = _search_masks(files.search)
    return {name: int(mask.sum()) for name, mask in zip(("feasible", "infeasible", "failed"), masks, strict=True)}


def searched_paragraph(files: DesignFiles) -> str:
    f = files.facts
    varied = [
        name
        for name in VARIABLES
        if name in files.search.columns and files.search[name].dropna().astype(str).nunique() > 1
    ]
    motions = f.get("motions", {})
    text = (
        f"The search of {f.get('config', '?')}: NSGA-II over the damper's design and its controller "
        f"({', '.join(f.get('controllers', [])) or '?'}), population {f.get('population', '?')} for "
        f"{f.get('generations', '?')} generations (seed {f.get('seed', '?')}). It asked "
        f"{_plural(int(f.get('asked', len(files.search))), 'candidate')} ({f.get('unique', '?')} distinct); "
        f"{f.get('evaluations_run', '?')} evaluations were run in all (the search's, then the front, the "
        f"comparators and the paper's choices on the held-out motions) and {f.get('evaluations_stored', '?')} "
        f"answered from the store; {f.get('failed', 0)} of the search's failed; {_number(f.get('seconds'), 3)} s."
    )
    if varied:
        text += f" Varied: {', '.join(varied)}."
    text += (
        f" Motions: {motions.get('design', '?')} design motions (the only ones the search and the choice see) and "
        f"{motions.get('held_out', '?')} held-out motions (which judge the front and the comparators, never choose), "
        f"site {', '.join(f.get('sites', [])) or '?'}"
        + (f", records {f['records']}" if f.get("records") else "")
        + f"; the building's first mode (no TMD) {_number(f.get('building_first_mode_hz'), 4)} Hz."
    )
    return text


def objectives_paragraph(files: DesignFiles) -> str:
    f = files.facts
    objectives = "; ".join(f"{spec} ({describe(spec, f)})" for spec in files.objectives) or "none recorded"
    constraints = [f"{spec} <= {_number(limit, 4)}" for spec, limit in f.get("constraints", {}).items()]
    constraints.append("the coil's room between the drums (the geometry)")
    return (
        f"Objectives, each minimised: {objectives}. A ratio is to the same motion through the no-TMD building (the "
        f"paper's device held rigid), so 1 is no change and below 1 a reduction. Constraints: {'; '.join(constraints)}."
    )


def front_paragraph(files: DesignFiles) -> str:
    f, counts = files.facts, _counts(files)
    front = int(f.get("front_size", len(files.pareto)))
    tally = (
        f"{counts['feasible']} of the candidates asked were feasible, {counts['infeasible']} infeasible and "
        f"{counts['failed']} failed"
    )
    if front == 0 or files.chosen is None:
        return (
            f"No feasible design: {tally}, so there is no front, no chosen design and no chosen.toml. The figures "
            "below draw what the search has: every candidate asked, the paper's device and the passive TMD."
        )
    how = (
        "the knee: the member nearest the ideal point, each objective scaled to [0, 1] over the front"
        if f.get("choose") == "knee"
        else f"the lowest {f.get('choose')}"
    )
    text = (
        f"The front: {_plural(front, 'feasible non-dominated design')} ({tally}). The chosen design is {how}, on the "
        f"design motions only. It is: {_design_line(files.chosen)}; its parameter file is chosen.toml "
        "(`mrptmd seismic --params chosen.toml`)."
    )
    return text + still_current(files)


def still_current(files: DesignFiles) -> str:
    """A semi-active design whose controller never moves its current is a passive damper: say so."""
    if files.chosen is None or files.chosen.get("controller") == "passive":
        return ""
    rows = files.comparators[
        (files.comparators["system"] == "chosen design") & (files.comparators["set"] == "held_out")
    ]
    if rows.empty or "max:current_range_a" not in rows.columns or not np.isfinite(rows["max:current_range_a"].iloc[0]):
        return ""
    spread = float(rows["max:current_range_a"].iloc[0])
    if spread == 0:
        return (
            " Its controller never moves the current on any held-out motion (it stays at its starting current, at "
            f"most the {_number(files.chosen['current_a'], 3)} A ceiling): it is in effect a passive damper."
        )
    return f" Its current moves over up to {_number(spread, 3)} A on a held-out motion."


def reductions(files: DesignFiles, set_name: str = "held_out") -> pd.DataFrame:
    """Per system and ratio quantity on a set: the median and 90th-percentile reductions of comparators.csv, as the
    report writes them (``reduction_text``), beside the ratios they come from."""
    table = files.comparators[files.comparators["set"] == set_name]
    rows = []
    for quantity, label in RATIOS.items():
        median, p90 = f"p50:{quantity}", f"p90:{quantity}"
        if median not in table.columns or p90 not in table.columns:
            continue
        for _, row in table.iterrows():
            rows.append(
                {
                    "quantity": label,
                    "system": _system_label(row["system"]),
                    "median reduction": reduction_text(row[median]),
                    "90th-percentile reduction": reduction_text(row[p90]),
                    "median ratio": float(row[median]),
                    "90th-percentile ratio": float(row[p90]),
                }
            )
    return pd.DataFrame(rows)


def held_out_paragraphs(files: DesignFiles) -> list[str]:
    """The chosen design (when there is one) against the paper's device and the passive TMD on the held-out motions."""
    held = files.comparators[files.comparators["set"] == "held_out"]
    if held.empty:
        return ["comparators.csv has no held-out rows: nothing to compare on the held-out motions."]
    quantities = [q for q in RATIOS if f"p50:{q}" in held.columns and f"p90:{q}" in held.columns]
    n = files.facts.get("motions", {}).get("held_out", "the")
    lines = []
    for quantity in quantities:
        parts = []
        for _, row in held.iterrows():
            status = "" if row["status"] == "ok" else f" ({row['status']})"
            parts.append(
                f"{_system_label(row['system'])} {reduction_text(row[f'p50:{quantity}'])} / "
                f"{reduction_text(row[f'p90:{quantity}'])}{status}"
            )
        lines.append(f"{RATIOS[quantity][0].upper()}{RATIOS[quantity][1:]}: " + "; ".join(parts) + ".")
    out = [
        f"On the {n} held-out motions, the reductions 100 (1 - ratio) % of the ratio to the no-TMD building, as "
        "median / 90th percentile (from the median ratio and from the 90th-percentile ratio, the reduction that 9 "
        "in 10 motions reach at least; negative: the response grows). " + " ".join(lines)
    ]
    chosen = held[held["system"] == CHOSEN]
    if not chosen.empty and quantities:
        chosen = chosen.iloc[0]
        verdicts = []
        for _, row in held[held["system"] != CHOSEN].iterrows():
            better = total = 0
            for quantity in quantities:
                for statistic in ("p50", "p90"):
                    spec = f"{statistic}:{quantity}"
                    if np.isfinite(chosen[spec]) and np.isfinite(row[spec]):
                        total += 1
                        better += bool(chosen[spec] < row[spec])
            verdicts.append(f"{better} of {total} against the {_system_label(row['system'])}")
        out.append(
            "Of these medians and 90th percentiles, the chosen design's reduction is the larger in "
            + "; ".join(verdicts)
            + "."
        )
    return out


def _constraint_text(item: dict) -> str:
    if "value_m" in item:
        return f"{item['constraint']} (gap {_number(1000 * item['value_m'], 3)} mm)"
    return f"{item['constraint']} <= {_number(item.get('limit'), 4)} (value {_number(item.get('value'), 4)})"


def activity_paragraph(files: DesignFiles) -> str:
    f = files.facts
    text = ""
    if files.chosen is not None:
        active = f.get("chosen_active", {})
        items = [_constraint_text(c) for c in active.get("constraints", [])]
        items += [
            f"{b['variable']} at its {b['bound']} bound {_number(b.get('limit'), 4)} "
            f"(value {_number(b.get('value'), 4)})"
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
            f"{c['constraint']} <= {_number(c['limit'], 4)}: {_number(c['design'], 4)} on the design motions, "
            f"{_number(c['held_out'], 4)} on the held-out ones" + ("" if c["held_out_met"] else " (not met)")
            for c in held
        ]
        missed = sum(not c["held_out_met"] for c in held)
        verdict = f"{missed} of {len(held)} not met on the held-out motions" if missed else "all met on both sets"
        text += f" The chosen design's constraints ({verdict}): " + "; ".join(parts) + "."
    activity = f.get("front_activity", {})
    if activity:
        shares = "; ".join(f"{name} {100 * share:.0f} %" for name, share in activity.items())
        text += f" Share of the front each holds back: {shares}."
    elif files.chosen is not None:
        text += " None is active at any member of the front."
    return text.strip()


# ----------------------------------------------------------------------------------------------------- figures


SYSTEM_STYLES = {  # comparators by the start of their name: marker, colour
    "paper device, STFT": ("s", "C3"),
    "paper device, passive": ("D", "C1"),
    "passive TMD": ("^", "C2"),
}


def _style(name: str) -> tuple[str, str]:
    for start, style in SYSTEM_STYLES.items():
        if name.startswith(start):
            return style
    return ("v", "C5")


def _axis_label(spec: str, facts: dict) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(f"{spec}: {describe(spec, facts)}", 48))


def _no_tmd_lines(ax, x_spec: str | None, y_spec: str | None) -> None:
    if x_spec and _is_ratio(x_spec):
        ax.axvline(1.0, color="grey", lw=0.8, ls=":")
    if y_spec and _is_ratio(y_spec):
        ax.axhline(1.0, color="grey", lw=0.8, ls=":")


def _comparator_points(ax, table: pd.DataFrame, x, y) -> None:
    for _, row in table[table["system"] != CHOSEN].iterrows():
        marker, colour = _style(row["system"])
        ax.plot(x(row), y(row), marker, color=colour, ms=8, mec="k", label=_system_label(row["system"]))


def _front_two(files: DesignFiles, axes) -> None:
    o1, o2 = files.objectives[:2]
    search, pareto, facts = files.search, files.pareto, files.facts
    left, right = axes
    if not search.empty:
        feasible, infeasible, failed = _search_masks(search)
        left.plot(search.loc[feasible, o1], search.loc[feasible, o2], "o", color="0.55", ms=4, label="feasible")
        left.plot(search.loc[infeasible, o1], search.loc[infeasible, o2], "x", color="C1", ms=5, label="infeasible")
        # a failed evaluation has no objective values: counted in the legend, not placed
        left.plot([], [], "+", color="C3", label=f"failed: {int(failed.sum())} (no values to place)")
    for ax, prefix, set_name in ((left, "design", "design"), (right, "held_out", "held_out")):
        if not pareto.empty:
            # joined on the design motions (where it is a front); on the held-out ones the same members, unjoined
            members = pareto.sort_values(f"design {o1}")
            ax.plot(
                members[f"{prefix} {o1}"],
                members[f"{prefix} {o2}"],
                "o-" if prefix == "design" else "o",
                color="C0",
                ms=6,
                lw=1,
                label=f"front ({len(pareto)} members, numbered)",
            )
            for _, member in members.iterrows():
                ax.annotate(
                    str(int(member["member"])),
                    (member[f"{prefix} {o1}"], member[f"{prefix} {o2}"]),
                    xytext=(4, 4),
                    textcoords="offset points",
                    fontsize=7,
                    color="C0",
                )
            chosen = pareto[pareto["chosen"].astype(str).str.lower() == "true"]
            ax.plot(chosen[f"{prefix} {o1}"], chosen[f"{prefix} {o2}"], "*", color="gold", mec="k", ms=16, label=CHOSEN)
        table = files.comparators[files.comparators["set"] == set_name]
        _comparator_points(ax, table, lambda r: r[o1], lambda r: r[o2])
        _no_tmd_lines(ax, o1, o2)
        ax.set(xlabel=_axis_label(o1, facts), ylabel=_axis_label(o2, facts))
        ax.grid(alpha=0.3)
    left.set_title("design motions: every candidate asked", fontsize=10)
    right.set_title(
        "held-out motions: the same front members"
        if not pareto.empty
        else "held-out motions: the comparators (no front)",
        fontsize=10,
    )


def _front_one(files: DesignFiles, axes) -> None:
    (o1,) = files.objectives[:1]
    search, pareto, facts = files.search, files.pareto, files.facts
    left, right = axes
    if not search.empty:
        feasible, infeasible, failed = _search_masks(search)
        left.plot(
            search.loc[feasible, "generation"], search.loc[feasible, o1], "o", color="0.55", ms=4, label="feasible"
        )
        left.plot(
            search.loc[infeasible, "generation"], search.loc[infeasible, o1], "x", color="C1", ms=5, label="infeasible"
        )
        left.plot([], [], "+", color="C3", label=f"failed: {int(failed.sum())} (no values to place)")
        first = search.drop_duplicates("key").set_index("key")["generation"]
        if not pareto.empty:
            generation = pareto["key"].map(first)
            left.plot(generation, pareto[f"design {o1}"], "o", color="C0", ms=7, label=f"front ({len(pareto)})")
            chosen = pareto["chosen"].astype(str).str.lower() == "true"
            left.plot(
                generation[chosen], pareto.loc[chosen, f"design {o1}"], "*", color="gold", mec="k", ms=16, label=CHOSEN
            )
    design = files.comparators[files.comparators["set"] == "design"]
    for _, row in design[design["system"] != CHOSEN].iterrows():
        marker, colour = _style(row["system"])
        left.axhline(row[o1], color=colour, lw=1, ls="--", label=_system_label(row["system"]))
    left.set(xlabel="generation", ylabel=_axis_label(o1, facts))
    left.set_title("design motions: every candidate asked", fontsize=10)
    # right: each front member and comparator on both sets, the diagonal where the two agree
    held = files.comparators[files.comparators["set"] == "held_out"].set_index("system")
    both = design[["system", o1]].merge(held[[o1]], left_on="system", right_index=True, suffixes=("", " held_out"))
    both = both.set_index("system")
    if not pareto.empty:
        right.plot(
            pareto[f"design {o1}"], pareto[f"held_out {o1}"], "o", color="C0", ms=7, label=f"front ({len(pareto)})"
        )
        chosen = pareto["chosen"].astype(str).str.lower() == "true"
        right.plot(
            pareto.loc[chosen, f"design {o1}"],
            pareto.loc[chosen, f"held_out {o1}"],
            "*",
            color="gold",
            mec="k",
            ms=16,
            label=CHOSEN,
        )
    for name, row in both.iterrows():
        if name != CHOSEN:
            marker, colour = _style(name)
            right.plot(row[o1], row[f"{o1} held_out"], marker, color=colour, ms=8, mec="k", label=_system_label(name))
    values = pd.concat([both[o1], both[f"{o1} held_out"]]).dropna()
    if not values.empty:
        span = [values.min(), values.max()]
        right.plot(span, span, "k:", lw=0.8, label="held-out = design")
    right.set(xlabel=f"{o1} on the design motions", ylabel=f"{o1} on the held-out motions")
    right.set_title("the same designs on the held-out motions", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)


def front_figure(files: DesignFiles, path: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    if len(files.objectives) >= 2:
        _front_two(files, axes)
    elif len(files.objectives) == 1:
        _front_one(files, axes)
    _legend_beside(axes)
    return _save(fig, path)


def maps_figure(files: DesignFiles, path: Path) -> Path:
    table = files.maps[files.maps["definition"] == "absolute"] if not files.maps.empty else files.maps
    systems = [s for s in (CHOSEN, PAPER_MAP) if s in set(table["system"])]
    fig, axes = plt.subplots(1, max(len(systems), 1), figsize=(5.6 * max(len(systems), 1) + 2, 4.2), sharey=True)
    axes = np.atleast_1d(axes)
    amplitudes = sorted(table["amplitude_mm"].unique()) if not table.empty else []
    first_mode = files.facts.get("building_first_mode_hz")
    for ax, system in zip(axes, systems, strict=False):
        rows = table[table["system"] == system]
        for k, amplitude in enumerate(amplitudes):
            curve = rows[rows["amplitude_mm"] == amplitude].sort_values("current_A")
            colour = plt.cm.plasma(k / max(len(amplitudes), 1))
            ax.plot(curve["current_A"], curve["resonance_hz"], "o-", ms=3, color=colour, label=f"{amplitude:g} mm")
        if first_mode:
            ax.axhline(first_mode, color="k", ls="--", lw=1, label=f"building's first mode {first_mode:.3g} Hz")
        if system == CHOSEN and files.chosen and files.chosen.get("current_a") is not None:
            word = "current" if files.chosen.get("controller") == "passive" else "current ceiling"
            ax.axvline(
                files.chosen["current_a"],
                color="C0",
                ls=":",
                label=f"the chosen design's {word}, {files.chosen['current_a']:.3g} A",
            )
        title = "the chosen design" if system == CHOSEN else "the paper's device"
        if system != CHOSEN and CHOSEN not in systems:
            title += " (no chosen design)"
        ax.set(xlabel="current I [A]", title=f"{title}, absolute reading")
        ax.grid(alpha=0.3)
    if not systems:
        axes[0].text(0.5, 0.5, "maps.csv has no absolute-reading rows", ha="center", transform=axes[0].transAxes)
    axes[0].set_ylabel("resonance frequency [Hz]")
    _legend_beside(axes, title="base amplitude")
    return _save(fig, path)


def _legend_beside(axes, **kwargs) -> None:
    """One legend of every panel's lines (each label once), outside the last panel."""
    handles = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if handles:
        np.ravel(axes)[-1].legend(
            handles.values(), handles.keys(), fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), **kwargs
        )


def _systems_order(names) -> list[str]:
    names = list(dict.fromkeys(names))
    return (
        [n for n in names if n == CHOSEN]
        + [n for n in names if n not in (CHOSEN, NO_TMD)]
        + ([NO_TMD] if NO_TMD in names else [])
    )


def _line_style(name: str) -> dict:
    if name == CHOSEN:
        return {"color": "C0", "marker": "*", "ms": 9, "lw": 2}
    if name == NO_TMD:
        return {"color": "k", "marker": "o", "ms": 4, "ls": "--", "lw": 1.2}
    marker, colour = _style(name)
    return {"color": colour, "marker": marker, "ms": 5, "lw": 1.2}


def profile_factor(verification: pd.DataFrame) -> float | None:
    """The scale the floor profiles are drawn at: 1.0 when the verification has it, else the nearest."""
    factors = np.sort(verification["factor"].unique()) if not verification.empty else np.array([])
    if factors.size == 0:
        return None
    return float(factors[np.argmin(np.abs(factors - 1.0))])


def floor_profiles(verification: pd.DataFrame) -> pd.DataFrame:
    """Median over the held-out motions at ``profile_factor`` of each floor quantity, per system and floor."""
    factor = profile_factor(verification)
    if factor is None:
        return pd.DataFrame(columns=["system", "quantity", "floor", "median", "motions"])
    rows = verification[
        np.isclose(verification["factor"], factor)
        & (verification["floor"] >= 1)
        & verification["quantity"].isin(list(PROFILES))
    ]
    grouped = rows.groupby(["system", "quantity", "floor"], sort=False)["value"]
    return pd.DataFrame({"median": grouped.median(), "motions": grouped.count()}).reset_index()


def profiles_figure(files: DesignFiles, path: Path) -> Path:
    table = floor_profiles(files.verification)
    fig, axes = plt.subplots(1, len(PROFILES), figsize=(13, 4.2), sharey=True)
    threshold = files.facts.get("drift_threshold")
    for ax, (quantity, label) in zip(axes, PROFILES.items(), strict=True):
        cells = table[table["quantity"] == quantity]
        for system in _systems_order(cells["system"]):
            line = cells[cells["system"] == system].sort_values("floor")
            ax.plot(line["median"], line["floor"], label=_system_label(system), **_line_style(system))
        if quantity == "peak_drift_ratio" and threshold:
            ax.axvline(threshold, color="C3", ls=":", lw=1, label=f"drift threshold {threshold:g}")
        ax.set(xlabel=f"median {label}")
        ax.grid(alpha=0.3)
    floors = sorted(table["floor"].unique()) if not table.empty else []
    if floors:
        axes[0].set_yticks(floors)
    axes[0].set_ylabel("floor")
    _legend_beside(axes)
    return _save(fig, path)


def fragility(verification: pd.DataFrame, threshold: float) -> pd.DataFrame:
    """Per system and scale: the share of held-out motions whose largest peak drift ratio over the floors exceeds
    ``threshold``, at the median scaled PGA of that scale."""
    drift = verification[(verification["quantity"] == "peak_drift_ratio") & (verification["floor"] >= 1)]
    columns = ["system", "factor", "pga_g", "motions", "exceeding", "share_exceeding"]
    if drift.empty:
        return pd.DataFrame(columns=columns)
    pga = drift.drop_duplicates(["factor", "motion"]).groupby("factor")["pga_g"].median()
    largest = drift.groupby(["system", "factor", "motion"], sort=False)["value"].max().reset_index()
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
    out = pd.DataFrame(rows, columns=columns)
    order = {name: k for k, name in enumerate(_systems_order(out["system"]))}
    return out.sort_values(["system", "factor"], key=lambda c: c.map(order) if c.name == "system" else c).reset_index(
        drop=True
    )


def fragility_figure(curves: pd.DataFrame, threshold: float, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for system in _systems_order(curves["system"]):
        curve = curves[curves["system"] == system].sort_values("pga_g")
        ax.plot(curve["pga_g"], curve["share_exceeding"], label=_system_label(system), **_line_style(system))
    if not curves.empty and curves["pga_g"].gt(0).all():
        ax.set_xscale("log")
        # The scales' own PGAs as the ticks: log minor labels (4e-2, 6e-2, ...) overlap on a short axis.
        ticks = sorted(curves["pga_g"].unique())
        ax.set_xticks(ticks, [f"{t:.3g}" for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set(
        ylim=(-0.03, 1.03),
        xlabel="scaled PGA [g] (median over the held-out motions at each scale)",
        ylabel="share of held-out motions",
        title=f"Largest peak inter-storey drift ratio above {threshold:g}",
    )
    ax.grid(alpha=0.3, which="both")
    if not curves.empty:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, path)


def _paper_row(files: DesignFiles) -> pd.Series | None:
    """The paper's passive-on device in comparators.csv: where its current and spring are marked."""
    table = files.comparators
    rows = table[table["system"].str.startswith("paper device") & (table["controller"] == "passive")]
    return rows.iloc[0] if not rows.empty else None


def paper_choices_figure(files: DesignFiles, path: Path) -> Path:
    choices, objectives = files.paper_choices, files.objectives or []
    sweeps = list(dict.fromkeys(choices["sweep"])) if not choices.empty else []
    current = next((s for s in sweeps if s.startswith("passive current")), None)
    spring = next((s for s in sweeps if s.startswith("spring")), None)
    rows = max(len(objectives), 1)
    fig, axes = plt.subplots(rows, 2, figsize=(11, 3.3 * rows), sharey="row", squeeze=False)
    paper = _paper_row(files)
    held = files.comparators[files.comparators["set"] == "held_out"]
    chosen = held[held["system"] == CHOSEN]
    for r, spec in enumerate(objectives):
        for c, (sweep, variable, unit, xlabel) in enumerate(
            (
                (current, "current_a", "A", "passive current I [A]"),
                (spring, "k_t", "N m/rad", "torsional spring k_t [N m/rad]"),
            )
        ):
            ax = axes[r, c]
            if sweep is not None and spec in choices.columns:
                line = choices[choices["sweep"] == sweep].sort_values("value")
                ax.plot(line["value"], line[spec], "o-", color="C1", label=f"the paper's device, {sweep}")
            if paper is not None and variable in paper.index and np.isfinite(paper[variable]):
                ax.axvline(paper[variable], color="k", ls="--", lw=1, label=f"the paper's {paper[variable]:g} {unit}")
            if not chosen.empty and spec in chosen.columns:
                ax.axhline(chosen[spec].iloc[0], color="C0", ls=":", lw=1.2, label="the chosen design")
            _no_tmd_lines(ax, None, spec)
            ax.set(xlabel=xlabel)
            ax.grid(alpha=0.3)
            if c == 0:
                ax.set_ylabel(_axis_label(spec, files.facts), fontsize=8)
            if r == 0:
                ax.legend(fontsize=7)
    if not objectives:
        axes[0, 0].text(0.5, 0.5, "no objectives recorded", ha="center", transform=axes[0, 0].transAxes)
    return _save(fig, path)


def convergence_figure(files: DesignFiles, path: Path) -> Path:
    history = pd.DataFrame(files.facts.get("generation_history", []))
    objectives = files.objectives
    fig, axes = plt.subplots(1, len(objectives) + 1, figsize=(4.2 * (len(objectives) + 1), 3.6), squeeze=False)
    axes = axes[0]
    for ax, spec in zip(axes, objectives, strict=False):
        column = f"best {spec}"
        if not history.empty and column in history:
            values = pd.to_numeric(history[column], errors="coerce")
            ax.plot(history["generation"], values, "o-", color="C0")
            if values.isna().all():
                ax.text(0.5, 0.5, "no feasible design yet", ha="center", transform=ax.transAxes)
                ax.set_xlim(history["generation"].min() - 0.5, history["generation"].max() + 0.5)
                ax.set_yticks([])
        ax.set(xlabel="generation", title=f"best feasible {spec}")
        ax.set_ylabel(_axis_label(spec, files.facts), fontsize=8)
        ax.grid(alpha=0.3)
    ax = axes[-1]
    if not history.empty:
        for column, style, label in (
            ("front_size", "o-", "front size"),
            ("feasible_so_far", "s--", "feasible so far"),
            ("failed", "x:", "failed in the generation"),
        ):
            if column in history:
                ax.plot(history["generation"], history[column], style, label=label)
        ax.legend(fontsize=8)
    ax.set(xlabel="generation", ylabel="candidates", title="the front and the feasible")
    ax.grid(alpha=0.3)
    for a in axes:
        a.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    return _save(fig, path)


# ----------------------------------------------------------------------------------------------------- tables


def _shown(frame: pd.DataFrame) -> pd.DataFrame:
    """Missing values as '-' (the passive TMD has no drums, a failed row no values)."""
    return frame.astype(object).where(frame.notna(), "-")


def comparators_table(files: DesignFiles) -> pd.DataFrame:
    table = files.comparators.copy()
    table["system"] = table["system"].map(_system_label)
    keep = ["system", "set", "status", "controller"]
    specs = [c for c in table.columns if ":" in c or c in files.facts.get("objectives", {})]
    return _shown(table[keep + specs])


def variables_table(files: DesignFiles) -> pd.DataFrame:
    """The chosen design's variables beside each comparator's (held-out rows: the same systems)."""
    held = files.comparators[files.comparators["set"] == "held_out"]
    columns = {}
    for _, row in held.iterrows():
        columns[_system_label(row["system"])] = [row.get(name, np.nan) for name in VARIABLES]
    if files.chosen is not None and CHOSEN not in columns:
        columns = {CHOSEN: [files.chosen.get(name, np.nan) for name in VARIABLES], **columns}
    frame = pd.DataFrame({"variable": list(VARIABLES), "meaning": list(VARIABLES.values()), **columns})
    return _shown(frame)


def tuning_table(files: DesignFiles) -> pd.DataFrame:
    tuning = files.facts.get("passive_tmd_tuning") or {}
    return pd.DataFrame(
        [{"item": name, "meaning": TUNING.get(name, name), "value": value} for name, value in tuning.items()]
    )


def failures_table(files: DesignFiles) -> pd.DataFrame:
    reasons = files.facts.get("failure_reasons") or {}
    return pd.DataFrame([{"reason": reason, "candidates": n} for reason, n in reasons.items()])


def run_table(files: DesignFiles) -> pd.DataFrame:
    f = files.facts
    items = ("config", "seed", "population", "generations", "choose", "sites", "records", "records_set")
    rows = [(name, json.dumps(f[name]) if isinstance(f.get(name), list | dict) else str(f.get(name))) for name in items]
    rows += [
        ("fragility scales", ", ".join(f"{x:g}" for x in f.get("fragility_scales", []))),
        ("drift threshold", _number(f.get("drift_threshold"), 4)),
        ("evaluation seconds (workers)", _number(f.get("evaluation_seconds"), 4)),
        ("seconds (wall clock)", _number(f.get("seconds"), 4)),
    ]
    return pd.DataFrame(rows, columns=["item", "value"])


# ----------------------------------------------------------------------------------------------------- document


def _caption(text: str, name: str) -> str:
    return f"{text} (figures/{name}.png)"


def design_document(files: DesignFiles, figures: Path) -> Document:
    """The report as a document; its figures are drawn into ``figures`` when it is written."""
    facts = files.facts
    objectives = files.objectives
    threshold = float(facts.get("drift_threshold") or 0.0)
    doc = Document(f"mrptmd design: {files.out.name}")
    doc.heading("Summary")
    doc.paragraph(searched_paragraph(files))
    doc.paragraph(objectives_paragraph(files))
    doc.paragraph(front_paragraph(files))
    for text in held_out_paragraphs(files):
        doc.paragraph(text)
    activity = activity_paragraph(files)
    if activity:
        doc.paragraph(activity)
    summary = reductions(files)
    if not summary.empty:
        doc.table(summary, digits=3)

    doc.heading("The front")
    if len(objectives) >= 2:
        text = (
            "Left: every candidate asked on the design motions in the plane of the first two objectives "
            f"({objectives[0]}, {objectives[1]}), feasible, infeasible and (counted) failed; the front joined, the "
            "chosen design a star, the comparators on the same motions. Right: the same front members and "
            "comparators on the held-out motions."
        )
        if len(objectives) > 2:
            text += f" The search has {len(objectives)} objectives; the others are in the tables."
    elif len(objectives) == 1:
        text = (
            f"Left: every candidate asked, its objective {objectives[0]} against its generation, the front and the "
            "chosen design marked, the comparators as lines. Right: the front and the comparators on the held-out "
            "motions against the design motions."
        )
    else:
        text = "design_facts.json names no objectives: nothing to draw the front in."
    if files.chosen is None:
        text += " No feasible design: no front and no chosen design to mark."
    doc.figure(lambda: front_figure(files, figures / "front.png"), _caption(text, "front"))

    doc.heading("Resonance maps")
    doc.figure(
        lambda: maps_figure(files, figures / "resonance_maps.png"),
        _caption(
            "The resonance (absolute reading) against the current, one line per base amplitude: "
            + ("the chosen design beside the paper's device" if files.chosen is not None else "the paper's device")
            + "; dashed, the building's first mode the damper tunes to.",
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
            f"Per floor, the median over the held-out motions {at} of the peak displacement, the peak absolute "
            "acceleration and the peak inter-storey drift ratio, for every system and the no-TMD building.",
            "floor_profiles",
        ),
    )

    doc.heading("Fragility")
    curves = fragility(files.verification, threshold)
    doc.figure(
        lambda: fragility_figure(curves, threshold, figures / "fragility.png"),
        _caption(
            f"Fragility-style curves: per system, the share of held-out motions whose largest peak inter-storey "
            f"drift ratio over the floors exceeds {threshold:g}, against the scaled PGA (the median over the motions "
            "at each scale factor).",
            "fragility",
        ),
    )

    doc.heading("The paper's choices")
    paper = _paper_row(files)
    marks = f" (the paper's {paper['current_a']:g} A and {paper['k_t']:g} N m/rad dashed)" if paper is not None else ""
    doc.figure(
        lambda: paper_choices_figure(files, figures / "paper_choices.png"),
        _caption(
            "The paper's device on the held-out motions with its passive current varied (left) and its spring "
            f"varied (right){marks}: each objective; dotted, the chosen design on the same motions.",
            "paper_choices",
        ),
    )

    doc.heading("Convergence")
    doc.figure(
        lambda: convergence_figure(files, figures / "convergence.png"),
        _caption(
            "Per generation: the best feasible value of each objective so far (on the design motions), and the "
            "front's size, the feasible candidates so far and the generation's failures.",
            "convergence",
        ),
    )

    doc.heading("Tables")
    doc.heading("The chosen design and the comparators", 3)
    doc.paragraph(
        "Each statistic over the motions of its set (design: the search's; held_out: the judges'). Columns: "
        + "; ".join(
            f"{c}: {describe(c, facts)}"
            for c in files.comparators.columns
            if ":" in c or c in facts.get("objectives", {})
        )
        + "."
    )
    doc.table(comparators_table(files), digits=4)
    doc.heading("Design variables", 3)
    doc.table(variables_table(files), digits=4)
    doc.heading("The Pareto set", 3)
    if files.pareto.empty:
        doc.paragraph("The Pareto set is empty: no candidate was feasible.")
    else:
        pareto = _shown(files.pareto.drop(columns=["key"], errors="ignore"))
        doc.table(
            pareto,
            digits=4,
            summary=f"The Pareto set: {_plural(len(pareto), 'member')}, its variables and every objective and "
            "constraint on the design and held-out motions",
        )
    doc.heading("Every candidate asked", 3)
    search = files.search.drop(columns=["key"], errors="ignore")
    doc.table(_shown(search), digits=4, summary=f"search.csv: {_plural(len(search), 'candidate')} asked, in order")
    doc.heading("Failures", 3)
    failures = failures_table(files)
    if failures.empty:
        doc.paragraph("No evaluation failed.")
    else:
        doc.paragraph(
            f"{_plural(int(facts.get('failed', failures['candidates'].sum())), 'evaluation')} failed; the most "
            "common reasons "
            "(a failed candidate is dominated by every other):"
        )
        doc.table(failures)
    doc.heading("The passive TMD's tuning", 3)
    doc.paragraph(
        "The passive TMD is the chosen design's pendulum (mass and length; the paper's without a chosen design) with "
        "the damper locked, on a spring and a viscous damper of Warburton's optimum for its mass ratio."
    )
    doc.table(tuning_table(files), digits=4)
    doc.heading("Fragility table", 3)
    doc.table(
        curves.assign(system=curves["system"].map(_system_label)),
        digits=3,
        summary=f"The fragility curves: {_plural(len(curves), 'row')}",
    )
    doc.heading("Floor profile table", 3)
    profiles = floor_profiles(files.verification)
    if not profiles.empty:
        order = {name: k for k, name in enumerate(_systems_order(profiles["system"]))}
        profiles = (
            profiles.pivot_table(index=["system", "floor"], columns="quantity", values="median", sort=False)
            .reset_index()
            .sort_values(["system", "floor"], key=lambda c: c.map(order) if c.name == "system" else c)
            .rename(columns={q: f"median {label}" for q, label in PROFILES.items()})
        )
        profiles.columns.name = None
        profiles["system"] = profiles["system"].map(_system_label)
    doc.table(profiles, digits=4, summary=f"The floor profiles: {_plural(len(profiles), 'row')}")
    doc.heading("The run", 3)
    doc.table(run_table(files))
    return doc


def build_design_report(out: Path, log=None) -> Path:
    """OUT/report/index.html (and report.md beside it) from a design search's files; returns the page."""
    files = read_design(out)
    report = Path(out) / "report"
    figures = report / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    for name in FIGURES:  # drawn again below: none of an earlier report's stays
        (figures / f"{name}.png").unlink(missing_ok=True)
    doc = design_document(files, figures)
    html_path, md_path = report / "index.html", report / "report.md"
    html_path.write_text(doc.to_html())
    md_path.write_text(doc.to_markdown(report))
    if log is not None:
        log(f"design report: {html_path} and {md_path}")
    return html_path

"""The design report's figures, each drawn from OUT's files (``DesignFiles``) into one PNG."""

from __future__ import annotations

import textwrap
import zlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .design_files import DesignFiles  # noqa: E402
from .design_labels import is_ratio, ratio_label, system_label  # noqa: E402
from .design_verification import CHOSEN, NO_TMD, PROFILES, floor_profiles, systems_order  # noqa: E402
from .figures import save_figure  # noqa: E402

# The figures in the order the report shows them (each OUT/report/figures/NAME.png); the frequency responses and the
# mass ratio are drawn by ``design_response_figures``.
FIGURES = (
    "front",
    "convergence",
    "frequency_responses",
    "mass_ratio",
    "detuning",
    "resonance_maps",
    "floor_profiles",
    "fragility",
    "paper_choices",
)
PAPER_MAP = "paper device"
# detuning.csv's quantities the detuning figure draws (their medians over the held-out motions).
DETUNED = ("rms_disp_top", "peak_drift")
SEARCHES = {"design": "the MR design search", "baseline": "the baseline search (passive TMD of the chosen mass)"}
SYSTEM_STYLES = {  # systems by the start of their name: marker, colour
    CHOSEN: ("*", "C0"),
    "best passive TMD": ("^", "C2"),
    "closed-form TMD": ("v", "C4"),
    "paper device, STFT": ("s", "C3"),
    "paper device, passive": ("D", "C1"),
    NO_TMD: ("o", "k"),
}
BASELINE_FRONT = "C2"


def truthy(column: pd.Series) -> pd.Series:
    """A CSV's boolean column (True/False, or their text) as booleans."""
    return column.astype(str).str.lower().eq("true")


# The closed form retuned to each other building: told apart by their names (a stable pick, whatever the order).
RETUNED_STYLES = (("<", "C6"), (">", "C8"), ("<", "C9"), (">", "C7"))


def system_style(name: str) -> tuple[str, str]:
    if name.startswith("closed-form TMD retuned"):
        return RETUNED_STYLES[zlib.crc32(name.split(",")[0].encode()) % len(RETUNED_STYLES)]
    for start, style in SYSTEM_STYLES.items():
        if name.startswith(start):
            return style
    return ("P", "C5")


def _line_style(name: str) -> dict:
    marker, colour = system_style(name)
    if name == CHOSEN:
        return {"color": colour, "marker": marker, "ms": 9, "lw": 2}
    if name == NO_TMD:
        return {"color": colour, "marker": marker, "ms": 4, "ls": "--", "lw": 1.2}
    return {"color": colour, "marker": marker, "ms": 5, "lw": 1.2}


def axis_label(spec: str) -> str:
    return "\n".join(textwrap.wrap(ratio_label(spec), 44))


def no_tmd_lines(ax, x_spec: str | None, y_spec: str | None) -> None:
    if x_spec and is_ratio(x_spec):
        ax.axvline(1.0, color="grey", lw=0.8, ls=":")
    if y_spec and is_ratio(y_spec):
        ax.axhline(1.0, color="grey", lw=0.8, ls=":")


def legend_beside(axes, **kwargs) -> None:
    """One legend of every panel's lines (each label once), outside the last panel."""
    handles = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if handles:
        np.ravel(axes)[-1].legend(
            handles.values(), handles.keys(), fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), **kwargs
        )


def search_masks(search: pd.DataFrame) -> tuple[pd.Series, pd.Series, pd.Series]:
    """search.csv's rows that are feasible, infeasible (evaluated, a constraint broken) and failed."""
    ok = search["status"] == "ok"
    feasible = ok & truthy(search["feasible"])
    return feasible, ok & ~feasible, ~ok


def design_search(files: DesignFiles) -> pd.DataFrame:
    return files.search[files.search["search"] == "design"]


# ----------------------------------------------------------------------------------------------------- the front


def _front_members(ax, front: pd.DataFrame, prefix: str, o1: str, o2: str, colour: str, label: str, numbered: bool):
    if front.empty:
        return
    # joined on the design motions (where it is a front); on the held-out ones the same members, unjoined
    members = front.sort_values(f"design {o1}")
    ax.plot(
        members[f"{prefix} {o1}"],
        members[f"{prefix} {o2}"],
        "o-" if prefix == "design" else "o",
        color=colour,
        ms=6,
        lw=1,
        label=label,
    )
    if numbered:
        for _, member in members.iterrows():
            ax.annotate(
                str(int(member["member"])),
                (member[f"{prefix} {o1}"], member[f"{prefix} {o2}"]),
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=7,
                color=colour,
            )


def _comparator_points(ax, table: pd.DataFrame, x, y) -> None:
    for _, row in table[table["system"] != CHOSEN].iterrows():
        marker, colour = system_style(row["system"])
        ax.plot(x(row), y(row), marker, color=colour, ms=8, mec="k", label=system_label(row["system"]))


def _front_two(files: DesignFiles, axes) -> None:
    o1, o2 = files.objectives[:2]
    search, pareto, baseline = design_search(files), files.pareto, files.baseline
    left, right = axes
    if not search.empty:
        feasible, infeasible, failed = search_masks(search)
        left.plot(search.loc[feasible, o1], search.loc[feasible, o2], "o", color="0.6", ms=4, label="MR: feasible")
        left.plot(search.loc[infeasible, o1], search.loc[infeasible, o2], "x", color="C1", ms=5, label="MR: infeasible")
        # a failed evaluation has no objective values: counted in the legend, not placed
        left.plot([], [], "+", color="C3", label=f"MR: failed, {int(failed.sum())} (no values to place)")
    for ax, prefix, set_name in ((left, "design", "design"), (right, "held_out", "held_out")):
        _front_members(ax, pareto, prefix, o1, o2, "C0", f"MR front ({len(pareto)} members, numbered)", True)
        _front_members(
            ax, baseline, prefix, o1, o2, BASELINE_FRONT, f"passive TMD front, same search ({len(baseline)})", False
        )
        if not pareto.empty:
            chosen = pareto[truthy(pareto["chosen"])]
            ax.plot(chosen[f"{prefix} {o1}"], chosen[f"{prefix} {o2}"], "*", color="gold", mec="k", ms=16, label=CHOSEN)
        table = files.comparators[files.comparators["set"] == set_name]
        _comparator_points(ax, table, lambda r: r[o1], lambda r: r[o2])
        no_tmd_lines(ax, o1, o2)
        ax.set(xlabel=axis_label(o1), ylabel=axis_label(o2))
        ax.grid(alpha=0.3)
    left.set_title("design motions: every MR candidate asked, both fronts", fontsize=10)
    right.set_title(
        "held-out motions: the same front members" if not pareto.empty else "held-out motions: the comparators",
        fontsize=10,
    )


def _front_one(files: DesignFiles, axes) -> None:
    (o1,) = files.objectives[:1]
    search, pareto, baseline = design_search(files), files.pareto, files.baseline
    left, right = axes
    if not search.empty:
        feasible, infeasible, failed = search_masks(search)
        left.plot(
            search.loc[feasible, "generation"], search.loc[feasible, o1], "o", color="0.6", ms=4, label="MR: feasible"
        )
        left.plot(
            search.loc[infeasible, "generation"],
            search.loc[infeasible, o1],
            "x",
            color="C1",
            ms=5,
            label="MR: infeasible",
        )
        left.plot([], [], "+", color="C3", label=f"MR: failed, {int(failed.sum())} (no values to place)")
    for front, colour, label in ((pareto, "C0", "MR front"), (baseline, BASELINE_FRONT, "passive TMD front")):
        if front.empty:
            continue
        left.plot(front["generation"], front[f"design {o1}"], "o", color=colour, ms=7, label=f"{label} ({len(front)})")
        right.plot(front[f"design {o1}"], front[f"held_out {o1}"], "o", color=colour, ms=7, label=f"{label}")
    if not pareto.empty:
        chosen = pareto[truthy(pareto["chosen"])]
        left.plot(chosen["generation"], chosen[f"design {o1}"], "*", color="gold", mec="k", ms=16, label=CHOSEN)
        right.plot(chosen[f"design {o1}"], chosen[f"held_out {o1}"], "*", color="gold", mec="k", ms=16)
    design = files.comparators[files.comparators["set"] == "design"]
    for _, row in design[design["system"] != CHOSEN].iterrows():
        _, colour = system_style(row["system"])
        left.axhline(row[o1], color=colour, lw=1, ls="--", label=system_label(row["system"]))
    left.set(xlabel="generation", ylabel=axis_label(o1))
    left.set_title("design motions: every MR candidate asked", fontsize=10)
    # right: each front member and comparator on both sets, the diagonal where the two agree
    held = files.comparators[files.comparators["set"] == "held_out"].set_index("system")
    both = design[["system", o1]].merge(held[[o1]], left_on="system", right_index=True, suffixes=("", " held_out"))
    both = both.set_index("system")
    for name, row in both.iterrows():
        if name != CHOSEN:
            marker, colour = system_style(name)
            right.plot(row[o1], row[f"{o1} held_out"], marker, color=colour, ms=8, mec="k", label=system_label(name))
    values = pd.concat([both[o1], both[f"{o1} held_out"]]).dropna()
    if not values.empty:
        span = [values.min(), values.max()]
        right.plot(span, span, "k:", lw=0.8, label="held-out = design")
    right.set(xlabel=f"{ratio_label(o1)}, design motions", ylabel="the same, held-out motions")
    right.set_title("the same designs on the held-out motions", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)


def front_figure(files: DesignFiles, path: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    if len(files.objectives) >= 2:
        _front_two(files, axes)
    elif len(files.objectives) == 1:
        _front_one(files, axes)
    legend_beside(axes)
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------------- convergence


def convergence_lines(files: DesignFiles) -> dict[str, list[tuple[int, int, bool]]]:
    """Per search (design, baseline) in convergence.csv: (seed, generations run, converged) of each seed."""
    table, out = files.convergence, {}
    for search in SEARCHES:
        rows = table[table["search"] == search]
        out[search] = [
            (int(seed), int(group["generation"].max()), bool(truthy(group["search_converged"]).any()))
            for seed, group in rows.groupby("seed", sort=True)
        ]
    return {search: lines for search, lines in out.items() if lines}


def seed_outcome(generations: int, converged: bool) -> str:
    """One seed's search in words: where it converged, or that it did not."""
    if converged:
        return f"converged at generation {generations}"
    return f"not converged (stopped at its cap, {generations} generation{'' if generations == 1 else 's'})"


def convergence_figure(files: DesignFiles, path: Path) -> Path:
    lines = convergence_lines(files)
    searches = list(lines) or ["design"]
    fig, axes = plt.subplots(1, len(searches), figsize=(5.6 * len(searches) + 1, 4.0), squeeze=False)
    for ax, search in zip(axes[0], searches, strict=True):
        rows = files.convergence[files.convergence["search"] == search]
        for k, (seed, generations, converged) in enumerate(lines.get(search, [])):
            line = rows[rows["seed"] == seed].sort_values("generation")
            ax.plot(
                line["generation"],
                line["hypervolume"],
                "o-" if converged else "o--",
                color=f"C{k}",
                label=f"seed {seed}: {seed_outcome(generations, converged)}",
            )
        if search not in lines:
            ax.text(0.5, 0.5, "convergence.csv has no rows", ha="center", transform=ax.transAxes)
        ax.set(xlabel="generation", ylabel="hypervolume of the feasible front [-]")
        ax.set_title(SEARCHES[search], fontsize=10)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        if not rows.empty:  # a search of one generation is one point: still a generation axis around it
            ax.set_xlim(0.5, rows["generation"].max() + 0.5)
        ax.grid(alpha=0.3)
        if search in lines:
            ax.legend(fontsize=8, loc="lower right")
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------------- detuning


def detuning_rows(files: DesignFiles) -> pd.DataFrame:
    """detuning.csv's rows at the reference level (the level the detuning runs were made at)."""
    table = files.detuning
    level = files.facts.get("reference_level")
    if level is not None and not table.empty and (table["level"] == level).any():
        table = table[table["level"] == level]
    return table


def detuning_figure(files: DesignFiles, path: Path) -> Path:
    table = detuning_rows(files)
    fig, axes = plt.subplots(1, len(DETUNED), figsize=(12, 4.2), squeeze=False)
    for ax, quantity in zip(axes[0], DETUNED, strict=True):
        rows = table[table["quantity"] == quantity]
        for system in systems_order(rows["system"]):
            line = rows[rows["system"] == system].sort_values("f_ratio")
            ax.plot(line["f_ratio"], line["p50"], label=system_label(system), **_line_style(system))
        if rows.empty:
            ax.text(0.5, 0.5, f"detuning.csv has no {quantity} rows", ha="center", transform=ax.transAxes)
        ax.axhline(1.0, color="grey", lw=0.8, ls=":")
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set(xlabel="building's first mode / the nominal building's [-]", ylabel=axis_label(f"p50:{quantity}"))
        ax.grid(alpha=0.3)
    legend_beside(axes)
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------------- the device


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
            ax.axhline(
                first_mode, color="k", ls="--", lw=1, label=f"building's first mode, device rigid, {first_mode:.3g} Hz"
            )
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
    legend_beside(axes, title="base amplitude")
    return save_figure(fig, path)


def paper_row(files: DesignFiles) -> pd.Series | None:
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
    paper = paper_row(files)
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
            no_tmd_lines(ax, None, spec)
            ax.set(xlabel=xlabel)
            ax.grid(alpha=0.3)
            if c == 0:
                ax.set_ylabel(axis_label(spec), fontsize=8)
            if r == 0:
                ax.legend(fontsize=7)
    if not objectives:
        axes[0, 0].text(0.5, 0.5, "no objectives recorded", ha="center", transform=axes[0, 0].transAxes)
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------------- verification


def profiles_figure(files: DesignFiles, path: Path) -> Path:
    table = floor_profiles(files.verification)
    fig, axes = plt.subplots(1, len(PROFILES), figsize=(13, 4.2), sharey=True)
    threshold = files.facts.get("drift_threshold")
    for ax, (quantity, label) in zip(axes, PROFILES.items(), strict=True):
        cells = table[table["quantity"] == quantity]
        for system in systems_order(cells["system"]):
            line = cells[cells["system"] == system].sort_values("floor")
            ax.plot(line["median"], line["floor"], label=system_label(system), **_line_style(system))
        if quantity == "peak_drift_ratio" and threshold:
            ax.axvline(threshold, color="C3", ls=":", lw=1, label=f"drift threshold {threshold:g}")
        ax.set(xlabel=f"median {label}")
        ax.grid(alpha=0.3)
    floors = sorted(table["floor"].unique()) if not table.empty else []
    if floors:
        axes[0].set_yticks(floors)
    axes[0].set_ylabel("floor")
    legend_beside(axes)
    return save_figure(fig, path)


def fragility_figure(curves: pd.DataFrame, threshold: float, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for system in systems_order(curves["system"]):
        curve = curves[curves["system"] == system].sort_values("pga_g")
        ax.plot(curve["pga_g"], curve["share_exceeding"], label=system_label(system), **_line_style(system))
    if not curves.empty and curves["pga_g"].gt(0).all():
        ax.set_xscale("log")
        # The scales' own PGAs as the ticks: log minor labels (4e-2, 6e-2, ...) overlap on a short axis.
        ticks = sorted(curves["pga_g"].unique())
        ax.set_xticks(ticks, [f"{t:.3g}" for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set(
        ylim=(-0.03, 1.03),
        xlabel="scaled PGA [g]\n(median over the held-out motions at each scale)",
        ylabel="share of held-out motions",
        title=f"Largest peak inter-storey drift ratio above {threshold:g}",
    )
    ax.grid(alpha=0.3, which="both")
    if not curves.empty:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return save_figure(fig, path)

"""The design report's two figures of the building's response: its frequency responses with each compared system
(frequency_responses.csv, their peaks from frequency_peaks.csv) and the objectives against the mass ratio mu
(mass_ratio.csv, the chosen design and the best passive TMD from comparators.csv)."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .design_figures import axis_label, legend_beside, no_tmd_lines, system_style  # noqa: E402
from .design_files import DesignFiles  # noqa: E402
from .design_labels import RESPONSE_MODELS, RESPONSE_OUTPUTS, controller_words, spec_words, system_label  # noqa: E402
from .design_practice import DISPLACEMENT, is_tmd  # noqa: E402
from .design_verification import CHOSEN, systems_order  # noqa: E402
from .figures import save_figure  # noqa: E402

PANELS_PER_ROW = 3
# How each linear model of the building is drawn, the system's colour on its own two.
MODEL_LINES = {"no_tmd": {"color": "k", "ls": "--", "lw": 1.0}, "locked": {"ls": ":", "lw": 1.6}, "mr_equivalent": {}}
CLOSED_FORM = "closed-form TMD"
MR_BINS = "best MR candidate in the bin"
CONTROLLER_MARKERS = {"passive": "o", "stft": "s", "amplitude_aware": "D", "tmd": "^"}


def frequency_figure(files: DesignFiles, path: Path) -> Path:
    """One panel per compared system: the 5th-floor displacement over the ground acceleration against frequency,
    log-log, without a TMD, with the damper locked and with the MR device equivalent-linear; each peak marked."""
    curves = files.frequency_responses
    curves = curves[curves["output"] == DISPLACEMENT] if not curves.empty else curves
    peaks = files.frequency_peaks
    designs = systems_order(curves["design"]) if not curves.empty else []
    columns = min(max(len(designs), 1), PANELS_PER_ROW)
    rows = max(math.ceil(len(designs) / PANELS_PER_ROW), 1)
    fig, axes = plt.subplots(
        rows, columns, figsize=(4.6 * columns, 3.6 * rows), sharex=True, sharey=True, squeeze=False
    )
    for ax, design in zip(axes.flat, designs, strict=False):
        _, colour = system_style(design)
        tmd = is_tmd(files, design)
        for model, words in RESPONSE_MODELS.items():
            line = curves[(curves["design"] == design) & (curves["system"] == model)].sort_values("frequency_hz")
            if line.empty or (tmd and model == "mr_equivalent"):
                continue  # a passive TMD's damper is locked: its locked model is the one it runs, drawn solid
            style = {"color": colour, "lw": 1.6, **({} if tmd and model == "locked" else MODEL_LINES[model])}
            words = f"{words} (a passive TMD)" if tmd and model == "locked" else words
            ax.plot(line["frequency_hz"], line["magnitude"], label=words, **style)
            peak = peaks[(peaks["design"] == design) & (peaks["system"] == model) & (peaks["output"] == DISPLACEMENT)]
            if not peak.empty:
                ax.plot(peak["peak_hz"], peak["peak_magnitude"], "o", color=style["color"], ms=4)
        mu = peaks.loc[peaks["design"] == design, "mu"]
        title = system_label(design) + (f", mu = {mu.iloc[0]:.3g}" if not mu.empty else "")
        ax.set_title("\n".join(textwrap.wrap(title, 46)), fontsize=9)
        ax.set(xscale="log", yscale="log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    for ax in list(axes.flat)[len(designs) :]:
        ax.set_visible(False)
    if not designs:
        axes[0, 0].text(
            0.5,
            0.5,
            "no frequency responses:\nno compared system's pendulum moved",
            ha="center",
            va="center",
            transform=axes[0, 0].transAxes,
        )
    unit = curves["unit"].iloc[0] if not curves.empty else "s^2"
    for ax in axes[:, 0]:
        ax.set_ylabel("\n".join(textwrap.wrap(f"{RESPONSE_OUTPUTS[DISPLACEMENT]} [{unit}]", 30)), fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel("frequency [Hz]")
    return save_figure(fig, path)


def mass_ratio_figure(files: DesignFiles, path: Path) -> Path:
    """One panel per objective against mu (design motions, aggregated over the cells): the closed-form TMD as a
    line, each mass bin's best feasible MR candidate as a point (marked by its controller), the chosen design and
    the best passive TMD of its mass."""
    table, objectives = files.mass_ratio, files.objectives
    fig, axes = plt.subplots(
        1, max(len(objectives), 1), figsize=(5.4 * max(len(objectives), 1) + 2, 4.0), squeeze=False
    )
    design = files.comparators[files.comparators["set"] == "design"]
    mu = files.facts.get("chosen_mass_ratio")
    for ax, spec in zip(axes[0], objectives, strict=False):
        if spec in table.columns:
            closed = table[table["system"].str.startswith(CLOSED_FORM)].sort_values("mu")
            marker, colour = system_style(CLOSED_FORM)
            ax.plot(closed["mu"], closed[spec], "-", marker=marker, color=colour, label="closed-form TMD (Warburton)")
            bins = table[table["system"] == MR_BINS]
            for controller, points in bins.groupby("controller", sort=False):
                ax.plot(
                    points["mu"],
                    points[spec],
                    CONTROLLER_MARKERS.get(controller, "P"),
                    color="0.45",
                    ms=6,
                    label=f"best feasible MR candidate of its mass bin, {controller_words(controller)}",
                )
        for system, marker_size in ((CHOSEN, 16), (files.facts.get("baseline"), 10)):
            row = design[design["system"] == system] if system else design.iloc[0:0]
            if mu is None or row.empty or spec not in row.columns:
                continue
            marker, colour = system_style(system)
            face = "gold" if system == CHOSEN else colour
            ax.plot([mu], row[spec], marker, color=face, mec="k", ms=marker_size, label=system_label(system))
        no_tmd_lines(ax, None, spec)
        ax.set(xlabel="mass ratio mu: pendulum / first-mode modal mass [-]", ylabel=axis_label(spec))
        ax.set_title(spec_words(spec), fontsize=10)
        ax.grid(alpha=0.3)
    if not objectives or table.empty:
        axes[0, 0].text(
            0.5, 0.5, "mass_ratio.csv has no rows", ha="center", va="center", transform=axes[0, 0].transAxes
        )
    legend_beside(axes)
    return save_figure(fig, path)

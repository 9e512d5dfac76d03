"""Figures of the report, drawn from the result files only (no physics here)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.validation.result_files import read_results_facts

FIGURE5_CURRENTS = (0.0, 0.5, 1.0, 1.5, 1.8, 2.0, 2.5, 3.0)


def save_figure(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return path


def flux_curves(results: Path, published: dict, out: Path) -> Path:
    chain = pd.read_csv(results / "mr_chain.csv")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax1.plot(chain["current_A"], chain["flux_inner"], label="B_i, Eq. 1")
    ax1.plot(chain["current_A"], chain["flux_outer"], label="B_o, Eq. 2")
    for key, style, name in (("flux_inner_3A", "C0o", "B_i"), ("flux_outer_3A", "C1s", "B_o")):
        ax1.plot([3.0], [published[key]], style, label=f"{name}(3 A) = {published[key]:g} T, Section 2.2")
    ax1.set(xlabel="current I [A]", ylabel="mean flux density [T]", title="Figure 3(a): gap flux")
    ax1.legend(fontsize=8)
    ax2.plot(chain["current_A"], chain["damper_yield_torque"], label="T_MR,y (damper, Eq. 5)")
    ax2.plot(chain["current_A"], chain["pendulum_yield_torque"], label="T_y,p (referred to the pendulum)")
    ax2.set(xlabel="current I [A]", ylabel="yield torque [N m]", title="MR torque chain")
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return save_figure(fig, out)


def figure5(results: Path, out: Path) -> Path:
    sweep = pd.read_csv(results / "sweep.csv")
    amplitude = read_results_facts(results / "facts.json")["device_settings"]["amplitude_mm"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, definition in zip(axes, ("relative", "absolute"), strict=True):
        for current in FIGURE5_CURRENTS:
            curve = sweep[(sweep["current_A"] - current).abs() < 1e-9]
            if not curve.empty:
                ax.plot(curve["frequency_hz"], curve[definition], label=f"{current:g} A")
        ax.set(xlabel="frequency [Hz]", title=f"Figure 5, {definition} mass displacement / {amplitude:g} mm")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("transmissibility [-]")
    axes[1].legend(fontsize=8, ncol=2)
    return save_figure(fig, out)


def figure6(results: Path, published: dict, out: Path) -> Path:
    resonance = pd.read_csv(results / "resonance.csv")
    df = pd.read_csv(results / "df_resonance.csv")
    curves = pd.read_csv(results / "current_frequency_curves.csv")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for definition, style in (("absolute", "C0-o"), ("relative", "C1-s")):
        r = resonance[resonance["definition"] == definition]
        ax.plot(r["current_A"], r["resonance_hz"], style, ms=3, label=f"time domain, {definition}")
        d = df[df["definition"] == definition]
        ax.plot(
            d["current_A"],
            d["describing_function_hz"],
            style[:2] + "--",
            lw=1,
            label=f"describing function, {definition}",
        )
    ax.plot(curves["eq24_A"], curves["frequency_hz"], "k:", label="Eq. 24 (read backwards)")
    ax.plot(
        [0.0, 3.0],
        [published["resonance_0A"], published["resonance_3A"]],
        "r*",
        ms=12,
        label=f"published: {published['resonance_0A']:g} Hz at 0 A, {published['resonance_3A']:g} Hz at 3 A",
    )
    ax.set(xlabel="current I [A]", ylabel="resonance frequency [Hz]", title="Figure 6: resonance against current")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, out)


def current_frequency(results: Path, out: Path) -> Path:
    curves = pd.read_csv(results / "current_frequency_curves.csv")
    resonance = pd.read_csv(results / "resonance.csv")
    r = resonance[resonance["definition"] == "absolute"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(r["resonance_hz"], r["current_A"], "C0o", ms=3, label="our resonance curve (absolute)")
    ax.plot(curves["frequency_hz"], curves["our_fit_A"], "C0-", label="our cubic fit I(f)")
    ax.plot(curves["frequency_hz"], curves["eq24_A"], "k--", label="Eq. 24")
    ax.axhline(0, color="grey", lw=0.5)
    ax.axhline(3, color="grey", lw=0.5)
    ax.set(xlabel="frequency f [Hz]", ylabel="current I [A]", title="Eq. 24: current for a target resonance")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, out)


def linear_response(results: Path, out: Path) -> Path:
    lin = pd.read_csv(results / "linear_response.csv")
    fig, ax = plt.subplots(figsize=(7, 4))
    for mode, colour in (("stick", "C3"), ("slip", "C2")):
        m = lin[lin["mode"] == mode]
        ax.semilogy(m["frequency_hz"], m["absolute"], colour, label=f"{mode} mode, absolute")
        ax.semilogy(m["frequency_hz"], m["relative"], colour + "--", label=f"{mode} mode, relative")
    ax.set(xlabel="frequency [Hz]", ylabel="transmissibility [-]", title="Linear modes (python-control)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_figure(fig, out)


def convergence(results: Path, out: Path) -> Path:
    conv = pd.read_csv(results / "convergence.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    for case, group in conv.groupby("case"):
        ax.loglog(group["steps_per_cycle"], group["final_angle_error_rad"], "o-", label=case)
    ax.set(xlabel="steps per cycle", ylabel="final-angle error [rad]", title="Compiled stepper: step refinement")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_figure(fig, out)


def amplitude_heat_map(results: Path, out: Path, name: str = "amplitude_map.csv", title_note: str = "") -> Path:
    import numpy as np

    table = pd.read_csv(results / name)
    grid = table[table["definition"] == "absolute"].pivot(
        index="amplitude_mm", columns="current_A", values="resonance_hz"
    )
    fig, ax = plt.subplots(figsize=(7, 4.5))
    mesh = ax.pcolormesh(grid.columns, grid.index, grid.to_numpy(), shading="nearest", cmap="viridis")
    contours = ax.contour(
        grid.columns, grid.index, grid.to_numpy(), levels=np.arange(2, 10.5, 1), colors="w", linewidths=0.6
    )
    ax.clabel(contours, fmt="%.0f Hz", fontsize=7)
    ax.axhline(10.0, color="r", ls="--", lw=1.2, label="10 mm: where Eq. 24 was fitted")
    ax.set_yscale("log")
    ax.set(
        xlabel="current I [A]",
        ylabel="base amplitude [mm]",
        title="Resonance (absolute reading) over current and amplitude" + title_note,
    )
    fig.colorbar(mesh, ax=ax, label="resonance [Hz]")
    ax.legend(fontsize=8, loc="lower right")
    return save_figure(fig, out)


def figure6_by_amplitude(results: Path, out: Path) -> Path:
    table = pd.read_csv(results / "amplitude_map.csv")
    curves = pd.read_csv(results / "current_frequency_curves.csv")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    absolute = table[table["definition"] == "absolute"]
    for k, (amplitude, group) in enumerate(absolute.groupby("amplitude_mm")):
        ax.plot(
            group["current_A"],
            group["resonance_hz"],
            "-",
            color=plt.cm.plasma(k / 11),
            lw=1.2,
            label=f"{amplitude:.3g} mm",
        )
    ax.plot(curves["eq24_A"], curves["frequency_hz"], "k:", lw=2, label="Eq. 24 (read backwards)")
    ax.set(xlabel="current I [A]", ylabel="resonance frequency [Hz]", title="Figure 6 at each base amplitude")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, out)


def amplitude_collapse(results: Path, out: Path) -> Path:
    table = pd.read_csv(results / "amplitude_map.csv")
    absolute = table[table["definition"] == "absolute"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    points = ax.scatter(
        absolute["yield_ratio"],
        absolute["resonance_hz"],
        c=absolute["amplitude_mm"],
        s=10,
        cmap="plasma",
        norm=matplotlib.colors.LogNorm(),
    )
    fig.colorbar(points, ax=ax, label="base amplitude [mm]")
    ax.set_xscale("log")
    ax.set(
        xlabel="yield ratio r = T_y,p(I) / (k_p * pendulum angle amplitude)",
        ylabel="resonance [Hz]",
        title="Every current and amplitude against one variable",
    )
    ax.grid(alpha=0.3, which="both")
    return save_figure(fig, out)

"""The controller study's section: each controller over records and amplitude scales, beside the paper."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.validation.published.layout import reduction_pct  # noqa: E402
from mrptmd.validation.result_files import read_results_facts

from .figures import save_figure  # noqa: E402

LABELS = {
    "no_tmd": "no TMD",
    "passive_off": "passive-off (0 A)",
    "passive_on": "passive-on (1.8 A)",
    "paper_stft": "paper's STFT (Eq. 24)",
    "amplitude_aware": "amplitude-aware (I(f, A))",
    "best_constant": "best constant current",
}
TITLES = {"elcentro": "El Centro", "mexico": "Mexico City", "northridge": "Northridge"}
PAPER_COLUMNS = {"passive_off": "passive_off", "passive_on": "passive_on", "semi_active": "paper_stft"}


def _cells(comparison: pd.DataFrame, quantity: str, floor: str) -> pd.DataFrame:
    return comparison[(comparison["quantity"] == quantity) & (comparison["floor"].astype(str) == floor)]


def _scale_figure(comparison: pd.DataFrame, out: Path) -> Path:
    records = list(dict.fromkeys(comparison["record"]))
    panels = (("rms_disp_mm", "5", "5th-floor RMS displacement"), ("peak_acc_g", "5", "5th-floor peak acceleration"))
    fig, axes = plt.subplots(len(panels), len(records), figsize=(4.2 * len(records), 6.4), squeeze=False)
    for row, (quantity, floor, label) in enumerate(panels):
        cells = _cells(comparison, quantity, floor)
        for col, record in enumerate(records):
            ax = axes[row, col]
            mine = cells[cells["record"] == record]
            baseline = mine[mine["controller"] == "no_tmd"].set_index("scale")["value"]
            for k, controller in enumerate(LABELS):
                line = mine[mine["controller"] == controller].set_index("scale")["value"]
                if controller != "no_tmd" and not line.empty:
                    ax.plot(line.index, line / baseline, f"C{k}o-", ms=3, label=LABELS[controller])
            ax.axhline(1.0, color="k", lw=0.6)
            scales = sorted(mine["scale"].unique())
            ax.set(xscale="log", title=f"{TITLES.get(record, record)}: {label}", xlabel="record scale")
            ax.set_xticks(scales, [f"{v:g}" for v in scales])
            ax.minorticks_off()
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_ylabel("over no TMD")
    axes[0, 0].legend(fontsize=7)
    return save_figure(fig, out)


def _trace_figure(traces: pd.DataFrame, out: Path) -> Path:
    records = list(dict.fromkeys(traces["record"]))
    # 11 in wide: the page shows it near full size, so the 9 pt legend and labels stay legible
    fig, axes = plt.subplots(len(records), 3, figsize=(11, 2.5 * len(records)), squeeze=False, sharex="row")
    for row, record in enumerate(records):
        for k, controller in enumerate(("paper_stft", "amplitude_aware")):
            d = traces[(traces["record"] == record) & (traces["controller"] == controller)]
            for col, (column, unit) in enumerate(
                (
                    ("estimate_hz", "dominant frequency [Hz]"),
                    ("estimate_mm", "amplitude [mm]"),
                    ("current_A", "current [A]"),
                )
            ):
                axes[row, col].plot(d["t_s"], d[column], f"C{k + 3}", lw=0.8, label=LABELS[controller])
                axes[row, col].set(ylabel=unit, title=TITLES.get(record, record))
                axes[row, col].grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("model time [s]")
    axes[0, 2].legend(fontsize=9, loc="upper right")  # El Centro's current falls to ~1 A: the upper right is clear
    return save_figure(fig, out)


def fifth_floor_beside_paper(comparison: pd.DataFrame, published: pd.DataFrame) -> pd.DataFrame:
    """5th floor at the records' own scale: the paper's three columns beside every controller of ours."""
    at_one = comparison[(comparison["scale"] == 1.0) & (comparison["floor"].astype(str) == "5")]
    wide = at_one.pivot_table(index=["record", "quantity"], columns="controller", values="value")
    wide = wide[[c for c in LABELS if c in wide.columns]].rename(columns=lambda c: f"ours: {LABELS[c]}")
    paper = published[published["floor"] == 5].set_index(["record", "quantity"])[list(PAPER_COLUMNS)]
    paper = paper.rename(columns=lambda c: f"paper: {c.replace('_', '-')}")
    return paper.join(wide, how="inner").reset_index()


def _reduction(values: pd.Series, column: str) -> float:
    return reduction_pct(values["passive_off"], values[column])


def _gap_paragraph(comparison: pd.DataFrame, published: pd.DataFrame) -> str:
    """Does a controller close the gap: El Centro's 5th-floor RMS displacement against passive-off, in points."""
    cells = comparison[(comparison["scale"] == 1.0) & (comparison["floor"].astype(str) == "5")]
    mine = cells[(cells["record"] == "elcentro") & (cells["quantity"] == "rms_disp_mm")]
    theirs = published[(published["record"] == "elcentro") & (published["quantity"] == "rms_disp_mm")]
    theirs = theirs[theirs["floor"] == 5]
    if mine.empty or theirs.empty:
        return ""
    values = mine.set_index("controller")["value"]
    paper = theirs.iloc[0]
    target = _reduction(paper, "semi_active")
    paper_on, ours_on = _reduction(paper, "passive_on"), _reduction(values, "passive_on")
    gaps = {c: abs(_reduction(values, c) - target) for c in ("paper_stft", "amplitude_aware", "best_constant")}
    parts = [f"{LABELS[c]} {_reduction(values, c):+.1f} % ({gaps[c]:.0f} points from it)" for c in gaps]
    closed = 100 * (1 - gaps["amplitude_aware"] / gaps["paper_stft"]) if gaps["paper_stft"] > 0 else 0.0
    return (
        "Does the amplitude-aware controller close the gap? On the paper's El Centro headline (5th-floor RMS "
        f"displacement against passive-off) the experiment measured {target:+.1f} % for semi-active; ours: "
        + "; ".join(parts)
        + f". The amplitude-aware controller closes {closed:.0f} % of the paper controller's gap"
        + (
            "; the best constant current does better still, so a controller that tracked the response better "
            "could gain more, yet even the best passive setting stays short of the experiment."
            if gaps["best_constant"] < gaps["amplitude_aware"]
            else "."
        )
        + f" What remains is the passive device: passive-on measured {paper_on:+.1f} % against passive-off and "
        f"gives {ours_on:+.1f} % here ({abs(ours_on - paper_on):.0f} points), because our damper at 1.8 A is far "
        "stiffer at building amplitudes than the experiment's. Which device law explains that is the model-form "
        "study's question; this one keeps the device as derived."
    )


def add_controller_section(doc, results: Path, fig_dir: Path, published: pd.DataFrame) -> None:
    path = results / "controller_comparison.csv"
    if not path.exists():
        return
    comparison = pd.read_csv(path, dtype={"floor": str})
    best = pd.read_csv(results / "controller_best_constant.csv")
    step = read_results_facts(results / "controller_facts.json")["constant_current_step_a"]
    doc.heading("Controllers across amplitude: Eq. 24, I(f, A) and the best constant current", 3)
    doc.paragraph(
        "On the calibrated building, each record scaled by "
        + ", ".join(f"{s:g}" for s in sorted(comparison["scale"].unique()))
        + " (times the calibrated shaker gain): no TMD, passive-off, passive-on, the paper's controller (Eq. 20-24 "
        "as published), the amplitude-aware controller and the best constant current. The amplitude-aware "
        "controller uses the same window, hop, band, delay and initial current; from the same transform it also "
        "reads the acceleration amplitude at the dominant frequency (the bin nearest to it, over the Hann window's "
        "gain at that offset), turns it into the 5th floor's displacement amplitude (over (2 pi f)^2), which is the "
        "base motion the pendulum feels, and sets the current from I(f, A) fitted to the resonance map. The best "
        "constant current is searched per record and scale on the 5th-floor RMS displacement (a grid over 0-3 A in "
        f"steps of {step:g} A, then a bounded Brent search): the most any passive setting reaches on that measure."
    )
    doc.figure(
        lambda: _scale_figure(comparison, fig_dir / "controllers_by_scale.png"),
        "Each controller over no TMD against the record's scale (below 1: the TMD helps).",
    )
    traces_path = results / "controller_traces.csv"
    if traces_path.exists() and traces_path.stat().st_size > 1:
        doc.figure(
            lambda: _trace_figure(pd.read_csv(traces_path), fig_dir / "controllers_traces.png"),
            "What the two controllers estimate and command over time (records at their own scale).",
        )
    beside = fifth_floor_beside_paper(comparison, published)
    if not beside.empty:
        gap = _gap_paragraph(comparison, published)
        if gap:
            doc.paragraph(gap)
        doc.paragraph("The 5th floor at the records' own scale, the paper's columns beside ours:")
        doc.table(beside, digits=4)
    claims_path = results / "controller_claims.csv"
    if claims_path.exists():
        claims = pd.read_csv(claims_path)
        held = {
            c: f"{(h['holds'] == 'yes').sum()} of {len(h)} (in sign {(h['sign'] == 'yes').sum()})"
            for c, h in claims.groupby("controller", sort=False)
        }
        doc.paragraph(
            "The paper's headline claims with each controller in the semi-active column, held in sign and size "
            "(in sign alone in brackets): "
            + "; ".join(f"{LABELS[c]} {n}" for c, n in held.items())
            + " (the passive-only claims are the same for every controller)."
        )
        doc.table(claims, digits=4)
    tables_path = results / "controller_tables.csv"
    if tables_path.exists():
        doc.heading("Tables 1-4 layout with each controller in the semi-active column (records at their own scale)", 4)
        doc.table(pd.read_csv(tables_path), digits=4)
    doc.heading("Best constant current per record and scale", 4)
    doc.table(best, digits=3)
    indices = comparison[comparison["floor"] == "all"]
    doc.heading("Indices over no TMD and the median current, every record, scale and controller", 4)
    doc.table(
        indices.pivot_table(index=["record", "scale", "controller"], columns="quantity", values="value").reset_index(),
        digits=4,
    )

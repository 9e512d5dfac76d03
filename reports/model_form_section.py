"""The model-form study's section: which device law explains Tables 1-4, fitted columns and predictions apart."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.validation.published.layout import reduction_pct  # noqa: E402
from mrptmd.validation.result_files import read_results_facts

from . import figures  # noqa: E402
from .controller_section import LABELS, TITLES, fifth_floor_beside_paper  # noqa: E402
from .figures import save_figure  # noqa: E402
from .robustness_part import robustness_part, search_words  # noqa: E402

QUANTITIES = {"peak_disp_mm": "peak disp. [mm]", "rms_disp_mm": "RMS disp. [mm]", "peak_acc_g": "peak acc. [g]"}
QUANTITIES |= {"rms_acc_g": "RMS acc. [g]"}


def _misfit_figure(summary: pd.DataFrame, facts: dict, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4.6))
    for k, (form, group) in enumerate(summary.groupby("form", sort=False)):
        for marker, (_, row) in zip("os", group.iterrows(), strict=False):
            # A failed fit's point is where its search stopped: drawn hollow, as a stop and not an optimum.
            hollow = {} if row["converged"] else {"mfc": "none"}
            ax.plot(row["calibration_misfit"], row["prediction_misfit"], f"C{k}{marker}", ms=8, **hollow)
        ax.plot([], [], f"C{k}o", label=form)
    ax.plot([], [], "o", color="0.5", label=f"zeta_1 held at {100 * facts['held_zeta_1']:g} %")
    ax.plot([], [], "s", color="0.5", label="zeta_1 free")
    if not summary["converged"].all():
        ax.plot([], [], "o", color="0.5", mfc="none", label="hollow: the fit failed (not ranked)")
    ax.set(
        xlabel=f"calibration misfit (RMS log error, {facts['fitted_numbers']} fitted numbers)",
        ylabel=f"prediction misfit (RMS log error, {facts['predicted_numbers']} predicted numbers)",
        title="Misfit on the fitted columns against misfit on the predictions",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, out)


def _profiles_figure(profiles: pd.DataFrame, damping: str, record: str, summary: pd.DataFrame, out: Path) -> Path:
    """One record's per-floor profiles: a row per mode, a column per quantity. One figure per record (not all 24
    panels in one) so that the panels stay legible at the page's width; three x ticks, since the values are
    printed to three digits and more ticks run into each other; the legend in a panel of its own, not over data."""
    from matplotlib.ticker import MaxNLocator

    models = summary[summary["damping"] == damping]["model"].tolist()
    cells = profiles[profiles["record"] == record]
    modes = list(dict.fromkeys(cells["mode"]))
    fig = plt.figure(figsize=(11, 2.6 * len(modes) + 1.0))
    grid = fig.add_gridspec(len(modes) + 1, len(QUANTITIES), height_ratios=[1] * len(modes) + [0.28])
    first = fig.add_subplot(grid[0, 0])
    axes = [
        [fig.add_subplot(grid[r, c], sharey=first) if (r, c) != (0, 0) else first for c in range(4)]
        for r in range(len(modes))
    ]
    for row, mode in enumerate(modes):
        for col, (quantity, label) in enumerate(QUANTITIES.items()):
            ax = axes[row][col]
            if col:
                ax.tick_params(labelleft=False)
            here = cells[(cells["mode"] == mode) & (cells["quantity"] == quantity)]
            reference = here[here["model"] == models[0]].sort_values("floor")
            role = reference["role"].iloc[0] if not reference.empty else ""
            for k, model in enumerate(models):
                line = here[here["model"] == model].sort_values("floor")
                failed = not bool(summary.set_index("model").loc[model, "converged"])
                label = f"model: {model.split(' (')[0]}" + (" (fit failed)" if failed else "")
                ax.plot(line["ours"], line["floor"], f"C{k}{'--' if failed else '-'}", lw=1.3, label=label)
            ax.plot(reference["published"], reference["floor"], "ko", mfc="none", ms=6, label="published (Tables 1-4)")
            ax.set_title(f"{mode.replace('_', '-')}: {label}\n[{role}]", fontsize=10)
            ax.xaxis.set_major_locator(MaxNLocator(nbins=3, min_n_ticks=2))
            ax.tick_params(labelsize=9)
            ax.grid(alpha=0.3)
            ax.set_yticks(range(1, 6))
        axes[row][0].set_ylabel("floor", fontsize=10)
    key = fig.add_subplot(grid[-1, :])  # the legend's own panel, under the data
    key.axis("off")
    key.legend(*first.get_legend_handles_labels(), loc="center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle(f"{TITLES.get(record, record)}: per-floor response of each device model ({damping})", fontsize=12)
    return save_figure(fig, out)


def _failures(summary: pd.DataFrame, facts: dict) -> str:
    failed = summary[~summary["converged"]]
    if failed.empty:
        return f"Every fit converged within {facts['search']['evaluations']} residual calls per start. "
    return (
        f"{len(failed)} of {len(summary)} fits failed (budget {facts['search']['evaluations']} residual calls per "
        "start), so their misfits are where a search stopped and they are not ranked: "
        + "; ".join(f"{row.model} ({row.fit})" for row in failed.itertuples())
        + ". "
    )


def _verdict(summary: pd.DataFrame, facts: dict, published_range: str) -> str:
    if facts["best_model"] is None:
        return _failures(summary, facts) + "No fit converged, so no model is named best."
    failures = _failures(summary, facts)
    summary = summary[summary["converged"]]
    best = summary[summary["model"] == facts["best_model"]].iloc[0]
    best_predictor = summary.loc[summary["prediction_misfit"].idxmin()]
    keeps = summary["keeps_figure_6"].astype(bool)
    published = summary[summary["form"] == "published"]["prediction_misfit"].min()
    if facts.get("chosen_by") != "aicc":  # results written before the choice moved onto the fitted numbers
        return failures + (
            f"These results chose {best['model']} by its prediction misfit ({best['prediction_misfit']:.3f}), on the "
            "numbers it is judged on: an earlier version's choice. Run validate again for the model chosen on the "
            "fitted numbers alone."
        )
    text = failures + (
        f"Chosen on the {facts['fitted_numbers']} fitted numbers alone (the lowest AICc of the converged fits): "
        f"{best['model']}, AICc {best['aicc']:.1f}, calibration misfit {best['calibration_misfit']:.3f}. Judged on "
        f"the {facts['predicted_numbers']} numbers it was not fitted on: RMS log error {best['prediction_misfit']:.3f} "
        f"(the published element's best: {published:.3f}), largest error {best['largest_prediction_error_pct']:.0f} %, "
        f"claims {best['claims_held']}, fitted constants {best['device_constants']}. "
    )
    amplitude = f"{facts['resonance_amplitude_mm']:g} mm"
    if keeps[best.name]:
        text += f"It keeps the published device behaviour at {amplitude}. "
    else:
        text += (
            f"It loses Figure 6: at {amplitude} its 0 A and 3 A resonances are {best['resonance_0A_hz']:.2f} and "
            f"{best['resonance_3A_hz']:.2f} Hz against the published {published_range}, so it fits the building "
            "at the device's expense. "
        )
    if best_predictor.name != best.name:
        text += (
            f"The lowest prediction misfit of the converged fits is {best_predictor['model']}'s "
            f"({best_predictor['prediction_misfit']:.3f}, AICc {best_predictor['aicc']:.1f}): what fits the El Centro "
            "passive columns best is not what predicts the rest best, and choosing on the predictions would make "
            "them a fit, not a test. "
        )
    keepers = summary[keeps]
    if not keepers.empty and not keeps[best.name]:
        alt = keepers.loc[keepers["aicc"].idxmin()]
        text += (
            f"Of the models that keep Figure 6, the lowest AICc is {alt['model']}'s ({alt['aicc']:.1f}, prediction "
            f"misfit {alt['prediction_misfit']:.3f}). "
        )
    return text


def _headlines(comparison: pd.DataFrame, published: pd.DataFrame) -> str:
    """The paper's two headline measures on the best device: reductions against passive-off and passive-on."""
    cells = comparison[(comparison["scale"] == 1.0) & (comparison["floor"].astype(str) == "5")]
    parts = []
    for record, quantity, against, label in (
        ("elcentro", "rms_disp_mm", "passive_off", "El Centro 5th-floor RMS displacement against passive-off"),
        ("mexico", "peak_disp_mm", "passive_on", "Mexico City 5th-floor peak displacement against passive-on"),
        ("mexico", "peak_acc_g", "passive_on", "Mexico City 5th-floor peak acceleration against passive-on"),
    ):
        mine = cells[(cells["record"] == record) & (cells["quantity"] == quantity)].set_index("controller")["value"]
        ref = published[(published["record"] == record) & (published["quantity"] == quantity)]
        ref = ref[ref["floor"] == 5]
        if mine.empty or ref.empty:
            continue
        ref = ref.iloc[0]
        paper_semi = reduction_pct(ref[against], ref["semi_active"])
        ours = {c: reduction_pct(mine[against], mine[c]) for c in ("passive_on", "paper_stft", "amplitude_aware")}
        text = f"{label}: semi-active {paper_semi:+.1f} % in the paper; ours, paper's controller "
        text += f"{ours['paper_stft']:+.1f} %"
        text += f", amplitude-aware {ours['amplitude_aware']:+.1f} %"
        if against == "passive_off":
            paper_on = reduction_pct(ref["passive_off"], ref["passive_on"])
            text += f" (passive-on {ours['passive_on']:+.1f} %, paper {paper_on:+.1f} %, a fitted column)"
        parts.append(text)
    return "The headlines on this device (positive: the controller is better). " + "; ".join(parts) + "."


def add_model_form_section(doc, results: Path, fig_dir: Path, published: pd.DataFrame) -> None:
    path = results / "model_forms.csv"
    if not path.exists():
        return
    summary = pd.read_csv(path)
    facts = read_results_facts(results / "model_form_facts.json")
    profiles = pd.read_csv(results / "model_form_profiles.csv")
    doc.heading("Which device model explains Tables 1-4 (model-form study)", 3)
    doc.paragraph(
        "Candidates (each derived in derivation/device_forms.py and generated): "
        + "; ".join(f"{name}: {text}" for name, text in facts["candidates"].items())
        + ". Each is fitted with the building's first-mode frequency, first-storey stiffness ratio and shaker gain "
        f"to the {facts['fitted_numbers']} numbers of the El Centro passive-off and passive-on columns of Tables 1-2 "
        "(least squares on the log-ratios), with the first-mode damping held at "
        f"{100 * facts['held_zeta_1']:g} % (small welded steel shear frames with bolted floor plates typically show "
        "0.5-2 % in free vibration) and, separately, free within "
        f"{100 * facts['zeta_1_range'][0]:g}-{100 * facts['zeta_1_range'][1]:g} %. Everything else is a prediction: "
        "El Centro semi-active (the paper's controller) and all of Mexico City. Beside the misfits, the 0 A and 3 A "
        f"resonances at {facts['resonance_amplitude_mm']:g} mm say whether the fitted device still shows Figures 5-6. "
        f"Each fit starts from the calibrated building and from {search_words(facts['search'])}, every start to "
        f"its own convergence test (difference step {facts['search']['diff_step']:g})."
    )
    checks = pd.read_csv(results / "checks.csv").set_index("id")["published"]
    published_range = f"{checks['resonance_0A']:g} and {checks['resonance_3A']:g} Hz"
    doc.paragraph(_verdict(summary, facts, published_range))
    doc.figure(
        lambda: _misfit_figure(summary, facts, fig_dir / "model_forms_misfit.png"),
        "Each model's misfit on the fitted columns against its misfit on the predicted ones.",
    )
    for k, damping in enumerate(dict.fromkeys(summary["damping"])):
        for record in dict.fromkeys(profiles["record"]):
            doc.figure(
                lambda damping=damping, k=k, record=record: _profiles_figure(
                    profiles, damping, record, summary, fig_dir / f"model_forms_profiles_{k}_{record}.png"
                ),
                f"Per-floor profiles of every model against Tables 1-4, {TITLES.get(record, record)}, {damping}; "
                "[fitted] and [prediction] marked.",
            )
    headline = facts["summary_columns"]
    doc.table(summary[[*headline, "keeps_figure_6"]], digits=4)
    robustness_part(doc, results, "model_form", "the model of the lowest AICc")
    doc.heading("Fitted constants, damping and AICc", 4)
    doc.table(summary.drop(columns=[c for c in (*headline, "keeps_figure_6") if c != "model"]), digits=4)
    doc.heading("Errors per table, fitted and predicted cells apart", 4)
    doc.table(pd.read_csv(results / "model_form_tables.csv"), digits=3)
    doc.heading("The paper's claims under each model", 4)
    doc.table(pd.read_csv(results / "model_form_claims.csv"), digits=4)

    if facts["best_model"] is None:
        return
    doc.heading(f"The chosen model, {facts['best_model']}: its map and its controllers", 4)
    if (results / "model_form_amplitude_map.csv").exists():
        doc.figure(
            lambda: figures.amplitude_heat_map(
                results, fig_dir / "model_form_heat_map.png", "model_form_amplitude_map.csv", " (chosen device model)"
            ),
            "Resonance over current and amplitude with the chosen device model (lowest AICc).",
        )
    controllers = results / "model_form_controllers.csv"
    if controllers.exists():
        comparison = pd.read_csv(controllers, dtype={"floor": str})
        beside = fifth_floor_beside_paper(comparison, published)
        doc.paragraph(
            "The controller study again on this device (its own I(f, A) for the amplitude-aware controller), 5th floor "
            "at the records' own scale beside the paper: "
            + ", ".join(LABELS[c] for c in LABELS if f"ours: {LABELS[c]}" in beside.columns)
            + "."
        )
        doc.table(beside, digits=4)
        doc.paragraph(_headlines(comparison, published))

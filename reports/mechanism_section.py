"""The mechanism study's section: each candidate fitted on the rig and El Centro passive, judged on the rest."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.validation.result_files import read_results_facts

from .figures import save_figure  # noqa: E402
from .robustness_part import robustness_part, search_words  # noqa: E402

MODES = ("passive_off", "passive_on", "semi_active")


MARKERS = "osD^vP*Xh<>"


def _style(k: int) -> dict:
    """A colour and a marker per mechanism: more mechanisms than the ten default colours stay apart."""
    return {"color": plt.get_cmap("tab20")(k % 20), "marker": MARKERS[k % len(MARKERS)], "ls": "none"}


def _misfit_figure(summary: pd.DataFrame, facts: dict, out: Path) -> Path:
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4))
    target = facts["target"]
    for k, row in enumerate(summary.itertuples()):
        # A failed fit's point is where its search stopped, not its optimum: hollow, and named so.
        hollow = {} if row.converged else {"mfc": "none"}
        label = row.model if row.converged else f"{row.model} (fit failed)"
        left.plot(row.calibration_misfit, row.prediction_misfit, ms=8, label=label, **_style(k), **hollow)
        right.plot(row.resonance_0A_hz, row.resonance_3A_hz, ms=8, alpha=0.8, **_style(k), **hollow)
    left.axhline(target["prediction_misfit"], color="k", ls=":", lw=1, label="target (prediction)")
    left.set(
        xlabel=f"calibration misfit (RMS log error, {facts['fitted_cells']} fitted numbers)",
        ylabel=f"prediction misfit (RMS log error, {facts['predicted_cells']} predicted numbers)",
        title="Tables 1-4: fitted against predicted",
    )
    (f0, _), (f3, _) = facts["rig_targets_hz"][:2]
    box = target["rig_hz"]
    right.add_patch(plt.Rectangle((f0 - box, f3 - box), 2 * box, 2 * box, fill=False, ls=":", label="target"))
    right.plot(f0, f3, "k*", ms=12, label="rig (Figure 6)")
    amplitude = f"{facts['rig_amplitude_mm']:g} mm"
    right.set(
        xlabel=f"resonance at 0 A, {amplitude} [Hz]", ylabel=f"resonance at 3 A, {amplitude} [Hz]", title="The rig"
    )
    for ax in (left, right):
        ax.grid(alpha=0.3)
    left.legend(fontsize=7)
    right.legend(fontsize=7)
    return save_figure(fig, out)


def _mexico_figure(cells: pd.DataFrame, out: Path, failed=frozenset()) -> Path:
    """Mexico City peak acceleration per floor, every mechanism beside the paper (the 2-3x of the model-form study)."""
    peak = cells[(cells["record"] == "mexico") & (cells["quantity"] == "peak_acc_g")]
    fig, axes = plt.subplots(1, len(MODES), figsize=(12, 3.8), sharey=True)
    for ax, mode in zip(axes, MODES, strict=True):
        group = peak[peak["mode"] == mode]
        reference = group[group["model"] == group["model"].iloc[0]].sort_values("floor")
        ax.plot(reference["published"], reference["floor"], "ko-", mfc="none", lw=2, label="paper (Table 4)")
        for k, (model, line) in enumerate(group.groupby("model", sort=False)):
            line = line.sort_values("floor")
            # A failed fit's lines are where its search stopped: dashed and named so, never read as a prediction.
            style = {**_style(k), "ls": "--" if model in failed else "-"}
            label = f"{model} (fit failed)" if model in failed else model
            ax.plot(line["ours"], line["floor"], lw=1, ms=3, label=label, **style)
        ax.set(title=f"Mexico City {mode.replace('_', '-')}", xlabel="peak absolute acceleration [g]")
        ax.set_yticks(range(1, 6))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("floor")
    axes[-1].legend(fontsize=6, loc="lower right")
    return save_figure(fig, out)


def _profiles_figure(profiles: pd.DataFrame, facts: dict, out: Path) -> Path:
    constants = list(dict.fromkeys(profiles["constant"]))
    columns = min(3, len(constants))
    rows = int(np.ceil(len(constants) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.0 * rows), squeeze=False)
    best = {c["constant"]: c["value"] for c in facts["constants"]}
    for ax, constant in zip(axes.ravel(), constants, strict=False):
        line = profiles[profiles["constant"] == constant].sort_values("value")
        # Relative to the optimum, on a linear axis: the profiles span a few standard errors, too little for log ticks.
        ax.plot(line["value"] / best[constant], line["cost"], "C0o-")
        ax.axvline(1.0, color="k", lw=0.8, ls=":")
        # Log cost: a point whose re-optimisation failed sits far above the rest without flattening them.
        ax.set(xlabel=f"{constant} / {best[constant]:.4g}", ylabel="calibration cost", yscale="log")
        ax.ticklabel_format(axis="x", style="plain", useOffset=False)
        # a cost spanning less than a decade gets only minor log ticks, labelled "7.4 x 10^1": plain numbers read
        ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.3g"))
        ax.yaxis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%.3g"))
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(constants) :]:
        ax.set_visible(False)
    fig.suptitle(f"Profiles of the calibration cost, {facts['defended']} (the others re-optimised)", fontsize=10)
    return save_figure(fig, out)


def bands_figure(bands: pd.DataFrame, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 5))
    inside = bands["inside"].astype(bool)
    ratio_low, ratio_high = bands["q05"] / bands["published"], bands["q95"] / bands["published"]
    order = np.arange(len(bands))
    ax.vlines(order, ratio_low, ratio_high, color=np.where(inside, "C2", "C3"), lw=2)
    ax.plot(order, bands["ours"] / bands["published"], "k.", ms=3)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set(
        yscale="log",
        xlabel="predicted cell (El Centro semi-active, then Mexico City off, on, semi-active)",
        ylabel="ours / published (90 % band)",
        title=f"Bands on the {len(bands)} predicted numbers: {inside.mean():.0%} hold the paper's value",
    )
    ax.grid(alpha=0.3)
    return save_figure(fig, out)


def _verdict(summary: pd.DataFrame, facts: dict) -> str:
    target = facts["target"]
    (f0, _), (f3, _) = facts["rig_targets_hz"][:2]
    if facts["meets_target"]:
        opening = f"Meeting the target: {', '.join(facts['meets_target'])}."
    else:
        opening = (
            f"No candidate meets the target (both {facts['rig_amplitude_mm']:g} mm resonances within "
            f"{target['rig_hz']:g} Hz of {f0:g} and {f3:g} Hz, the {facts['predicted_cells']} predicted numbers within "
            f"an RMS log error of {target['prediction_misfit']:g}, the "
            f"Mexico City 5th-floor peak accelerations within {100 * target['mexico_peak_share']:g} %)."
        )
    misses = []
    for row in summary[summary["converged"]].itertuples():
        fails = []
        if abs(row.resonance_0A_hz - f0) > target["rig_hz"] or abs(row.resonance_3A_hz - f3) > target["rig_hz"]:
            fails.append(f"rig {row.resonance_0A_hz:.2f}/{row.resonance_3A_hz:.2f} Hz")
        if row.prediction_misfit >= target["prediction_misfit"]:
            fails.append(f"prediction misfit {row.prediction_misfit:.2f}")
        if row.mexico_peak_acc_5_error_pct > 100 * target["mexico_peak_share"]:
            fails.append(f"Mexico City floor 5 up to {row.mexico_peak_acc_5_error_pct:.0f} % off")
        misses.append(f"{row.model}: {', '.join(fails) if fails else 'meets it'}")
    failed = summary[~summary["converged"]]
    failures = (
        f" {len(failed)} fit(s) failed and are not ranked, their misfits being where a search stopped: "
        + "; ".join(f"{row.model} ({row.fit.removeprefix('failed: ')})" for row in failed.itertuples())
        + "."
        if len(failed)
        else " Every fit converged."
    )
    if facts["defended"] is None:
        return (
            f"{opening} No fit converged within {facts['settings']['evaluations']} residual calls per start, so no "
            "mechanism is defended and no misfit here is a result (raise the evaluations per start)."
        )
    best = summary.set_index("model").loc[facts["defended"]]
    summary = summary[summary["converged"]]
    lowest = summary.loc[summary["prediction_misfit"].idxmin()]
    ours = summary["mexico_peak_acc_5_g"].str.split(" / ").apply(lambda v: [float(x) for x in v])
    paper = summary["mexico_peak_acc_5_paper_g"].str.split(" / ").apply(lambda v: [float(x) for x in v])
    ratios = np.array([np.array(o) / np.array(p) for o, p in zip(ours, paper, strict=True)])
    worst_each = ratios.max(axis=1)
    calmest = summary["model"].iloc[int(np.argmin(worst_each))]
    reference = summary["model"].iloc[0]
    spread = (
        f"{calmest}'s {ratios[int(np.argmin(worst_each))].min():.1f}-{worst_each.min():.1f} times, against "
        f"{ratios[0].min():.1f}-{worst_each[0]:.1f} for {reference}"
    )
    if (ratios > 1).all():
        closing = (
            f" Every candidate over-predicts the Mexico City 5th-floor peaks (passive-off, passive-on, semi-active), "
            f"the least by {spread}."
        )
    else:
        closing = f" Mexico City 5th-floor peaks against the paper's: from {spread}."
    return (
        f"{opening}{failures} Candidate by candidate: {'; '.join(misses)}. The defended model ("
        f"{facts['selection']}) "
        f"is {facts['defended']} ({_evidence_words(best)}AICc {best['aicc']:.1f}, {best['fit']}, prediction misfit "
        f"{best['prediction_misfit']:.3f}); the lowest prediction misfit of all is {lowest['model']}'s "
        f"({lowest['prediction_misfit']:.3f})." + closing
    )


def _evidence_words(row) -> str:
    """'log evidence -17.5 +- 0.04 (nested sampling), ' or '' where the row has none."""
    value = row.get("log_evidence", np.nan)
    if not np.isfinite(value):
        return ""
    error = row.get("log_evidence_error", np.nan)
    spread = f" +- {error:.2f}" if np.isfinite(error) else ""
    return f"log evidence {value:.2f}{spread} ({row['evidence_method']}), "


def evidence_paragraph(summary: pd.DataFrame, facts: dict) -> str:
    """What the evidence says, ranked, and how far each sampled value lies from its Laplace approximation."""
    evidence = facts.get("evidence") or {}
    converged = summary[summary["converged"] & np.isfinite(summary["log_evidence"].astype(float))]
    if converged.empty:
        return "No converged fit has a finite evidence."
    ranked = converged.sort_values("log_evidence", ascending=False)
    settings = evidence.get("settings")
    method = (
        f"by nested importance sampling (nautilus, {settings['live']} live points, to an effective sample of "
        f"{settings['effective']}, seed {settings['seed']}) for every converged fit within "
        f"{evidence['window_nats']:g} nats of the best Laplace approximation, by that approximation elsewhere"
        if settings
        else "by the Laplace approximation about each converged fit (no sampler in this run)"
    )
    sampled = ranked[ranked["evidence_method"].str.startswith("nested")]
    gaps = "; ".join(
        f"{row.model} {row.log_evidence:.2f} against {row.log_evidence_laplace:.2f}" for row in sampled.itertuples()
    )
    sampler_check = f" Sampled beside Laplace: {gaps}." if gaps else ""
    # A sampler stopped at its budget leaves a Laplace value that is not set beside the sampled ones (the verdict
    # calls it unresolved): the runner-up is the next of the ranked.
    stopped = ranked["evidence_method"].str.contains("stopped at its budget")
    rankable = ranked[~stopped] if sampled.shape[0] else ranked
    runner_up = rankable.iloc[1] if len(rankable) > 1 else None
    against = (
        f" Against the runner-up, {runner_up['model']}, the log Bayes factor is {-runner_up['log_bayes_factor']:.2f} "
        f"(a factor of {np.exp(-runner_up['log_bayes_factor']):.3g})."
        if runner_up is not None
        else ""
    )
    groups = ", ".join(evidence.get("groups", []))
    low, high = evidence.get("sigma_bounds", (np.nan, np.nan))
    return (
        "The evidence (the likelihood averaged over the prior: uniform in each constant's logarithm within its "
        "bounds) weighs fit against the room a model has to fit. Its likelihood has one Gaussian error scale per "
        f"group ({groups}): the rig's at its stated precision, each cell class's a model discrepancy, log-uniform on "
        f"{low:g}-{high:g} and integrated out in closed form. Computed {method}." + sampler_check + against + " "
        "A log Bayes factor above 1 is worth noting, above 3 strong, above 5 decisive (Kass and Raftery's scale in "
        "natural logarithms, halved); it depends on the bounds, which are the constants' physical ranges."
    )


def _constants_paragraph(facts: dict) -> str:
    refit = facts.get("refit_from_profile")
    opening = ""
    if refit and refit.get("refit", "").startswith("failed"):
        opening = (
            f"The fit ended at a cost of {refit['previous_cost']:.4g}; a profile point ({refit['constant']} = "
            f"{refit['value']:.4g}) lay below it, and the fit from there {refit['refit']}, so the first fit stands: "
            "it is not the lowest point its own profiles found. "
        )
    elif refit:
        opening = (
            f"The first fit ended at a cost of {refit['previous_cost']:.4g}; a profile point ({refit['constant']} = "
            f"{refit['value']:.4g}) lay below it, so the model was fitted again from there and profiled anew. "
        )
    parts = []
    for c in facts["constants"]:
        bound = " (at its bound)" if c["at_bound"] else ""
        parts.append(f"{c['constant']} = {c['value']:.4g} (90 %: {c['low_90']:.3g}-{c['high_90']:.3g}){bound}")
    return (
        opening
        + f"{facts['defended']}'s constants with Gauss-Newton (Laplace) 90 % intervals: "
        + "; ".join(parts)
        + ". "
        f"Its linearised 90 % bands hold {100 * facts['band_coverage']:.0f} % of the {facts['predicted_cells']} "
        "published predicted values from the constants' uncertainty alone, and "
        f"{100 * facts['predictive_coverage']:.0f} % with a cell's scatter about the model as the fit shows it "
        f"(a log-ratio standard deviation of {facts['cell_scatter']:.3f}); a band that held the paper's values at its "
        "nominal rate would hold about nine in ten."
    )


def add_mechanism_section(doc, results: Path, fig_dir: Path) -> None:
    path = results / "mechanisms.csv"
    if not path.exists():
        return
    summary = pd.read_csv(path)
    facts = read_results_facts(results / "mechanism_facts.json")
    cells = pd.read_csv(results / "mechanism_cells.csv")
    doc.heading("Mechanisms: rig and building together (mechanism study)", 3)
    settings = facts["settings"]
    doc.paragraph(
        "Each candidate (derived in derivation/device_forms.py, generated, run by the compiled cores; the test-chain "
        "parts in validation/building/test_chain.py) is fitted, with the building's four unknowns, on the rig and the "
        f"El Centro passive columns together ({facts['n_data']} numbers: the {facts['rig_amplitude_mm']:g} mm "
        "resonances at 0 A and 3 A and 2.5 A equal to 3 A, each over its stated precision, and the "
        f"{facts['fitted_cells']} passive-off and passive-on numbers as log-ratios over a cell scale of "
        f"{facts['cell_scale']:g}), by the shared least-squares routine. Its starts: the simplest mechanism from "
        "several buildings, every other from the optima of the mechanisms it extends, and each also from "
        f"{search_words(settings)}. Every start runs to its own convergence test (forward differences of relative step "
        f"{settings['diff_step']:g}); {settings['evaluations']} residual calls per start is a guard, and a fit whose "
        "best start reaches it has failed: it is shown, hollow, and not ranked. 'Starts reach its cost' counts the "
        f"converged starts within {100 * facts['agreement']:g} % of the best cost: one alone is an optimum no other "
        "start confirms. "
        f"The {facts['predicted_cells']} other numbers (El Centro semi-active, all of Mexico City) are predictions."
    )
    doc.paragraph(_verdict(summary, facts))
    if "log_evidence" in summary and np.isfinite(summary.loc[summary["converged"], "log_evidence"]).any():
        doc.paragraph(evidence_paragraph(summary, facts))
        doc.figure(
            lambda: _evidence_figure(summary, fig_dir / "mechanisms_evidence.png"),
            "Each converged mechanism's log evidence (filled: nested sampling with its error; hollow: the Laplace "
            "approximation) relative to the best, "
            "beside its AICc (as -AICc/2, on the same scale of log-likelihood units): a model the two rank apart is "
            "one whose room to fit the criteria weigh differently.",
        )
    _cv_part(doc, results, summary, facts, fig_dir)
    doc.figure(
        lambda: _misfit_figure(summary, facts, fig_dir / "mechanisms_misfit.png"),
        "Each mechanism: misfit on the fitted and the predicted numbers (left), and the rig resonances it keeps "
        "(right).",
    )
    doc.figure(
        lambda: _mexico_figure(cells, fig_dir / "mechanisms_mexico.png", frozenset(facts.get("failed_fits", []))),
        "Mexico City peak floor accelerations (all predictions) under every mechanism, beside Table 4.",
    )
    # What every candidate is fitted on is one sentence above, not a column of the same long text in every row.
    doc.table(summary[[c for c in facts["summary_columns"] if c != "fitted_on"]], digits=4)
    if facts["defended"] is not None:
        _defended_part(doc, results, facts, fig_dir)
        _predictive_part(doc, results, facts, fig_dir)
    robustness_part(doc, results, "mechanism", "the defended model")
    _platform_part(doc, results)
    _verdict_part(doc, facts)
    doc.heading("Every mechanism: constants, Mexico City floor 5, convergence", 4)
    doc.table(summary.drop(columns=[c for c in facts["summary_columns"] if c != "model"]), digits=4)
    doc.heading("Errors per table, fitted and predicted cells apart", 4)
    doc.table(pd.read_csv(results / "mechanism_tables.csv"), digits=3)
    doc.heading("The paper's claims under each mechanism", 4)
    doc.table(pd.read_csv(results / "mechanism_claims.csv"), digits=4)


def _named(models, candidates) -> str:
    return ", ".join(f"{m} ({candidates[m]['log_bayes_factor']:+.2f})" for m in models) or "none"


def referee_paragraph(verdict: dict) -> str:
    """The verdict a referee can check: what the evidence supports and excludes, what the paper's account of its
    tests contradicts, each record's drive gain, and the measurement that would decide between the survivors."""
    candidates = verdict["candidates"]
    order = verdict["order"]
    by_class = {
        c: [m for m in order if candidates[m]["class"] == c] for c in ("disfavoured", "excluded by the evidence")
    }
    text = (
        f"What the data support: by the evidence on the fitted data (log Bayes factor against the defended model in "
        f"brackets), within {-verdict['supported_within']:g} nats: {_named(verdict['supported'], candidates)}; "
        f"disfavoured (up to {-verdict['excluded_at']:g} nats behind): {_named(by_class['disfavoured'], candidates)}; "
        f"excluded ({-verdict['excluded_at']:g} nats or more behind): "
        f"{_named(by_class['excluded by the evidence'], candidates)}."
    )
    if verdict["failed"]:
        text += f" No verdict on the fits that failed: {', '.join(verdict['failed'])}."
    if verdict.get("unresolved"):
        text += (
            " Unresolved, their samplers having stopped at their budget (the Laplace value in brackets, not set "
            f"beside the sampled ones): {_named(verdict['unresolved'], candidates)}."
        )
    flags = verdict["platform_flags"]
    if flags:
        parts = []
        for model, rows in flags.items():
            changes = ", ".join(
                f"{row['record']} {row['asked_mm']:.1f} -> {row['table_mm']:.1f} mm ({100 * row['change']:+.0f} %)"
                for row in rows
            )
            parts.append(f"{model} ({changes})")
        text += (
            " What the paper's account of its tests contradicts: a fitted table that changes a record's "
            f"peak-to-peak stroke by more than {100 * verdict['stroke_change']:g} %, where Section 4.2 says the "
            "records were adjusted by the 1:4 time scale alone and the same platform ran Northridge (the largest "
            "stroke of the three): " + "; ".join(parts) + ". Such a table is a drive prepared otherwise than "
            "the paper says, or a fit of something else."
        )
    gains = verdict["drive_gains"]
    if gains:
        low, high = verdict["drive_gain_ratio_range"]
        text += (
            " Each record's drive gain, the shaker gain its passive columns ask for when fitted alone (El Centro: "
            "the study's fit; Mexico City: the reverse fold): Mexico City's over El Centro's is "
            f"{low:.2f}-{high:.2f} across the mechanisms. The paper gives the records' time scale, "
            "not their amplitude scale; a ratio far from 1 says the model needs Mexico City played weaker (or "
            "stronger) than El Centro's normalisation, which the table's recorded peak acceleration would confirm "
            "or exclude."
        )
    survivors = verdict["survivors"]
    text += (
        f" Surviving both the evidence and the platform: {', '.join(survivors)}."
        if survivors
        else " No candidate survives both the evidence and the platform."
    )
    deciding = verdict.get("deciding")
    if deciding:
        first, second = deciding["between"]
        measurement = deciding["measurement"]
        stop = "" if measurement.endswith(("?", ".")) else "."
        text += f" What would decide between {first} and {second}: {measurement}{stop}"
    return text


def _drive_gain_table(verdict: dict) -> pd.DataFrame:
    rows = [
        {
            "model": model,
            "El Centro gain": g["elcentro"],
            "Mexico City gain": g["mexico"],
            "Mexico City / El Centro": g["mexico_over_elcentro"],
        }
        for model, g in verdict["drive_gains"].items()
    ]
    return pd.DataFrame(rows)


def _verdict_part(doc, facts: dict) -> None:
    verdict = facts.get("verdict")
    if not verdict or not verdict.get("candidates"):
        return
    doc.heading("The verdict: what the data support, what they exclude, what would decide", 4)
    doc.paragraph(referee_paragraph(verdict))
    if verdict["drive_gains"]:
        doc.table(_drive_gain_table(verdict), digits=3)


def cv_sentence(summary: pd.DataFrame, folds: pd.DataFrame, facts: dict) -> str:
    """What the folds say: the lowest cross-validated error, and where it and the evidence part."""
    fold_names = list(dict.fromkeys(folds["fold"]))
    finite = summary[np.isfinite(summary["cv_error"].astype(float))]
    opening = (
        f"Cross-validation: each converged mechanism on {len(fold_names)} folds ({', '.join(fold_names)}): the "
        "study's own (fitted on El Centro, judged on the Mexico City passive columns), its reverse (fitted on Mexico "
        "City's passive columns, judged on El Centro's), and each table of the passive columns left out in turn "
        "(fitted on the other three). Each fold is refitted from the study's optimum (one start: a fold tests what "
        "the data support near the fit, not another search). The error is the RMS log error on the judged cells, "
        "averaged over the folds; a fold whose fit failed leaves its mechanism without one."
    )
    if finite.empty:
        return opening + " No mechanism has every fold converged."
    best = finite.loc[finite["cv_error"].astype(float).idxmin()]
    defended = facts.get("defended")
    relation = (
        "the defended model too"
        if best["model"] == defended
        else f"not the defended {defended}"
        + (
            f" ({float(summary.set_index('model').loc[defended, 'cv_error']):.3f})"
            if defended in set(finite["model"])
            else " (which has no cross-validated error)"
        )
    )
    return opening + f" The lowest is {best['model']}'s, {best['cv_error']:.3f}: {relation}."


def _cv_part(doc, results: Path, summary: pd.DataFrame, facts: dict, fig_dir: Path) -> None:
    path = results / "mechanism_cv.csv"
    if not path.exists() or "cv_error" not in summary:
        return
    folds = pd.read_csv(path)
    if folds.empty:
        return
    doc.paragraph(cv_sentence(summary, folds, facts))
    doc.figure(
        lambda: _cv_figure(folds, fig_dir / "mechanisms_cv.png"),
        "Each mechanism's error on each fold's judged cells (RMS log error; hollow: the fold's fit failed).",
    )
    doc.table(folds.pivot(index="model", columns="fold", values="judged_error").reset_index(), digits=3)


def _cv_figure(folds: pd.DataFrame, path: Path) -> Path:
    models = list(dict.fromkeys(folds["model"]))
    names = list(dict.fromkeys(folds["fold"]))
    fig, ax = plt.subplots(figsize=(8, 0.4 * len(models) + 1.8))
    for j, fold in enumerate(names):
        rows = folds[folds["fold"] == fold].set_index("model").reindex(models)
        ok = rows["fit"].astype(str).str.startswith("converged").to_numpy()
        y = np.arange(len(models)) + (j - len(names) / 2) * 0.08
        ax.plot(rows["judged_error"].to_numpy()[ok], y[ok], "o", color=f"C{j}", ms=4, label=fold)
        ax.plot(rows["judged_error"].to_numpy()[~ok], y[~ok], "o", mfc="none", color=f"C{j}", ms=4)
    ax.set_yticks(np.arange(len(models)), models)
    ax.set_xlabel("RMS log error on the judged cells")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=3, frameon=False)
    return save_figure(fig, path)


def _evidence_figure(summary: pd.DataFrame, path: Path) -> Path:
    rows = summary[summary["converged"] & np.isfinite(summary["log_evidence"].astype(float))]
    rows = rows.sort_values("log_evidence")
    fig, ax = plt.subplots(figsize=(7.5, 0.4 * len(rows) + 2.0))
    y = np.arange(len(rows))
    sampled = rows["evidence_method"].str.startswith("nested").to_numpy()
    best = rows["log_evidence"].max()
    values = rows["log_evidence"].to_numpy() - best
    errors = np.nan_to_num(rows["log_evidence_error"].to_numpy())
    ax.errorbar(values[sampled], y[sampled], xerr=errors[sampled], fmt="o", color="C0", label="log evidence (sampled)")
    laplace = rows["log_evidence_laplace"].to_numpy() - best
    ax.plot(laplace, y, "o", mfc="none", color="C2", label="Laplace approximation")
    aic = -0.5 * rows["aicc"].to_numpy()
    ax.plot(aic - aic.max(), y, "s", mfc="none", color="C1", label="-AICc/2 (relative to its best)")
    ax.set_yticks(y, rows["model"])
    ax.set_xlabel("relative to the best [nats]")
    ax.axvline(0, color="0.7", lw=0.8)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=3, frameon=False)
    return save_figure(fig, path)


def _predictive_part(doc, results: Path, facts: dict, fig_dir: Path) -> None:
    predictive = facts.get("predictive")
    if not predictive:
        return
    doc.heading(f"Posterior-predictive bands of {predictive['model']}, with the model's discrepancy", 4)
    inner, outer = (100 * share for share in predictive["bands"])
    per_table = pd.DataFrame(
        [{"table": name, **values} for name, values in predictive["per_table"].items()]
        + [
            {
                "table": "all",
                "cells": predictive["cells"],
                "coverage_50": predictive["coverage_50"],
                "coverage_90": predictive["coverage_90"],
            }
        ]
    )
    doc.paragraph(predictive_sentence(predictive))
    table = pd.read_csv(results / "mechanism_predictive.csv")
    doc.figure(
        lambda: _predictive_figure(table, fig_dir / "mechanisms_predictive.png"),
        f"Posterior-predictive {inner:.0f} % (thick) and {outer:.0f} % (thin) bands on every predicted number, as a "
        f"ratio to the paper's value (green: the {outer:.0f} % band holds it).",
    )
    doc.table(per_table, digits=3)


def predictive_sentence(predictive: dict) -> str:
    """The coverage of each band against its nominal share and the binomial spread of that share."""
    cells = predictive["cells"]
    parts = []
    pairs = list(zip(predictive["bands"], ("coverage_50", "coverage_90"), strict=True))
    for share, key in pairs:
        spread = 2 * np.sqrt(share * (1 - share) / cells)
        parts.append(
            f"the {100 * share:.0f} % bands hold {100 * predictive[key]:.0f} % (nominal {100 * share:.0f} +- "
            f"{100 * spread:.0f} %, two binomial standard errors for {cells} cells)"
        )
    within = all(abs(predictive[key] - share) <= 2 * np.sqrt(share * (1 - share) / cells) for share, key in pairs)
    verdict = "within sampling error of nominal" if within else "not within sampling error of nominal"
    return (
        f"From the sampler's posterior: each point's model on the {cells} unfitted cells, with a draw of its quantity "
        "class's discrepancy scale given that point's fitted residuals, and that error. Over all cells "
        + " and ".join(parts)
        + f": {verdict}. The cells are not independent (one model error moves a whole column), so the binomial "
        "spread is the least the coverage can scatter by."
    )


def _predictive_figure(table: pd.DataFrame, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 3.2))
    x = np.arange(len(table))
    ratio = {q: table[q] / table["published"] for q in ("q05", "q25", "q50", "q75", "q95")}
    colour = np.where(table["inside_90"], "tab:green", "tab:red")
    ax.vlines(x, ratio["q05"], ratio["q95"], colors=colour, lw=1)
    ax.vlines(x, ratio["q25"], ratio["q75"], colors=colour, lw=3)
    ax.plot(x, ratio["q50"], "k.", ms=3)
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_yscale("log")
    ax.set_ylabel("ours / paper")
    labels = table["record"] + " " + table["mode"]
    starts = [k for k in range(len(table)) if k == 0 or labels.iloc[k] != labels.iloc[k - 1]]
    ax.set_xticks(starts, labels.iloc[starts], fontsize=7, rotation=20, ha="left")
    fig.tight_layout()
    return save_figure(fig, path)


def _defended_part(doc, results: Path, facts: dict, fig_dir: Path) -> None:
    doc.heading(f"Identifiability and uncertainty of the defended model, {facts['defended']}", 4)
    doc.paragraph(_constants_paragraph(facts))
    profiles = pd.read_csv(results / "mechanism_profiles.csv")
    doc.figure(
        lambda: _profiles_figure(profiles, facts, fig_dir / "mechanisms_profiles.png"),
        "The calibration cost along each fitted constant with the others re-optimised: a flat profile is a constant "
        "the data do not determine.",
    )
    bands = pd.read_csv(results / "mechanism_bands.csv")
    doc.figure(
        lambda: bands_figure(bands, fig_dir / "mechanisms_bands.png"),
        "Linearised 90 % bands of the defended model on every predicted number, as a ratio to the paper's value "
        "(green: the band holds it).",
    )
    doc.heading("Correlation of the fitted constants (Gauss-Newton)", 4)
    doc.table(pd.read_csv(results / "mechanism_correlation.csv"), digits=3)


def platform_sentence(platform: pd.DataFrame) -> str:
    """Each table mechanism's strokes beside the records' own, and what the platform having run them all excludes."""
    parts = []
    platform = platform[~platform["fit"].str.startswith("failed")]  # a failed fit's table is no reading of the lab
    if platform.empty:
        return "Every fit with a table part failed: none of their tables is read here."
    for model, rows in platform.groupby("model", sort=False):
        own = rows[rows["table"] == "the mechanism's table"].set_index("record")
        asked = rows[rows["table"] == "the records as scaled"].set_index("record")
        strokes = ", ".join(
            f"{record} {own.loc[record, 'stroke_pp_mm']:.1f} mm of {asked.loc[record, 'stroke_pp_mm']:.1f}"
            for record in own.index
        )
        parts.append(f"{model} ({own['fit'].iloc[0]}): {strokes}")
    text = (
        "What each fitted table asks of the platform: the table's peak-to-peak stroke for each record through the "
        "mechanism's table part, beside the stroke the record asks as scaled (at the mechanism's own gain, one gain "
        "for every record as the calibration assumes; building/platform.py, integrated twice from rest, less a "
        "constant acceleration offset). " + "; ".join(parts) + "."
    )
    asked = platform[platform["table"] == "the records as scaled"].groupby("record")["stroke_pp_mm"].min()
    if {"mexico", "northridge"} <= set(asked.index) and asked["northridge"] > asked["mexico"]:
        text += (
            f" The platform ran Northridge, which asks {asked['northridge']:.1f} mm against Mexico City's "
            f"{asked['mexico']:.1f} mm (as scaled, at the smallest gain of these fits): a stroke limit that clipped "
            "Mexico City alone is excluded, and a table part that calms Mexico City must be a property of how every "
            "record was driven (a filtered drive), not a limit only Mexico City reached."
        )
    return text


def _platform_part(doc, results: Path) -> None:
    path = results / "mechanism_platform.csv"
    if not path.exists():
        return
    platform = pd.read_csv(path)
    if platform.empty:
        return
    doc.heading("What the fitted table parts ask of the platform", 4)
    doc.paragraph(platform_sentence(platform))
    doc.table(platform, digits=4)

"""The report of an identification (``mrptmd identify``): each constant with its band and verdict, what the tests'
design leaves out, and each rig file's data beside the identified model. Reads the files identify wrote."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from .document import Document  # noqa: E402
from .figures import save_figure  # noqa: E402

LABELS = {
    "frequency_response": ("frequency [Hz]", "transmissibility [-]"),
    "resonance": ("current [A]", "resonance [Hz]"),
    "damper": ("rate [rad/s]", "torque [N m]"),
    "time_history": ("time [s]", "pendulum angle [rad] or mass displacement [m]"),
}


def _data_figure(rows: pd.DataFrame, kind: str, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k, (group, curve) in enumerate(rows.groupby("group", sort=False)):
        curve = curve.sort_values("x")
        ax.plot(curve["x"], curve["measured"], f"C{k % 10}o", ms=4, label=f"{group} (rig)")
        ax.plot(curve["x"], curve["model"], f"C{k % 10}-", lw=1.2)
    unused = rows[~rows["fitted"]]
    if not unused.empty:
        ax.plot(unused["x"], unused["measured"], "kx", ms=4, label="not fitted (a cycle's turning point)")
    xlabel, ylabel = LABELS[kind]
    ax.set(xlabel=xlabel, ylabel=ylabel, title="rig (points) and the identified model (lines)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, out)


def _profiles_figure(profiles: pd.DataFrame, constants: pd.DataFrame, limit: float, out: Path) -> Path:
    names = list(dict.fromkeys(profiles["name"]))
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 3.2), squeeze=False)
    bands = constants.set_index("name")
    for ax, name in zip(axes[0], names, strict=True):
        rows = profiles[profiles["name"] == name].sort_values("value")
        ax.plot(rows["value"], rows["rise"], "C0o-", ms=3)
        ax.axhline(limit, color="k", lw=0.6, ls="--")
        for end in ("low_90", "high_90"):
            ax.axvline(bands.loc[name, end], color="C1", lw=0.8)
        ax.set(xlabel=name, ylabel="rise of -log L", title=name)
        ax.grid(alpha=0.3)
    return save_figure(fig, out)


def build_identify_report(results: Path, report: Path, shown: Path | None = None, log=print) -> Path:
    """The report of the identify files in ``results``, written into ``report`` (``shown``: the folder it names)."""
    results, report = Path(results), Path(report)
    constants = pd.read_csv(results / "identified_constants.csv", keep_default_na=False, na_values=[""])
    constants["unit"] = constants["unit"].fillna("-")  # a ratio's unit is none, not missing
    residuals = pd.read_csv(results / "identified_residuals.csv")
    facts = json.loads((results / "identify_facts.json").read_text())
    figures = report / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    doc = Document(f"mrptmd identify: {(shown or results).name}")
    doc.heading("Summary")
    converged = facts["converged"]
    fit = facts.get("calibration") or {}
    status = (
        f"The fit converged ({str(fit.get('status', '')).rstrip('.')}; {fit.get('evaluations', 0)} evaluations)."
        if converged
        else f"THE FIT DID NOT CONVERGE ({fit.get('status', 'no fit')}): no value below is a result."
    )
    identified = ", ".join(facts["identified"]) or "none"
    loose = ", ".join(facts["not_identified"]) or "none"
    doc.paragraph(
        f"{len(facts['files'])} rig file(s) ({', '.join(facts['kinds'])}), damper law `{facts['form']}`. {status} "
        f"Identified: {identified}. Fitted but not identified: {loose}."
    )
    for note in facts["notes"]:
        doc.paragraph(f"The tests' design: {note}.")
    play = facts.get("play_search")
    if play:
        free = ", ".join(f"{name} {value:.4g}" for name, value in play["play_free"].items() if name != "gap_rad")
        doc.paragraph(
            f"A play: the starts are the {play['starts']} lowest cells of {play['rounds']} screens of "
            f"{play['cells']} cells each of play width against spring, begun around the play-free fit ({free}; "
            f"{'converged' if play['play_free_converged'] else 'NOT converged'}), {play['evaluations']} evaluations "
            "before the joint fit."
        )
    doc.heading("Constants")
    doc.paragraph(
        "Each constant's value, 90 % band (the Gauss-Newton covariance at the optimum, the noise estimated from the "
        "residuals, at a difference step where the band has settled) and verdict; a held constant keeps its source."
    )
    doc.table(constants.drop(columns=["fitted"]), digits=4)
    profiles_path = results / "identify_profiles.csv"
    if profiles_path.is_file():
        doc.heading("Profiles", 3)
        doc.paragraph(
            "Each fitted constant's profile: the others refitted at each of its values, the rise of -log L (the noise "
            "marginalised: n/2 log SSR). The 90 % intervals (profile_low_90, profile_high_90 above) are where the "
            "rise stays below chi2(0.9, 1)/2 = 1.353 (dashed); the orange lines are the Laplace band. Where the two "
            "agree the valley is the parabola the Laplace band assumes."
        )
        doc.figure(
            _profiles_figure(pd.read_csv(profiles_path), constants, 1.3527717, figures / "profiles.png"),
            "Profiles of the fitted constants against the Laplace bands.",
        )
    posterior_path = results / "identify_posterior.csv"
    if posterior_path.is_file():
        doc.heading("Posterior", 3)
        verdict = (
            "converged (every R-hat at most 1.01, every effective sample at least 400)"
            if facts.get("posterior_converged")
            else "NOT converged (an R-hat above 1.01 or an effective sample below 400): its quantiles are no result"
        )
        doc.paragraph(f"emcee's chain (identify_chain.h5), its second half: {verdict}.")
        doc.table(pd.read_csv(posterior_path), digits=4)
    doc.heading("Data and model")
    for (name, kind), rows in residuals.groupby(["file", "kind"], sort=False):
        figure = figures / f"{Path(name).stem}.png"
        doc.figure(_data_figure(rows, kind, figure), f"{name} ({kind}): the rig's rows and the identified model.")
    doc.heading("Parameter file", 3)
    doc.paragraph(
        "identified.toml holds the identified device in the parameter-file format: `mrptmd params --check "
        "identified.toml`, then `mrptmd seismic --params identified.toml` or `mrptmd validate --params "
        "identified.toml`."
    )
    report.mkdir(parents=True, exist_ok=True)
    html_path = report / "index.html"
    html_path.write_text(doc.to_html())
    (report / "report.md").write_text(doc.to_markdown(report))
    log(f"identify report: {(shown or results) / 'report' / 'index.html'}")
    return html_path

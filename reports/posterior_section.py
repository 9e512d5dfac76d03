"""The posteriors ``mrptmd calibrate`` wrote beside the results: chains, diagnostics, predictive bands."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from .mechanism_section import bands_figure

R_HAT_GOOD = 1.01  # Vehtari et al. 2021's threshold for a converged chain


def posterior_folders(results: Path) -> list[Path]:
    """The folders beside ``results`` that hold a chain's summary (``mrptmd calibrate --out build/posterior...``)."""
    return sorted(p.parent for p in Path(results).parent.glob("posterior*/posterior_facts.json"))


def _paragraph(facts: dict, diagnostics: pd.DataFrame) -> str:
    worst = diagnostics["r_hat"].max()
    ess = diagnostics["ess_bulk"].min()
    state = (
        "converged by R-hat"
        if worst <= R_HAT_GOOD
        else f"not converged (R-hat up to {worst:.2f} against {R_HAT_GOOD:g}: run more --steps, the chain continues)"
    )
    speed = facts.get("runs_per_second")
    return (
        f"{facts['model']}: {facts['walkers']} walkers x {facts['steps']} steps (the first {facts['discarded']} "
        f"discarded), acceptance {facts['acceptance']:.2f}, smallest bulk ESS {ess:.0f}; {state}. The posterior-"
        f"predictive 90 % bands over {facts['band_samples']} samples hold {100 * facts['coverage']:.0f} % of the "
        f"judged published values"
        + (f"; the sampler ran {speed:.1f} log-probability evaluations per second." if speed else ".")
    )


def add_posterior_section(doc, posteriors: list[Path], fig_dir: Path) -> None:
    if not posteriors:
        return
    doc.heading("Posteriors (mrptmd calibrate)", 3)
    doc.paragraph(
        "Sampled with emcee on the problem the study fits (the sigma of the log-ratios marginalised, uniform priors "
        "within the bounds), the chain in HDF5 beside these summaries, R-hat and ESS from ArviZ with the walkers as "
        "chains. These are included when a calibrate run's folder lies beside the results."
    )
    for k, folder in enumerate(posteriors):
        facts = json.loads((folder / "posterior_facts.json").read_text())
        diagnostics = pd.read_csv(folder / "posterior_diagnostics.csv")
        bands = pd.read_csv(folder / "posterior_bands.csv").rename(columns={"q50": "ours"})
        doc.heading(f"Posterior of {facts['model']}", 4)
        doc.paragraph(_paragraph(facts, diagnostics))
        doc.figure(
            lambda bands=bands, k=k: bands_figure(bands, fig_dir / f"posterior_bands_{k}.png"),
            f"Posterior-predictive 90 % bands of {facts['model']} on every judged number, as a ratio to the paper's "
            "(green: the band holds it; the dot is the posterior median).",
        )
        doc.table(diagnostics, digits=4)

"""The posteriors ``mrptmd calibrate`` wrote beside the results: chains, diagnostics, predictive bands."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.result_files import POSTERIOR_FACTS, read_posterior_facts

from .mechanism_section import bands_figure

R_HAT_GOOD = 1.01  # Vehtari et al. 2021's threshold for a converged chain
DIAGNOSTIC_COLUMNS = ("constant", "r_hat", "ess_bulk")
# emcee's bands (posterior_bands.csv) and the nested runs' (posterior_predictive.csv): the columns drawn
BANDS = {"posterior_bands.csv": "inside", "posterior_predictive.csv": "inside_90"}
BAND_COLUMNS = ("published", "q05", "q50", "q95")


def posterior_folders(results: Path) -> list[Path]:
    """The folders beside ``results`` that hold a chain's summary (``mrptmd calibrate --out build/posterior...``)."""
    return sorted(p.parent for p in Path(results).parent.glob(f"posterior*/{POSTERIOR_FACTS}"))


@dataclass(frozen=True)
class Posterior:
    """A calibrate run's folder, read and checked: its facts, diagnostics and bands (``ours`` the median)."""

    folder: Path
    facts: dict
    diagnostics: pd.DataFrame
    bands: pd.DataFrame

    @property
    def nested(self) -> bool:
        return str(self.facts.get("sampler", "")).startswith("nested")


def _remedy(folder: Path) -> str:
    return (
        f"run `mrptmd calibrate --out {folder} --fresh` to write it afresh, or move {folder} away (the report "
        "includes every posterior* folder beside the results)"
    )


def _table(path: Path, columns: tuple[str, ...], numeric: tuple[str, ...], remedy: str) -> pd.DataFrame:
    if not path.is_file():
        raise InputError(f"{path}: missing beside {POSTERIOR_FACTS} (a calibrate run that did not finish); {remedy}")
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as err:  # pandas' parser errors, an empty file and undecodable bytes are ValueErrors
        raise InputError(f"{path}: not a table calibrate writes ({type(err).__name__}: {err}); {remedy}") from None
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: no column {', '.join(missing)}; {remedy}")
    for column in numeric:
        values = pd.to_numeric(frame[column], errors="coerce")
        if (values.isna() & frame[column].notna()).any():
            raise InputError(f"{path}: column {column} holds values that are not numbers; {remedy}")
        frame[column] = values
    if frame.empty:
        raise InputError(f"{path}: no rows; {remedy}")
    return frame


def read_posterior(folder: Path) -> Posterior:
    """One calibrate run's folder, every file the report reads checked: a damaged or foreign one is an
    ``InputError`` naming it, what is wrong and what to do (``validate`` reads them before its studies start)."""
    folder = Path(folder)
    remedy = _remedy(folder)
    facts = read_posterior_facts(folder, remedy)
    diagnostics = _table(folder / "posterior_diagnostics.csv", DIAGNOSTIC_COLUMNS, DIAGNOSTIC_COLUMNS[1:], remedy)
    name = "posterior_predictive.csv" if str(facts.get("sampler", "")).startswith("nested") else "posterior_bands.csv"
    inside = BANDS[name]
    bands = _table(folder / name, (*BAND_COLUMNS, inside), BAND_COLUMNS, remedy)
    bands = bands.assign(inside=bands[inside].astype(str).str.lower().isin(("true", "1", "1.0")))
    return Posterior(folder, facts, diagnostics, bands.rename(columns={"q50": "ours"}))


def _paragraph(facts: dict, diagnostics: pd.DataFrame) -> str:
    worst = diagnostics["r_hat"].max()
    ess = diagnostics["ess_bulk"].min()
    if str(facts.get("sampler", "")).startswith("nested"):
        target = facts["targets"]["r_hat"]
        state = "converged" if facts["converged"] else "not converged"
        coverage = facts["coverage"]
        return (
            f"{facts['model']}: nested sampling, two runs; {state} (R-hat between the runs up to "
            f"{facts['r_hat_max']:.4f} against {target:g}, effective sample {facts['effective_sample']:.0f} against "
            f"{facts['targets']['ess']:g})"
            + (
                f"; the posterior-predictive 90 % bands hold {100 * coverage:.0f} % of the judged published values."
                if coverage is not None
                else "."
            )
        )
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
        found = read_posterior(folder)
        facts, diagnostics, bands = found.facts, found.diagnostics, found.bands
        doc.heading(f"Posterior of {facts['model']}", 4)
        doc.paragraph(_paragraph(facts, diagnostics))
        doc.figure(
            lambda bands=bands, k=k: bands_figure(bands, fig_dir / f"posterior_bands_{k}.png"),
            f"Posterior-predictive 90 % bands of {facts['model']} on every judged number, as a ratio to the paper's "
            "(green: the band holds it; the dot is the posterior median).",
        )
        doc.table(diagnostics, digits=4)

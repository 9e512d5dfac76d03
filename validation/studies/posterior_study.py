"""The posterior of a mechanism's or a model-form candidate's constants (``numerics.posterior``).

``MechanismPosterior`` states one candidate of the mechanism study (``mechanism_problem``: the rig and the El Centro
passive columns together, the 80 other numbers predicted) as a ``Problem``; it is what ``mrptmd calibrate`` samples
by default.

``ModelFormProblem`` states one candidate of the model-form study (in one damping setting) as a ``Problem``:
the residuals are the 40 El Centro passive log-ratios ``model_form_study.calibrate`` minimises, the predictions
the log of the 80 judged cells ``model_form_study.judge`` computes. ``run_posterior`` finds the least-squares
optimum (the seismic study's building calibration, then the model-form calibration from it, as the study
starts), runs or continues the chain and writes its diagnostics, the predictive bands and a summary.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.building import calibration as building_calibration
from mrptmd.validation.building import simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import RECORDS, load_record
from mrptmd.validation.numerics import posterior
from mrptmd.validation.numerics.calibration import Search
from mrptmd.validation.numerics.evidence import EvidenceSettings
from mrptmd.validation.published.registry import load_published_tables
from mrptmd.validation.result_files import MECHANISM_FACTS, read_mechanism_start
from mrptmd.validation.studies import cells
from mrptmd.validation.studies import model_form_study as mfs
from mrptmd.validation.studies.mechanism_problem import CELL_SCALE, ProblemFactory

USED_RECORDS = ("elcentro", "mexico")
CHAIN_FILE = "posterior_chain.h5"
# Every file calibrate writes in its folder (either sampler's): what --fresh removes, and nothing else.
OUTPUTS = (
    CHAIN_FILE,
    "posterior_diagnostics.csv",
    "posterior_bands.csv",
    "posterior_predictive.csv",
    "posterior_facts.json",
)
BAND_SAMPLES = 200  # posterior samples the predictive bands are over (each costs four building runs)
DIAGNOSTIC_COLUMNS = (
    "constant",
    "mean",
    "sd",
    "q05",
    "q50",
    "q95",
    "r_hat",
    "ess_bulk",
    "ess_tail",
    "autocorr_time",
)


def candidate_named(name: str) -> mfs.Candidate:
    for candidate in mfs.CANDIDATES:
        if candidate.name == name:
            return candidate
    known = [c.name for c in mfs.CANDIDATES]
    close = difflib.get_close_matches(name, known, n=2)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    raise InputError(f"--model {name}: unknown model; {hint}allowed: {', '.join(known)}")


@dataclass(frozen=True)
class ModelFormProblem:
    """A picklable recipe for one candidate's ``Problem`` (rebuilt on every Dask worker from these three)."""

    candidate: str
    zeta_free: bool
    records_folder: str

    @property
    def setting(self) -> mfs.Setting:
        return mfs.SETTINGS[1] if self.zeta_free else mfs.SETTINGS[0]

    def loaded(self) -> dict:
        return {name: load_record(name, Path(self.records_folder)) for name in USED_RECORDS}

    def build(self) -> posterior.Problem:
        candidate, setting = candidate_named(self.candidate), self.setting
        loaded, published = self.loaded(), load_published_tables()
        constants = mfs.fitted_constants(candidate, setting)
        predicted = cells.targets(published, mfs.PREDICTED)
        return posterior.Problem(
            names=tuple(f"log {name}" for name, *_ in constants),
            low=np.log([low for _, low, _ in constants]),
            high=np.log([high for _, _, high in constants]),
            residuals=mfs.fitted_residuals(candidate, setting, loaded, published),
            predictions=_LogOf(mfs.predicted_values(candidate, setting, loaded, published)),
            published_predictions=np.log([value for *_, value in predicted]),
        )

    @property
    def label(self) -> str:
        return self.candidate

    def identity(self) -> dict:
        """What a chain of this problem is of: the candidate, the setting, the bytes of the records it reads."""
        return {"model": self.candidate, "zeta_free": bool(self.zeta_free), "records": _digests(self.records_folder)}

    def optimum(self, log=print) -> np.ndarray:
        return optimum(self, log=log)


def _digests(folder) -> dict:
    digests = {}
    for name in USED_RECORDS:
        path = Path(folder) / RECORDS[name].filename
        digests[name] = hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.is_file() else "missing"
    return digests


@dataclass(frozen=True)
class MechanismPosterior:
    """A picklable recipe for one mechanism's ``Problem`` (its residuals are the scaled ones the study fits)."""

    mechanism: str
    records_folder: str
    evaluations: int = 120  # per start of the least-squares optimum the chain starts around
    start_from: str | None = None  # a results folder whose mechanism study fitted this mechanism: start there

    @property
    def label(self) -> str:
        return self.mechanism

    @property
    def zeta_free(self) -> bool:
        return True  # a mechanism always fits the first-mode damping

    def problem(self):
        return ProblemFactory(self.mechanism, self.records_folder).build()

    def build(self) -> posterior.Problem:
        problem = self.problem()
        return posterior.Problem(
            names=tuple(f"log {name}" for name in problem.names),
            low=problem.low,
            high=problem.high,
            residuals=problem.residuals,
            predictions=problem.predictions,
            published_predictions=problem.published_predictions,
            residuals_batch=problem.residuals_batch,
        )

    def identity(self) -> dict:
        records = _digests(self.records_folder)
        return {"family": "mechanisms", "model": self.mechanism, "cell_scale": CELL_SCALE, "records": records}

    def optimum(self, log=print) -> np.ndarray:
        """The mechanism study's end point when ``start_from`` holds it (its fit had every start and parent), else a
        fit of this mechanism alone from the seismic study's calibrated building."""
        from mrptmd.validation.studies import mechanism_study

        problem = self.problem()
        if self.start_from and (Path(self.start_from) / MECHANISM_FACTS).is_file():
            remedy = f"give another results folder to start from, or none to fit {self.mechanism} alone first"
            known = read_mechanism_start(self.start_from, self.mechanism, remedy)
            if known and set(known["x"]) == set(problem.names):
                x = np.array([known["x"][name] for name in problem.names])
                # A chain may start anywhere it then leaves; but a reader should know it began at a failed fit.
                failed = "" if known["converged"] else ", a fit that failed: the chain starts at its stop"
                log(
                    f"[posterior] {self.mechanism}: starting around the mechanism study's fit in {self.start_from} "
                    f"(cost {known['cost']:.4g}{failed})"
                )
                return np.clip(x, problem.low, problem.high)
            log(f"[posterior] {self.mechanism}: no fit of it in {self.start_from}; fitting it alone first")
        building = building_calibration.calibrate_to_passive_off(
            problem.loaded["elcentro"], load_published_tables(), simulation.Similitude(), StftController()
        )
        factory = ProblemFactory(self.mechanism, self.records_folder)
        settings = mechanism_study.StudySettings(search=Search(evaluations=self.evaluations))
        fit = mechanism_study.fit(factory, [building], settings)
        log(f"[posterior] {self.mechanism}: least-squares cost {fit['cost']:.4g} after {fit['evaluations']} calls")
        return np.asarray(fit["x"], dtype=float)


class _LogOf:  # a class, not a closure: the problem is built on a worker, but picklable all the same
    def __init__(self, func):
        self.func = func

    def __call__(self, z):
        return np.log(self.func(z))


def optimum(factory: ModelFormProblem, max_evaluations: int = 60, log=print) -> np.ndarray:
    """The least-squares optimum as the model-form study finds it: the seismic study's building first, then the
    candidate's calibration from the start that building gives."""
    loaded, published = factory.loaded(), load_published_tables()
    building = building_calibration.calibrate_to_passive_off(
        loaded["elcentro"], published, simulation.Similitude(), StftController()
    )
    candidate, setting = candidate_named(factory.candidate), factory.setting
    start = mfs.first_start(candidate, setting, building)
    fit = mfs.calibrate(candidate, setting, loaded, published, [start], Search(max_evaluations, refine=0), log)
    return np.asarray(fit["x"], dtype=float)


def run_posterior(
    factory: ModelFormProblem,
    out_dir,
    walkers: int,
    steps: int,
    client=None,
    log=print,
    seed: int = 0,
    band_samples: int = BAND_SAMPLES,
) -> dict:
    """The chain (``posterior_chain.h5``, continued when it is there), ``posterior_diagnostics.csv``,
    ``posterior_bands.csv`` and ``posterior_facts.json`` in ``out_dir``; returns the facts.

    The first quarter of the chain is discarded as burn-in for the summaries and the bands.
    """
    out = Path(out_dir)
    chain_path = out / CHAIN_FILE
    # The stored chain read first: a damaged one is refused before the problem is built (records, compiled code).
    stored = posterior.read_chain(chain_path)
    if stored is not None and stored.steps == 0:  # interrupted before its first step: nothing to continue
        log(f"[posterior] {chain_path} holds no stored step (its first step was interrupted): starting afresh")
        chain_path.unlink()
        stored = None
    problem = posterior.problem_of(factory)
    k = len(problem.names)
    if walkers < 2 * k:  # before the optimum is searched for: a refusal is quick
        named = f"twice the {k} fitted constants of {factory.label}"
        raise InputError(f"--walkers {walkers}: allowed >= {2 * k} ({named})")
    if steps < 1:
        raise InputError(f"--steps {steps}: allowed >= 1")
    identity = factory.identity()
    x0 = None
    if stored is None:
        log(f"[posterior] {factory.label}: the least-squares optimum first")
        x0 = factory.optimum(log=log)
    chain = posterior.sample(
        factory, walkers, steps, chain_path, client=client, seed=seed, progress=log, identity=identity, x0=x0
    )
    discard = chain.chain.shape[0] // 4
    diag = posterior.diagnostics(chain.chain, chain.names, discard=discard, acceptance=chain.acceptance)
    rows = [{"constant": name, **values} for name, values in diag["constants"].items()]
    pd.DataFrame(rows, columns=list(DIAGNOSTIC_COLUMNS)).to_csv(out / "posterior_diagnostics.csv", index=False)
    started = time.perf_counter()
    samples = posterior.thin(chain.chain, band_samples, discard=discard, seed=seed)
    bands = posterior.predictive_bands(factory, samples, client=client)
    band_seconds = time.perf_counter() - started
    published = load_published_tables()
    table = []
    for i, ((record, mode), quantity, floor, value) in enumerate(cells.targets(published, cells.PREDICTED)):
        row = {"record": record, "mode": mode, "quantity": quantity, "floor": floor + 1, "published": value}
        for q, label in ((0.05, "q05"), (0.5, "q50"), (0.95, "q95")):
            row[label] = float(np.exp(bands.values[bands.quantiles.index(q), i]))
        row["inside"] = bool(bands.inside[i])
        table.append(row)
    pd.DataFrame(table).to_csv(out / "posterior_bands.csv", index=False)
    evaluations = chain.steps_run * walkers
    facts = {
        "model": factory.label,
        "zeta_free": factory.zeta_free,
        "constants": list(chain.names),
        "walkers": walkers,
        "steps": int(chain.chain.shape[0]),
        "steps_run": chain.steps_run,
        "discarded": discard,
        "acceptance": float(np.mean(chain.acceptance)),
        "coverage": bands.coverage,
        "band_samples": bands.samples,
        "band_samples_failed": bands.failed,
        "runs_per_second": evaluations / chain.seconds if chain.steps_run else None,
        "band_predictions_per_second": (bands.samples + bands.failed) / band_seconds,
        "seconds": chain.seconds,
        "workers": _workers(client),
        "identity": identity,
        # A diagnostic the chain is too short for (R-hat, ESS: 4 steps per walker after burn-in) is empty.
        "short_chain": diag["steps"] < 4,
        "converged": _chain_converged(diag),
        "targets": {"r_hat": R_HAT_TARGET, "ess": ESS_TARGET},
    }
    (out / "posterior_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True))
    return facts


def _chain_converged(diag: dict) -> bool:
    """The nested posterior's criterion on a chain: every constant's R-hat at most R_HAT_TARGET and bulk ESS at
    least ESS_TARGET (a chain too short for them has not converged)."""
    if diag["steps"] < 4:
        return False
    values = diag["constants"].values()
    return all(
        v["r_hat"] is not None
        and v["ess_bulk"] is not None
        and v["r_hat"] <= R_HAT_TARGET
        and v["ess_bulk"] >= ESS_TARGET
        for v in values
    )


def _workers(client) -> int:
    return len(client.scheduler_info().get("workers", {})) if client is not None else 0


# The nested sampler's posterior (``numerics.evidence``): independent weighted draws, so its effective sample size is
# the draws', not a chain's, and two seeds' runs give a between-run R-hat. Converged: every constant's R-hat at or
# below R_HAT_TARGET and the effective sample at or above ESS_TARGET, both runs finished.
# 800 live points: at 200 the two runs weighted the high-pass's two valleys (about 1 and 3 Hz) differently (R-hat
# 1.023, and 1.017 at three times the effective sample); at 800 they agree (R-hat 1.0011, 57,856 calls in 18 min).
NESTED = EvidenceSettings(live=800, effective=1000)
NESTED_SEEDS = (0, 1)
R_HAT_TARGET, ESS_TARGET = 1.01, 400
NESTED_DRAWS = 4000  # equally weighted draws per run the summaries are over


def run_nested_posterior(
    factory: MechanismPosterior,
    out_dir,
    settings: EvidenceSettings = NESTED,
    seeds=NESTED_SEEDS,
    client=None,
    log=print,
    band_draws: int = BAND_SAMPLES,
) -> dict:
    """A mechanism's posterior by nested sampling with the discrepancy likelihood (``mechanism_problem``), two seeds
    apart: ``posterior_diagnostics.csv`` (R-hat between the runs, the effective sample), ``posterior_predictive.csv``
    (50 % and 90 % bands with the model's discrepancy, their coverage per table) and ``posterior_facts.json``."""
    import arviz as az

    from mrptmd.validation.studies import cluster, mechanism_study

    out = Path(out_dir)
    problem_factory = ProblemFactory(factory.mechanism, factory.records_folder)
    started = time.perf_counter()
    arguments = [(problem_factory, replace(settings, seed=seed), NESTED_DRAWS) for seed in seeds]
    if client is None:
        runs = []
        for k, args in enumerate(arguments, start=1):
            log(f"[posterior] {factory.mechanism}: nested sampling, run {k} of {len(arguments)}")
            runs.append(mechanism_study.sampled_evidence(*args))
    else:
        log(f"[posterior] {factory.mechanism}: nested sampling, {len(arguments)} runs on the cluster")
        runs = cluster.gather(
            client, mechanism_study.sampled_evidence, arguments, log, f"[posterior] {factory.mechanism}"
        )
    seconds = time.perf_counter() - started
    draws = np.stack([run["draws"] for run in runs])  # (runs, draws, k)
    names = tuple(f"log {name}" for name in problem_factory.build().names)
    effective = float(sum(run["evidence_effective"] for run in runs))
    rows = []
    for j, name in enumerate(names):
        values = draws[:, :, j]
        pooled = values.ravel()
        rows.append(
            {
                "constant": name,
                "mean": float(pooled.mean()),
                "sd": float(pooled.std(ddof=1)),
                "q05": float(np.quantile(pooled, 0.05)),
                "q50": float(np.quantile(pooled, 0.5)),
                "q95": float(np.quantile(pooled, 0.95)),
                "r_hat": float(az.rhat(values)),
                "ess_bulk": effective,  # importance weights: one effective size for every constant
                "ess_tail": effective,
                "autocorr_time": math.nan,  # independent draws: no chain
            }
        )
    table = pd.DataFrame(rows, columns=list(DIAGNOSTIC_COLUMNS))
    table.to_csv(out / "posterior_diagnostics.csv", index=False)
    finished = all(run["evidence_converged"] for run in runs)
    converged = bool(finished and (table["r_hat"] <= R_HAT_TARGET).all() and effective >= ESS_TARGET)
    thinned = draws.reshape(-1, draws.shape[-1])[:: max(1, draws.shape[0] * draws.shape[1] // band_draws)][:band_draws]
    bands_started = time.perf_counter()
    predictive = mechanism_study.posterior_predictive(problem_factory, thinned, seeds[0], client, log)
    band_seconds = time.perf_counter() - bands_started
    coverage = mechanism_study.write_predictive(out, predictive, "posterior_predictive.csv")
    calls = int(sum(run["evidence_calls"] for run in runs))
    facts = {
        "model": factory.mechanism,
        "sampler": "nested (nautilus)",
        "settings": settings.record(),
        "seeds": list(seeds),
        "constants": list(names),
        "log_evidence": [run["log_evidence"] for run in runs],
        "log_evidence_error": [run["log_evidence_error"] for run in runs],
        "likelihood_calls": calls,
        "effective_sample": effective,
        "r_hat_max": float(table["r_hat"].max()),
        "converged": converged,
        "targets": {"r_hat": R_HAT_TARGET, "ess": ESS_TARGET},
        "runs_finished": finished,
        "calls_per_second": calls / seconds if seconds > 0 else None,
        "seconds": seconds,
        "band_seconds": band_seconds,
        "predictive": coverage,
        "coverage": coverage["coverage_90"] if coverage else None,
        "workers": _workers(client),
        "identity": factory.identity(),
    }
    (out / "posterior_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True, default=float))
    return facts

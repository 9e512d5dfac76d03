"""Which mechanism makes the real damper soft at building amplitudes: each candidate fitted on the rig and the El
Centro passive columns together (``mechanism_problem``), judged on the 80 numbers it never saw.

Per mechanism: the calibration (the shared routine, from two starts, a stated budget of residual calls per start),
its misfits, the rig resonances it gives, the Mexico City 5th-floor peak accelerations beside the paper's, the
claims it holds and its AICc. The defended mechanism is the one with the lowest AICc: it is chosen on the fitted
data alone, so its prediction misfit is an honest one. For it: the profile of the calibration cost over each
fitted constant (the others re-optimised), and a Gauss-Newton (Laplace) covariance with 90 % bands on every
predicted cell. The fits are independent, so they run as tasks on a Dask client (a LocalCluster by default).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from mrptmd.validation.building import calibration, identification
from mrptmd.validation.device import rig
from mrptmd.validation.numerics import calibration as least_squares
from mrptmd.validation.numerics import evidence as model_evidence
from mrptmd.validation.numerics import posterior
from mrptmd.validation.published import claims
from mrptmd.validation.published.registry import load_published_tables
from mrptmd.validation.studies import cells, cluster
from mrptmd.validation.studies.cluster import local_client
from mrptmd.validation.studies.mechanism_problem import DISCREPANCY_CLASS, FOLDS, MECHANISMS, ProblemFactory
from mrptmd.validation.studies.mechanism_verdict import SAMPLED, STOPPED, referee_verdict

MECHANISM_COLUMNS = (
    "model",
    "parts",
    "n_fitted",
    "fitted_on",
    "calibration_misfit",
    "prediction_misfit",
    "largest_prediction_error_pct",
    "resonance_0A_hz",
    "resonance_3A_hz",
    "mexico_peak_acc_5_g",
    "claims_held",
    "aicc",
    "log_evidence",
    "log_evidence_error",
    "log_bayes_factor",
    "evidence_method",
    "cv_error",
    "fit",
)
FITTED_ON = "rig at 10 mm (0 A, 3 A, 2.5 A = 3 A) and El Centro passive-off and passive-on (Tables 1-2, 40 numbers)"
# The study's target (what "explains the building and keeps the rig" means here): both 10 mm resonances within this
# of 2.3 and 4.6 Hz, the 80 predicted numbers within this RMS log error, the Mexico City floor-5 peaks within this.
TARGET_RIG_HZ = 0.2
TARGET_PREDICTION_MISFIT = 0.25
TARGET_MEXICO_PEAK_SHARE = 0.30
PROFILE_SIGMAS = (-2.0, -1.0, 1.0, 2.0)  # profile points in Laplace standard errors either side of the optimum
PROFILE_FALLBACK_STEP = 0.5  # in log space, where a constant's standard error is not finite or the bounds are near
PROFILE_COLUMNS = ("model", "constant", "value", "cost", "converged")
QUANTILE_90 = 1.6448536269514722  # the standard normal's 95th percentile: a two-sided 90 % band


# The sampler's evidence for every converged fit within this many nats of the best Laplace evidence (and where the
# Laplace one is not finite); further behind, a Laplace error would have to exceed e^10 to change a ranking.
EVIDENCE_WINDOW = 10.0
# A budget of likelihood calls per mechanism: a device law's call sweeps the rig (about 0.12 s on the 2-core machine),
# and two of them ran past 5,700 s each unfinished at 40,000; 10,000 bounds a device law at about 20-35 min. A run
# that reaches it has no evidence: its Laplace value is shown and it is not ranked by evidence (``defended``).
EVIDENCE = model_evidence.EvidenceSettings(live=100, effective=500, max_calls=10000)

PREDICTIVE_DRAWS = 100  # posterior points the defended model's predictive bands are over (each four building runs)
PREDICTIVE_BANDS = (0.5, 0.9)


@dataclass(frozen=True)
class StudySettings:
    search: least_squares.Search = least_squares.Search()  # each mechanism's fit
    profile_evaluations: int = 60  # residual calls per profile point (never fewer than one Jacobian's)
    starts: int = 2  # buildings the simplest mechanism starts from (its children start from it)
    evidence: model_evidence.EvidenceSettings | None = EVIDENCE  # None: the Laplace evidence alone
    predictive_draws: int = PREDICTIVE_DRAWS
    cross_validation: bool = True

    def robustness(self) -> StudySettings:
        """The same study under ``Search.robustness`` (another Sobol design and difference step) and another seed of
        the evidence sampler, without the cross-validation."""
        evidence = None if self.evidence is None else replace(self.evidence, seed=self.evidence.seed + 1)
        # The folds refit from each fit's end: they test the data's support, not the optimiser, so they run once.
        return replace(self, search=self.search.robustness(), evidence=evidence, cross_validation=False)


def _buildings(calibrated: dict, count: int) -> list[dict]:
    """Starting buildings: the seismic study's calibrated one, then the building calibration's other starts."""
    nominal_f1 = identification.identify()["f_1_hz"]
    others = [
        {"f_1_hz": nominal_f1 * f_factor, "first_storey_ratio": ratio, "zeta_1": zeta, "amplitude_factor": gain}
        for f_factor, ratio, zeta, gain in calibration.STARTS[1:]
    ]
    return [calibrated, *others][:count]


def fit(factory: ProblemFactory, buildings: list[dict], settings: StudySettings, *parents: dict) -> dict:
    """Calibrate one mechanism and judge it (a task: everything it needs comes in, plain data goes out).

    Starts: each parent's optimum extended to this mechanism, once with the new constants at their starts (inside
    their range, where the cost has a slope to follow) and once at their neutral values (the parent's own fit, so a
    mechanism that extends another never fits worse than it merely because its search ended in another valley);
    then ``buildings``, and the lowest ``settings.search.refine`` of a Sobol screen over every bound. Each start runs
    to its own convergence test within ``settings.search.evaluations`` calls; a best start that stops at that budget
    is a failed fit.
    """
    started = time.perf_counter()
    problem = factory.build()
    count = [0]
    starts = [problem.extend(p["names"], p["x"], neutral=neutral) for p in parents for neutral in (False, True)]
    if not problem.mechanism.device:
        # A test-chain part on the derived element leaves the rig alone, so its search is cheap: it also starts from
        # three points across its constants' ranges (the table high-pass's cost has two valleys, near 1 and 3 Hz).
        starts += [x for p in parents for x in problem.spread(p["names"], p["x"])]
    starts += [problem.start(b) for b in buildings]
    # A start given twice (a parent whose constants are all this mechanism's, a refit's own point) would be fitted
    # twice and count as two starts that agree: each once, in the order given.
    starts = [x for k, x in enumerate(starts) if not any(np.array_equal(x, y) for y in starts[:k])]

    def residuals(x):
        count[0] += 1
        return problem.residuals(x)

    def residuals_batch(xs):
        count[0] += len(xs)
        return problem.residuals_batch(xs)

    result = least_squares.global_calibrate(
        residuals,
        problem.low,
        problem.high,
        starts,
        settings.search,
        residuals_batch,
        tolerance=calibration.TOLERANCE,
        names=problem.names,
    )
    x = np.asarray(result.x, dtype=float)
    verdict = judge(problem, x)
    return {
        "mechanism": factory.mechanism,
        "names": problem.names,
        "starts": len(result.starts),
        "x": x,
        "cost": float(result.cost),
        "evaluations": count[0],
        "convergence": result.record(),
        "seconds": time.perf_counter() - started,
        **verdict,
    }


PREDICTIVE_COLUMNS = (
    "model",
    "record",
    "mode",
    "quantity",
    "floor",
    "table",
    "published",
    "q05",
    "q25",
    "q50",
    "q75",
    "q95",
    "inside_50",
    "inside_90",
)
CV_COLUMNS = ("model", "fold", "fitted_cells", "judged_cells", "fit", "calibration_misfit", "judged_error", "gain")
CV_FOLDS = tuple(FOLDS)


def cross_validate(factory: ProblemFactory, x, search: least_squares.Search, study_fit: str) -> dict:
    """One fold of one mechanism (a task): refitted from the study's optimum (the study's own fold is the study's
    fit), judged on the cells the fold left out."""
    problem = factory.build()
    x = np.asarray(x, dtype=float)
    fit = study_fit
    if factory.fold != "study":
        result = least_squares.calibrate(
            problem.residuals,
            problem.low,
            problem.high,
            [x],
            tolerance=calibration.TOLERANCE,
            max_evaluations=search.evaluations,
            diff_step=search.diff_step,
            names=problem.names,
        )
        x, fit = np.asarray(result.x, dtype=float), least_squares.fit_status(result.record())
    fitted = problem.unscaled(problem.residuals(x))[0, : len(problem.fitted)]
    return {
        "model": factory.mechanism,
        "fold": factory.fold,
        "fitted_cells": len(problem.fitted),
        "judged_cells": len(problem.judged),
        "fit": fit,
        "calibration_misfit": float(np.sqrt(np.mean(fitted**2))),
        "judged_error": problem.judged_error(x),
        # The shaker gain this fold's records ask for: fitted on one record alone, a per-record drive gain.
        "gain": float(np.exp(x[list(problem.names).index("gain")])),
    }


def _cross_validation(summary, factories, outcomes, settings: StudySettings, client, log) -> pd.DataFrame:
    """Every converged mechanism on every fold (``mechanism_problem.FOLDS``); a failed fit has no folds."""
    arguments = []
    for k, factory in enumerate(factories):
        if not bool(summary.loc[k, "converged"]):
            continue
        for fold in CV_FOLDS:
            arguments.append((replace(factory, fold=fold), outcomes[k]["x"], settings.search, summary.loc[k, "fit"]))
    rows = cluster.gather(client, cross_validate, arguments, log, "[mechanisms] cross-validation") if arguments else []
    return pd.DataFrame(rows, columns=list(CV_COLUMNS))


def cv_errors(table: pd.DataFrame) -> dict:
    """Each model's mean judged error over the folds; NaN where a fold's fit failed (its error is no result)."""
    out = {}
    for model, rows in table.groupby("model", sort=False):
        ok = rows["fit"].str.startswith("converged") & np.isfinite(rows["judged_error"].astype(float))
        out[model] = float(rows["judged_error"].mean()) if ok.all() else math.nan
    return out


PLATFORM_RECORDS = ("elcentro", "mexico", "northridge")  # the records the platform ran (Section 4.2)
PLATFORM_COLUMNS = (
    "model",
    "fit",
    "record",
    "table",
    "stroke_pp_mm",
    "peak_displacement_mm",
    "peak_velocity_mm_s",
    "peak_acceleration_g",
)


def platform_rows(factory: ProblemFactory, x, fit: str, records: dict) -> list[dict]:
    """What the mechanism's fitted table asks of the platform for each record beside what the records ask as scaled
    (its own gain both times): the physical reading of a fitted table constant."""
    from mrptmd.validation.building import platform
    from mrptmd.validation.building.simulation import Similitude
    from mrptmd.validation.building.test_chain import IDEAL_CHAIN

    model = factory.build().unpack(x)
    similitude = Similitude(amplitude_factor=model.gain)
    rows = []
    for name, record in records.items():
        for table, chain in (("the records as scaled", IDEAL_CHAIN), ("the mechanism's table", model.chain)):
            rows.append(
                {"model": factory.mechanism, "fit": fit, "record": name, "table": table}
                | platform.demand(record, similitude, chain)
            )
    return rows


def judge(problem, x) -> dict:
    """Misfits, rig, Mexico City floor 5 and claims of the point ``x`` of ``problem``."""
    model = problem.unpack(x)
    metrics = problem.all_metrics(x)
    rows = problem.cell_rows(metrics)
    log_error = np.log(rows["ours"] / rows["published"])
    fitted, predicted = rows["role"] == "fitted", rows["role"] == "prediction"
    rig = problem.resonances(model)
    published = load_published_tables()
    tables = cells.tables_layout(metrics)
    held = claims.evaluate(tables, published)
    floor_5 = published[(published["record"] == "mexico") & (published["quantity"] == "peak_acc_g")]
    floor_5 = floor_5[floor_5["floor"] == 5].iloc[0]
    modes = ("passive_off", "passive_on", "semi_active")
    mexico = {mode: float(metrics[("mexico", mode)]["peak_acc_g"][4]) for mode in modes}
    mexico_paper = {mode: float(floor_5[mode]) for mode in modes}
    return {
        "rows": rows,
        "claims": held,
        "calibration_misfit": float(np.sqrt(np.mean(log_error[fitted] ** 2))),
        "prediction_misfit": float(np.sqrt(np.mean(log_error[predicted] ** 2))),
        "largest_prediction_error_pct": float(rows.loc[predicted, "error_pct"].abs().max()),
        "resonances": rig,
        "mexico_peak_acc_5": mexico,
        "mexico_peak_acc_5_paper": mexico_paper,
        "constants": dict(zip(problem.names, np.exp(np.asarray(x, dtype=float)).tolist(), strict=True)),
    }


def meets_target(row: dict) -> bool:
    """The study's target: the rig kept, the 80 numbers predicted, the Mexico City floor-5 peaks within 30 %."""
    return bool(
        abs(row["resonance_0A_hz"] - 2.3) <= TARGET_RIG_HZ
        and abs(row["resonance_3A_hz"] - 4.6) <= TARGET_RIG_HZ
        and row["prediction_misfit"] < TARGET_PREDICTION_MISFIT
        and row["mexico_peak_acc_5_error_pct"] <= 100 * TARGET_MEXICO_PEAK_SHARE
    )


def summary_row(factory: ProblemFactory, outcome: dict) -> dict:
    problem = factory.build()
    mechanism = problem.mechanism
    n_fitted = len(problem.names)
    mexico, paper = outcome["mexico_peak_acc_5"], outcome["mexico_peak_acc_5_paper"]
    rig = outcome["resonances"]
    row = {
        "model": mechanism.name,
        "parts": mechanism.parts,
        "n_fitted": n_fitted,
        "fitted_on": FITTED_ON,
        "calibration_misfit": outcome["calibration_misfit"],
        "prediction_misfit": outcome["prediction_misfit"],
        "largest_prediction_error_pct": outcome["largest_prediction_error_pct"],
        "resonance_0A_hz": rig[0.0],
        "resonance_3A_hz": rig[3.0],
        "mexico_peak_acc_5_g": " / ".join(f"{mexico[m]:.3f}" for m in mexico),
        "claims_held": cells.claims_held(outcome["claims"]),
        "aicc": cells.aicc(outcome["cost"], problem.n_data, n_fitted),
        "fit": least_squares.fit_status(outcome["convergence"]),
        "description": mechanism.description,
        "resonance_2p5A_hz": rig[2.5],
        "mexico_peak_acc_5_paper_g": " / ".join(f"{paper[m]:.3f}" for m in paper),
        "mexico_peak_acc_5_error_pct": max(100 * abs(mexico[m] / paper[m] - 1) for m in mexico),
        "cost": outcome["cost"],
        "evaluations": outcome["evaluations"],
        "starts": outcome["starts"],
        "converged": bool(outcome["convergence"]["converged"]),
        "starts_agreeing": int(outcome["convergence"]["starts_agreeing"]),
        "constants": "; ".join(f"{k} = {v:.4g}" for k, v in outcome["constants"].items()),
    }
    row["meets_target"] = row["converged"] and meets_target(row)  # a failed fit is no result, good or bad
    return row


def _ranked_by_evidence(summary: pd.DataFrame) -> pd.DataFrame:
    """The converged fits whose evidence ranks them: a sampler's that finished where any did (a mechanism whose
    sampler stopped at its budget has only a Laplace value, which flatters a barely determined constant: it is not
    set beside sampled ones), otherwise every finite Laplace value."""
    converged = summary[summary["converged"].astype(bool)]
    if "log_evidence" not in converged:
        return converged.iloc[:0]
    finite = converged[np.isfinite(converged["log_evidence"].astype(float))]
    sampled = finite[finite["evidence_method"] == SAMPLED] if "evidence_method" in finite else finite.iloc[:0]
    return sampled if not sampled.empty else finite


def defended(summary: pd.DataFrame) -> str | None:
    """The highest evidence of the converged fits (``_ranked_by_evidence``; the lowest AICc where no evidence is
    finite): chosen on the fitted data alone (the predictions judge it, they do not pick it); a fit that failed is no
    candidate, whatever its misfit."""
    converged = summary[summary["converged"].astype(bool)]
    if converged.empty:
        return None
    ranked = _ranked_by_evidence(summary)
    if not ranked.empty:
        return str(ranked.loc[ranked["log_evidence"].astype(float).idxmax(), "model"])
    return str(converged.loc[converged["aicc"].idxmin(), "model"])


def selection(summary: pd.DataFrame) -> str:
    """How ``defended`` chose, in words."""
    ranked = _ranked_by_evidence(summary)
    if ranked.empty:
        return "lowest AICc of the converged fits, chosen on the fitted data only, no evidence being finite"
    stopped = summary["evidence_method"] == STOPPED if "evidence_method" in summary else pd.Series(False, summary.index)
    if "evidence_method" in ranked and (ranked["evidence_method"] == SAMPLED).all() and stopped.any():
        return (
            "highest sampled evidence of the converged fits, chosen on the fitted data only; "
            f"{', '.join(summary.loc[stopped, 'model'])} unranked, the sampler having stopped at its budget"
        )
    return "highest evidence of the converged fits, chosen on the fitted data only"


def laplace_evidence(factory: ProblemFactory, x, diff_step: float) -> float:
    """The Laplace log evidence about the fit's end (a task: k + 1 residual vectors in one batched run)."""
    problem = factory.build()
    x = np.asarray(x, dtype=float)
    steps = np.array(
        [
            diff_step * max(1.0, abs(v)) * (1 if v + diff_step * max(1.0, abs(v)) <= hi else -1)
            for v, hi in zip(x, problem.high, strict=True)
        ]
    )
    points = np.vstack([x, x + np.diag(steps)])
    r = problem.unscaled(problem.residuals_batch(points))
    jacobian = (r[1:] - r[0]).T / steps
    return model_evidence.laplace_log_evidence(r[0], jacobian, problem.likelihood_groups(), problem.low, problem.high)


def sampled_evidence(factory: ProblemFactory, settings: model_evidence.EvidenceSettings, draws: int) -> dict:
    """The sampler's evidence of one mechanism and ``draws`` equally weighted posterior points (a task)."""
    problem = factory.build()
    found = model_evidence.log_evidence(problem.log_likelihood_batch, problem.low, problem.high, settings)
    return {**found.record(), "draws": found.resample(draws, settings.seed)}


def _with_evidence(summary, factories, outcomes, settings: StudySettings, client, log) -> tuple[pd.DataFrame, dict]:
    """``summary`` with every converged fit's evidence (the sampler's within ``EVIDENCE_WINDOW`` of the best Laplace
    one, where ``settings.evidence`` is set; Laplace's elsewhere) and the posterior draws of those sampled."""
    summary = summary.copy()
    converged = [k for k in range(len(factories)) if bool(summary.loc[k, "converged"])]
    arguments = [(factories[k], outcomes[k]["x"], settings.search.diff_step) for k in converged]
    laplace_values = (
        cluster.gather(client, laplace_evidence, arguments, log, "[mechanisms] Laplace evidence") if converged else []
    )
    summary["log_evidence_laplace"] = np.nan
    for k, value in zip(converged, laplace_values, strict=True):
        summary.loc[k, "log_evidence_laplace"] = value
    summary["log_evidence"] = summary["log_evidence_laplace"]
    summary["log_evidence_error"] = np.nan
    summary["evidence_method"] = np.where(summary["converged"], "Laplace", "none: the fit failed")
    summary["evidence_calls"] = 0
    draws = {}
    finite = [v for v in laplace_values if math.isfinite(v)]
    if settings.evidence is not None and converged:
        top = max(finite) if finite else math.inf
        chosen = [
            k
            for k, v in zip(converged, laplace_values, strict=True)
            if not math.isfinite(v) or v >= top - EVIDENCE_WINDOW
        ]
        names = ", ".join(factories[k].mechanism for k in chosen)
        log(f"[mechanisms] evidence by nested sampling for {names} (within {EVIDENCE_WINDOW:g} nats, Laplace)")
        arguments = [(factories[k], settings.evidence, settings.predictive_draws) for k in chosen]
        for k, found in zip(
            chosen, cluster.gather(client, sampled_evidence, arguments, log, "[mechanisms] evidence"), strict=True
        ):
            summary.loc[k, "evidence_calls"] = found["evidence_calls"]
            if found["evidence_converged"]:
                summary.loc[k, "log_evidence"] = found["log_evidence"]
                summary.loc[k, "log_evidence_error"] = found["log_evidence_error"]
                summary.loc[k, "evidence_method"] = SAMPLED
                draws[factories[k].mechanism] = found["draws"]
            else:  # a sampler that stopped at its budget is no result: Laplace's stands, and the row says so
                summary.loc[k, "evidence_method"] = STOPPED
    return summary, draws


def laplace(problem, x, diff_step: float = calibration.DIFF_STEP) -> dict:
    """The defended fit's Gauss-Newton covariance at ``x`` and linearised 90 % bands on the predicted cells
    (``numerics.posterior.laplace``, a singular J^T J by its pseudo-inverse: a constant at its bound has no
    curvature there, its row is reported and its band is the others').

    The residuals are scaled (``mechanism_problem``), so s^2 = SSR/(n - k) rescales them to the scatter they show.
    """
    found = posterior.laplace(problem, x, diff_step, singular="pseudo_inverse")
    # A new table cell scatters about the model as the fitted ones do: s in the residuals' units, a cell's log-ratio
    # being its residual times the problem's cell scale. The predictive band adds that scatter to the constants'.
    scatter = math.sqrt(found.s2) * getattr(problem, "cell_scale", 1.0)
    return {
        "covariance": found.covariance,
        "se": found.standard_errors,
        "correlation": found.correlation,
        "predictions": found.predictions,
        "band": QUANTILE_90 * found.prediction_sd,
        "predictive_band": QUANTILE_90 * np.sqrt(found.prediction_variance + scatter**2),
        "scatter": scatter,
    }


def profile_point(factory: ProblemFactory, x_opt, index: int, value: float, evaluations: int, diff_step: float) -> dict:
    """The calibration cost with constant ``index`` held at ``value`` (log), the others re-optimised from x_opt."""
    problem = factory.build()
    free = [k for k in range(len(x_opt)) if k != index]

    def full(z):
        x = np.array(x_opt, dtype=float)
        x[free] = z
        x[index] = value
        return x

    result = least_squares.calibrate(
        lambda z: problem.residuals(full(z)),
        problem.low[free],
        problem.high[free],
        [np.clip(np.asarray(x_opt, dtype=float)[free], problem.low[free], problem.high[free])],
        tolerance=calibration.TOLERANCE,
        max_evaluations=max(evaluations, len(free) + 1),
        diff_step=diff_step,
        names=[problem.names[k] for k in free],
    )
    return {
        "model": factory.mechanism,
        "constant": problem.names[index],
        "value": float(np.exp(value)),
        "cost": float(result.cost),
        "converged": bool(result.record()["converged"]),
        "x": full(result.x),
    }


def profile_values(problem, x_opt, se) -> list[tuple[int, float]]:
    """(index, log value) of every profile point: the optimum's neighbours at PROFILE_SIGMAS standard errors."""
    points = []
    for k in range(len(x_opt)):
        step = se[k] if math.isfinite(se[k]) and 0 < se[k] < 2.0 else PROFILE_FALLBACK_STEP
        for sigma in PROFILE_SIGMAS:
            value = float(np.clip(x_opt[k] + sigma * step, problem.low[k], problem.high[k]))
            if not math.isclose(value, x_opt[k]):
                points.append((k, value))
    return points


def run_mechanism_study(records_folder, calibrated, client, settings=StudySettings(), mechanisms=MECHANISMS, log=print):
    """Every mechanism's fit and verdict, then the defended one's profiles and Laplace bands."""
    buildings = _buildings(calibrated, settings.starts)
    factories = [ProblemFactory(m.name, str(records_folder)) for m in mechanisms]
    futures = {}
    for m, f in zip(mechanisms, factories, strict=True):
        # A child waits for its parents (Dask resolves the futures among its arguments) and starts from their optima
        # and from the calibrated building with its own starts (the valleys differ: each finds optima the other
        # misses); a root starts from every building.
        parents = [futures[name] for name in m.parents if name in futures]
        own = buildings if not parents else buildings[:1]
        futures[m.name] = client.submit(fit, f, own, settings, *parents, pure=False)
    outcomes = cluster.wait_all(client, [futures[m.name] for m in mechanisms], log, "[mechanisms] fits")
    summary = pd.DataFrame([summary_row(f, o) for f, o in zip(factories, outcomes, strict=True)])
    summary, draws = _with_evidence(summary, factories, outcomes, settings, client, log)
    folds = (
        _cross_validation(summary, factories, outcomes, settings, client, log) if settings.cross_validation else None
    )
    errors = cv_errors(folds) if folds is not None else {}
    summary["cv_error"] = [errors.get(name, math.nan) for name in summary["model"]]
    best = defended(summary)
    if best is not None:
        best_evidence = float(summary.loc[summary["model"] == best, "log_evidence"].iloc[0])
        summary["log_bayes_factor"] = summary["log_evidence"].astype(float) - best_evidence
    else:
        summary["log_bayes_factor"] = np.nan
    summary = summary[[*MECHANISM_COLUMNS, *(c for c in summary.columns if c not in MECHANISM_COLUMNS)]]
    outcomes_by_name = dict(zip([f.mechanism for f in factories], outcomes, strict=True))
    if best is None:
        log("[mechanisms] no fit converged within its budget: no mechanism is defended")
        return {
            "summary": summary,
            "outcomes": outcomes_by_name,
            "defended": None,
            "laplace": None,
            "problem": factories[0].build(),  # for what every mechanism shares: the data, the targets
            "profiles": pd.DataFrame(columns=list(PROFILE_COLUMNS)),
            "predictive": None,
            "folds": folds,
        }
    factory = factories[[f.mechanism for f in factories].index(best)]
    outcome = outcomes[[f.mechanism for f in factories].index(best)]
    problem = factory.build()
    log(f"[mechanisms] defended ({selection(summary)}): {best}; its Laplace covariance and profiles")
    profile_search = (settings.profile_evaluations, settings.search.diff_step)
    band = laplace(problem, outcome["x"], settings.search.diff_step)
    points = profile_values(problem, outcome["x"], band["se"])
    arguments = [(factory, outcome["x"], k, v, *profile_search) for k, v in points]
    profiles = cluster.gather(client, profile_point, arguments, log, "[mechanisms] profiles")
    lowest = min(profiles, key=lambda row: row["cost"])
    if lowest["cost"] < outcome["cost"] * (1 - calibration.TOLERANCE):
        # A profile point below the fit's end: the fit stopped short (its budget, or a collapsed trust region). Fit
        # again from that point, all constants free, and profile around the new end (once: the report says so).
        log(
            f"[mechanisms] a profile point ({lowest['constant']} = {lowest['value']:.4g}) is below the fit's end "
            f"({lowest['cost']:.4g} < {outcome['cost']:.4g}): fitting {best} again from it"
        )
        point = {"names": problem.names, "x": lowest["x"], "mechanism": f"{best} at its profile point"}
        from_point = replace(settings, search=replace(settings.search, refine=0))
        refit = client.submit(fit, factory, [], from_point, point, pure=False).result()
        note = {"constant": lowest["constant"], "value": lowest["value"], "previous_cost": outcome["cost"]}
        if not refit["convergence"]["converged"]:
            # A refit that failed is no result: the converged fit stays defended, and the report says what happened.
            log(f"[mechanisms] the refit of {best} from its profile point failed; its first fit stands")
            outcome["refit_from_profile"] = {**note, "refit": least_squares.fit_status(refit["convergence"])}
            study = _defended_study(summary, factories, outcomes, best, problem, band, profiles, outcome)
            predictive = posterior_predictive(factory, draws.get(best), _seed(settings), client, log)
            return {**study, "predictive": predictive, "folds": folds}
        refit["refit_from_profile"] = {**note, "refit": least_squares.fit_status(refit["convergence"])}
        outcome = refit
        outcomes[[f.mechanism for f in factories].index(best)] = refit
        row = summary.index[summary["model"] == best][0]
        for key, value in summary_row(factory, refit).items():  # its evidence is the prior's integral: it stays
            summary.loc[row, key] = value
        band = laplace(problem, outcome["x"], settings.search.diff_step)
        points = profile_values(problem, outcome["x"], band["se"])
        arguments = [(factory, outcome["x"], k, v, *profile_search) for k, v in points]
        profiles = cluster.gather(client, profile_point, arguments, log, "[mechanisms] profiles again")
    study = _defended_study(summary, factories, outcomes, best, problem, band, profiles, outcome)
    predictive = posterior_predictive(factory, draws.get(best), _seed(settings), client, log)
    return {**study, "predictive": predictive, "folds": folds}


def _seed(settings: StudySettings) -> int:
    return 0 if settings.evidence is None else settings.evidence.seed


def predictive_runs(factory: ProblemFactory, xs) -> dict:
    """The fitted residuals (log-ratios) and the 80 predicted logs at every posterior point of ``xs`` (a task)."""
    problem = factory.build()
    xs = np.atleast_2d(np.asarray(xs, dtype=float))
    return {
        "residuals": problem.unscaled(problem.residuals_batch(xs)),
        "predictions": np.array([problem.predictions(x) for x in xs]),
    }


def posterior_predictive(factory: ProblemFactory, draws, seed: int, client, log) -> pd.DataFrame | None:
    """Posterior-predictive bands on the 80 unfitted cells from the sampler's posterior points: each point's model,
    plus a draw of each quantity class's discrepancy scale given that point's fitted residuals (the likelihood's own
    model of the error), plus that error. None where the defended model has no sampled posterior."""
    if draws is None or len(draws) == 0:
        return None
    log(f"[mechanisms] predictive bands of {factory.mechanism}: {len(draws)} posterior points")
    chunks = [c for c in np.array_split(np.asarray(draws), 4) if len(c)]
    if client is None:  # in this process (``mrptmd calibrate`` without workers)
        parts = [predictive_runs(factory, c) for c in chunks]
    else:
        parts = cluster.gather(
            client, predictive_runs, [(factory, c) for c in chunks], log, "[mechanisms] predictive runs"
        )
    residuals = np.vstack([p["residuals"] for p in parts])
    predictions = np.vstack([p["predictions"] for p in parts])
    problem = factory.build()
    rng = np.random.default_rng(seed)
    groups = {g.name: g for g in problem.likelihood_groups() if g.sigma is None}
    sigma = {name: model_evidence.sigma_posterior_draws(residuals, g, rng) for name, g in groups.items()}
    per_point = 20  # discrepancy draws per posterior point
    rows = []
    for j, (key, quantity, floor, theirs) in enumerate(problem.predicted):
        scale = sigma[DISCREPANCY_CLASS[quantity]]
        samples = predictions[:, j][:, None] + scale[:, None] * rng.standard_normal((len(scale), per_point))
        q05, q25, q50, q75, q95 = np.exp(np.quantile(samples, [0.05, 0.25, 0.5, 0.75, 0.95]))
        rows.append(
            {
                "model": factory.mechanism,
                "record": key[0],
                "mode": key[1],
                "quantity": quantity,
                "floor": floor + 1,
                "table": cells.TABLE_OF[(key[0], quantity)],
                "published": theirs,
                "q05": q05,
                "q25": q25,
                "q50": q50,
                "q75": q75,
                "q95": q95,
                "inside_50": bool(q25 <= theirs <= q75),
                "inside_90": bool(q05 <= theirs <= q95),
            }
        )
    return pd.DataFrame(rows, columns=list(PREDICTIVE_COLUMNS))


def _defended_study(summary, factories, outcomes, best, problem, band, profiles, outcome) -> dict:
    optimum = [
        {
            "model": best,
            "constant": n,
            "value": float(np.exp(outcome["x"][k])),
            "cost": outcome["cost"],
            "converged": bool(outcome["convergence"]["converged"]),
        }
        for k, n in enumerate(problem.names)
    ]
    profile_table = pd.DataFrame([{k: v for k, v in p.items() if k != "x"} for p in profiles] + optimum)[
        list(PROFILE_COLUMNS)
    ]
    profile_table = profile_table.sort_values(["constant", "value"], ignore_index=True)
    return {
        "summary": summary,
        "outcomes": dict(zip([f.mechanism for f in factories], outcomes, strict=True)),
        "defended": best,
        "laplace": band,
        "problem": problem,
        "profiles": profile_table,
    }


def bands_table(problem, band: dict, model: str) -> pd.DataFrame:
    """The defended mechanism's linearised 90 % bands on every predicted cell (the constants' uncertainty alone, and
    with a cell's scatter about the model as the fit shows it), and whether each holds the paper's value."""
    rows = []
    for (key, quantity, floor, theirs), centre, half, wide in zip(
        problem.predicted, band["predictions"], band["band"], band["predictive_band"], strict=True
    ):
        low, high = float(np.exp(centre - half)), float(np.exp(centre + half))
        wide_low, wide_high = float(np.exp(centre - wide)), float(np.exp(centre + wide))
        rows.append(
            {
                "model": model,
                "record": key[0],
                "mode": key[1],
                "quantity": quantity,
                "floor": floor + 1,
                "published": theirs,
                "ours": float(np.exp(centre)),
                "q05": low,
                "q95": high,
                "inside": bool(low <= theirs <= high),
                "predictive_q05": wide_low,
                "predictive_q95": wide_high,
                "inside_predictive": bool(wide_low <= theirs <= wide_high),
                "method": "Laplace (Gauss-Newton, linearised)",
            }
        )
    return pd.DataFrame(rows)


def write_mechanism_study(
    out_dir,
    records_folder,
    calibrated,
    settings=StudySettings(),
    client=None,
    workers=None,
    mechanisms=MECHANISMS,
    log=print,
) -> dict:
    """The study into ``out_dir``: mechanisms.csv, mechanism_profiles.csv, the cells, tables, claims, bands, facts."""
    import json

    if client is None:
        with local_client(workers) as own:
            study = run_mechanism_study(records_folder, calibrated, own, settings, mechanisms, log)
    else:
        study = run_mechanism_study(records_folder, calibrated, client, settings, mechanisms, log)
    summary = study["summary"]
    summary.to_csv(out_dir / "mechanisms.csv", index=False)
    study["profiles"].to_csv(out_dir / "mechanism_profiles.csv", index=False)
    rows = pd.concat([o["rows"].assign(model=name) for name, o in study["outcomes"].items()], ignore_index=True)
    rows.to_csv(out_dir / "mechanism_cells.csv", index=False)
    cells.per_table_errors(rows).to_csv(out_dir / "mechanism_tables.csv", index=False)
    held = pd.concat([o["claims"].assign(model=name) for name, o in study["outcomes"].items()], ignore_index=True)
    held.to_csv(out_dir / "mechanism_claims.csv", index=False)
    platform = _platform_table(out_dir, records_folder, study, mechanisms)
    problem, band, best = study["problem"], study["laplace"], study["defended"]
    uncertainty = _defended_uncertainty(out_dir, problem, band, best, study["outcomes"]) if best else {}
    if not best:  # an earlier run's bands in this folder would read as this run's
        for name in ("mechanism_bands.csv", "mechanism_correlation.csv"):
            (out_dir / name).unlink(missing_ok=True)
    predictive = write_predictive(out_dir, study.get("predictive"))
    folds_path = out_dir / "mechanism_cv.csv"
    if study.get("folds") is None:
        folds_path.unlink(missing_ok=True)  # an earlier run's folds would read as this run's
    else:
        study["folds"].to_csv(folds_path, index=False)
    facts = {
        "defended": best,
        "selection": selection(summary),
        "evidence": {
            "settings": None if settings.evidence is None else settings.evidence.record(),
            "window_nats": EVIDENCE_WINDOW,
            "sigma_bounds": list(model_evidence.SIGMA_BOUNDS),
            "groups": [g.name for g in problem.likelihood_groups()],
        },
        "predictive": predictive,
        "cross_validation": {
            "folds": {
                name: {
                    "fitted_on": [list(k) for k in FOLDS[name].fitted_on],
                    "left_out": list(FOLDS[name].left_out),
                    "judged_on": [list(k) for k in FOLDS[name].judged_on],
                    "judged_tables": list(FOLDS[name].judged_tables),
                }
                for name in CV_FOLDS
            },
            "start": "each fold refitted from the study's optimum (one start); the study's fold is its own fit",
        }
        if settings.cross_validation
        else None,
        "failed_fits": [str(m) for m in summary.loc[~summary["converged"], "model"]],
        "verdict": referee_verdict(summary, platform, study.get("folds")),
        "agreement": least_squares.AGREEMENT,  # the share of the best cost within which starts agree
        "cell_scale": problem.cell_scale,
        "rig_targets_hz": [list(t) for t in problem.rig_targets],
        "n_data": problem.n_data,
        "fitted_cells": len(problem.fitted),
        "predicted_cells": len(problem.predicted),
        "rig_amplitude_mm": 1000 * rig.RIG_AMPLITUDE_M,
        "target": {
            "rig_hz": TARGET_RIG_HZ,
            "prediction_misfit": TARGET_PREDICTION_MISFIT,
            "mexico_peak_share": TARGET_MEXICO_PEAK_SHARE,
        },
        "meets_target": [str(m) for m in summary.loc[summary["meets_target"], "model"]],
        "constants": [],
        "refit_from_profile": None,
        **uncertainty,
        "settings": {
            **settings.search.record(),
            "starts": settings.starts,
            "profile_evaluations": settings.profile_evaluations,
        },
        "summary_columns": list(MECHANISM_COLUMNS),
        "convergence": {name: o["convergence"] for name, o in study["outcomes"].items()},
        "seconds": {name: o["seconds"] for name, o in study["outcomes"].items()},
        # Every mechanism's end point to the last digit, for ``mrptmd calibrate`` to start its chain around.
        "optima": {name: dict(zip(o["names"], o["x"].tolist(), strict=True)) for name, o in study["outcomes"].items()},
        "costs": {name: o["cost"] for name, o in study["outcomes"].items()},  # wall times stay out of the CSVs
    }
    (out_dir / "mechanism_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True, default=float))
    return facts


def _defended_uncertainty(out_dir, problem, band: dict, best: str, outcomes: dict) -> dict:
    """The defended model's bands and correlation into ``out_dir``; its constants' intervals and coverage as facts."""
    bands = bands_table(problem, band, best)
    bands.to_csv(out_dir / "mechanism_bands.csv", index=False)
    names = list(problem.names)
    correlation = pd.DataFrame(band["correlation"], index=names, columns=names)
    correlation.to_csv(out_dir / "mechanism_correlation.csv", index_label="constant")
    x = outcomes[best]["x"]
    return {
        "constants": [
            {
                "constant": n,
                "value": float(np.exp(x[k])),
                "log_se": float(band["se"][k]),
                "low_90": float(np.exp(x[k] - QUANTILE_90 * band["se"][k])),
                "high_90": float(np.exp(x[k] + QUANTILE_90 * band["se"][k])),
                "at_bound": bool(np.isclose(x[k], problem.low[k]) or np.isclose(x[k], problem.high[k])),
            }
            for k, n in enumerate(names)
        ],
        "band_coverage": float(bands["inside"].mean()),
        "predictive_coverage": float(bands["inside_predictive"].mean()),
        "cell_scatter": float(band["scatter"]),
        # Set when a profile point lay below the first fit's end and the defended model was fitted again from it.
        "refit_from_profile": outcomes[best].get("refit_from_profile"),
    }


def write_predictive(out_dir, table: pd.DataFrame | None, name: str = "mechanism_predictive.csv") -> dict | None:
    """``name`` (the predictive bands) and the coverage of its 50 % and 90 % bands per table (None, and no file,
    where the model has no sampled posterior)."""
    path = out_dir / name
    if table is None:
        path.unlink(missing_ok=True)
        return None
    table.to_csv(path, index=False)
    per_table = {
        name: {
            "cells": len(g),
            "coverage_50": float(g["inside_50"].mean()),
            "coverage_90": float(g["inside_90"].mean()),
        }
        for name, g in table.groupby("table")
    }
    return {
        "model": str(table["model"].iloc[0]),
        "bands": list(PREDICTIVE_BANDS),
        "cells": len(table),
        "coverage_50": float(table["inside_50"].mean()),
        "coverage_90": float(table["inside_90"].mean()),
        "per_table": per_table,
    }


def _platform_table(out_dir, records_folder, study: dict, mechanisms) -> pd.DataFrame:
    """``mechanism_platform.csv``: each mechanism whose table part changes the table's motion, against the records
    as scaled, for every record the platform ran that is in ``records_folder``."""
    from pathlib import Path

    from mrptmd.validation.building.records import RECORDS, load_record

    # A record not in the folder has no rows; the others are there.
    records = {
        name: load_record(name, Path(records_folder))
        for name in PLATFORM_RECORDS
        if (Path(records_folder) / RECORDS[name].filename).is_file()
    }
    table_parts = {"table_highpass_hz", "table_hz", "table_delay_s", "table_stroke_mm", "table_velocity_mm_s"}
    rows = []
    for m in mechanisms:
        if not table_parts & {name for name, *_ in m.chain}:
            continue
        outcome = study["outcomes"][m.name]
        fit = least_squares.fit_status(outcome["convergence"])
        rows += platform_rows(ProblemFactory(m.name, str(records_folder)), outcome["x"], fit, records)
    table = pd.DataFrame(rows, columns=list(PLATFORM_COLUMNS))
    table.to_csv(out_dir / "mechanism_platform.csv", index=False)
    return table

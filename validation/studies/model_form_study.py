"""Which device law explains Tables 1-4: each candidate calibrated on two columns, judged on the rest.

Every candidate (``device_forms``) is fitted, together with the building's unknowns (first-mode frequency,
first-storey stiffness ratio, shaker gain and, in one setting, the first-mode damping), to the El Centro
passive-off and passive-on columns of Tables 1-2 (40 numbers; bounded least squares on their log-ratios). The
first-mode damping is either held at ``HELD_ZETA_1`` (1 %: small welded steel shear frames with bolted floor plates
typically sit at 0.5-2 % in free vibration, and 1 % is the middle of that) or free within 0.5-5 %. Everything else is a
prediction: El Centro semi-active (the paper's controller, Eq. 24 as published) and all of Mexico City
(Tables 3-4). Beside the misfits: whether the fitted device keeps the published device behaviour, the 0 A and
3 A resonances at 10 mm (Figures 5-6: 2.3 and 4.6 Hz).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from mrptmd.validation.building import calibration, identification, simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.device import rig
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.numerics import calibration as fitting_calibration
from mrptmd.validation.numerics.calibration import Search
from mrptmd.validation.published import claims
from mrptmd.validation.published.registry import load_published, load_published_tables
from mrptmd.validation.studies import cells
from mrptmd.validation.studies.cells import FITTED_ON, PREDICTED

HELD_ZETA_1 = 0.01
# "Keeps Figures 5-6": both ends of the 10 mm resonance range within this share of the published 2.3 and 4.6 Hz.
# Our reading (the paper gives the range to 0.1 Hz); the derived element itself is 5 % and 2 % off.
FIGURE_6_TOLERANCE = 0.10
ZETA_1_RANGE = (0.005, 0.05)
# Each candidate's fit. The costs have valleys within a few per cent of each other whose predictions differ (six
# Sobol screens of the torque scale, refined, ended in three: calibration misfits 0.155, 0.156 and 0.168, prediction
# misfits 0.64-1.00), so the starts come from differential evolution, run to SciPy's own convergence test: at 10
# members per constant 40 generations stopped before it (torque scale and compliance, zeta_1 free: misfits 0.1016 and
# 0.1068 under two seeds); at 15 it met the test in 85 and 100 generations, and still ended in two valleys (0.1014 and
# 0.1059): the fit's optimum depends on the seed, and the robustness check says so.
SEARCH = Search(refine=3, method="differential_evolution", generations=200, population=15)
MODEL_FORM_COLUMNS = (
    "model",
    "n_fitted",
    "fitted_on",
    "calibration_misfit",
    "aicc",
    "prediction_misfit",
    "largest_prediction_error_pct",
    "resonance_0A_hz",
    "resonance_3A_hz",
    "claims_held",
    "fit",
)


@dataclass(frozen=True)
class Candidate:
    """A device form and the constants fitted for it: (attribute, lower, upper, start), fitted in log."""

    name: str
    description: str
    free: tuple[tuple[str, float, float, float], ...] = ()


CANDIDATES = (
    Candidate("published", "Jenkin element with the Eq. 1-5 yield torque (the derived model)"),
    Candidate(
        "torque_scale",
        "Jenkin element, yield torque kappa*T_Eq5(I) + T_0",
        (("kappa", 0.01, 3.0, 0.5), ("torque_offset_nm", 1e-4, 1.0, 0.02)),
    ),
    Candidate(
        "compliance",
        "Jenkin element with a pre-yield carrier spring k_c in series",
        (("carrier_stiffness_nm_per_rad", 0.5, 1e4, 30.0),),
    ),
    Candidate(
        "bouc_wen", "Bouc-Wen element (beta = gamma = 1/2) in place of the slider", (("exponent", 0.3, 200.0, 2.0),)
    ),
    Candidate(
        "torque_scale_compliance",
        "torque scale and pre-yield compliance together",
        (
            ("kappa", 0.01, 3.0, 0.5),
            ("torque_offset_nm", 1e-4, 1.0, 0.02),
            ("carrier_stiffness_nm_per_rad", 0.5, 1e4, 30.0),
        ),
    ),
)
BUILDING_FREE = (("f_factor", 0.5, 2.0, 1.0), ("first_storey_ratio", 0.3, 5.0, 1.0), ("gain", 0.2, 5.0, 1.0))


@dataclass(frozen=True)
class Setting:
    label: str
    zeta_free: bool


SETTINGS = (Setting(f"zeta_1 held at {100 * HELD_ZETA_1:g} %", False), Setting("zeta_1 free in 0.5-5 %", True))


def _names(candidate: Candidate, setting: Setting):
    return [*BUILDING_FREE, *(("zeta_1", *ZETA_1_RANGE, HELD_ZETA_1),) * setting.zeta_free, *candidate.free]


def _unpack(z, candidate: Candidate, setting: Setting, nominal_f1: float):
    values = {name: float(np.exp(zk)) for zk, (name, *_) in zip(z, _names(candidate, setting), strict=True)}
    zeta = values.pop("zeta_1", HELD_ZETA_1)
    design = identification.design(nominal_f1 * values.pop("f_factor"), zeta, values.pop("first_storey_ratio"))
    gain = values.pop("gain")
    device = DeviceForm(candidate.name if candidate.free else "published", **values)
    return design, gain, device


def _start(candidate: Candidate, setting: Setting, calibrated: dict, nominal_f1: float) -> np.ndarray:
    """From the seismic study's calibrated building: the search then starts near a fit of passive-off."""
    start = [calibrated["f_1_hz"] / nominal_f1, calibrated["first_storey_ratio"], calibrated["amplitude_factor"]]
    if setting.zeta_free:
        start.append(float(np.clip(calibrated["zeta_1"], *ZETA_1_RANGE)))
    start += [s for *_, s in candidate.free]
    return np.log(start)


def fitted_constants(candidate: Candidate, setting: Setting) -> list[tuple[str, float, float]]:
    """(name, lower, upper) of each constant ``calibrate`` fits, in its order (fitted as the log of each)."""
    return [(name, low, high) for name, low, high, _ in _names(candidate, setting)]


def first_start(candidate: Candidate, setting: Setting, calibrated: dict) -> np.ndarray:
    """The start ``run_model_form_study`` gives ``calibrate`` first (from the seismic study's ``calibrated``)."""
    return _start(candidate, setting, calibrated, identification.identify()["f_1_hz"])


def _columns(record, modes, p, similitude, device, controller) -> dict:
    out = {}
    for mode in modes:
        out[mode] = simulation.floor_metrics(
            simulation.simulate(record, mode, p, similitude, controller, device=device)
        )
    return out


def fitted_residuals(candidate, setting, loaded, published):
    """z -> the 40 log-ratios ``calibrate`` minimises (``FITTED_ON``, ``cells.targets`` order); non-finite: 10."""
    nominal_f1 = identification.identify()["f_1_hz"]
    controller, record = StftController(), loaded["elcentro"]
    # The 40 published cells once, not a table lookup per evaluation (that was a third of the calibration's time).
    targets = cells.targets(published, FITTED_ON)
    theirs = np.array([t[3] for t in targets])

    def residuals(z):
        design, gain, device = _unpack(z, candidate, setting, nominal_f1)
        p, sim = identification.vector_of(design), simulation.Similitude(amplitude_factor=gain)
        runs = _columns(record, ("passive_off", "passive_on"), p, sim, device, controller)
        ours = np.array([runs[key[1]][quantity][floor] for key, quantity, floor, _ in targets])
        r = np.log(ours / theirs)
        return np.where(np.isfinite(r), r, 10.0)

    return residuals


def predicted_values(candidate, setting, loaded, published):
    """z -> our value at every judged cell (``PREDICTED``, in ``cells.targets`` order), as ``judge`` computes them."""
    nominal_f1 = identification.identify()["f_1_hz"]

    def predictions(z):
        design, gain, device = _unpack(z, candidate, setting, nominal_f1)
        metrics = _judged_metrics(loaded, design, gain, device, PREDICTED)
        return np.array([row["ours"] for row in cells.cell_residuals(published, metrics, PREDICTED)[1]])

    return predictions


def _judged_metrics(loaded, design, gain, device, keys) -> dict:
    """(record, mode) -> floor metrics of each of ``keys`` whose record is loaded."""
    p, sim = identification.vector_of(design), simulation.Similitude(amplitude_factor=gain)
    controller = StftController()
    metrics = {}
    for record in dict.fromkeys(r for r, _ in keys):
        if record in loaded:
            modes = tuple(m for r, m in keys if r == record)
            for mode, value in _columns(loaded[record], modes, p, sim, device, controller).items():
                metrics[(record, mode)] = value
    return metrics


def calibrate(candidate, setting, loaded, published, starts, search=SEARCH, log=print) -> dict:
    """The shared routine (``numerics.calibration``: bounded least squares in log space) on the 40 log-ratios.

    Several starts, ``starts`` and the lowest of a Sobol screen (``search``), because the misfit has local minima (a
    stiff-and-light and a soft-and-damped building explain passive-off alike); the best end point is kept, and a
    best start that stopped at its budget is a failed fit.
    """
    nominal_f1 = identification.identify()["f_1_hz"]
    names = _names(candidate, setting)
    low, high = np.log([n[1] for n in names]), np.log([n[2] for n in names])
    count = [0]
    fitted = fitted_residuals(candidate, setting, loaded, published)

    def residuals(z):
        count[0] += 1
        return fitted(z)

    best = fitting_calibration.global_calibrate(
        residuals, low, high, starts, search, tolerance=calibration.TOLERANCE, names=[n[0] for n in names]
    )
    design, gain, device = _unpack(best.x, candidate, setting, nominal_f1)
    cost = float(best.cost)
    log(
        f"[model forms] {candidate.name}, {setting.label}: cost {cost:.4f} after {count[0]} evaluations ({best.status})"
    )
    return {
        "design": design,
        "gain": gain,
        "device": device,
        "cost": cost,
        "evaluations": count[0],
        "x": best.x,
        "convergence": best.record(),
    }


def _held_to_free(x_held: np.ndarray, candidate: Candidate) -> np.ndarray:
    """A held-damping solution as a start for the free setting (zeta_1 inserted after the building's)."""
    n = len(BUILDING_FREE)
    return np.concatenate([x_held[:n], [np.log(HELD_ZETA_1)], x_held[n:]])


def keeps_figure_6(resonance_0a_hz: float, resonance_3a_hz: float) -> bool:
    """Whether a device's 10 mm resonance range is the published one (Section 3.2, Figures 5-6) within tolerance."""
    published = load_published()
    ends = ((resonance_0a_hz, published["resonance_0A"].value), (resonance_3a_hz, published["resonance_3A"].value))
    return all(abs(ours - theirs) <= FIGURE_6_TOLERANCE * theirs for ours, theirs in ends)


def judge(fit: dict, loaded, published) -> dict:
    """Predictions of the fitted model against every column it was not fitted on, and its claims."""
    metrics = _judged_metrics(loaded, fit["design"], fit["gain"], fit["device"], (*FITTED_ON, *PREDICTED))
    fitted_res, fitted_rows = cells.cell_residuals(published, metrics, FITTED_ON)
    keys = [k for k in PREDICTED if k in metrics]
    predicted_res, predicted_rows = cells.cell_residuals(published, metrics, keys)
    for row in fitted_rows:
        row["role"] = "fitted"
    for row in predicted_rows:
        row["role"] = "prediction"
    tables = cells.tables_layout(metrics)
    held = claims.evaluate(tables, published)
    return {
        "rows": fitted_rows + predicted_rows,
        "calibration_misfit": float(np.sqrt(np.mean(fitted_res**2))),
        "prediction_misfit": float(np.sqrt(np.mean(predicted_res**2))),
        "largest_prediction_error_pct": float(np.max(np.abs(np.expm1(predicted_res)) * 100)),
        "claims": held,
    }


def candidate_fits(candidate, loaded, published, calibrated, search=SEARCH, settings=SETTINGS, log=print):
    """One candidate in every damping setting (the held setting first: its end point starts the free one); a task.

    Returns (summary rows, profile rows, {label: (fit, verdict)}).
    """
    summary, profiles, fits = [], [], {}
    nominal_f1 = identification.identify()["f_1_hz"]
    held_x = None
    for setting in settings:
        starts = [_start(candidate, setting, calibrated, nominal_f1)]
        if setting.zeta_free and held_x is not None:
            starts.append(_held_to_free(held_x, candidate))  # the free fit can only improve on the held one
        fit = calibrate(candidate, setting, loaded, published, starts, search, log)
        if not setting.zeta_free:
            held_x = fit["x"]
        verdict = judge(fit, loaded, published)
        label = f"{candidate.name} ({setting.label})"
        n_fitted = len(BUILDING_FREE) + setting.zeta_free + len(candidate.free)
        device = fit["device"]
        summary.append(
            {
                "model": label,
                "n_fitted": n_fitted,
                "fitted_on": "El Centro passive-off and passive-on, Tables 1-2 (40 numbers)",
                "calibration_misfit": verdict["calibration_misfit"],
                "aicc": cells.aicc(fit["cost"], 2 * 20, n_fitted),
                "prediction_misfit": verdict["prediction_misfit"],
                "largest_prediction_error_pct": verdict["largest_prediction_error_pct"],
                "resonance_0A_hz": (low := float((ends := rig.resonances(device, (0.0, 3.0)))[0])),
                "resonance_3A_hz": (high := float(ends[1])),
                "claims_held": cells.claims_held(verdict["claims"]),
                "fit": fitting_calibration.fit_status(fit["convergence"]),
                "keeps_figure_6": keeps_figure_6(low, high),
                "form": candidate.name,
                "damping": setting.label,
                "zeta_1": fit["design"]["zeta_1"],
                "f_1_hz": fit["design"]["f_1_hz"],
                "first_storey_ratio": fit["design"]["first_storey_ratio"],
                "gain": fit["gain"],
                "device_constants": "; ".join(f"{name} = {getattr(device, name):.4g}" for name, *_ in candidate.free)
                or "none",
                "evaluations": fit["evaluations"],
                "converged": bool(fit["convergence"]["converged"]),
                "starts_agreeing": int(fit["convergence"]["starts_agreeing"]),
            }
        )
        for row in verdict["rows"]:
            profiles.append({"model": label, **row})
        fits[label] = (fit, verdict)
    return summary, profiles, fits


def _quiet(*_args, **_kwargs):
    """A task's log: its lines would print on a worker, so the study reports each candidate when it is gathered."""


def run_model_form_study(
    loaded, published, calibrated, search=SEARCH, candidates=CANDIDATES, settings=SETTINGS, log=print, client=None
) -> dict:
    """Every candidate in every damping setting: the summary table, the per-cell profiles and each fit.

    With a Dask ``client`` the candidates are fitted as independent tasks (the same fits, in the same order).
    """
    arguments = [(c, loaded, published, calibrated, search, settings) for c in candidates]
    if client is None:
        results = [candidate_fits(*args, log=log) for args in arguments]
    else:
        futures = [client.submit(candidate_fits, *args, log=_quiet, pure=False) for args in arguments]
        results = client.gather(futures)
        for summary_rows, *_ in results:
            for row in summary_rows:
                log(f"[model forms] {row['model']}: {row['evaluations']} evaluations")
    summary, profiles, fits = [], [], {}
    for summary_rows, profile_rows, candidate_fits_ in results:
        summary += summary_rows
        profiles += profile_rows
        fits.update(candidate_fits_)
    return {"summary": pd.DataFrame(summary), "profiles": pd.DataFrame(profiles), "fits": fits}


def published_building(loaded, published, calibrated, fits=None, max_evaluations=calibration.MAX_EVALUATIONS) -> dict:
    """The published device's building on the seismic study's problem (``building.calibration``), beside its own.

    The same routine, residuals, bounds and starts as the seismic study: the same device must give the same
    building (``same_as_seismic``). Then, when this study has fitted the published element, one start more from
    its building (the 40-number fit): where that start ends says how sharply the 20 numbers fix the building.
    """
    args = (loaded["elcentro"], published, simulation.Similitude(), StftController())
    ours = calibration.calibrate_to_passive_off(*args, max_evaluations=max_evaluations)
    same, worst = calibration.same_building(ours, calibrated)
    keys = ("f_1_hz", "first_storey_ratio", "zeta_1", "amplitude_factor", "cost")
    out = {
        "building": {k: float(ours[k]) for k in keys},
        "seismic_building": {k: float(calibrated.get(k, float("nan"))) for k in keys},
        "same_as_seismic": bool(same),
        "largest_relative_difference": float(worst),
        "rtol": calibration.SAME_BUILDING_RTOL,
        "starts": len(ours["starts"]),
        "convergence": ours["convergence"],
    }
    for label, (fit, _) in (fits or {}).items():
        if label.startswith("published ("):
            d = fit["design"]
            point = (
                d["f_1_hz"] / identification.identify()["f_1_hz"],
                d["first_storey_ratio"],
                d["zeta_1"],
                fit["gain"],
            )
            other = calibration.calibrate_to_passive_off(*args, max_evaluations=max_evaluations, starts=(point,))
            out["from_own_fit"] = {
                "model": label,
                "building": {k: float(other[k]) for k in keys},
                "largest_relative_difference": float(calibration.same_building(other, ours)[1]),
                "converged": bool(other["convergence"]["converged"]),
            }
            break
    return out


def best_model(summary: pd.DataFrame) -> str | None:
    """The converged fit of the lowest AICc: chosen on the 40 fitted numbers alone, so that its prediction misfit on
    the other 80 is a judgement, not a choice made on them; a failed fit is no candidate, whatever its misfit."""
    converged = summary[summary["converged"]]
    if converged.empty:
        return None
    return str(converged.loc[converged[CHOSEN_BY].idxmin(), "model"])


CHOSEN_BY = "aicc"  # the column best_model minimises, and the one the robustness check ranks by


def with_device(fit: dict):
    """(building vector, similitude, device) of a fit, for the studies that redo their work on it."""
    return identification.vector_of(fit["design"]), simulation.Similitude(amplitude_factor=fit["gain"]), fit["device"]


def write_model_form_study(
    out_dir,
    loaded,
    calibrated,
    search=SEARCH,
    map_currents=None,
    map_amplitudes_mm=None,
    controller_scales=None,
    log=print,
    candidates=CANDIDATES,
    settings=SETTINGS,
    constant_current_step_a=0.1,
    calibration_evaluations=calibration.MAX_EVALUATIONS,
    client=None,
) -> dict:
    """The study into ``out_dir``, then the best model's resonance map, current law and controller study."""
    import json

    if not {"elcentro", "mexico"} <= set(loaded):
        log("[model forms] skipped: needs the El Centro and Mexico City records")
        return {}
    published = load_published_tables()
    study = run_model_form_study(loaded, published, calibrated, search, candidates, settings, log, client)
    summary, profiles = study["summary"], study["profiles"]
    summary.to_csv(out_dir / "model_forms.csv", index=False)
    profiles.to_csv(out_dir / "model_form_profiles.csv", index=False)
    cells.per_table_errors(profiles).to_csv(out_dir / "model_form_tables.csv", index=False)
    claim_tables = []
    for label, (_, verdict) in study["fits"].items():
        claim_tables.append(verdict["claims"].assign(model=label))
    pd.concat(claim_tables, ignore_index=True).to_csv(out_dir / "model_form_claims.csv", index=False)

    check = published_building(loaded, published, calibrated, study["fits"], calibration_evaluations)
    log(
        f"[model forms] the published device on the seismic problem: f_1 = {check['building']['f_1_hz']:.3f} Hz, "
        f"gain {check['building']['amplitude_factor']:.3f}; the same building as the seismic study's: "
        f"{'yes' if check['same_as_seismic'] else 'no'} (largest difference {check['largest_relative_difference']:.1e})"
    )
    best = best_model(summary)
    if best is None:
        log("[model forms] no fit converged within its budget: no best model, no map and no controllers of it")
        best_device, scales = None, []
        for name in ("model_form_amplitude_map.csv", "model_form_controllers.csv"):  # an earlier run's, not this one's
            (out_dir / name).unlink(missing_ok=True)
    else:
        best_device, scales = _best_model_studies(
            out_dir,
            loaded,
            study["fits"][best][0],
            best,
            map_currents,
            map_amplitudes_mm,
            controller_scales,
            constant_current_step_a,
            log,
        )
    facts = {
        "best_model": best,
        "chosen_by": CHOSEN_BY,
        "held_zeta_1": HELD_ZETA_1,
        "zeta_1_range": list(ZETA_1_RANGE),
        "candidates": {c.name: c.description for c in CANDIDATES},
        "best_device": best_device,
        "failed_fits": [str(m) for m in summary.loc[~summary["converged"], "model"]],
        "search": search.record(),
        "controller_scales": list(scales),
        "summary_columns": list(MODEL_FORM_COLUMNS),  # the headline columns of model_forms.csv, for the report
        "resonance_amplitude_mm": 1000 * rig.RIG_AMPLITUDE_M,
        "published_building": check,
        "calibrations": {label: fit["convergence"] for label, (fit, _) in study["fits"].items()},
        # How many published cells each model is fitted on and judged on (the same for every model).
        "fitted_numbers": int((profiles[profiles["model"] == summary["model"].iloc[0]]["role"] == "fitted").sum()),
        "predicted_numbers": int(
            (profiles[profiles["model"] == summary["model"].iloc[0]]["role"] == "prediction").sum()
        ),
    }
    (out_dir / "model_form_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True))
    return facts


def _best_model_studies(
    out_dir, loaded, fit, best, map_currents, map_amplitudes_mm, controller_scales, constant_current_step_a, log
):
    """The best model's resonance map, current law and controller study into ``out_dir``: (its device, scales)."""
    from mrptmd.validation.device import amplitude_map, current_law
    from mrptmd.validation.studies import controller_study

    p, similitude, device = with_device(fit)
    log(f"[model forms] chosen by AICc: {best}; its resonance map, current law and controller study")
    currents = map_currents or tuple(np.round(np.arange(0.0, 3.0 + 1e-9, 0.2), 6))
    amplitudes = map_amplitudes_mm or amplitude_map.AMPLITUDES_MM
    table = amplitude_map.resonance_map(currents, amplitudes, device=device, log=lambda *_: None)
    table.to_csv(out_dir / "model_form_amplitude_map.csv", index=False)
    law = current_law.fit(table)
    scales = controller_scales or controller_study.SCALES
    controllers = controller_study.run_controller_study(
        loaded, p, similitude, law, scales, constant_current_step_a, log=log, device=device
    )
    controllers["comparison"].to_csv(out_dir / "model_form_controllers.csv", index=False)
    best_device = {name: getattr(device, name) for name in ("name", "kappa", "torque_offset_nm")} | {
        "carrier_stiffness_nm_per_rad": min(device.carrier_stiffness_nm_per_rad, 1e300),
        "exponent": min(device.exponent, 1e300),
    }
    return best_device, scales

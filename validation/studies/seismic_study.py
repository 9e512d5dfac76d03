"""The scale-building seismic study (Section 4, Tables 1-4, Figures 8-13): writes ``build/results/``.

1. Identify the building (``identification.identify``): the nominal building.
2. Calibrate f_1, the first-storey stiffness ratio, zeta_1 and the shaker gain to the El Centro passive-off columns of
   Tables 1-2 only (``building.calibration``: bounded least squares on the log-ratios of the 20 published numbers
   from several starts; its convergence record goes to ``seismic_calibration.csv`` and the facts).
3. Predict everything else (passive-on, semi-active, all of Mexico City, Northridge) with both buildings;
   only predictions are judged against the paper.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.validation.building import calibration, identification, simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import RECORDS, load_record
from mrptmd.validation.published import claims, layout
from mrptmd.validation.published.layout import TABLE_COLUMNS
from mrptmd.validation.published.registry import load_claims, load_published_tables

PUBLISHED_RECORDS = ("elcentro", "mexico")


def calibrate(
    record, published, similitude, controller, max_evaluations=calibration.MAX_EVALUATIONS, log=print
) -> dict:
    """Fit the first-mode frequency, the first-storey stiffness ratio, zeta_1 and the shaker gain (shared routine)."""
    fitted = calibration.calibrate_to_passive_off(
        record, published, similitude, controller, max_evaluations=max_evaluations
    )
    c = fitted["convergence"]
    log(
        f"    calibration: {c['evaluations']} evaluations from {c['starts']} starts "
        f"({c['starts_converged']} converged), "
        f"cost {c['cost']:.4f}, {c['status']}, final step {c['final_step']:.2e}, "
        f"cost change over the last {c['last_iterations']} iterations {c['cost_change_last_iterations']:.2e}"
    )
    return fitted


def run_seismic_study(
    out_dir: Path,
    folder: Path,
    log=print,
    calibration_evaluations=calibration.MAX_EVALUATIONS,
    records=tuple(RECORDS),
    loaded=None,
) -> dict:
    """The whole seismic study into ``out_dir``; ``loaded`` holds records already read (name -> Record)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    published = load_published_tables()
    controller = StftController()
    similitude = simulation.Similitude()
    loaded = loaded or {name: load_record(name, folder) for name in records}
    facts = {
        "records": {
            n: {"pga_g": r.pga_g, "dt_s": r.dt, "points": int(r.acceleration_g.size), "description": r.description}
            for n, r in loaded.items()
        }
    }
    nominal = identification.identify()
    log(f"[seismic] nominal building: {nominal['stiffness'][0]:.0f} N/m per storey, f_1 = {nominal['f_1_hz']:.3f} Hz")
    calibrated = {"amplitude_factor": 1.0}
    if "elcentro" in loaded:
        log("[seismic] calibrating to the El Centro passive-off columns of Tables 1-2 ...")
        calibrated = calibrate(loaded["elcentro"], published, similitude, controller, calibration_evaluations, log)
        log(
            f"[seismic] calibrated: f_1 = {calibrated['f_1_hz']:.3f} Hz, first storey x"
            f"{calibrated['first_storey_ratio']:.2f}, zeta_1 = {calibrated['zeta_1']:.4f}, "
            f"amplitude factor {calibrated['amplitude_factor']:.3f}"
        )
    else:
        calibrated = dict(
            nominal,
            amplitude_factor=1.0,
            evaluations=0,
            fitted_numbers=0,
            cost=float("nan"),
            rms_log_error=float("nan"),
            nominal_cost=float("nan"),
            nominal_rms_log_error=float("nan"),
            convergence={},
            starts=[],
        )
    pd.DataFrame(calibrated["starts"]).to_csv(out_dir / "seismic_calibration.csv", index=False)
    buildings = {
        "nominal": (identification.vector_of(nominal), similitude),
        "calibrated": (
            identification.vector_of(calibrated),
            replace(similitude, amplitude_factor=calibrated["amplitude_factor"]),
        ),
    }
    facts["nominal_building"], facts["calibrated_building"] = nominal, calibrated
    facts["controller"] = {
        "window_s": controller.window_s,
        "hop_s": controller.hop_s,
        "band_hz": list(controller.band_hz),
        "delay_s": controller.delay_s,
        "initial_current_a": controller.initial_current_a,
        "saturation_hz": list(controller.saturation_hz),
    }
    facts["similitude"] = {"time_scale": similitude.time_scale, "acceleration_scale": similitude.acceleration_scale}
    facts["passive_on_current_A"] = identification.DESIGN_CURRENT_A
    for name, (p, _) in buildings.items():
        facts[f"{name}_modes_hz"] = list(identification.modal_frequencies_hz(p))

    tables, benchmarks, traces, timings = [], [], {}, []
    for bname, (p, sim) in buildings.items():
        for rname, record in loaded.items():
            metrics = {}
            for mode in simulation.MODES:
                t0 = time.perf_counter()
                run = simulation.simulate(record, mode, p, sim, controller)
                timings.append(time.perf_counter() - t0)
                metrics[mode] = simulation.floor_metrics(run)
                benchmarks.append(
                    {"building": bname, "record": rname, "mode": mode, **simulation.benchmark_responses(run, p)}
                )
                if bname == "calibrated":
                    traces[(rname, mode)] = run
            table = layout.from_metrics(rname, metrics)
            table["building"] = bname
            for mode in ("no_tmd",):
                for q in simulation.QUANTITIES:
                    table.loc[table["quantity"] == q, mode] = metrics[mode][q]
            tables.append(table)
        log(f"[seismic] {bname} building: {len(loaded)} records x {len(simulation.MODES)} modes done")
    all_tables = pd.concat(tables, ignore_index=True)
    all_tables[all_tables["building"] == "calibrated"][list(TABLE_COLUMNS)].to_csv(
        out_dir / "seismic_tables.csv", index=False
    )
    all_tables.to_csv(out_dir / "seismic_tables_all.csv", index=False)
    _indices(pd.DataFrame(benchmarks)).to_csv(out_dir / "seismic_indices.csv", index=False)
    pd.DataFrame(benchmarks)[["building", "record", "mode", "slip_fraction", "peak_pendulum_angle_rad"]].to_csv(
        out_dir / "seismic_damper_state.csv", index=False
    )
    _comparison(all_tables, published).to_csv(out_dir / "seismic_comparison.csv", index=False)
    settings = _controller_sensitivity(loaded, buildings)
    settings.to_csv(out_dir / "seismic_controller_settings.csv", index=False)
    claims = pd.concat([_claims(all_tables, published), _switch_claims(settings, all_tables, published)])
    claims.to_csv(out_dir / "seismic_claims.csv", index=False)
    _traces(traces).to_csv(out_dir / "seismic_traces.csv", index=False)
    _controller_trace(traces).to_csv(out_dir / "seismic_controller.csv", index=False)
    _similitude_sensitivity(loaded, buildings).to_csv(out_dir / "seismic_similitude.csv", index=False)
    facts["seconds_per_simulation_median"] = float(np.median(timings))
    facts["seconds_per_simulation_max"] = float(np.max(timings))
    facts["wall_time_s"] = time.perf_counter() - started
    (out_dir / "seismic_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True, default=_jsonable))
    log(
        f"[seismic] done in {facts['wall_time_s']:.1f} s ({facts['seconds_per_simulation_median'] * 1000:.0f} ms "
        "per simulation)"
    )
    return facts


def _jsonable(value):
    return value.tolist() if hasattr(value, "tolist") else float(value)


def _indices(frame: pd.DataFrame) -> pd.DataFrame:
    """Ohtori et al. (2004) style: each response over the same building's no-TMD response."""
    out = []
    for (bname, rname), group in frame.groupby(["building", "record"], sort=False):
        base = group[group["mode"] == "no_tmd"].iloc[0]
        for _, row in group.iterrows():
            entry = {"building": bname, "record": rname, "mode": row["mode"]}
            for col in (
                "peak_drift_ratio",
                "rms_drift_ratio",
                "peak_acceleration",
                "rms_acceleration",
                "peak_base_shear",
                "rms_base_shear",
            ):
                entry[f"J_{col}"] = row[col] / base[col]
            out.append(entry)
    return pd.DataFrame(out)


def _comparison(tables: pd.DataFrame, published: pd.DataFrame) -> pd.DataFrame:
    """Ours beside the published value for every table cell; the calibration's inputs are 'fitted'."""
    rows = []
    for bname in ("nominal", "calibrated"):
        merged = tables[tables["building"] == bname].merge(
            published, on=["record", "quantity", "floor"], suffixes=("", "_published")
        )
        for mode in ("passive_off", "passive_on", "semi_active"):
            for r in merged.itertuples():
                fitted = bname == "calibrated" and mode == "passive_off" and r.record == "elcentro"
                ours_v, pub_v = getattr(r, mode), getattr(r, f"{mode}_published")
                rows.append(
                    {
                        "building": bname,
                        "record": r.record,
                        "quantity": r.quantity,
                        "floor": r.floor,
                        "mode": mode,
                        "role": "fitted" if fitted else "prediction",
                        "published": pub_v,
                        "ours": ours_v,
                        "error_pct": 100 * (ours_v - pub_v) / pub_v,
                    }
                )
    return pd.DataFrame(rows)


def _claims(tables: pd.DataFrame, published: pd.DataFrame) -> pd.DataFrame:
    return pd.concat(
        [
            claims.evaluate(tables[tables["building"] == b], published, label=f"[{b}] ")
            for b in ("calibrated", "nominal")
        ],
        ignore_index=True,
    )


def _switch_claims(settings: pd.DataFrame, tables: pd.DataFrame, published: pd.DataFrame) -> pd.DataFrame:
    """The Mexico City claims again with the controller listening to the table (the 'ground' switch)."""
    rows = []
    chosen = settings[(settings["source"] == "ground") & (settings["window_s"] == 1.0) & (settings["delay_s"] == 0.0)]
    t = tables[tables["building"] == "calibrated"].set_index(["record", "quantity", "floor"])
    pub = published.set_index(["record", "quantity", "floor"])
    semi = chosen[chosen["record"] == "mexico"]
    registry = {c["id"]: c for c in load_claims()}
    if semi.empty or ("mexico", "peak_disp_mm", 5) not in t.index:
        return pd.DataFrame(rows)
    for quantity, column, label in (
        ("peak_disp_mm", "floor5_peak_disp_mm", "peak displacement"),
        ("peak_acc_g", "floor5_peak_acc_g", "peak acceleration"),
    ):
        on = t.loc[("mexico", quantity, 5)].passive_on
        ours = layout.reduction_pct(on, float(semi[column].iloc[0]))
        ref = pub.loc[("mexico", quantity, 5)].red_vs_on_pct
        claim = registry[f"mexico_{quantity.removesuffix('_mm').removesuffix('_g')}_vs_on"]
        rows.append(
            claims.claim_row(
                f"{claim['id']}_table_signal",
                claim,
                f"[calibrated, controller on the table signal] Mexico City: semi-active beats passive-on "
                f"in 5th-floor {label} (%)",
                ref,
                ours,
                ours > 0,
            )
        )
    return pd.DataFrame(rows)


def _traces(traces) -> pd.DataFrame:
    frames = []
    for (rname, mode), run in traces.items():
        frames.append(
            pd.DataFrame(
                {
                    "record": rname,
                    "mode": mode,
                    "t_s": run.t,
                    "floor5_disp_mm": run.displacement[4] * 1000,
                    "floor5_acc_g": run.acceleration[4] / 9.80665,
                }
            )
        )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _controller_trace(traces) -> pd.DataFrame:
    frames = []
    for (rname, mode), run in traces.items():
        if mode == "semi_active":
            frames.append(pd.DataFrame({"record": rname, "t_s": run.t, "current_A": run.current}))
            frames.append(pd.DataFrame({"record": rname, "t_s": run.estimate_t, "estimate_hz": run.estimate_hz}))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _similitude_sensitivity(loaded, buildings) -> pd.DataFrame:
    rows = []
    p, sim = buildings["nominal"]
    for label, scale in (("L/T^2 = 0.8", 0.8), ("gravity similitude 1.0", 1.0)):
        for rname, record in loaded.items():
            for mode in ("passive_off", "passive_on", "semi_active"):
                m = simulation.floor_metrics(
                    simulation.simulate(record, mode, p, replace(sim, acceleration_scale=scale))
                )
                rows.append(
                    {
                        "acceleration_scale": label,
                        "record": rname,
                        "mode": mode,
                        "floor5_peak_disp_mm": m["peak_disp_mm"][4],
                        "floor5_rms_disp_mm": m["rms_disp_mm"][4],
                        "floor5_peak_acc_g": m["peak_acc_g"][4],
                    }
                )
    return pd.DataFrame(rows)


def _controller_sensitivity(loaded, buildings) -> pd.DataFrame:
    """Semi-active results for other windows, delays and the ground-signal switch (calibrated building)."""
    rows = []
    p, sim = buildings["calibrated"]
    settings = [("top_floor", w, d) for w in (0.5, 1.0, 2.0) for d in (0.0, 0.25, 0.5)]
    settings += [("ground", 1.0, 0.0), ("ground", 2.0, 0.0)]
    for source, window, delay in settings:
        controller = StftController(window_s=window, delay_s=delay, source=source)
        for rname in [r for r in PUBLISHED_RECORDS if r in loaded]:
            run = simulation.simulate(loaded[rname], "semi_active", p, sim, controller)
            m = simulation.floor_metrics(run)
            rows.append(
                {
                    "source": source,
                    "window_s": window,
                    "delay_s": delay,
                    "record": rname,
                    "median_current_A": float(np.median(run.current)),
                    "floor5_peak_disp_mm": m["peak_disp_mm"][4],
                    "floor5_rms_disp_mm": m["rms_disp_mm"][4],
                    "floor5_peak_acc_g": m["peak_acc_g"][4],
                    "floor5_rms_acc_g": m["rms_acc_g"][4],
                }
            )
    return pd.DataFrame(rows)

"""The files a design search leaves (``run`` lists them): tables, the chosen design's parameter file, the facts;
written into the run's staging folder, a fresh one each time (``run`` swaps them into OUT together)."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.generated import parameters as table
from mrptmd.validation.design import comparators, evaluate, frequency_response, metrics, verdict
from mrptmd.validation.design.search import cell_quantities, cell_spec_values, spec_values
from mrptmd.validation.design.space import DESIGNED, DEVICE_VARIABLES
from mrptmd.validation.design.store import per_motion
from mrptmd.validation.parameters import COIL_GAP_M, parameter_values
from mrptmd.validation.result_files import write_design_file

VARIABLE_COLUMNS = (*DEVICE_VARIABLES, "N_S", "N_R", "current_a")
# Always reported beside the objectives: the median and 90th-percentile reductions the closing note gives.
REPORTED = (
    "p50:rms_disp_top",
    "p90:rms_disp_top",
    "p50:peak_drift",
    "p90:peak_drift",
    "p50:peak_acc",
    "p90:peak_acc",
    "max:pendulum_angle_deg",
    "max:pendulum_stroke_mm",
    "max:damper_torque_nm",
    "max:peak_current_a",
    "max:current_range_a",
    "max:coil_mean_power_w",
)
# A design controller's name in a parameter file's [controller] law (building.controllers.LAWS): what seismic runs.
PARAMETER_FILE_LAWS = {"stft": "device_10mm", "amplitude_aware": "amplitude_aware"}
# A constraint within this share of its limit, or a variable within this share of its range from a bound, is
# called active.
ACTIVE_SHARE = 0.02


def _specs(config) -> list[str]:
    specs = list(config.objectives) + [spec for spec, _ in config.constraints]
    return list(dict.fromkeys([*specs, *REPORTED]))


def _judged_specs(config) -> list[str]:
    """The specs the search is judged by, shown per cell in pareto.csv."""
    return list(dict.fromkeys([*config.objectives, *(spec for spec, _ in config.constraints)]))


def _variables(candidate: dict) -> dict:
    return {"controller": candidate["controller"], **{n: candidate.get(n, float("nan")) for n in VARIABLE_COLUMNS}}


def search_table(config, results, search_name: str = "design") -> pd.DataFrame:
    rows = []
    specs = [*config.objectives, *(s for s, _ in config.constraints)]
    for result in results:
        for entry in result.asked:
            candidate, row = entry["candidate"], entry["row"]
            values = spec_values(row, candidate, specs, config.aggregation)
            rows.append(
                {
                    "search": search_name,
                    "seed": entry["seed"],
                    "generation": entry["generation"],
                    **_variables(candidate),
                    **values,
                    "feasible": bool(row["status"] == "ok" and np.all(entry["G"] <= 0)),
                    "status": row["status"],
                    "reason": row["reason"],
                    "seconds": row["seconds"],
                    "key": row["key"],
                }
            )
    return pd.DataFrame(rows)


def convergence_table(config, results, search_name: str = "design") -> pd.DataFrame:
    rows = []
    for result in results:
        for summary in result.generations:
            rows.append({"search": search_name, **summary, "search_converged": result.converged})
    return pd.DataFrame(rows)


def _cell_columns(config, prefix: str, row, candidate) -> dict:
    by_cell = cell_spec_values(row, candidate, _judged_specs(config))
    out = {}
    for spec in _judged_specs(config):
        for cell in config.cells:
            out[f"{prefix} {spec} [{cell.label}]"] = by_cell[spec].get(cell.label, float("nan"))
    return out


def front_table(config, front, chosen_index, held_out_rows) -> pd.DataFrame:
    """A front's members: variables, the reported specs on the design and held-out motions (aggregated over the
    cells), and the judged specs per cell (held-out)."""
    specs = _specs(config)
    rows = []
    for k, (entry, held) in enumerate(zip(front, held_out_rows, strict=True)):
        candidate = entry["candidate"]
        design = spec_values(entry["row"], candidate, specs, config.aggregation)
        held_values = spec_values(held, candidate, specs, config.aggregation)
        rows.append(
            {
                "member": k,
                "chosen": k == chosen_index,
                "seed": entry["seed"],
                "generation": entry["generation"],
                **_variables(candidate),
                "tuning_0a_hz": entry["row"]["tuning_0a_hz"],
                "tuning_3a_hz": entry["row"]["tuning_3a_hz"],
                **{f"design {s}": design[s] for s in specs},
                **{f"held_out {s}": held_values[s] for s in specs},
                **_cell_columns(config, "held_out", held, candidate),
                "key": entry["row"]["key"],
            }
        )
    # An empty front keeps its header: a reader of pareto.csv finds the columns and no rows.
    cells = [f"held_out {s} [{c.label}]" for s in _judged_specs(config) for c in config.cells]
    columns = [
        "member",
        "chosen",
        "seed",
        "generation",
        "controller",
        *VARIABLE_COLUMNS,
        "tuning_0a_hz",
        "tuning_3a_hz",
        *(f"design {s}" for s in specs),
        *(f"held_out {s}" for s in specs),
        *cells,
        "key",
    ]
    return pd.DataFrame(rows, columns=columns)


def seeds_table(config, judged, results) -> pd.DataFrame:
    """Each seed's own search: its convergence and its own choice on both motion sets."""
    specs = _specs(config)
    rows = []
    for result in results:
        pick = judged["seeds"].get(result.seed)
        last = result.generations[-1] if result.generations else {}
        row = {
            "seed": result.seed,
            "generations": len(result.generations),
            "converged": result.converged,
            "hypervolume": last.get("hypervolume", float("nan")),
            "front_size": last.get("front_size", 0),
        }
        if pick is not None:
            candidate = pick["entry"]["candidate"]
            design = spec_values(pick["entry"]["row"], candidate, specs, config.aggregation)
            held = spec_values(pick["held_out"], candidate, specs, config.aggregation)
            row.update(_variables(candidate))
            row.update({f"design {s}": design[s] for s in specs})
            row.update({f"held_out {s}": held[s] for s in specs})
        rows.append(row)
    return pd.DataFrame(rows)


def cells_table(config, judged) -> pd.DataFrame:
    """Every compared system's reported specs per set, scenario and level (long: one value a row)."""
    specs = _specs(config)
    rows = []
    for set_name, by_system in judged["compared"].items():
        for name, row in by_system.items():
            by_cell = cell_spec_values(row, judged["bare_systems"][name], specs)
            for cell in config.cells:
                for spec in specs:
                    rows.append(
                        {
                            "system": name,
                            "set": set_name,
                            "scenario": cell.scenario,
                            "level": cell.level,
                            "factor": cell.factor,
                            "spec": spec,
                            "value": by_cell[spec].get(cell.label, float("nan")),
                        }
                    )
    return pd.DataFrame(rows, columns=["system", "set", "scenario", "level", "factor", "spec", "value"])


def records_table(config, judged, record_names) -> pd.DataFrame:
    """Every compared system on each real record of the held-out set, per level and building: the per-motion
    quantities (real records are few, so each is shown, not pooled into the held-out statistics alone)."""
    columns = ["system", "record", "scenario", "level", "factor", "quantity", "value"]
    rows = []
    for name, row in judged["compared"]["held_out"].items():
        quantities = cell_quantities(row)
        if quantities is None:
            continue
        motions = per_motion(row)["motions"]
        for cell in config.cells:
            for k, motion in enumerate(motions):
                if motion not in record_names:
                    continue
                for quantity, values in quantities[cell.label].items():
                    rows.append([name, motion, cell.scenario, cell.level, cell.factor, quantity, float(values[k])])
    return pd.DataFrame(rows, columns=columns)


def comparators_table(config, judged) -> pd.DataFrame:
    specs = _specs(config)
    rows = []
    for set_name, by_system in judged["compared"].items():
        for name, row in by_system.items():
            system = judged["bare_systems"][name]
            rows.append(
                {
                    "system": name,
                    "set": set_name,
                    "status": row["status"],
                    **_variables(system),
                    **spec_values(row, system, specs, config.aggregation),
                }
            )
    return pd.DataFrame(rows)


def paper_choices_table(config, judged) -> pd.DataFrame:
    specs = _specs(config)
    rows = []
    for sweep, entries, variable in (
        ("passive current", judged["paper_currents"], "current_a"),
        (f"spring ({judged['spring_controller']})", judged["paper_springs"], "k_t"),
    ):
        for candidate, row in entries:
            rows.append(
                {
                    "sweep": sweep,
                    "value": candidate[variable],
                    "controller": candidate["controller"],
                    "status": row["status"],
                    **spec_values(row, candidate, specs, config.aggregation),
                }
            )
    return pd.DataFrame(rows)


def mass_curve_table(config, results, judged) -> pd.DataFrame:
    """The objectives against the mass ratio mu on the design motions: the search's best feasible candidate (by the
    first objective) in each bin of mass around the closed-form TMDs' masses, and each closed-form TMD."""
    specs = [*config.objectives]
    columns = ["system", "m_p", "mu", "controller", *specs, "key"]
    curve = judged.get("mass_curve", [])
    if not curve:
        return pd.DataFrame(columns=columns)
    masses = np.array([system["m_p"] for system, _ in curve])
    edges = np.concatenate([[-np.inf], (masses[1:] + masses[:-1]) / 2, [np.inf]])
    rows = []
    for system, row in curve:
        values = spec_values(row, system, specs, config.aggregation)
        rows.append(
            {
                "system": "closed-form TMD",
                "m_p": system["m_p"],
                "mu": system["tuning"]["mu"],
                "controller": "tmd",
                **values,
                "key": row["key"],
            }
        )
    feasible = [e for r in results for e in r.asked if e["row"]["status"] == "ok" and np.all(e["G"] <= 0)]
    for k in range(len(masses)):
        inside = [e for e in feasible if edges[k] <= e["candidate"]["m_p"] < edges[k + 1]]
        if not inside:
            continue
        best = min(inside, key=lambda e: e["F"][0])
        candidate = best["candidate"]
        mu = comparators.modal_mass_ratio(config.setting, candidate["m_p"])[0]
        rows.append(
            {
                "system": "best MR candidate in the bin",
                "m_p": candidate["m_p"],
                "mu": mu,
                "controller": candidate["controller"],
                **dict(zip(specs, map(float, best["F"]), strict=True)),
                "key": best["row"]["key"],
            }
        )
    return pd.DataFrame(rows, columns=columns)


def detuning_table(detuning: pd.DataFrame) -> pd.DataFrame:
    """Per system and f_1 ratio, each per-motion quantity's median and 90th percentile over the held-out motions."""
    columns = ["system", "f_ratio", "level", "quantity", "motions", "p50", "p90"]
    per_motion = detuning[detuning["floor"] == 0] if len(detuning) else detuning
    if not len(per_motion):
        return pd.DataFrame(columns=columns)
    grouped = per_motion.groupby(["system", "f_ratio", "level", "quantity"], sort=False)["value"]
    table = grouped.agg(
        motions="size", p50=lambda v: float(np.percentile(v, 50)), p90=lambda v: float(np.percentile(v, 90))
    )
    return table.reset_index()[columns]


def _toml_value(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    return repr(float(value))


def parameter_file(config, chosen: dict) -> str:
    """The chosen design in ``mrptmd params`` format: its device, the design's building, controller, similitude."""
    setting = config.setting
    hardware = config.space.hardware
    device = parameter_values({**hardware, **{n: chosen[n] for n in DESIGNED}})
    kind = chosen["controller"]
    lines = [
        f"# The chosen design of `mrptmd design --config {config.path.name}` (mrptmd params format).",
        "# validate --params FILE runs the paper's validation with this device (its own building and controller);",
        "# seismic --params FILE runs it in the design's building:",
    ]
    if kind == "passive":
        current = repr(float(chosen["current_a"]))
        lines.append(f"#   mrptmd seismic --params FILE --record elcentro --mode constant_current --current {current}")
    elif kind == "tmd":
        # seismic has no locked damper: at its largest current the damper may still slip, so this is not the TMD
        lines.append("#   (a passive TMD: the damper locked, which seismic cannot run; --mode constant_current")
        lines.append("#   --current 3 runs the same device with the damper at its largest current, which may slip)")
    else:
        lines.append("#   mrptmd seismic --params FILE --record elcentro --mode semi_active")
    lines += ["", "[device]"]
    rows = {r["name"]: r for r in table.PARAMETER_TABLE}
    for name, value in device.items():
        row = rows[name]
        changed = (
            "designed"
            if name in DESIGNED
            else (f"from {Path(config.space.hardware_source).name}" if name in hardware else row["source"])
        )
        lines.append(f"# {row['description']} [{row['unit']}]; {changed}")
        lines.append(f"{name} = {value!r}")
    if chosen.get("form"):
        form = dict(chosen["form"])
        lines += [
            "",
            f"# The damper-spring law every candidate ran with (from {Path(config.space.hardware_source).name}).",
            "[form]",
        ]
        lines += [f"name = {_toml_value(form.pop('name'))}", *(f"{k} = {float(v)!r}" for k, v in form.items())]
    lines += ["", "# The design's building (fixed through the search).", "[building]"]
    lines += [f"m_f = {setting.m_f!r}", f"h_f = {setting.h_f!r}"]
    lines += [f"k_{k + 1} = {v!r}" for k, v in enumerate(setting.stiffness)]
    lines += [f"c_{k + 1} = {v!r}" for k, v in enumerate(setting.damping)]
    if kind in PARAMETER_FILE_LAWS:
        # The controller the search ran, read back: its law's name in a parameter file and its starting current.
        law, _ = evaluate.device_law(device, chosen.get("form"))
        controller = evaluate.controller_for(chosen, setting, law)
        law_name = PARAMETER_FILE_LAWS[kind]
        lines += ["", "# The design's controller: its own current law, mapped for this device.", "[controller]"]
        lines += [
            f"law = {_toml_value(law_name)}",
            f"ceiling_a = {float(chosen['current_a'])!r}",
            f"initial_current_a = {controller.initial_current_a!r}",
        ]
    lines += ["", "[similitude]", f"time_scale = {setting.time_scale!r}"]
    lines += [
        f"acceleration_scale = {setting.acceleration_scale!r}",
        f"amplitude_factor = {setting.amplitude_factor!r}",
    ]
    return "\n".join(lines) + "\n"


def _active(config, chosen_entry) -> dict:
    """Which constraints and bounds hold the chosen design back."""
    candidate, g = chosen_entry["candidate"], chosen_entry["G"]
    constraints = []
    for (spec, limit), value in zip(config.constraints, g, strict=True):
        # g is the worst cell's value over its limit, less 1 (``metrics.normalised_violation``)
        if value > -ACTIVE_SHARE:
            worst = (value + np.sign(limit)) * abs(limit) if limit != 0 else value
            constraints.append({"constraint": spec, "limit": limit, "value": float(worst)})
    if candidate["r_o"] - candidate["r_i"] - COIL_GAP_M < ACTIVE_SHARE * COIL_GAP_M:
        constraints.append(
            {"constraint": "coil gap r_o - r_i >= 4 mm", "value_m": float(candidate["r_o"] - candidate["r_i"])}
        )
    bounds = []
    for name, (low, high) in config.space.bounds.items():
        value = candidate.get(name)
        if value is None:
            continue
        span = high - low
        if value - low <= ACTIVE_SHARE * span:
            bounds.append({"variable": name, "bound": "lower", "limit": low, "value": value})
        elif high - value <= ACTIVE_SHARE * span:
            bounds.append({"variable": name, "bound": "upper", "limit": high, "value": value})
    return {"constraints": constraints, "bounds": bounds}


def _front_activity(config, front) -> dict:
    """Per constraint and bound: the share of the front it holds (within ACTIVE_SHARE)."""
    counts: Counter = Counter()
    for entry in front:
        active = _active(config, entry)
        counts.update(c["constraint"] for c in active["constraints"])
        counts.update(f"{b['variable']} {b['bound']}" for b in active["bounds"])
    return {name: n / len(front) for name, n in sorted(counts.items())} if front else {}


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    return value


def _frequency_responses(config, out: Path, judged) -> None:
    """Each compared system's frequency responses (``frequency_response.write``), its MR device linearised at its
    median stroke on the held-out motions at the reference level in the nominal building; a system whose pendulum
    never moves there has no stroke to linearise at and is left out."""
    label = f"{config.reference_level.name}/{config.scenarios[0].name}"
    systems, strokes = {}, {}
    for name, system in judged["bare_systems"].items():
        quantities = cell_quantities(judged["compared"]["held_out"][name])
        if quantities is None:
            continue
        stroke = float(np.median(quantities[label]["pendulum_stroke_mm"]))
        if stroke > 0:
            systems[name], strokes[name] = system, stroke
    if systems:
        frequency_response.write(out, systems, config.setting, strokes)


def _rank_correlation(config, pareto: pd.DataFrame) -> dict[str, float | None]:
    """Per objective, Spearman's rank correlation of the front's members on the design and the held-out motions:
    near 1, the held-out motions order the front as the search did; near 0, the front's order is seed scatter."""
    from scipy.stats import spearmanr

    out = {}
    for spec in config.objectives:
        design, held = pareto[f"design {spec}"], pareto[f"held_out {spec}"]
        ok = design.notna() & held.notna()
        out[spec] = float(spearmanr(design[ok], held[ok]).statistic) if ok.sum() >= 3 else None
    return out


# The closed form tuned to another scenario's building than the nominal one (named after it).
RETUNED = "closed-form TMD retuned to the"
# In each cell, the better of the searched and the closed-form passive TMD on the held-out motions.
STRONGER_PASSIVE = "stronger passive TMD of the same mass (searched or closed-form, cell by cell)"


def _baseline_name(judged) -> str | None:
    return next((n for n in judged["systems"] if n.startswith("best passive TMD")), None)


def _closed_form_name(judged) -> str:
    return next(n for n in judged["systems"] if n.startswith("closed-form TMD,"))


def write_all(
    config,
    out: Path,
    results,
    front,
    chosen_index,
    judged,
    verification,
    detuning,
    maps,
    evaluations,
    seconds,
    baseline,
) -> dict:
    out = Path(out)
    search = search_table(config, results)
    convergence = convergence_table(config, results)
    if baseline is not None:
        search = pd.concat([search, search_table(baseline["config"], baseline["results"], "baseline")])
        convergence = pd.concat([convergence, convergence_table(baseline["config"], baseline["results"], "baseline")])
    write_design_file(out, "search.csv", search)
    write_design_file(out, "convergence.csv", convergence)
    pareto = front_table(config, front, chosen_index, judged["front_held_out"])
    write_design_file(out, "pareto.csv", pareto)
    if baseline is not None:
        baseline_front = front_table(
            baseline["config"], baseline["front"], baseline["chosen_index"], judged["baseline_held_out"]
        )
        write_design_file(out, "baseline.csv", baseline_front)
    write_design_file(out, "seeds.csv", seeds_table(config, judged, results))
    write_design_file(out, "cells.csv", cells_table(config, judged))
    write_design_file(out, "records.csv", records_table(config, judged, set(judged.get("record_names", ()))))
    compared = comparators_table(config, judged)
    write_design_file(out, "comparators.csv", compared)
    choices = paper_choices_table(config, judged)
    write_design_file(out, "paper_choices.csv", choices)
    write_design_file(out, "verification.parquet", verification)
    write_design_file(out, "detuning.csv", detuning_table(detuning))
    write_design_file(out, "mass_ratio.csv", mass_curve_table(config, results, judged))
    _frequency_responses(config, out, judged)
    write_design_file(out, "maps.csv", maps)
    chosen_entry = front[chosen_index] if chosen_index is not None else None
    chosen_file = out / "chosen.toml"
    if chosen_entry is not None:  # none without a choice: the swap takes an earlier run's away with the rest
        chosen_file.write_text(parameter_file(config, chosen_entry["candidate"]))
    asked = [e for r in results for e in r.asked]
    failures = Counter(e["row"]["reason"] for e in asked if e["row"]["status"] != "ok")
    closed_form = judged["systems"][_closed_form_name(judged)]
    facts = {
        "config": str(config.path),
        "controllers": list(config.controllers),
        "objectives": {spec: metrics.describe(spec) for spec in config.objectives},
        "constraints": {spec: limit for spec, limit in config.constraints},
        "aggregation": config.aggregation.describe(),
        "levels": [{"name": lv.name, "factor": lv.factor, "weight": lv.weight} for lv in config.levels],
        "scenarios": [
            {"name": s.name, "first_mode_hz": s.setting.first_mode_hz, "description": s.description}
            for s in config.scenarios
        ],
        "reference_level": config.reference_level.name,
        "device_file": {
            "file": config.space.hardware_source,
            "held": dict(config.space.hardware),
            "form": dict(config.space.form) or {"name": "published"},
            "chosen_by_search": list(config.space.file_variables),
        }
        if config.space.hardware_source
        else None,
        "detuning": list(config.detuning),
        "population": config.population,
        "generations": config.generations,
        "seeds": list(config.seeds),
        "stopping_rule": {
            "tolerance": config.tolerance,
            "patience": config.patience,
            "min_generations": config.min_generations,
        },
        "convergence": {
            "design": {str(r.seed): {"generations": len(r.generations), "converged": r.converged} for r in results},
            "baseline": {
                str(r.seed): {"generations": len(r.generations), "converged": r.converged}
                for r in (baseline["results"] if baseline else [])
            },
        },
        "choose": config.choose,
        "sites": [f.site for f in config.families],
        "motions": judged["motion_counts"],  # families and records alike
        "verification_failures": judged["verification_failures"],
        "records": str(config.records) if config.records else None,
        "records_set": config.records_set,
        "building_first_mode_hz": config.setting.first_mode_hz,
        # The no-TMD reference of every ratio: the design's building with the paper's device held rigid.
        "reference_building": "the design's building with the paper's device (1.75 kg) held rigid",
        "asked": len(asked),
        "unique": int(search[search["search"] == "design"]["key"].nunique()) if len(search) else 0,
        "evaluations_in_store": len(evaluations.store.rows),
        "baseline_search": (
            {"population": config.baseline.population, "generations": config.baseline.generations}
            if config.baseline.search
            else None
        ),
        "evaluations_run": evaluations.ran,
        "evaluations_stored": evaluations.reused,
        "evaluation_seconds": evaluations.run_seconds,
        # What the search's evaluations cost when they ran (this run's or an earlier one's, from the store).
        "search_evaluation_seconds": float(search.drop_duplicates("key")["seconds"].sum()) if len(search) else 0.0,
        "failed": int(sum(failures.values())),
        "failure_reasons": dict(failures.most_common(5)),
        "seconds": seconds,
        "front_size": len(front),
        "front_activity": _front_activity(config, front),
        "closed_form_tmd_tuning": closed_form["tuning"],
        "retuned_tmd_tunings": {
            name: system["tuning"] for name, system in judged["systems"].items() if name.startswith(RETUNED)
        },
        "closed_form_tmd": _closed_form_name(judged),
        "baseline": _baseline_name(judged),
        "drift_threshold": config.drift_threshold,
        "fragility_scales": list(config.fragility_scales),
    }
    if chosen_entry is not None:
        chosen = chosen_entry["candidate"]
        facts["chosen"] = chosen
        facts["chosen_mass_ratio"] = comparators.modal_mass_ratio(config.setting, chosen["m_p"])[0]
        facts["chosen_active"] = _active(config, chosen_entry)
        facts["chosen_objectives_design"] = dict(zip(config.objectives, map(float, chosen_entry["F"]), strict=True))
        # The constraints were met on the design motions; the held-out ones may not meet them (the search never
        # saw them), which is the honest test of a limit such as the stroke.
        row = pareto[pareto["chosen"]].iloc[0]
        facts["chosen_constraints"] = [
            {
                "constraint": spec,
                "limit": limit,
                "design": float(row[f"design {spec}"]),
                "held_out": float(row[f"held_out {spec}"]),
                "held_out_met": bool(row[f"held_out {spec}"] <= limit),
            }
            for spec, limit in config.constraints
        ]
        facts["front_rank_correlation"] = _rank_correlation(config, pareto)
        facts["verdict"] = verdict.verdict(config, judged, "chosen design", _baseline_name(judged))
        facts["verdict_closed_form"] = verdict.verdict(config, judged, "chosen design", _closed_form_name(judged))
        facts["verdict_passive"] = verdict.against_stronger(
            facts["verdict"], facts["verdict_closed_form"], STRONGER_PASSIVE
        )
    facts = _finite(facts)
    (out / "design_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True) + "\n")
    return facts

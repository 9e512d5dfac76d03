"""``run_design``: the search, then the front judged on held-out motions, the chosen design beside the paper's
device and a passive TMD of its mass, and the files the report and ``mrptmd seismic`` read.

Files in OUT (default build/design/<config name>):
    design.toml          the config as given
    evaluations/         every evaluation (Parquet parts, ``store``): the search resumes from them
    verification/        the systems' held-out runs at every fragility scale (Parquet parts, keyed likewise)
    detuning/            the systems on detuned buildings (Parquet parts, keyed likewise)
    search.csv           every candidate asked: seed, generation, variables, objectives, constraints, feasibility
    convergence.csv      per search (design and baseline) and seed, per generation: the hypervolume and front
    seeds.csv            each seed's own choice, on the design and held-out motions
    pareto.csv           the front: variables, objectives and constraints on the design and held-out motions,
                         aggregated and per level and scenario
    baseline.csv         the baseline search's front (the best passive TMDs of the chosen mass)
    cells.csv            every judged system's reported quantities per level and scenario (long)
    records.csv          every compared system on each real record of the held-out set, per level and scenario
    comparators.csv      chosen design, best passive TMD of its mass (same search), Warburton's closed form, the
                         paper's device (STFT with Eq. 24, passive-on 1.8 A): per set
    detuning.csv         per system and f_1 ratio: the held-out medians and 90th percentiles
    frequency_responses.csv, frequency_peaks.csv   each system's building frequency responses (the MR device
                         equivalent-linear at its median held-out stroke), their peaks, mu and linearisation
    mass_ratio.csv       the objectives against the mass ratio: each mass bin's best feasible MR candidate and
                         the closed-form TMD of that mass (design motions, aggregated over the cells)
    paper_choices.csv    the paper's device with its passive current and its spring varied (held-out motions)
    verification.parquet per system, scale, motion: the quantities and the floor profiles
    maps.csv             the resonance over current and amplitude of the chosen design and the paper's device
    chosen.toml          the chosen design as a parameter file (``mrptmd params`` format)
    design_facts.json    what the report and a closing note need, to the last digit
    report/              the command line's report (``finish``)
Only these are removed by ``fresh``.

The finished files (all but the stored runs and the motions, ``FINISHED``) are written into a staging folder inside
OUT and moved in together once the last is written (``mrptmd.base.outputs.swap_in``): a run interrupted or failing
while it writes them leaves the earlier run's files as they were, and one that finishes replaces them whole (a file
the new run does not write, such as chosen.toml when nothing is feasible, goes with the old ones). The stored runs
are Parquet parts by key, each written on its own as it finishes, so a resumed run finds them wherever it stopped.
"""

from __future__ import annotations

import dataclasses
import shutil
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.base.locks import output_lock
from mrptmd.base.outputs import clear_leftovers, copy_atomic, staging_folder, swap_in
from mrptmd.base.paths import remove_outputs
from mrptmd.validation.design import comparators, evaluate, outputs
from mrptmd.validation.design.config import DesignConfig, motion_sets
from mrptmd.validation.design.evaluate import RecordChangedError, RecordMotion, check_unchanged
from mrptmd.validation.design.search import Evaluations, choose, pareto, search_seeds
from mrptmd.validation.design.space import SEMI_ACTIVE, VARIABLES, Space, paper_candidate
from mrptmd.validation.design.store import Store, fresh_remedy, run_key
from mrptmd.validation.ensemble.dataset import parts, read_part, write_part
from mrptmd.validation.result_files import DETUNING_RUN_COLUMNS, RUN_ROW_COLUMNS, VERIFICATION_COLUMNS

OUTPUTS = (
    "design.toml",
    "evaluations",
    "verification",
    "detuning",
    "search.csv",
    "convergence.csv",
    "seeds.csv",
    "baseline.csv",
    "cells.csv",
    "records.csv",
    "detuning.csv",
    "mass_ratio.csv",
    "frequency_responses.csv",
    "frequency_peaks.csv",
    "pareto.csv",
    "comparators.csv",
    "paper_choices.csv",
    "verification.parquet",
    "maps.csv",
    "chosen.toml",
    "design_facts.json",
    "report",
    "motions",
)
# What a run resumes from or reads again (kept as they are when the finished files are swapped in).
STORED = ("evaluations", "verification", "detuning", "motions")
FINISHED = tuple(name for name in OUTPUTS if name not in STORED)
PAPER_CURRENTS_A = (0.0, 0.6, 1.2, 1.8, 2.4, 3.0)
PAPER_SPRING_FACTORS = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0)
MAP_GRID = ((0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0), (1.0, 2.0, 5.0, 10.0, 20.0))


@dataclass
class DesignRun:
    out: Path
    evaluations_run: int
    evaluations_stored: int
    failed: int
    seconds: float
    front_size: int
    chosen: dict | None


def default_out(config: DesignConfig) -> Path:
    return Path("build") / "design" / config.name


def _empty(out: Path, log) -> None:
    removed = remove_outputs(out, OUTPUTS)
    if removed:
        log(f"[design] --fresh: removed {', '.join(removed)} from {out}")


def run_design(
    config: DesignConfig,
    out: Path | None = None,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    fresh: bool = False,
    log=print,
    progress=sys.stderr,
    finish=None,
) -> DesignRun:
    """Search, judge on the held-out motions, compare and write OUT's files; resumes from OUT's evaluations.
    ``finish``, given the staging folder once every finished file is written there, adds its own (the command
    line's report), which move in with them."""
    out = Path(out) if out is not None else default_out(config)
    out.mkdir(parents=True, exist_ok=True)
    with output_lock(out, f"design --config {config.path}", notice=log):
        # Before --fresh: a run killed while it swapped its files in may have set the earlier ones aside there.
        for leftover in clear_leftovers(out):
            log(f"[design] removed {leftover}, left by an earlier design that did not finish")
        if fresh:
            _empty(out, log)
        return _run(config, out, client, scheduler, workers, log, progress, finish)


def _run(config, out, client, scheduler, workers, log, progress, finish=None) -> DesignRun:
    started = time.perf_counter()
    sets = motion_sets(config, out / "motions")
    log(
        f"[design] {len(sets['design'])} design motions, {len(sets['held_out'])} held-out; "
        f"{len(config.levels)} levels ({', '.join(f'{lv.name} x{lv.factor:g}' for lv in config.levels)}), "
        f"{len(config.scenarios)} scenarios ({', '.join(s.name for s in config.scenarios)}); "
        f"{len(config.space.names)} variables, {len(config.space.gears)} gear pairs, controllers "
        f"{', '.join(config.controllers)}; population {config.population}, up to {config.generations} generations, "
        f"seeds {', '.join(map(str, config.seeds))}"
    )
    space = config.space
    if space.hardware_source:
        held = ", ".join(f"{k} {v:g}" for k, v in space.hardware.items()) or "none"
        form = space.form.get("name", "published")
        chosen = ", ".join(space.file_variables)
        log(
            f"[design] device {space.hardware_source}: held {held}; every candidate runs the {form} form"
            + (
                f"; its {chosen} are design variables the search chooses (fix them in [variables] to keep them)"
                if chosen
                else ""
            )
        )
    remedy = fresh_remedy(out, config.path)
    store = Store(out, remedy=remedy)
    stored_runs(out, remedy)  # the verification's and detuning's parts read now, not after the search
    if store.rows:
        log(f"[design] {len(store.rows)} evaluations stored in {store.folder}: a resumed search reuses them")
    evaluations = Evaluations(config, store, client, scheduler, workers, log, progress)
    try:
        results = search_seeds(config, evaluations, sets["design"], log)
        _refuse_all_failed(config, results)
        front = pareto(config, results)
        log(
            f"[design] front: {len(front)} feasible non-dominated designs of {sum(len(r.asked) for r in results)} asked"
        )
        chosen_index = choose(config, front) if front else None
        chosen = front[chosen_index]["candidate"] if front else None
        baseline = _baseline(config, evaluations, sets, chosen, log)
        _records_unchanged(sets, "during the search")
        judged = _judge(config, evaluations, front, sets, chosen_index, results, baseline, log)
        judged["mass_curve"] = _mass_curve(config, evaluations, results, chosen, sets, log)
        verification = _verify(config, evaluations, judged, sets["held_out"], out, log)
        detuning = _detune(config, evaluations, judged, sets["held_out"], out, log)
        maps = _maps(judged, log)
        _records_unchanged(sets, "while the front was judged")
    except KeyboardInterrupt:  # the cluster's shutdown would warn of every task it cuts off: the caller says it once
        evaluations.close(interrupted=True)
        raise
    finally:
        evaluations.close()
    seconds = time.perf_counter() - started
    staging = staging_folder(out)
    try:
        facts = outputs.write_all(
            config,
            staging,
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
        )
        copy_atomic(config.path, staging / "design.toml")
        if finish is not None:
            finish(staging)
        swap_in(staging, out, FINISHED)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    chosen = facts.get("chosen")
    asked = sum(len(r.asked) for r in results)
    if chosen is None:
        log(
            f"[design] no feasible design: none of the {asked} asked meets the constraints; wrote {out}: "
            f"pareto.csv (empty), comparators.csv, design_facts.json, no chosen.toml ({seconds:.0f} s)"
        )
    else:
        log(f"[design] wrote {out}: pareto.csv, comparators.csv, chosen.toml, design_facts.json ({seconds:.0f} s)")
    return DesignRun(out, evaluations.ran, evaluations.reused, evaluations.failed, seconds, len(front), chosen)


def _records_unchanged(sets, when: str) -> None:
    """Every record file of the motion sets read again now, against the bytes checked with the design file. A
    process checks a record when it first reads it and keeps those bytes, so the judging itself reads no changed
    file; refused here, a change is said once, before the judging starts (and after it, before the outputs name
    the file for a judgement of other bytes)."""
    for motions in sets.values():
        for motion, _ in motions:
            if isinstance(motion, RecordMotion):
                check_unchanged(motion, when)


def _refuse_all_failed(config: DesignConfig, results) -> None:
    """A search none of whose candidates could be run leaves nothing to judge: the config's building or bounds are
    the matter (every evaluation is stored, so a corrected config that reaches the same questions reuses them)."""
    rows = {e["row"]["key"]: e["row"] for r in results for e in r.asked}
    if not rows or any(row["status"] == "ok" for row in rows.values()):
        return
    reasons = Counter(row["reason"] for row in rows.values()).most_common(2)
    shown = "; ".join(f"{n} x {reason[:200]}{'...' if len(reason) > 200 else ''}" for reason, n in reasons)
    raise InputError(
        f"{config.path}: every one of the {len(rows)} candidates asked failed on the design motions, so there is "
        f"nothing to judge; check [building] and [variables] ({shown})"
    )


def baseline_config(config: DesignConfig, mass_kg: float) -> DesignConfig:
    """The search for the best passive pendulum TMD of a mass: the design's objectives, constraints, motions,
    levels, scenarios and seeds; its spring, viscous damper and length within the design's bounds (the damper's
    full range where the design fixes it), its gear pairs; the damper locked."""
    bounds, fixed = {}, {"m_p": float(mass_kg)}
    for name in ("l_p", "k_t", "c_GB"):
        if name in config.space.bounds:
            bounds[name] = config.space.bounds[name]
        elif name == "c_GB":  # a TMD without its damper is no TMD
            bounds[name] = (VARIABLES[name].low, VARIABLES[name].high)
        else:
            fixed[name] = config.space.fixed[name]
    space = Space(bounds, fixed, config.space.gears, ("tmd",))
    return dataclasses.replace(
        config,
        controllers=("tmd",),
        space=space,
        population=config.baseline.population,
        generations=config.baseline.generations,
    )


def _baseline(config, evaluations, sets, chosen, log) -> dict | None:
    """The best passive TMD of the chosen design's mass, by the same search (None if there is nothing to match)."""
    if chosen is None or not config.baseline.search:
        return None
    if chosen["controller"] == "tmd":
        log("[design] the chosen design is itself a passive TMD: no separate baseline search")
        return None
    derived = baseline_config(config, chosen["m_p"])
    log(
        f"[design] baseline: the best passive TMD of {chosen['m_p']:.3g} kg (spring, viscous damper, length), "
        f"population {derived.population}, up to {derived.generations} generations"
    )
    baseline_evaluations = Evaluations(
        derived, evaluations.store, evaluations.client_now(), log=evaluations.log, progress=evaluations.progress
    )
    results = search_seeds(derived, baseline_evaluations, sets["design"], log, what="baseline ")
    evaluations.ran += baseline_evaluations.ran
    evaluations.reused += baseline_evaluations.reused
    evaluations.failed += baseline_evaluations.failed
    evaluations.run_seconds += baseline_evaluations.run_seconds
    front = pareto(derived, results)
    index = choose(derived, front) if front else None
    return {
        "config": derived,
        "results": results,
        "front": front,
        "chosen_index": index,
        "chosen": front[index]["candidate"] if front else None,
    }


def seed_fronts(config, results) -> dict[int, list[dict]]:
    """Each seed's own front (its feasible non-dominated asked)."""
    return {r.seed: pareto(config, [r]) for r in results}


def judged_systems(config: DesignConfig, chosen: dict | None, baseline: dict | None) -> dict[str, dict]:
    """The systems the chosen design is judged beside: the best passive TMD of its mass by the same search,
    Warburton's closed-form TMD for ground acceleration (tuned to the nominal building, and retuned to each other
    scenario's), and the paper's device."""
    systems = {}
    if chosen is not None:
        systems["chosen design"] = chosen
    mass, length = (chosen["m_p"], chosen["l_p"]) if chosen is not None else (1.75, 0.07)
    if baseline is not None and baseline["chosen"] is not None:
        systems[f"best passive TMD, {mass:.3g} kg (same search)"] = baseline["chosen"]
    systems[f"closed-form TMD, {mass:.3g} kg (Warburton, ground acceleration)"] = comparators.passive_tmd(
        config.setting, mass, length
    )
    # What tuning to the wrong building costs: the same closed form tuned to each other scenario's building
    # (a designer who knew it), judged in every cell as the others are.
    for scenario in config.scenarios[1:]:
        systems[f"{outputs.RETUNED} {scenario.name} building, {mass:.3g} kg"] = comparators.passive_tmd(
            scenario.setting, mass, length
        )
    systems.update(comparators.paper_systems())
    return systems


def _judge(config, evaluations, front, sets, chosen_index, results, baseline, log) -> dict:
    """The front, each seed's choice and the comparators on both motion sets, and the paper's choices varied."""
    front_candidates = [e["candidate"] for e in front]
    held_out_rows = evaluations.rows(front_candidates, "held_out", sets["held_out"], "held-out front: ")
    chosen = front_candidates[chosen_index] if chosen_index is not None else None
    seeds = {}
    for seed, own in seed_fronts(config, results).items():
        if own:
            entry = own[choose(config, own)]
            held = evaluations.rows([entry["candidate"]], "held_out", sets["held_out"], f"seed {seed}'s choice: ")[0]
            seeds[seed] = {"entry": entry, "held_out": held}
    baseline_held = []
    if baseline is not None and baseline["front"]:
        baseline_held = evaluations.rows(
            [e["candidate"] for e in baseline["front"]], "held_out", sets["held_out"], "held-out baseline front: "
        )
    systems = judged_systems(config, chosen, baseline)
    bare = {name: {k: v for k, v in s.items() if k != "tuning"} for name, s in systems.items()}
    compared = {}
    for set_name in ("design", "held_out"):
        rows = evaluations.rows(list(bare.values()), set_name, sets[set_name], f"comparators ({set_name}): ")
        compared[set_name] = dict(zip(bare, rows, strict=True))
    paper = paper_candidate("passive")
    kind = chosen["controller"] if chosen is not None and chosen["controller"] in SEMI_ACTIVE else "amplitude_aware"
    currents = [{**paper, "current_a": c} for c in PAPER_CURRENTS_A]
    springs = [{**paper_candidate(kind), "k_t": paper["k_t"] * f} for f in PAPER_SPRING_FACTORS]
    log("[design] the paper's choices: its passive current and its spring, varied")
    current_rows = evaluations.rows(currents, "held_out", sets["held_out"], "paper's current: ")
    spring_rows = evaluations.rows(springs, "held_out", sets["held_out"], "paper's spring: ")
    return {
        "front_held_out": held_out_rows,
        "seeds": seeds,
        "baseline_held_out": baseline_held,
        "systems": systems,
        "bare_systems": bare,
        "compared": compared,
        "paper_currents": list(zip(currents, current_rows, strict=True)),
        "paper_springs": list(zip(springs, spring_rows, strict=True)),
        "spring_controller": kind,
        "chosen": chosen,
        "verification_failures": [],
        "motion_counts": {name: len(motions) for name, motions in sets.items()},
        "record_names": [m.name for m, _ in sets["held_out"] if isinstance(m, RecordMotion)],
    }


MASS_POINTS = 6  # closed-form TMDs across the mass bounds, for the performance against the mass ratio


def _mass_curve(config, evaluations, results, chosen, sets, log) -> list[tuple[dict, dict]]:
    """Warburton's closed-form TMD at masses across the search's bounds (the chosen design's length), on the design
    motions in every cell: beside each mass bin's best MR candidate of the search, the performance against the
    mass ratio (``outputs.mass_curve_table``)."""
    low, high = config.space.bounds.get("m_p", (config.space.fixed.get("m_p", 1.75),) * 2)
    length = chosen["l_p"] if chosen is not None else paper_candidate()["l_p"]
    masses = np.linspace(low, high, MASS_POINTS) if high > low else np.array([low])
    systems = [comparators.passive_tmd(config.setting, float(m), length) for m in masses]
    bare = [{k: v for k, v in s.items() if k != "tuning"} for s in systems]
    log(f"[design] performance against the mass ratio: the closed-form TMD at {len(masses)} masses")
    rows = evaluations.rows(bare, "design", sets["design"], "closed-form TMD by mass: ")
    return list(zip(systems, rows, strict=True))


# The stored runs of a design's folder (their Parquet parts, by key): the folder and what each part holds.
RUN_FOLDERS = {
    "verification": ("key", *VERIFICATION_COLUMNS),
    "detuning": ("key", *DETUNING_RUN_COLUMNS),
}


def stored_runs(out: Path, remedy: str, name: str | None = None) -> pd.DataFrame | None:
    """The rows stored in ``out/name`` (every run folder's, checked, when ``name`` is None): a part that is
    truncated, foreign or without its columns is refused naming it, before a search that would need it."""
    frames = {}
    for folder_name, columns in RUN_FOLDERS.items():
        if name not in (None, folder_name):
            continue
        folder = out / folder_name
        found = parts(folder, remedy) if folder.is_dir() else []
        frames[folder_name] = [read_part(p, list(columns), f"design {folder_name} part", remedy) for p in found]
    if name is None:
        return None
    return pd.concat(frames[name], ignore_index=True) if frames[name] else pd.DataFrame(columns=["key"])


def _runs(evaluations, jobs: dict, motions, folder: Path, what: str, judged, log) -> pd.DataFrame:
    """Each job (key -> (labels, description, system, setting, factor)) as ``evaluate.verification_rows`` on the
    motions, stored as Parquet parts in ``folder`` by key; the rows of ``jobs`` (a failure recorded, not fatal)."""
    from distributed import as_completed

    folder.mkdir(parents=True, exist_ok=True)
    stored = stored_runs(folder.parent, fresh_remedy(folder.parent), folder.name)
    have = set(stored["key"])
    todo = {key: job for key, job in jobs.items() if key not in have}
    if todo:
        log(f"[design] {what}: {len(todo)} system runs on {len(motions)} held-out motions")
        client = evaluations.client_now()
        futures = {
            client.submit(evaluate.verification_rows, system, setting, motions, factor, pure=False): (
                key,
                labels,
                description,
            )
            for key, (labels, description, system, setting, factor) in todo.items()
        }
        for future in as_completed(futures):
            key, labels, description = futures[future]
            try:
                answer = future.result()
            except RecordChangedError:  # the file is at fault, not the system: nothing is judged on it
                raise
            except Exception as err:  # one system at one scale that cannot run must not cost the search's outputs
                reason = f"{description}: {type(err).__name__}: {err}"
                log(f"[design] {what} failed: {reason}; left out of the curves and profiles")
                judged["verification_failures"].append(f"{what}: {reason}")
                continue
            rows = pd.DataFrame(answer, columns=list(RUN_ROW_COLUMNS))
            for column, value in reversed(list(labels.items())):
                rows.insert(0, column, value)
            rows.insert(0, "key", key)
            write_part(folder, rows)
            stored = pd.concat([stored, rows], ignore_index=True)
    return stored[stored["key"].isin(list(jobs))].drop(columns="key").reset_index(drop=True)


def _with_no_tmd(judged) -> dict:
    return {**judged["bare_systems"], "no TMD": {**paper_candidate(), "controller": "no_tmd"}}


def _verify(config, evaluations, judged, motions, out: Path, log) -> pd.DataFrame:
    """Every system and the no-TMD building on the held-out motions at every fragility scale (nominal building)."""
    jobs = {}
    for name, system in _with_no_tmd(judged).items():
        for factor in config.fragility_scales:
            key = run_key({**system, "verification": name}, config.setting, motions, factor)
            labels = {"system": name, "factor": float(factor)}
            jobs[key] = (labels, f"{name!r} at {factor:g} x the held-out motions", system, config.setting, factor)
    return _runs(evaluations, jobs, motions, out / "verification", "verification", judged, log)


def _detune(config, evaluations, judged, motions, out: Path, log) -> pd.DataFrame:
    """Every system on buildings whose first mode is the nominal one's times each detuning ratio (the devices
    tuned to the nominal building), on the held-out motions at the reference level; ratios against each
    building's own no-TMD runs."""
    level = config.reference_level
    jobs = {}
    for name, system in _with_no_tmd(judged).items():
        for ratio in config.detuning:
            setting = config.setting.scaled(ratio)
            key = run_key({**system, "detuning": name}, setting, motions, level.factor)
            labels = {"system": name, "f_ratio": float(ratio), "level": level.name}
            description = f"{name!r} on the building of first mode x {ratio:g} ({level.name} level)"
            jobs[key] = (labels, description, system, setting, level.factor)
    return _runs(evaluations, jobs, motions, out / "detuning", "detuning", judged, log)


def _maps(judged, log) -> pd.DataFrame:
    """In this process (a few seconds): a resumed search that finds every evaluation stored starts no cluster."""
    from mrptmd.validation.design.space import device_overrides

    tables = []
    systems = {"paper device": paper_candidate()}
    if judged["chosen"] is not None:
        systems["chosen design"] = judged["chosen"]
    log(f"[design] resonance maps of {' and '.join(systems)}")
    for name, system in systems.items():
        table = _map(device_overrides(system), system.get("form"))
        table.insert(0, "system", name)
        tables.append(table)
    return pd.concat(tables, ignore_index=True)


def _map(device: dict, form: dict | None) -> pd.DataFrame:
    from mrptmd.validation.device.amplitude_map import resonance_map
    from mrptmd.validation.device.forms import PUBLISHED, DeviceForm
    from mrptmd.validation.parameters import parameter_vector

    form_value = DeviceForm(**form) if form else PUBLISHED
    return resonance_map(*MAP_GRID, p=parameter_vector(device), device=form_value, log=lambda *_: None)

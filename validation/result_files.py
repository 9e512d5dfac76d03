"""Each result file's columns, declared once: the design search's writer checks every file against its entry before
it writes it, the design report reads it by the same entry, and the tests make their inputs by it. A column
declared here is one the writer guarantees (a file may hold more); a file whose writer stops producing one fails
at its writer, not in a report of a schema no longer written.

Also the one way a result table is written: under a temporary name in its folder, then renamed, so an interrupted
run leaves the earlier complete file, never half of one.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pandas as pd

from mrptmd.base.errors import NUMBER, InputError, kind_problems, read_json

# A design's verification and detuning runs: a row per system, scale (or detuning ratio), motion, quantity and floor.
RUN_ROW_COLUMNS = ("motion", "pga_g", "quantity", "floor", "value")
VERIFICATION_COLUMNS = ("system", "factor", *RUN_ROW_COLUMNS)
DETUNING_RUN_COLUMNS = ("system", "f_ratio", "level", *RUN_ROW_COLUMNS)
# The files a finished design search leaves, and the columns each holds.
DESIGN_FILES = {
    "design_facts.json": (),
    "search.csv": ("search", "seed", "generation", "controller", "feasible", "status", "reason", "key"),
    "convergence.csv": ("search", "seed", "generation", "hypervolume", "search_converged"),
    "seeds.csv": ("seed", "generations", "converged", "hypervolume", "front_size"),
    "pareto.csv": ("member", "chosen", "seed", "generation", "controller", "key"),
    "cells.csv": ("system", "set", "scenario", "level", "factor", "spec", "value"),
    # empty (its header alone) for a search without real records among its held-out motions
    "records.csv": ("system", "record", "scenario", "level", "factor", "quantity", "value"),
    "mass_ratio.csv": ("system", "m_p", "mu", "controller", "key"),
    "comparators.csv": ("system", "set", "status", "controller"),
    "detuning.csv": ("system", "f_ratio", "level", "quantity", "motions", "p50"),
    "paper_choices.csv": ("sweep", "value", "controller", "status"),
    "verification.parquet": VERIFICATION_COLUMNS,
    "maps.csv": ("system", "current_A", "amplitude_mm", "definition", "resonance_hz"),
}
# Written only when there is one: the baseline search's front (none without a chosen design to match), and the
# frequency responses (none when no compared system's pendulum moved, so none has a stroke to be linearised at).
DESIGN_OPTIONAL_FILES = {
    "baseline.csv": ("member", "chosen", "seed", "generation", "controller", "key"),
    "frequency_responses.csv": ("design", "system", "output", "frequency_hz", "magnitude", "phase_deg", "unit"),
    "frequency_peaks.csv": (
        "design",
        "system",
        "output",
        "peak_hz",
        "peak_magnitude",
        "unit",
        "mu",
        "state",
        "current_a",
        "stroke_mm",
        "theta_amplitude_rad",
        "theta_yield_rad",
        "k_eq_nm_per_rad",
        "c_eq_nms_per_rad",
        "reference_hz",
    ),
}


# The facts files read back as input (another command's, or a rerun's): each key their readers use, with its kind
# (``base.errors.read_json``), so a file of another version or an edited one is refused naming the key.
MECHANISM_FACTS = "mechanism_facts.json"
MECHANISM_START_KEYS = {"optima": "an object", "costs": "an object"}
POSTERIOR_FACTS = "posterior_facts.json"
POSTERIOR_FACTS_KEYS = {"model": "a string", "coverage": f"{NUMBER} or null"}
# emcee's chain (``posterior_study.run_posterior``) and the nested runs (``run_nested_posterior``): what each adds
POSTERIOR_EMCEE_KEYS = {
    "walkers": "a whole number",
    "steps": "a whole number",
    "discarded": "a whole number",
    "acceptance": NUMBER,
    "band_samples": "a whole number",
    "runs_per_second": f"{NUMBER} or null",
}
POSTERIOR_NESTED_KEYS = {
    "sampler": "a string",
    "converged": "true or false",
    "r_hat_max": NUMBER,
    "effective_sample": NUMBER,
    "targets": "an object",
    "calls_per_second": f"{NUMBER} or null",
}


def read_results_facts(path) -> dict:
    """A JSON object of a results folder (a study's facts, a verdict, the provenance), for the report: unreadable,
    not JSON or not an object is an ``InputError`` naming it, and so is a key the report reads that it lacks."""
    path = Path(path)
    remedy = f"run the command that wrote {path.parent} again (`mrptmd validate`, or `mrptmd study` for a study)"
    return read_json(path, "result file", remedy)


def read_mechanism_start(results, mechanism: str, remedy: str) -> dict | None:
    """The mechanism study's fit of ``mechanism`` in ``results/mechanism_facts.json``: {"x": name -> value, "cost",
    "converged"}; None when the study fitted no such mechanism. A file that is not the study's facts (not JSON, a key
    missing or of another kind) is an ``InputError`` naming it, what is wrong and ``remedy``."""
    path = Path(results) / MECHANISM_FACTS
    facts = read_json(path, "mechanism study facts", remedy, MECHANISM_START_KEYS)
    known = facts["optima"].get(mechanism)
    if known is None:
        return None
    problems = []
    if not (isinstance(known, dict) and known and not kind_problems(known, dict.fromkeys(known, NUMBER))):
        problems.append(f"optima {mechanism!r} is not an object of numbers (a constant's name -> its fitted value)")
    problems += kind_problems(facts["costs"], {mechanism: NUMBER}, "costs ")
    convergence = facts.get("convergence", {})
    record = convergence.get(mechanism, {}) if isinstance(convergence, dict) else None
    if not isinstance(record, dict):
        problems.append(f"convergence {mechanism!r} is not an object")
    elif "converged" in record:
        problems += kind_problems(record, {"converged": "true or false"}, f"convergence {mechanism!r} ")
    if problems:
        raise InputError(f"mechanism study facts {path}: {'; '.join(problems)}; {remedy}")
    return {"x": dict(known), "cost": float(facts["costs"][mechanism]), "converged": record.get("converged", True)}


def read_posterior_facts(folder, remedy: str) -> dict:
    """``folder/posterior_facts.json`` of ``mrptmd calibrate``, emcee's or the nested runs', with every key its
    readers use checked (``InputError`` naming the file and the key, and ``remedy``)."""
    path = Path(folder) / POSTERIOR_FACTS
    facts = read_json(path, "posterior facts", remedy, POSTERIOR_FACTS_KEYS)
    nested = str(facts.get("sampler", "")).startswith("nested")
    problems = kind_problems(facts, POSTERIOR_NESTED_KEYS if nested else POSTERIOR_EMCEE_KEYS)
    if nested and not problems:
        problems = kind_problems(facts["targets"], {"r_hat": NUMBER, "ess": NUMBER}, "targets ")
    if problems:
        raise InputError(f"posterior facts {path}: {'; '.join(problems)}; {remedy}")
    return facts


class UndeclaredColumns(RuntimeError):
    """A writer's table without a column its file declares: a bug of ours (the reader would refuse the file)."""


def write_result(path: Path, frame: pd.DataFrame, declared: tuple[str, ...]) -> Path:
    """``frame`` as ``path`` (CSV, or Parquet by its suffix), checked to hold the ``declared`` columns, written aside
    and renamed."""
    path = Path(path)
    missing = [column for column in declared if column not in frame.columns]
    if missing:
        raise UndeclaredColumns(f"{path.name}: the table to write has no column {', '.join(missing)}")
    handle, staging = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        if path.suffix == ".parquet":
            frame.to_parquet(staging, index=False)
        else:
            frame.to_csv(staging, index=False)
        os.chmod(staging, 0o644)
        os.replace(staging, path)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise
    return path


def write_design_file(out: Path, name: str, frame: pd.DataFrame) -> Path:
    """One of a design search's files (``DESIGN_FILES`` or ``DESIGN_OPTIONAL_FILES``), by its declared columns."""
    declared = DESIGN_FILES.get(name, DESIGN_OPTIONAL_FILES.get(name))
    if declared is None:
        raise UndeclaredColumns(f"{name}: not a declared file of the design search")
    return write_result(Path(out) / name, frame, declared)

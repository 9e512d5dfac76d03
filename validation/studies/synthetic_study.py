"""The building study on a machine without the paper's records: the project's seeded synthetic motions instead.

Two motions (``synthetic_motions.SITES``: a firm site like El Centro's, a soft one like Mexico City's lake bed, seed
``SEED``) through the nominal building in every mode, written in the Tables 1-4 layout as ``synthetic_tables.csv``
with the 5th-floor reductions of the semi-active mode. Nothing here is compared with the paper: its tables, the
calibrated building and the model-form and mechanism studies need the records (``mrptmd records fetch``).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mrptmd.validation.building import identification, simulation, synthetic_motions
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import Record
from mrptmd.validation.published import layout

SEED = 17  # any fixed seed: the same motions on every machine, so two bare-machine reports compare
NEEDS_RECORDS = (
    "the comparison with Tables 1-4 and the paper's claims",
    "the building calibrated on the El Centro passive-off columns",
    "the controller study",
    "the model-form study",
    "the mechanism study",
)


def synthetic_records() -> dict[str, Record]:
    """{site name: Record} of one seeded motion per site, made in memory."""
    out = {}
    for name, site in synthetic_motions.SITES.items():
        t, acceleration = synthetic_motions.motion(site, SEED)
        label = f"synthetic_{name}"
        description = f"synthetic {name}-site motion (seed {SEED}, PGA {site.pga_g:g} g; building.synthetic_motions)"
        out[label] = Record(label, description, Path(label), float(t[1] - t[0]), acceleration)
    return out


def write_synthetic_study(out_dir: Path, log=print) -> dict:
    """``synthetic_tables.csv`` (Tables 1-4 layout, with the semi-active reductions) and ``synthetic_facts.json``."""
    loaded = synthetic_records()
    p = identification.vector_of(identification.identify())
    controller, tables = StftController(), []
    for name, record in loaded.items():
        runs = {mode: simulation.simulate(record, mode, p, None, controller) for mode in simulation.MODES}
        tables.append(layout.from_metrics(name, {mode: simulation.floor_metrics(run) for mode, run in runs.items()}))
        log(f"[synthetic] {name}: {len(simulation.MODES)} modes on the nominal building")
    pd.concat(tables, ignore_index=True).to_csv(out_dir / "synthetic_tables.csv", index=False)
    facts = {
        "seed": SEED,
        "records": {n: {"description": r.description, "pga_g": r.pga_g, "dt_s": r.dt} for n, r in loaded.items()},
        "building": "nominal",
        "needs_records": list(NEEDS_RECORDS),
    }
    (out_dir / "synthetic_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True, default=float))
    return facts

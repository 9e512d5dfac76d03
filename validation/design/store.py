"""Every evaluation of a design search, stored as Parquet and found again by what produced it.

An evaluation's key hashes all that changes its numbers: the candidate (every value, as its exact float), the
building and how motions reach it (``Setting``), the motions (a synthetic motion by its generator inputs, a record
by its bytes) with their scales, the factor on them, and the code version (the simulation's packages, as the
ensemble study counts them, and this package's evaluation modules). So a stopped search resumes by asking its
questions again and finding the answers here, and a store can never answer for another building, another motion
set or another code version: those are other keys. Rows are ``OUT/evaluations/part-NNNNN.parquet``, each part
written under a temporary name and renamed, so a reader never sees half a file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import json
from functools import lru_cache
from pathlib import Path

import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.design.evaluate import Evaluation
from mrptmd.validation.ensemble.dataset import parts, read_part, write_part
from mrptmd.validation.ensemble.identity import code_version

COLUMNS = ("key", "set", "status", "reason", "seconds", "tuning_0a_hz", "tuning_3a_hz", "candidate", "per_motion")
# This package's modules whose code changes an evaluation's numbers (the search's own modules change only which
# candidates are asked, not their answers).
EVALUATION_MODULES = ("evaluate", "space", "metrics", "comparators", "demands", "coil")


@lru_cache(maxsize=1)
def design_code_version() -> str:
    digests = {"simulation": code_version()}
    for name in EVALUATION_MODULES:
        spec = importlib.util.find_spec(f"mrptmd.validation.design.{name}")
        digests[name] = hashlib.sha256(Path(spec.origin).read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(digests, sort_keys=True).encode()).hexdigest()


def _exact(value):
    """A value as canonical JSON can hold it exactly: floats by repr (round-trips), containers recursively."""
    if isinstance(value, dict):
        return {str(k): _exact(v) for k, v in sorted(value.items())}
    if isinstance(value, list | tuple):
        return [_exact(v) for v in value]
    if isinstance(value, float):
        return repr(value)
    if hasattr(value, "item"):  # a NumPy scalar
        return _exact(value.item())
    return value


def _key(content: dict) -> str:
    content = {**content, "code": design_code_version()}
    return hashlib.sha256(json.dumps(content, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _motions(motions: tuple) -> list:
    return [[m.sha256, repr(float(scale))] for m, scale in motions]


def evaluation_key(candidate: dict, cells: tuple, motions: tuple) -> str:
    """A candidate's evaluation on a motion set in every cell (scenario, level, building, factor)."""
    return _key(
        {
            "candidate": _exact(candidate),
            "cells": [
                [c.scenario, c.level, _exact(dataclasses.asdict(c.setting)), repr(float(c.factor))] for c in cells
            ],
            "motions": _motions(motions),
        }
    )


def run_key(system: dict, setting, motions: tuple, factor: float = 1.0) -> str:
    """One system's runs on a motion set in one building at one factor (the verification's and detuning's)."""
    return _key(
        {
            "candidate": _exact(system),
            "setting": _exact(dataclasses.asdict(setting)),
            "motions": _motions(motions),
            "factor": repr(float(factor)),
        }
    )


def row_of(key: str, set_name: str, candidate: dict, evaluation: Evaluation) -> dict:
    return {
        "key": key,
        "set": set_name,
        "status": evaluation.status,
        "reason": evaluation.reason,
        "seconds": float(evaluation.seconds),
        "tuning_0a_hz": float(evaluation.tuning_hz[0]),
        "tuning_3a_hz": float(evaluation.tuning_hz[1]),
        "candidate": json.dumps(_plain(candidate), sort_keys=True),
        "per_motion": json.dumps({"motions": evaluation.motions, "cells": evaluation.per_cell}),
    }


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value.item() if hasattr(value, "item") else value


class Store:
    """The evaluations of a folder: ``get`` by key, ``add`` rows, ``flush`` to a new part."""

    def __init__(self, out: Path, folder_name: str = "evaluations", remedy: str = ""):
        self.folder = Path(out) / folder_name
        self.remedy = remedy or fresh_remedy(out)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.rows: dict[str, dict] = {}
        self.pending: list[dict] = []
        for part in self.parts():
            frame = read_part(part, list(COLUMNS), "design evaluations part", self.remedy)
            for row in frame.to_dict("records"):
                problem = _row_problem(row)
                if problem:
                    raise InputError(f"design evaluations part {part}: {problem}; {self.remedy}")
                self.rows[row["key"]] = row  # a later part's row of a key replaces an earlier one

    def parts(self) -> list[Path]:
        return parts(self.folder, self.remedy)

    def get(self, key: str) -> dict | None:
        return self.rows.get(key)

    def add(self, row: dict) -> None:
        self.rows[row["key"]] = row
        self.pending.append(row)

    def flush(self) -> None:
        if not self.pending:
            return
        write_part(self.folder, pd.DataFrame(self.pending, columns=list(COLUMNS)))
        self.pending = []


def fresh_remedy(out: Path, config=None) -> str:
    """What a damaged stored part of a design's folder asks for: moving it away, or the search afresh."""
    command = f"mrptmd design --config {config or 'FILE'} --out {out} --fresh"
    return f"move it away (what it held is run again), or start the search afresh: `{command}`"


def _row_problem(row: dict) -> str:
    """What makes a stored row one this store cannot answer from ('' for none): its key, status and the JSON of
    its candidate and per-motion quantities, as ``row_of`` writes them."""
    key = row.get("key")
    if not (isinstance(key, str) and key):
        return f"a row whose key is {key!r}, not an evaluation's key"
    if row.get("status") not in ("ok", "failed"):
        return f"row {key[:12]}: status {row.get('status')!r}, not ok or failed"
    for column in ("candidate", "per_motion"):
        try:
            value = json.loads(row[column])
        except (TypeError, ValueError, RecursionError):
            value = None
        if not isinstance(value, dict):
            return f"row {key[:12]}: its {column} is not a JSON object"
    return ""


def per_motion(row: dict) -> dict:
    """The per-motion quantities of a stored row: its motions' names under "motions", and under "cells" each cell
    label's quantity -> list (one value per motion)."""
    return json.loads(row["per_motion"])


def candidate_of(row: dict) -> dict:
    return json.loads(row["candidate"])

"""A project-made stand-in for the earthquake records folder: three seeded synthetic motions written in the three
real formats under the real file names, so that ``load_record`` reads them exactly as it reads the real ones.

It serves the tests that need *some* records (formats, shapes, bad input, code paths, end-to-end runs) on a clone
without the real records; a number that depends on the real El Centro or Mexico City motion is never checked
against it. Each file copies its real counterpart's layout (header wording, widths, the time column starting at
0.02 s) so that a test's edit of a real file (a header field, the first value, a time) applies to it unchanged.

The motions are ``synthetic_motions``' Kanai-Tajimi motions at the real sample spacing (0.02 s) and peak values;
El Centro keeps its real length (1560 points, so the window bounds of `seismic` are the real ones), Mexico City
and Northridge are shorter than the real 163 s and 40 s so that the runs stay fast.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from mrptmd.validation.building.records import RECORDS, STAND_IN_LIST
from mrptmd.validation.building.synthetic_motions import Site, motion

DT_S = 0.02  # every real record's spacing
SEED = 20261218
# Name -> (site, points); the peaks are the real records' (0.31882 g, 0.17117 g E-W, 0.5904105 g).
MOTIONS = {
    "elcentro": (Site("elcentro", 2.0, 0.6, 0.2, 0.6, 31.18, 2.0, 12.0, 0.3, 0.31882, DT_S), 1560),
    "mexico": (Site("mexico", 0.5, 0.1, 0.1, 0.6, 40.0, 5.0, 25.0, 0.1, 0.17117, DT_S), 2000),
    "northridge": (Site("northridge", 1.5, 0.5, 0.2, 0.6, 19.98, 1.5, 8.0, 0.4, 0.5904105, DT_S), 1000),
}

PEKNOLD_HEADER = (
    "Data for El Centro 1940 North South Component (Peknold Version)\n"
    "{n} points at equal spacing of 0.02 sec\n"
    "Points are listed in the format of 8F10.5, i.e., 8 points across in\n"
    "a row with 5 decimal places\n"
    "The units are (g)\n"
    "*** Begin data ***\n"
)
AT2_HEADER = (
    "PEER NGA STRONG MOTION DATABASE RECORD\n"
    "Northridge-01, 1/17/1994, Newhall - Fire Sta, 360\n"
    "ACCELERATION TIME SERIES IN UNITS OF G\n"
    "NPTS=   {n}, DT=   .0200 SEC\n"
)


def _acceleration(name: str, seed: int, offset: int = 0, scale: float = 1.0) -> np.ndarray:
    """The motion rounded to the 1e-5 g of the real files (without a negative zero, which they never print)."""
    site, points = MOTIONS[name]
    _, acc = motion(site, seed + offset)
    return np.round(scale * acc[:points], 5) + 0.0


def _peknold(acc: np.ndarray) -> str:
    values = acc
    rows = ["".join(f"{v:10.5f}" for v in values[k : k + 8]) for k in range(0, values.size, 8)]
    return PEKNOLD_HEADER.format(n=values.size) + "\n".join(rows) + "\n*** End Data ***\n"


def _columns(ns: np.ndarray, ew: np.ndarray, vertical: np.ndarray) -> str:
    # As the SCT file: time from 0.02 s, then N-S, E-W (the record, column 2) and vertical, 12.5f each.
    t = DT_S * np.arange(1, ew.size + 1)
    table = np.column_stack([t, ns, ew, vertical])
    return "\n".join("".join(f"{v:12.5f}" for v in row) for row in table) + "\n"


def _at2(acc: np.ndarray) -> str:
    values = [f"{v:15.7E}" for v in acc]
    rows = ["".join(values[k : k + 5]) for k in range(0, len(values), 5)]
    return AT2_HEADER.format(n=acc.size) + "\n".join(rows) + "\n"


def texts(seed: int = SEED) -> dict[str, str]:
    """File name -> text of the three records (the same seed, the same bytes)."""
    mexico = _acceleration("mexico", seed, 1)
    return {
        RECORDS["elcentro"].filename: _peknold(_acceleration("elcentro", seed)),
        RECORDS["mexico"].filename: _columns(
            _acceleration("mexico", seed, 11, 0.6), mexico, _acceleration("mexico", seed, 21, 0.3)
        ),
        RECORDS["northridge"].filename: _at2(_acceleration("northridge", seed, 2)),
    }


def write_records(folder: Path, seed: int = SEED) -> Path:
    """The three records into ``folder`` (made if needed), each written under a temporary name and renamed, and
    beside them the stand-ins' list (``records.STAND_IN_LIST``: each file's SHA-256), by which ``load_record``
    runs them as the project's stand-ins, said so, and refuses any file changed since."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = texts(seed)
    for name, text in written.items():
        _write(folder / name, text)
    hashes = {name: hashlib.sha256(text.encode()).hexdigest() for name, text in written.items()}
    _write(folder / STAND_IN_LIST, json.dumps({"seed": seed, "sha256": hashes}, indent=1, sort_keys=True) + "\n")
    return folder


def _write(path: Path, text: str) -> None:
    handle, staging = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(handle, "w") as stream:
        stream.write(text)
    os.replace(staging, path)

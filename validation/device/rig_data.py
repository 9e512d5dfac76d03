"""A rig's test data, in the forms labs keep it, each declared once with its columns' units and checked on load.

Four kinds, told by their columns:

- ``frequency_response``: a sweep table, one row per (frequency, current, base amplitude): the measured
  transmissibility and whether it is the absolute or the relative reading (per row; Figure 5's is absolute), with an
  optional phase and a repeat number.
- ``resonance``: the resonance read off such sweeps, one row per (current, amplitude): Figure 6's form.
- ``time_history``: a record of one test at a stated sample rate (uniform time column): the base motion
  (displacement or acceleration), the pendulum (angle or mass displacement), the current. CSV or HDF5 (one dataset
  per column, at the file's root).
- ``damper``: the damper alone on a torque rig: torque against rotation and rate at several currents.

A file's every problem names the file, the column and the row (the file's line for CSV); a column's values are
checked against its declared field (``mrptmd.validation.fields``), so the words are those of every config table.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError, read_input
from mrptmd.validation.fields import choice, field, field_problem

INF = math.inf
SOURCE = "the rig's test"
# The most rows a rig file may hold (a 4096 Hz time history of 10 minutes): past it, a file is not a rig test.
MAX_ROWS = 5_000_000
MAX_PROBLEMS = 20  # a damaged file's first problems are named, the rest counted


def _number(name, lower, upper, unit, description, *, lower_open=True, integer=False):
    return field(name, lower, upper, unit, description, SOURCE, lower_open=lower_open, integer=integer)


FREQUENCY = _number("frequency_hz", 0.0, 1000.0, "Hz", "the base motion's frequency")
CURRENT = _number("current_a", 0.0, 3.0, "A", "the damper current (Eq. 1-2's fitted range)", lower_open=False)
AMPLITUDE = _number("amplitude_mm", 0.0, 500.0, "mm", "the base displacement amplitude")
READING = choice(
    "reading",
    ("absolute", "relative"),
    "absolute: the mass's displacement over the base's; relative: the mass's against the frame",
    SOURCE,
)
KINDS = {
    "frequency_response": (
        (
            FREQUENCY,
            CURRENT,
            AMPLITUDE,
            _number("transmissibility", 0.0, 1000.0, "", "peak mass displacement over peak base displacement"),
            READING,
        ),
        (
            _number("phase_deg", -360.0, 360.0, "deg", "the mass's phase against the base", lower_open=False),
            _number("repeat", 0, 1000, "", "which repeat of the test", lower_open=False, integer=True),
        ),
    ),
    "resonance": (
        (CURRENT, AMPLITUDE, _number("resonance_hz", 0.0, 1000.0, "Hz", "the frequency of the highest peak"), READING),
        (),
    ),
    "time_history": (
        (_number("time_s", -INF, INF, "s", "the sample's time (uniform)"), CURRENT),
        (
            _number("base_displacement_m", -1.0, 1.0, "m", "the base (shaker table) displacement", lower_open=False),
            _number("base_acceleration_m_s2", -500.0, 500.0, "m/s^2", "the base acceleration", lower_open=False),
            _number("pendulum_angle_rad", -1.5, 1.5, "rad", "the pendulum's angle from vertical", lower_open=False),
            _number(
                "mass_displacement_m", -1.0, 1.0, "m", "the mass's displacement against the frame", lower_open=False
            ),
        ),
    ),
    "damper": (
        (
            _number("rotation_rad", -1e4, 1e4, "rad", "the damper's rotation", lower_open=False),
            _number("rate_rad_s", -1e4, 1e4, "rad/s", "its rotation rate", lower_open=False),
            CURRENT,
            _number("torque_nm", -1e4, 1e4, "N*m", "the damper's torque", lower_open=False),
        ),
        (),
    ),
}
# One of each pair must be given in a time history.
EITHER = {
    "time_history": (("base_displacement_m", "base_acceleration_m_s2"), ("pendulum_angle_rad", "mass_displacement_m"))
}
UNIFORM_TIME = 1e-6  # a time history's steps may differ from their median by this share of it (rounding in the file)


@dataclass(frozen=True)
class RigData:
    """One rig file, checked: its kind (a key of ``KINDS``), its path, and its rows (the declared columns given)."""

    kind: str
    path: Path
    rows: pd.DataFrame

    @property
    def sample_rate_hz(self) -> float | None:
        """A time history's sample rate [Hz] (None for the other kinds)."""
        if self.kind != "time_history":
            return None
        return float(1.0 / np.median(np.diff(self.rows["time_s"].to_numpy())))

    def currents(self) -> np.ndarray:
        return np.unique(self.rows["current_a"].to_numpy())

    def amplitudes(self) -> np.ndarray:
        return np.unique(self.rows["amplitude_mm"].to_numpy()) if "amplitude_mm" in self.rows else np.array([])


def columns_of(kind: str) -> tuple[tuple[dict, ...], tuple[dict, ...]]:
    """The required and the optional columns of a kind, as declared fields."""
    if kind not in KINDS:
        raise InputError(f"rig data kind {kind!r}: one of {', '.join(KINDS)}")
    return KINDS[kind]


def kind_of(columns) -> str | None:
    """The kind whose required columns a file's header holds (the one with the most, where several would do)."""
    given = set(columns)
    fits = [kind for kind, (required, _) in KINDS.items() if {row["name"] for row in required} <= given]
    return max(fits, key=lambda kind: len(KINDS[kind][0])) if fits else None


def _read_csv(path: Path) -> pd.DataFrame:
    text = read_input(path, "rig data file")
    lines = text.splitlines()
    skipped = 0
    while skipped < len(lines) and (not lines[skipped].strip() or lines[skipped].lstrip().startswith("#")):
        skipped += 1  # a lab's header comments: the test's date, its rig
    body = "\n".join(lines[skipped:])
    if not body.strip():
        raise InputError(f"{path}: no header row; a rig file's first row names its columns")
    try:
        reader = csv.reader(io.StringIO(body))
        header = [name.strip() for name in next(reader)]
        records = list(reader)
    except csv.Error as err:
        raise InputError(f"{path}: not a CSV file ({err})") from None
    if len(records) > MAX_ROWS:
        raise InputError(f"{path}: {len(records):,} rows; a rig file holds at most {MAX_ROWS:,}")
    for n, record in enumerate(records):
        if len(record) != len(header) and any(cell.strip() for cell in record):
            line = skipped + 2 + n
            raise InputError(
                f"{path}, line {line}: {len(record)} fields for the header's {len(header)} ({', '.join(header)})"
            )
    rows = [record for record in records if any(cell.strip() for cell in record)]
    frame = pd.DataFrame(rows, columns=header, dtype=object)
    frame.index = [skipped + 2 + n for n, record in enumerate(records) if any(cell.strip() for cell in record)]
    return frame


def _read_hdf5(path: Path) -> pd.DataFrame:
    import h5py

    try:
        with h5py.File(path, "r") as handle:
            columns = {}
            for name, item in handle.items():
                if not isinstance(item, h5py.Dataset) or item.ndim != 1:
                    raise InputError(f"{path}: {name} is not a one-dimensional dataset; one dataset per column")
                columns[name] = np.asarray(item[()], dtype=float)
    except OSError as err:
        raise InputError(f"{path}: not an HDF5 file ({err})") from None
    lengths = {name: len(values) for name, values in columns.items()}
    if len(set(lengths.values())) > 1:
        raise InputError(f"{path}: columns of different lengths {lengths}; every column one value per sample")
    frame = pd.DataFrame(columns, dtype=object)
    frame.index = range(1, len(frame) + 1)
    return frame


def _value(cell):
    if isinstance(cell, str):
        text = cell.strip()
        try:
            return float(text)
        except ValueError:
            return text
    return float(cell)


def load_rig(path: str | Path, kind: str | None = None) -> RigData:
    """A rig file, its kind told by its columns (or ``kind``), every value checked; an ``InputError`` naming the
    file, the column and the row (CSV: its line) of each problem otherwise."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"rig data file {path} is a folder; a CSV or HDF5 file is needed")
    hdf5 = path.suffix.lower() in (".h5", ".hdf5")
    frame = _read_hdf5(path) if hdf5 else _read_csv(path)
    where = "row" if hdf5 else "line"
    found = kind or kind_of(frame.columns)
    if found is None:
        wanted = "; ".join(f"{k}: {', '.join(r['name'] for r in req)}" for k, (req, _) in KINDS.items())
        raise InputError(f"{path}: columns {', '.join(map(str, frame.columns))} are no rig data kind's ({wanted})")
    required, optional = columns_of(found)
    declared = {row["name"]: row for row in (*required, *optional)}
    problems = [
        f"{path}: column {name}: missing ({found} data)"
        for name in declared
        if name in {r["name"] for r in required} and name not in frame.columns
    ]
    unknown = [name for name in frame.columns if name not in declared]
    problems += [f"{path}: column {name}: not a {found} column ({', '.join(declared)})" for name in unknown]
    for pair in EITHER.get(found, ()):
        given = [name for name in pair if name in frame.columns]
        if len(given) != 1:
            problems.append(f"{path}: columns {' or '.join(pair)}: give exactly one ({found} data)")
    if frame.empty:
        problems.append(f"{path}: no data rows")
    if problems:
        raise InputError("\n".join(problems))
    values = {}
    for name in frame.columns:
        row, column = declared[name], []
        for index, cell in frame[name].items():
            value = _value(cell)
            if problem := field_problem(f"{path}, {where} {index}:", name, value, row):
                problems.append(problem)
            column.append(value)
        values[name] = column
    if len(problems) > MAX_PROBLEMS:
        problems = [*problems[:MAX_PROBLEMS], f"{path}: ... and {len(problems) - MAX_PROBLEMS:,} more problems"]
    if problems:
        raise InputError("\n".join(problems))
    rows = pd.DataFrame(values, index=frame.index)
    for name, row in declared.items():
        if name in rows and row.get("kind") == "number":
            rows[name] = rows[name].astype(int if row["integer"] else float)
    if found == "time_history":
        _check_uniform(path, rows, where)
    return RigData(found, path, rows.reset_index(drop=True))


def _check_uniform(path: Path, rows: pd.DataFrame, where: str) -> None:
    time = rows["time_s"].to_numpy()
    if len(time) < 3:
        raise InputError(f"{path}: {len(time)} samples; a time history needs at least 3")
    steps = np.diff(time)
    step = float(np.median(steps))
    if not step > 0:
        raise InputError(f"{path}: column time_s does not increase (median step {step:g} s)")
    off = np.flatnonzero(np.abs(steps - step) > UNIFORM_TIME * step)
    if off.size:
        first = int(off[0])
        raise InputError(
            f"{path}, {where} {rows.index[first + 1]}: time_s = {float(time[first + 1])!r} s: a step of "
            f"{steps[first]:g} s against the file's {step:g} s; a time history is sampled at one rate"
        )

"""Earthquake acceleration records: loaders for the three formats, with strict checking.

Records are read from a folder given by ``--records DIR`` or the ``MRPTMD_RECORDS`` environment
variable and never copied into the project. Formats:

- ``peknold``: a text header ending in ``*** Begin data ***`` that states the point count, the spacing
  ("... at equal spacing of 0.02 sec"), the format (8F10.5) and the units ("(g)"); fixed-width values;
  ``*** End Data ***``. (El Centro 1940 N-S.)
- ``columns``: whitespace-separated columns, the first the time [s], one chosen column of
  acceleration in g. (SCT 1985: time, N-S, E-W, V; E-W is column index 2.)
- ``at2``: PEER NGA-West2: 4 header lines, the third naming the units ("UNITS OF G"), the fourth
  ``NPTS= n, DT= dt SEC``; then the values. (Northridge 1994.)

A malformed file raises ``RecordFormatError`` naming the file, the line and the problem. A record is also
refused at the door (``load_record``, ``load_file``) when it cannot be an earthquake: fewer than ``MIN_SAMPLES``
(100) samples, shorter than ``MIN_DURATION_S`` (2 s of record time, 0.5 s of model time at the 1:4 similitude),
or no motion (every sample within ``MIN_MOTION_G`` of the first: all zero, or constant).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mrptmd.base.errors import InputError, MissingInputError, read_input

G = 9.80665  # m/s^2 per g


class RecordFormatError(InputError):
    def __init__(self, path: Path, line: int | None, problem: str):
        where = f"{path}, line {line}" if line else str(path)
        super().__init__(f"{where}: {problem}")


@dataclass(frozen=True)
class Record:
    """A uniformly sampled ground acceleration.

    Made by ``mrptmd.record``, ``mrptmd.record_from_array`` and ``mrptmd.synthetic_record``, which check it; one
    made directly is checked when a run takes it. Each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    name, description : str
        A short name and what the record is (event, station, component).
    path : Path
        The file it was read from.
    dt : float
        The sample spacing [s].
    acceleration_g : ndarray
        The ground acceleration [g], one value per sample.

    Examples
    --------
    >>> import numpy as np
    >>> import mrptmd
    >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
    >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
    >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
    >>> motion.name, motion.description, motion.acceleration_g.size
    ('sine', 'sine (given as an array)', 501)
    """

    name: str
    description: str
    path: Path
    dt: float
    acceleration_g: np.ndarray

    @property
    def duration(self) -> float:
        """The time from the first sample to the last [s].

        Examples
        --------
        >>> import numpy as np
        >>> import mrptmd
        >>> acceleration_g = 0.1 * np.sin(np.arange(501) * 0.1)
        >>> mrptmd.record_from_array(acceleration_g, dt=0.01).duration
        5.0
        """
        return self.dt * (self.acceleration_g.size - 1)

    @property
    def pga_g(self) -> float:
        """The peak ground acceleration, the largest absolute sample [g].

        Examples
        --------
        >>> import numpy as np
        >>> import mrptmd
        >>> mrptmd.record_from_array([0.0, -0.3, 0.2] * 100, dt=0.01).pga_g
        0.3
        """
        return float(np.abs(self.acceleration_g).max())


# What an accelerogram can be: the largest recorded peak ground accelerations are about 4 g, and strong-motion
# records are sampled between about 1 kHz and 10 Hz. Outside these the file is not a record (or not in g).
MAX_ABS_ACCELERATION_G = 10.0
DT_RANGE_S = (1e-4, 1.0)
# The least a record must hold to be a motion: 100 samples over at least 2 s of record time (the shortest useful
# strong-motion window; the controller's default 1 s window of model time needs 4 s), and a variation of more
# than 1e-6 g, a tenth of the 1e-5 g resolution of the shared records' files (else it is all zero or constant,
# and a building at rest makes every Ohtori index 0/0).
MIN_SAMPLES = 100
MIN_DURATION_S = 2.0
MIN_MOTION_G = 1e-6

WHERE_RECORDS = (
    "point --records DIR (or the MRPTMD_RECORDS environment variable) at a folder holding elcentro_1940_ns.dat, "
    "mexico_sct_1985_ns_ew_v.txt and northridge_1994_newhall_360.AT2, or put them in ../shared/records beside the "
    "project folder; `mrptmd records fetch` downloads them (each checked against its published SHA-256)"
)
# For validate, which runs without them: the study is skipped, the device sections are built.
NO_RECORDS = f"seismic study skipped: it needs the earthquake records. {WHERE_RECORDS[0].upper()}{WHERE_RECORDS[1:]}."


def needs_records(what: str, why: str) -> str:
    """The refusal of a single run that cannot go on without the records: what is missing, and where to put it."""
    return f"{what} needs the records: none found ({why}); {WHERE_RECORDS}"


def _read_lines(path: Path) -> list[str]:
    if path.is_dir():
        raise RecordFormatError(path, None, "is a folder; a record file is expected here")
    if not path.is_file():
        raise MissingInputError(f"record file {path} does not exist")
    raw = read_input(path, "record file", binary=True)
    try:
        return raw.decode("utf-8", errors="strict").splitlines()
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise RecordFormatError(path, line, f"not UTF-8 text (byte 0x{err.object[err.start]:02x})") from None


def _finite(path, values, first_line, per_line):
    bad = np.nonzero(~np.isfinite(values))[0]
    if bad.size:
        raise RecordFormatError(path, first_line + bad[0] // per_line, "value is not a finite number (NaN or inf)")
    large = np.nonzero(np.abs(values) > MAX_ABS_ACCELERATION_G)[0]
    if large.size:
        raise RecordFormatError(
            path,
            first_line + large[0] // per_line,
            f"acceleration {values[large[0]]:g} g outside +-{MAX_ABS_ACCELERATION_G:g} g: not a record in g",
        )


def _spacing(path, line, text: str) -> float:
    try:
        dt = float(text)
    except ValueError:
        raise RecordFormatError(path, line, f"sample spacing {text!r} is not a number") from None
    lo, hi = DT_RANGE_S
    if not (np.isfinite(dt) and lo <= dt <= hi):
        raise RecordFormatError(path, line, f"sample spacing {text} s outside the range [{lo:g}, {hi:g}] s of records")
    return dt


def load_peknold(path: Path) -> tuple[float, np.ndarray]:
    lines = _read_lines(path)
    try:
        begin = next(k for k, line in enumerate(lines) if line.strip().lower().startswith("*** begin data"))
    except StopIteration:
        raise RecordFormatError(path, None, "no '*** Begin data ***' line ending the header") from None
    header = " ".join(lines[:begin])
    count = re.search(r"(\d+)\s+points", header)
    spacing = re.search(r"spacing of\s+([0-9.eE+-]+)\s*sec", header)
    fmt = re.search(r"(\d+)F(\d+)\.(\d+)", header)
    if not (count and spacing and fmt):
        missing = [n for n, m in (("point count", count), ("spacing", spacing), ("format nFw.d", fmt)) if not m]
        raise RecordFormatError(path, begin, f"header lacks {', '.join(missing)}")
    if not re.search(r"units are \(g\)", header, re.IGNORECASE):
        raise RecordFormatError(path, begin, "header does not state the units as (g); unknown units")
    per_line, width = int(fmt.group(1)), int(fmt.group(2))
    values, first = [], begin + 2
    for number, line in enumerate(lines[begin + 1 :], start=begin + 2):
        if line.strip().lower().startswith("*** end data"):
            break
        if not line.strip():
            continue
        fields = [line[i : i + width] for i in range(0, len(line.rstrip()), width)]
        if len(fields) > per_line:
            raise RecordFormatError(path, number, f"{len(fields)} fields on a line of format {fmt.group(0)}")
        try:
            values += [float(f) for f in fields]
        except ValueError:
            raise RecordFormatError(path, number, f"not a number in {line.strip()!r}") from None
    else:
        raise RecordFormatError(path, None, "no '*** End Data ***' line")
    data = np.array(values)
    if data.size != int(count.group(1)):
        raise RecordFormatError(path, None, f"header says {count.group(1)} points, file holds {data.size}")
    _finite(path, data, first, per_line)
    return _spacing(path, begin, spacing.group(1)), data


def _rows_line_by_line(path: Path, lines: list[str]) -> list[list[float]]:
    rows = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            row = [float(v) for v in line.split()]
        except ValueError:
            raise RecordFormatError(path, number, f"not a number in {line.strip()!r}") from None
        if rows and len(row) != len(rows[0]):
            raise RecordFormatError(path, number, f"{len(row)} columns where the file has {len(rows[0])}")
        rows.append(row)
    return rows


def load_columns(path: Path, column: int, rel_jitter: float = 1e-3) -> tuple[float, np.ndarray]:
    lines = _read_lines(path)
    # Fast path for a well-formed file: one conversion of every field; any irregularity is found again line by
    # line, so that the error names its line.
    fields = [line.split() for line in lines if line.strip()]
    try:
        if len({len(f) for f in fields}) != 1:
            raise ValueError("ragged")
        rows = np.array(fields, dtype=float)
    except ValueError:
        rows = _rows_line_by_line(path, lines)
    if len(rows) < 3:
        raise RecordFormatError(path, None, "fewer than 3 samples")
    table = np.array(rows)
    if not 0 < column < table.shape[1]:
        raise RecordFormatError(path, None, f"column {column} not among the data columns 1..{table.shape[1] - 1}")
    bad = np.nonzero(~np.isfinite(table[:, 0]))[0]
    if bad.size:
        raise RecordFormatError(path, int(bad[0]) + 1, "time is not a finite number (NaN or inf)")
    _finite(path, table[:, column], 1, 1)
    steps = np.diff(table[:, 0])
    dt = float((table[-1, 0] - table[0, 0]) / (table.shape[0] - 1))
    off = np.nonzero(np.abs(steps - dt) > rel_jitter * abs(dt))[0]
    if dt <= 0 or off.size:
        line = int(off[0]) + 2 if off.size else None
        raise RecordFormatError(path, line, f"non-uniform time step, or time not increasing (mean step {dt:g} s)")
    return _spacing(path, None, repr(dt)), table[:, column]


def load_at2(path: Path) -> tuple[float, np.ndarray]:
    lines = _read_lines(path)
    if len(lines) < 5:
        raise RecordFormatError(path, None, "shorter than the 4 header lines of a PEER .AT2 file")
    if "UNITS OF G" not in lines[2].upper():
        raise RecordFormatError(path, 3, "units line does not say 'UNITS OF G'; unknown units")
    match = re.search(r"NPTS\s*=\s*(\d+)\s*,\s*DT\s*=\s*([0-9.eE+-]+)\s*SEC", lines[3], re.IGNORECASE)
    if not match:
        raise RecordFormatError(path, 4, "expected 'NPTS= n, DT= dt SEC'")
    values = []
    for number, line in enumerate(lines[4:], start=5):
        try:
            values += [float(v) for v in line.split()]
        except ValueError:
            raise RecordFormatError(path, number, f"not a number in {line.strip()!r}") from None
    data = np.array(values)
    if data.size != int(match.group(1)):
        raise RecordFormatError(path, None, f"header says NPTS={match.group(1)}, file holds {data.size} values")
    _finite(path, data, 5, 5)
    return _spacing(path, 4, match.group(2)), data


@dataclass(frozen=True)
class RecordSpec:
    """A record file: its loader, and the file's identity (``sha256``, ``size`` in bytes) with where a public copy
    is (``url``, a file at a fixed commit, so that its bytes cannot change) and where it first came from (``origin``,
    with how to get it when that needs an account). ``mrptmd records fetch`` downloads and checks these."""

    name: str
    filename: str
    loader: str
    description: str
    column: int | None = None
    sha256: str = ""
    size: int = 0
    url: str = ""
    origin: str = ""


# The identities and copies of the three files of shared/records (its README.md: each file is an unchanged copy
# of a file in a public GitHub repository, its blob id checked with git hash-object).
_RAW = "https://raw.githubusercontent.com"
RECORDS = {
    "elcentro": RecordSpec(
        "elcentro",
        "elcentro_1940_ns.dat",
        "peknold",
        "1940 El Centro N-S (Peknold version)",
        sha256="05a14a841754020063ff54d8067e562760b296c9ce9f76ee91f17507a5eb60b4",
        size=16256,
        url=f"{_RAW}/heedonggoh/NumericalDynamics/26d39d4f29e5b656d54dc86b82b9d6d335ea3edd/ELCENTRO.DAT",
        origin="1940 Imperial Valley, El Centro, N-S (S00E), the textbook (Chopra, Appendix 6) version; the file "
        "names no agency and no agency serves this version at a stable address",
    ),
    "mexico": RecordSpec(
        "mexico",
        "mexico_sct_1985_ns_ew_v.txt",
        "columns",
        "1985 Mexico City SCT E-W",
        column=2,
        sha256="576fd80de84236ca892fa23e30930569508025f434c786f8dbb6a50707bbaba9",
        size=400379,
        url=f"{_RAW}/GeorgePapazafeiropoulos/OpenSeismoMatlab/9998e97ed2f2c4ca5e3ff6d1853a8f5c6695efb0/"
        "lib/input/sct190985.txt",
        origin="1985 Michoacan, Mexico City SCT station, N-S / E-W / V; the file has no header, and no stable "
        "public address of the Mexican strong-motion database (BMSF) serves it",
    ),
    "northridge": RecordSpec(
        "northridge",
        "northridge_1994_newhall_360.AT2",
        "at2",
        "1994 Northridge, Newhall Fire Station 360",
        sha256="1d9df45854b07823dea2b3ed269cf96caaddf00f592eaca2da52a1d1657bc1a0",
        size=31008,
        url=f"{_RAW}/mtareqsoliman/msthesis/45a41011cba5005d79f28abbfcc6cc5d93640c07/RSN1044_NORTHR_NWH360.AT2",
        origin="PEER NGA-West2 RSN1044 (Northridge-01, Newhall - Fire Sta, 360); PEER serves it only with an "
        "account: sign up (free) at https://ngawest2.berkeley.edu, search RSN 1044, download "
        "RSN1044_NORTHR_NWH360.AT2 and save it as northridge_1994_newhall_360.AT2",
    ),
}


def check_motion(path: Path, dt: float, acceleration_g: np.ndarray) -> None:
    """Refuse a record that cannot be an earthquake: too few samples, too short, or no motion at all."""
    n = int(np.size(acceleration_g))
    duration = dt * (n - 1)
    if n < MIN_SAMPLES or duration < MIN_DURATION_S:
        raise RecordFormatError(
            path,
            None,
            f"{n} samples over {duration:g} s: too short for a record; need at least {MIN_SAMPLES} samples "
            f"and {MIN_DURATION_S:g} s of record time",
        )
    first = float(acceleration_g[0])
    if float(np.abs(acceleration_g - first).max()) <= MIN_MOTION_G:
        what = "all zero" if abs(first) <= MIN_MOTION_G else f"constant at {first:g} g"
        raise RecordFormatError(
            path, None, f"no motion: the acceleration is {what}; a record must vary by more than {MIN_MOTION_G:g} g"
        )


def find_records(explicit: str | os.PathLike | None = None) -> tuple[Path | None, str]:
    """The records folder and where it came from, as ``make`` finds it: ``explicit`` (--records), else
    $MRPTMD_RECORDS, else ``../shared/records`` beside the project folder when that folder exists, else the
    project's ``build/records`` (where ``mrptmd records fetch`` writes without a ../shared); (None, why) without
    one. MRPTMD_RECORDS set to the empty string turns the fallbacks off (no records, on purpose)."""
    from mrptmd.base.paths import project_folder

    if explicit:
        chosen, source = explicit, "--records"
    elif os.environ.get("MRPTMD_RECORDS"):
        chosen, source = os.environ["MRPTMD_RECORDS"], "MRPTMD_RECORDS"
    elif "MRPTMD_RECORDS" in os.environ:
        return None, "MRPTMD_RECORDS is set empty"
    else:
        # Beside the project folder (the working directory's checkout), never beside the installed code.
        project = project_folder()
        beside = project.parent / "shared" / "records" if project else None
        fetched = project / "build" / "records" if project else None
        if beside is not None and beside.is_dir():
            return beside, "../shared/records beside the project folder"
        if fetched is not None and fetched.is_dir():
            return fetched, "build/records, where `mrptmd records fetch` wrote them"
        return None, f"no --records, no MRPTMD_RECORDS and no {beside or '../shared/records'}"
    path = Path(chosen)
    if path.exists() and not path.is_dir():
        raise InputError(f"records folder {path} (from {source}) is a file; a folder of record files is needed")
    if not path.is_dir():
        raise MissingInputError(f"records folder {path} (from {source}) does not exist")
    return path, source


def records_dir(explicit: str | os.PathLike | None = None) -> Path | None:
    """The records folder of ``find_records``, or None (no seismic studies)."""
    return find_records(explicit)[0]


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes (hex), or an ``InputError`` naming it when it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except FileNotFoundError:
        raise MissingInputError(f"record file {path} does not exist") from None
    except OSError as err:
        raise MissingInputError(f"record file {path}: cannot be read ({err.strerror or err})") from None


_NOTICED: set[tuple[str, str]] = set()
# The list a folder of the project's own stand-in records carries (``building.fixture_records``): each file's
# SHA-256, so that a stand-in runs as one, said so, and a stand-in changed since is refused as any changed file.
STAND_IN_LIST = "stand_in_records.json"


def _stand_in(path: Path, found: str) -> bool:
    try:
        listed = json.loads((path.parent / STAND_IN_LIST).read_text()).get("sha256", {})
    except (OSError, ValueError, AttributeError):
        return False
    return isinstance(listed, dict) and listed.get(path.name) == found


def _notice_stand_in(path: Path, found: str) -> None:
    if (str(path), found) in _NOTICED:
        return
    _NOTICED.add((str(path), found))
    print(
        f"mrptmd: notice: {path} is one of the project's stand-in records ({STAND_IN_LIST} beside it): a synthetic "
        "motion in the real file's format, so no number of this run is the paper's",
        file=sys.stderr,
        flush=True,
    )


def _notice_changed(path: Path, found: str, spec: RecordSpec) -> None:
    """One line on stderr, once per file and content in a process: a run on a changed copy is not the paper's."""
    if (str(path), found) in _NOTICED:
        return
    _NOTICED.add((str(path), found))
    print(
        f"mrptmd: notice: {path} is not the published {spec.description} (SHA-256 {found[:12]}..., published "
        f"{spec.sha256[:12]}...): it runs as a changed copy, and no number of this run is the paper's",
        file=sys.stderr,
        flush=True,
    )


def load_record(name: str, folder: Path, published_only: bool = True) -> Record:
    """A published record by name from ``folder``, its bytes checked against the published file's SHA-256.

    A file under the record's name with other bytes is refused when ``published_only`` (anything compared with
    the paper: validate's Tables 1-4, claims, the mechanism and model-form studies, calibrate); otherwise it runs
    with a one-line notice naming it and both hashes, its description saying it is a changed copy.
    """
    spec = RECORDS.get(name)
    if spec is None:
        raise InputError(f"unknown record {name!r}; known records: {', '.join(RECORDS)}")
    path = Path(folder) / spec.filename
    # Read first: a damaged file is told by its line, a readable one with other bytes by its hash.
    if spec.loader == "peknold":
        dt, acc = load_peknold(path)
    elif spec.loader == "columns":
        dt, acc = load_columns(path, spec.column)
    else:
        dt, acc = load_at2(path)
    check_motion(path, dt, acc)
    found = file_sha256(path)
    description = spec.description
    if spec.sha256 and found != spec.sha256 and _stand_in(path, found):
        _notice_stand_in(path, found)
        description = f"{spec.description}, the project's stand-in (synthetic)"
    elif spec.sha256 and found != spec.sha256:
        if published_only:
            raise InputError(
                f"{path}: not the published {spec.description} (SHA-256 {found}, published {spec.sha256}); the "
                "comparisons with the paper need the published file: `mrptmd records fetch --to "
                f"{Path(folder)}` puts it back (a changed copy runs under another file name, or with `seismic`)"
            )
        _notice_changed(path, found, spec)
        description = f"{spec.description}, a changed copy ({path.name}: SHA-256 {found[:12]}...)"
    return Record(spec.name, description, path, dt, acc)


RECORD_SUFFIXES = (".dat", ".txt", ".at2", ".csv")


def load_file(path: Path) -> Record:
    """Any record file, its format told by its content: a PEER header (.AT2), a '*** Begin data ***' header
    (peknold), else time and acceleration columns. A file named as one of ``RECORDS`` reads as that record
    (the SCT file's E-W column), a changed copy with a notice; any other columns file reads its first acceleration
    column."""
    path = Path(path)
    for spec in RECORDS.values():
        if path.name == spec.filename:
            return load_record(spec.name, path.parent, published_only=False)
    lines = _read_lines(path)
    if path.suffix.lower() == ".at2":
        dt, acc = load_at2(path)
    elif any(line.strip().lower().startswith("*** begin data") for line in lines[:50]):
        dt, acc = load_peknold(path)
    else:
        dt, acc = load_columns(path, 1)
    check_motion(path, dt, acc)
    return Record(path.stem, f"{path.name}", path, dt, acc)


def record_files(folder: Path) -> list[Path]:
    """The record files of a folder (README and other text aside), in name order."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"records folder {folder} is a file; a folder of record files is needed")
    if not folder.is_dir():
        raise MissingInputError(f"records folder {folder} does not exist")
    return sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in RECORD_SUFFIXES)

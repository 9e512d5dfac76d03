"""Parameter files: the device parameters in TOML, checked against the parameter table as a whole.

A file holds ``name = value`` pairs at the top level or in a ``[device]`` table, names and units as in
``generated/parameters.py`` (``mrptmd params --dump`` writes the nominal file). Every problem in a file is
collected (unknown key with the nearest known names, a value that is not a number, out of range,
impossible tooth counts) and reported together, each naming the file, the key, the value, the unit and the
allowed range.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path

from mrptmd.generated import parameters as table

from .parameters import ParameterError, allowed_range, parameter_values

SECTIONS = ("device",)


def load_parameter_file(path: str | Path) -> dict[str, float]:
    """The overrides a parameter file gives, checked; raises ParameterError listing every problem."""
    path = Path(path)
    if not path.is_file():
        what = "is a folder, not a file" if path.is_dir() else "does not exist"
        raise FileNotFoundError(f"parameter file {path} {what}")
    try:
        document = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ParameterError([f"{path}: not a TOML file ({err})"]) from None
    values = {k: v for k, v in document.items() if not isinstance(v, dict)}
    problems = []
    for section, content in document.items():
        if isinstance(content, dict):
            if section in SECTIONS:
                values.update(content)
            else:
                problems.append(f"{path}: [{section}]: unknown table; known tables: {', '.join(SECTIONS)}")
    known = {row["name"]: row for row in table.PARAMETER_TABLE}
    overrides = {}
    for key, value in values.items():
        row = known.get(key)
        if row is None:
            close = difflib.get_close_matches(key, known, n=3)
            hint = f"; did you mean {' or '.join(close)}?" if close else f"; known keys: {', '.join(known)}"
            problems.append(f"{path}: {key}: unknown parameter{hint}")
        elif isinstance(value, bool) or not isinstance(value, int | float):
            allowed = f"allowed {allowed_range(row)} {row['unit']} ({row['description']})"
            problems.append(f"{path}: {key} = {value!r}: not a number; {allowed}")
        elif not math.isfinite(value):
            problems.append(f"{path}: {key} = {value!r}: not finite; allowed {allowed_range(row)} {row['unit']}")
        else:
            overrides[key] = float(value)
    try:
        parameter_values(overrides)
    except ParameterError as err:
        problems += [f"{path}: {problem}" for problem in err.problems]
    if problems:
        raise ParameterError(problems)
    return overrides


def nominal_file() -> str:
    """The nominal parameter file: every device parameter with its unit, range and source as comments."""
    lines = [
        "# MR-PTMD device parameters (mrptmd params --dump). Edit values; remove lines to keep the nominal.",
        "# Use with: mrptmd validate --params FILE (values given with --set override the file).",
        "[device]",
    ]
    for row in table.PARAMETER_TABLE:
        lines.append(f"# {row['description']} [{row['unit']}], allowed {allowed_range(row)}; {row['source']}")
        lines.append(f"{row['name']} = {row['value']!r}")
    return "\n".join(lines) + "\n"

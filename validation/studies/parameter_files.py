"""Parameter files: model and run settings in TOML, checked against the parameter table as a whole.

Tables: ``[device]`` (or the top level) with the device parameters, names and units as in
``generated/parameters.py``; ``[building]`` with m_f, h_f and the storeys' k_1..k_5, c_1..c_5; ``[controller]``
with the fields of ``StftController`` (window_s, hop_s, band_hz, delay_s, initial_current_a, saturation_hz,
source); ``[similitude]`` with time_scale, acceleration_scale, amplitude_factor. ``mrptmd params --dump``
writes the nominal file. Every problem in a file is collected (unknown key with the nearest known names, a
value that is not a number, out of range, impossible tooth counts, a controller window shorter than its
hop) and reported together, each naming the file, the key, the value, the unit and the allowed range.
"""

from __future__ import annotations

import math
from pathlib import Path

from mrptmd.generated import parameters as table
from mrptmd.validation.parameters import (
    ParameterError,
    allowed,
    allowed_range,
    is_number,
    parameter_values,
    read_toml,
    shown,
    unknown_key,
    value_problem,
)

SECTIONS = ("device", "building", "controller", "similitude")
# What each similitude factor may be: the time compression of the scale model (1 keeps the record's time; the
# paper's 1:4 is 0.25), and the two acceleration factors within the ranges of `seismic`'s own options.
SIMILITUDE_RANGES = {"time_scale": (0.01, 10.0), "acceleration_scale": (0.0, 10.0), "amplitude_factor": (0.0, 100.0)}
SIMILITUDE_KEYS = tuple(SIMILITUDE_RANGES)


def load_parameter_file(path: str | Path) -> dict[str, float]:
    """The device overrides of a file for ``validate``, which identifies and calibrates its own building."""
    settings = load_settings(path)
    extra = [name for name in SECTIONS[1:] if settings[name]]
    if extra:
        tables = ", ".join(f"[{name}]" for name in extra)
        raise ParameterError(
            [f"{path}: {tables} apply to `mrptmd seismic`; validate identifies and calibrates its own building"]
        )
    return settings["device"]


def _number_problem(path, section, key, value, row) -> str | None:
    reason = value_problem(row, value)
    if reason is None:
        return None
    unit = f" {row['unit']}" if reason in ("out of range", "not a whole number") else ""  # after a number only
    return f"{path}: [{section}] {key} = {shown(value)}{unit}: {reason}; {allowed(row)}"


def _tabled(path, section, values, rows, problems) -> dict[str, float]:
    """The values of a table whose keys are parameter-table rows, each checked against its row."""
    known = {row["name"]: row for row in rows}
    checked = {}
    for key, value in values.items():
        if key not in known:
            problems.append(unknown_key(f"{path}: [{section}]", key, known))
        elif problem := _number_problem(path, section, key, value, known[key]):
            problems.append(problem)
        else:
            checked[key] = float(value)
    return checked


def _controller(path, values, problems) -> dict:
    from mrptmd.validation.building.controllers import SETTINGS, StftController

    known = SETTINGS  # the settings a file may give (the amplitude-aware controller's law is fitted, not given)
    unknown = [key for key in values if key not in known]
    problems += [unknown_key(f"{path}: [controller]", key, known) for key in unknown]
    given = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items() if k in known}
    try:
        StftController(**given)  # its own checks: types, ranges, a window no shorter than the hop, the source
    except ValueError as err:
        problems += [f"{path}: [controller] {line}" for line in str(err).splitlines()]
    return given


def _similitude(path, values, problems) -> dict[str, float]:
    checked = {}
    for key, value in values.items():
        if key not in SIMILITUDE_KEYS:
            problems.append(unknown_key(f"{path}: [similitude]", key, SIMILITUDE_KEYS))
            continue
        low, high = SIMILITUDE_RANGES[key]
        if not (is_number(value) and math.isfinite(value) and low < value <= high):
            allowed_values = f"must be a finite number in ({low:g}, {high:g}]"
            problems.append(f"{path}: [similitude] {key} = {shown(value)}: {allowed_values}")
        else:
            checked[key] = float(value)
    return checked


def load_settings(path: str | Path) -> dict[str, dict]:
    """Every table of a parameter file, checked: {"device", "building", "controller", "similitude"} -> values.

    Raises ParameterError listing every problem in the file.
    """
    path = Path(path)
    document = read_toml(path, "parameter file")
    problems = []
    for name in SECTIONS:  # a table's name given a value: `device = 5` is not a device parameter called "device"
        if name in document and not isinstance(document[name], dict):
            problems.append(f"{path}: {name} = {shown(document[name])}: [{name}] must be a table")
    values = {k: v for k, v in document.items() if not isinstance(v, dict) and k not in SECTIONS}
    tables = {name: {} for name in SECTIONS[1:]}
    for section, content in document.items():
        if not isinstance(content, dict):
            continue
        if section == "device":
            values.update(content)
        elif section in tables:
            tables[section] = content
        else:
            problems.append(f"{path}: [{section}]: unknown table; known tables: {', '.join(SECTIONS)}")
    overrides = _tabled(path, "device", values, table.PARAMETER_TABLE, problems)
    if not problems:
        try:
            parameter_values(overrides)  # the combinations: tooth counts
        except ParameterError as err:
            problems += [f"{path}: [device] {problem}" for problem in err.problems]
    settings = {
        "device": overrides,
        "building": _tabled(path, "building", tables["building"], table.BUILDING_PARAMETER_TABLE, problems),
        "controller": _controller(path, tables["controller"], problems),
        "similitude": _similitude(path, tables["similitude"], problems),
    }
    if problems:
        raise ParameterError(problems)
    return settings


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

"""Parameter vectors for the generated model, checked against the parameter table.

``parameter_vector(overrides)`` is the one way the numeric layer builds ``p``: it starts from the
nominal values in ``generated/parameters.py``, applies overrides by name and checks every value
against its unit and allowed range, collecting all problems before raising one ``ParameterError``.
``value_problem`` (one value against its parameter-table row) and ``unknown_key`` (an unknown name with the
nearest known ones) are the checks every input file (parameter files, study files) uses as well.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping

import numpy as np

from mrptmd.errors import InputError
from mrptmd.generated import parameters as table

_BY_NAME = {row["name"]: row for row in table.PARAMETER_TABLE}


class ParameterError(InputError):
    """One or more parameters are unknown or outside their allowed range; ``problems`` lists each."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid MR-PTMD parameters:\n  " + "\n  ".join(problems))


def allowed_range(row: Mapping) -> str:
    lower, upper = row["lower"], row["upper"]
    left = "(" if row["lower_open"] or math.isinf(lower) else "["
    right = ")" if math.isinf(upper) else "]"
    kind = "an integer in " if row["integer"] else ""
    return f"{kind}{left}{lower:g}, {upper:g}{right}"


def allowed(row: Mapping) -> str:
    """'allowed <range> <unit> (<description>)': what a refusal of a value of this row says is allowed."""
    return f"allowed {allowed_range(row)} {row['unit']} ({row['description']})"


def value_problem(row: Mapping, value) -> str | None:
    """Why ``value`` cannot stand for the parameter-table ``row`` ('not a number', 'not finite', 'not a whole
    number', 'out of range'), or None."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        return "not a number"
    if not math.isfinite(value):
        return "not finite"
    if row["integer"] and float(value) != round(float(value)):
        return "not a whole number"
    below = value <= row["lower"] if row["lower_open"] else value < row["lower"]
    if below or value > row["upper"]:
        return "out of range"
    return None


def unknown_key(where: str, key: str, known) -> str:
    """'<where> <key>: unknown key; did you mean ...?' with the nearest known keys (else all of them)."""
    known = list(known)
    close = difflib.get_close_matches(key, known, n=3)
    hint = f"; did you mean {' or '.join(close)}?" if close else f"; known keys: {', '.join(known)}"
    return f"{where} {key}: unknown key{hint}"


def _check_one(name: str, value) -> str | None:
    row = _BY_NAME[name]
    reason = value_problem(row, value)
    return f"{name} = {value!r} {row['unit']}: {reason}; {allowed(row)}" if reason else None


def parameter_values(overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """Nominal parameters with ``overrides`` applied, checked; a dict in PARAM_NAMES order."""
    overrides = dict(overrides or {})
    problems = [
        f"{name}: unknown parameter; known parameters are {', '.join(table.PARAM_NAMES)}"
        for name in overrides
        if name not in _BY_NAME
    ]
    values = dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True))
    for name, value in overrides.items():
        if name in _BY_NAME:
            problem = _check_one(name, value)
            if problem:
                problems.append(problem)
            else:
                values[name] = float(value)
    if not problems and values["N_R"] <= values["N_S"]:
        problems.append(f"N_R = {values['N_R']:g} teeth must exceed N_S = {values['N_S']:g} teeth (ring outside sun)")
    elif not problems and (values["N_R"] - values["N_S"]) % 2:
        problems.append(
            f"N_R - N_S = {values['N_R'] - values['N_S']:g} teeth must be even: the planet has (N_R - N_S)/2 teeth"
        )
    if problems:
        raise ParameterError(problems)
    return values


def parameter_vector(overrides: Mapping[str, float] | None = None) -> np.ndarray:
    """The checked parameter vector ``p`` (float array in PARAM_NAMES order) for the generated functions."""
    return np.array(list(parameter_values(overrides).values()), dtype=float)


def check_current(current_a) -> np.ndarray:
    """Damper current(s) [A] as an array, refused outside the 0-3 A range of Eq. 1-2 or if not finite."""
    values = np.asarray(current_a, dtype=float)
    lo, hi = table.CURRENT_RANGE_A
    bad = ~np.isfinite(values) | (values < lo) | (values > hi)
    if np.any(bad):
        first = values[bad].flat[0]
        raise InputError(
            f"damper current I = {first!r} A is outside the fitted range [{lo:g}, {hi:g}] A of Eq. 1-2 (or not finite)"
        )
    return values

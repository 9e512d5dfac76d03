"""Parameter vectors for the generated model, checked against the parameter table.

``parameter_vector(overrides)`` is the one way the numeric layer builds ``p``: it starts from the
nominal values in ``generated/parameters.py``, applies overrides by name and checks every value
against its unit and allowed range, collecting all problems before raising one ``ParameterError``.
Each row is checked as every config table's fields are (``mrptmd.validation.fields``, whose names this module
passes on); ``read_toml`` (a file as a TOML document of at most ``MAX_TOML_BYTES``, or an ``InputError`` naming
it) reads every input file. ``device_problems`` holds the relations that make a device of in-range values
buildable.
"""

from __future__ import annotations

import codecs
import tomllib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from mrptmd.base.errors import InputError, MissingInputError, read_input
from mrptmd.generated import parameters as table
from mrptmd.validation.fields import (  # the declared-field checks, used by every config table as by this one
    UNKNOWN_KEYS_SHOWN,
    allowed,
    shown,
    value_problem,
)

_BY_NAME = {row["name"]: row for row in table.PARAMETER_TABLE}
_NOMINAL = dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True))
# The largest TOML file read (parameter, study and design files are a few kB): a larger one is refused unread.
MAX_TOML_BYTES = 8 * 1024 * 1024


class ParameterError(InputError):
    """One or more parameters are unknown or outside their allowed range; ``problems`` lists each."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid MR-PTMD parameters:\n  " + "\n  ".join(problems))


def read_toml(path: str | Path, what: str) -> dict:
    """The TOML document of the file ``what`` names (a UTF-8 byte-order mark is accepted and dropped), or an
    ``InputError`` naming the file: a folder, missing, not UTF-8 (with the line), or not TOML."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{what} {path} is a folder, not a file: a TOML file is needed")
    if not path.is_file():
        raise MissingInputError(f"{what} {path} does not exist")
    size = path.stat().st_size
    if size > MAX_TOML_BYTES:
        raise InputError(
            f"{what} {path}: {size:,} bytes; a settings file is a few kB, at most {MAX_TOML_BYTES:,} bytes are read"
        )
    raw = read_input(path, what, binary=True)
    raw = raw.removeprefix(codecs.BOM_UTF8)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise InputError(
            f"{what} {path}, line {line}: not UTF-8 text (byte 0x{raw[err.start]:02x}); save the file as UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{what} {path}: not a TOML file ({err})") from None


def _check_one(name: str, value) -> str | None:
    row = _BY_NAME[name]
    reason = value_problem(row, value)
    return f"{name} = {shown(value)} {row['unit']}: {reason}; {allowed(row)}" if reason else None


# The coil's room between the two drums, which the flux of Eq. 1-2 assumes (the paper's r_o - r_i is 5 mm).
COIL_GAP_M = 0.004
# The names the damper's yield torque (Eq. 1-5) depends on: the drums and the MR chain's fitted coefficients.
TORQUE_CHAIN = frozenset(
    ("r_i", "w_i", "r_o", "w_o", "B_i2", "B_i1", "B_o2", "B_o1", "H_3", "H_2", "H_1", "tau_2", "tau_1", "tau_0")
)
_CURRENTS_A = np.linspace(*table.CURRENT_RANGE_A, 61)


def device_problems(values: Mapping[str, float]) -> list[str]:
    """What makes a device of in-range values unbuildable: an inner drum that does not sit inside the outer with
    the coil's room between them, or a damper whose yield torque (Eq. 5) is negative or not finite somewhere in the
    fitted current range. Each problem names the parameters it is of."""
    from mrptmd.generated import mr_torque

    problems = []
    gap = values["r_o"] - values["r_i"]
    if gap < COIL_GAP_M:
        problems.append(
            f"r_i = {values['r_i']:g} m, r_o = {values['r_o']:g} m: the inner drum must sit inside the outer with the "
            f"coil's {COIL_GAP_M * 1000:g} mm between them (r_o - r_i = {gap * 1000:.4g} mm)"
        )
        return problems
    p = np.array([values[name] for name in table.PARAM_NAMES], dtype=float)
    with np.errstate(all="ignore"):
        torque = np.array([float(mr_torque.damper_yield_torque(current, p)) for current in _CURRENTS_A])
    bad = ~np.isfinite(torque) | (torque < 0)
    if bad.any():
        at = float(_CURRENTS_A[np.argmax(bad)])
        changed = [name for name in table.PARAM_NAMES if name in TORQUE_CHAIN and values[name] != _NOMINAL[name]]
        given = ", ".join(f"{name} = {values[name]:g}" for name in changed)
        low, high = table.CURRENT_RANGE_A
        problems.append(
            f"{given or 'the MR chain'}: the damper's yield torque (Eq. 5) is {torque[np.argmax(bad)]:.4g} N*m at "
            f"I = {at:g} A; a damper's yield torque is finite and >= 0 over {low:g}-{high:g} A"
        )
    return problems


def parameter_values(overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """Nominal parameters with ``overrides`` applied, checked; a dict in PARAM_NAMES order."""
    overrides = dict(overrides or {})
    unknown = [name for name in overrides if name not in _BY_NAME]
    problems = [
        f"{name}: unknown parameter; known parameters are {', '.join(table.PARAM_NAMES)}"
        for name in unknown[:UNKNOWN_KEYS_SHOWN]
    ]
    if (rest := len(unknown) - UNKNOWN_KEYS_SHOWN) > 0:
        problems.append(f"... and {rest:,} more unknown parameters (the first {UNKNOWN_KEYS_SHOWN} are named above)")
    values = dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True))
    for name, value in overrides.items():
        if name in _BY_NAME:
            problem = _check_one(name, value)
            if problem:
                problems.append(problem)
            else:
                values[name] = float(value)
    if not problems and TORQUE_CHAIN.intersection(overrides):  # the nominal device is buildable by construction
        problems += device_problems(values)
    if not problems and values["N_R"] <= values["N_S"]:
        problems.append(f"N_R = {values['N_R']:g} teeth must exceed N_S = {values['N_S']:g} teeth (ring outside sun)")
    elif not problems and (values["N_R"] - values["N_S"]) % 2:
        problems.append(
            f"N_R - N_S = {values['N_R'] - values['N_S']:g} teeth must be even: the planet has (N_R - N_S)/2 teeth"
        )
    if problems:
        raise ParameterError(problems)
    return values


def given_once(pairs, option: str = "--set") -> dict[str, float]:
    """NAME=VALUE pairs as given (``--set`` on the command line) as a dict, refusing a name given more than once:
    the later value would silently win."""
    values: dict[str, list[float]] = {}
    for name, value in pairs:
        values.setdefault(name, []).append(value)
    twice = {name: given for name, given in values.items() if len(given) > 1}
    if twice:
        listed = "; ".join(", ".join(f"{option} {name}={v:g}" for v in given) for name, given in twice.items())
        raise InputError(f"{listed}: {', '.join(twice)} given more than once; give each once")
    return {name: given[0] for name, given in values.items()}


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

"""The errors that bad input causes. The command line answers these (and only these) with one line naming the
input and exit status 2; every other exception is a bug of ours and exits 1.

``InputError`` derives from ``ValueError`` and its two refinements from ``FileNotFoundError`` and
``FloatingPointError`` as well, so a caller that catches the built-in kind still catches them.
"""

from __future__ import annotations

import math
from pathlib import Path


class InputError(ValueError):
    """A value, file or setting given to the project is outside what it accepts; the message names it."""


class MissingInputError(InputError, FileNotFoundError):
    """A file or folder the input names does not exist or cannot be read."""


class DivergedError(InputError, FloatingPointError):
    """A simulation that the given inputs make diverge (a step too long, a building too stiff, ...)."""


def read_input(path: Path, what: str, binary: bool = False) -> str | bytes:
    """The contents of a file the user named, or an ``InputError`` naming ``what`` and why it cannot be read."""
    path = Path(path)
    try:
        return path.read_bytes() if binary else path.read_text()
    except FileNotFoundError:
        raise MissingInputError(f"{what} {path} does not exist") from None
    except UnicodeDecodeError as err:
        raise InputError(f"{what} {path}: not text ({err.reason} at byte {err.start})") from None
    except OSError as err:
        raise MissingInputError(f"{what} {path}: cannot be read ({err.strerror or err})") from None


def check_in_range(named: str, value: float, low: float, high: float, unit: str = "", closed_low: bool = False) -> None:
    """Refuse ``value`` outside (low, high] (or [low, high]), naming it as given: ``named`` is '--name', or a
    template with {} for the value ('FILE: [section] key = {}')."""
    above_low = value >= low if closed_low else value > low
    if not (math.isfinite(value) and above_low and value <= high):
        bracket = "[" if closed_low else "("
        shown = named.format(f"{value:g}") if "{}" in named else f"{named} {value:g}"
        raise InputError(f"{shown}: allowed {bracket}{low:g}, {high:g}]{unit}")

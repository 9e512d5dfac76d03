"""The errors that bad input causes. The command line answers these (and only these) with one line naming the
input and exit status 2; every other exception is a bug of ours and exits 1.

``InputError`` derives from ``ValueError`` and its two refinements from ``FileNotFoundError`` and
``FloatingPointError`` as well, so a caller that catches the built-in kind still catches them.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

# A path's longest name (one component) and whole length, in bytes, where the file system cannot say (Linux's).
NAME_MAX_BYTES = 255
PATH_MAX_BYTES = 4096
# Room kept below PATH_MAX for what a command writes inside its output folder (report/figures/NAME.png, ...).
INSIDE_ROOM_BYTES = 256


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


def number(value) -> str:
    """A number for a message, as exact as it was given: ``:g`` where that is the same number (3, 0.05, 1e+06),
    else the shortest text that is (3.0000001, not the 3 that ``:g`` makes of it and that would seem allowed)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return repr(value)
    text = f"{value:g}"
    return text if float(text) == value or not math.isfinite(value) else repr(value)


def _name_max(path: Path) -> int:
    """NAME_MAX of the file system holding ``path``'s nearest existing folder."""
    for folder in (path, *path.parents):
        try:
            if folder.is_dir():
                return int(os.pathconf(folder, "PC_NAME_MAX"))
        except (OSError, ValueError):
            continue
    return NAME_MAX_BYTES


def check_path_text(text: str, named: str, room: int = 0) -> Path:
    """``text`` as a path we may create and name in messages, or an ``InputError`` beginning with ``named`` (the
    option as typed): its bytes UTF-8 (a name that cannot be printed or written into a report is refused before
    the work, not after it), each name at most the file system's NAME_MAX less ``room`` bytes (what a file
    written aside and renamed adds to its name), the whole short enough for the files made inside it."""
    try:
        str(text).encode("utf-8")
    except UnicodeEncodeError as err:
        raw = os.fsencode(text)
        at = len(os.fsencode(text[: err.start]))
        printable = os.fsencode(named).decode("utf-8", "backslashreplace")  # the bytes as typed, escaped
        raise InputError(
            f"{printable}: not UTF-8 (byte 0x{raw[at]:02x}, byte {at + 1} of the path); give the folder or file a "
            "name in UTF-8"
        ) from None
    path = Path(text)
    limit = _name_max(path.parent if path.parent != path else path) - room
    for part in path.parts:
        size = len(part.encode("utf-8"))
        if size > limit:
            extra = f" (the {room} bytes of a file written aside are kept free)" if room else ""
            raise InputError(
                f"{named}: the name {part[:24]}... is {size} bytes long; at most {limit} bytes{extra}: give a "
                "shorter name"
            )
    whole = len(os.fsencode(os.path.abspath(text)))
    if whole > PATH_MAX_BYTES - INSIDE_ROOM_BYTES:
        raise InputError(
            f"{named}: the path is {whole} bytes long from / ; at most {PATH_MAX_BYTES - INSIDE_ROOM_BYTES} bytes "
            "(room is kept for the files inside it): give a shorter path"
        )
    return path


def check_in_range(named: str, value: float, low: float, high: float, unit: str = "", closed_low: bool = False) -> None:
    """Refuse ``value`` outside (low, high] (or [low, high]), naming it as given: ``named`` is '--name', or a
    template with {} for the value ('FILE: [section] key = {}'). The value and the bounds are shown exactly
    (:func:`number`): a value just past a bound is not shown as the bound."""
    above_low = value >= low if closed_low else value > low
    if not (math.isfinite(value) and above_low and value <= high):
        bracket = "[" if closed_low else "("
        shown = named.format(number(value)) if "{}" in named else f"{named} {number(value)}"
        closing = ")" if math.isinf(high) else "]"
        raise InputError(f"{shown}: allowed {bracket}{number(low)}, {number(high)}{closing}{unit}")


# A JSON value's kinds as ``read_json`` checks them: a number is never a bool, though Python's bool is an int.
NUMBER = "a number"
KINDS = {
    NUMBER: lambda v: isinstance(v, int | float) and not isinstance(v, bool),
    "a whole number": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "a string": lambda v: isinstance(v, str),
    "true or false": lambda v: isinstance(v, bool),
    "a list": lambda v: isinstance(v, list),
    "an object": lambda v: isinstance(v, dict),
}


class JsonFacts(dict):
    """A JSON object read from one of our files by ``read_json``: a key it lacks is bad input naming the file and
    the key (``InputError``), never a ``KeyError`` of ours; ``get`` and ``in`` are a dict's."""

    def __init__(self, pairs, origin: str = "", remedy: str = ""):
        super().__init__(pairs)
        self.origin, self.remedy = origin, remedy

    def __missing__(self, key):
        raise InputError(f"{self.origin}: no {key!r} in it (a file of another version, or edited); {self.remedy}")


def read_json(path: Path, what: str, remedy: str, keys: dict[str, str] | None = None) -> JsonFacts:
    """The JSON object in ``path``, one of the files the project writes (facts, an identity) read back as input:
    missing, unreadable, not JSON, not an object, or a key of ``keys`` (name -> a kind of ``KINDS``, or a kind
    followed by " or null") absent or of another kind is an ``InputError`` naming ``what`` and the file, what is
    wrong, and ``remedy`` (the command that writes it again or starts afresh). Every object in it is a
    ``JsonFacts``, so a key read later that it lacks is refused the same way."""
    path = Path(path)
    where = f"{what} {path}"
    if path.is_dir():
        raise InputError(f"{where}: is a folder, not a file; {remedy}")
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise MissingInputError(f"{where} does not exist; {remedy}") from None
    except OSError as err:
        raise InputError(f"{where}: cannot be read ({err.strerror or err}); {remedy}") from None
    origin = where

    def hook(pairs):
        return JsonFacts(pairs, origin, remedy)

    try:
        data = json.loads(text, object_pairs_hook=hook)
    except UnicodeDecodeError as err:
        raise InputError(f"{where}: not text ({err.reason} at byte {err.start}); {remedy}") from None
    except ValueError as err:  # json's own message says where the text stops being JSON
        problem = "empty" if not text.strip() else f"not JSON ({err})"
        raise InputError(f"{where}: {problem}; {remedy}") from None
    except RecursionError:
        raise InputError(f"{where}: nested too deeply to read (not JSON this project writes); {remedy}") from None
    if not isinstance(data, dict):
        raise InputError(f"{where}: not a JSON object (it holds {type(data).__name__}); {remedy}")
    problems = kind_problems(data, keys or {})
    if problems:
        raise InputError(f"{where}: {'; '.join(problems)}; {remedy}")
    return data


def kind_problems(data: dict, keys: dict[str, str], within: str = "") -> list[str]:
    """What is wrong with ``data``'s ``keys`` (name -> a kind of ``KINDS``, optionally "... or null"): each key
    absent or of another kind, named (``within``: the object's own name, for a nested one)."""
    problems = []
    for key, kind in keys.items():
        name = f"{within}{key}"
        nullable = kind.endswith(" or null")
        base = kind.removesuffix(" or null")
        if key not in data:
            problems.append(f"no {name!r} in it")
        elif not ((nullable and data[key] is None) or KINDS[base](data[key])):
            shown = json.dumps(data[key])
            shown = shown if len(shown) <= 40 else shown[:37] + "..."
            problems.append(f"{name!r} is {shown}, not {kind}")
    return problems

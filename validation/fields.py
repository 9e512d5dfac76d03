"""Declared config fields: the one form every key of every config table takes (a parameter file's, a study's, a
design's), and the one routine that checks a table against its fields.

A field is a parameter-table row (name, unit, range, default, description, source) with a ``kind``: ``number``
(integer or not), ``flag``, ``choice`` (one of named words), ``text``, ``numbers`` and ``choices`` (non-empty lists,
no entry twice) and ``table`` (a sub-table checked by its own fields). :func:`check_table` answers every unknown key
and every refused value of a table at once, each refusal in the same words (:func:`field_problem`), and the
manual's config reference is written from the same rows, so the page and the checker cannot disagree.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

# A table's unknown keys named one by one up to this many, then counted: a file of 300,000 stray keys is refused
# in a screenful, not in 57 MB.
UNKNOWN_KEYS_SHOWN = 20
# The most entries of a list a message shows in full.
LONGEST_SHOWN = 12
KINDS = ("number", "flag", "choice", "text", "numbers", "choices", "table")
# How each reason of a refused value reads after the value: a number's unit belongs after the number.
UNIT_REASONS = ("out of range", "not a whole number")


def is_number(value) -> bool:
    """A real number (int or float, NumPy's too), and not a boolean: Python's bool is an int, TOML's true is 1."""
    return not isinstance(value, bool | np.bool_) and isinstance(value, int | float | np.integer | np.floating)


def shown(value) -> str:
    """A value as a file wrote it, for a message: TOML's true and false, not Python's True and False."""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, list | tuple) and len(value) > LONGEST_SHOWN:
        # A long list's ends and its length: a refusal stays a line, whatever the file holds.
        ends = [shown(v) for v in value[:3]] + ["...", shown(value[-1])]
        left, right = ("[", "]") if isinstance(value, list) else ("(", ")")
        return f"{left}{', '.join(ends)}{right} ({len(value):,} entries)"
    if isinstance(value, list):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    if isinstance(value, tuple):
        return "(" + ", ".join(shown(v) for v in value) + ("," if len(value) == 1 else "") + ")"
    return repr(value)


def field(
    name: str,
    lower: float,
    upper: float,
    unit: str,
    description: str,
    source: str,
    *,
    default: float | None = None,
    lower_open: bool = True,
    upper_open: bool = False,
    integer: bool = False,
) -> dict:
    """A number of a config table declared as a parameter-table row (name, unit, range, default, description,
    source): checked by :func:`check_table` and listed in the manual's config reference."""
    return {
        "name": name,
        "kind": "number",
        "value": default,
        "unit": unit,
        "lower": lower,
        "upper": upper,
        "lower_open": lower_open,
        "upper_open": upper_open,
        "integer": integer,
        "description": description,
        "source": source,
    }


def numbers(
    name: str,
    lower: float,
    upper: float,
    unit: str,
    description: str,
    source: str,
    *,
    default: Sequence[float] | None,
    lower_open: bool = True,
    integer: bool = False,
    most: int | None = None,
    distinct: bool = True,
) -> dict:
    """A non-empty list of numbers, each in the range, none given twice (it would run the same work twice; with
    ``distinct`` False the table checks that itself), at most ``most`` of them."""
    row = field(name, lower, upper, unit, description, source, lower_open=lower_open, integer=integer)
    value = None if default is None else list(default)
    return {**row, "kind": "numbers", "value": value, "most": most, "distinct": distinct}


def _named(kind: str, name: str, description: str, source: str, default, **extra) -> dict:
    return {
        "name": name,
        "kind": kind,
        "value": default,
        "unit": "",
        "integer": False,
        "description": description,
        "source": source,
        **extra,
    }


def flag(name: str, description: str, source: str, *, default: bool) -> dict:
    """true or false."""
    return _named("flag", name, description, source, default)


def choice(name: str, words: Sequence[str], description: str, source: str, *, default: str | None = None) -> dict:
    """One of ``words``."""
    return _named("choice", name, description, source, default, words=tuple(words))


def choices(
    name: str,
    words: Sequence[str] | None,
    description: str,
    source: str,
    *,
    default: Sequence[str],
    check: Callable[[str], str | None] | None = None,
    distinct: bool = True,
) -> dict:
    """A non-empty list of entries, none twice (``distinct`` False: the table checks that itself, as when two
    spellings name one entry): each one of ``words``, or (``words`` None) a string ``check`` accepts (it answers
    why not, or None)."""
    words = None if words is None else tuple(words)
    return _named("choices", name, description, source, list(default), words=words, check=check, distinct=distinct)


def text(name: str, description: str, source: str, *, default: str | None = None, forbidden: str = "") -> dict:
    """A non-empty string, holding none of the characters ``forbidden`` (a name that joins others with '/')."""
    return _named("text", name, description, source, default, forbidden=forbidden)


def table(name: str, description: str, source: str) -> dict:
    """A sub-table (``key = { ... }`` or ``[parent.key]``), checked by its own fields."""
    return _named("table", name, description, source, None)


def kind_of(row: Mapping) -> str:
    # The generated parameter table's rows carry no kind: they are numbers.
    return row.get("kind", "number")


def _quoted(words) -> str:
    return ", ".join(map(repr, words))


def allowed_range(row: Mapping) -> str:
    """What a row allows, as the manual's table and a refusal say it."""
    kind = kind_of(row)
    if kind == "flag":
        return "true or false"
    if kind == "choice":
        return f"one of {_quoted(row['words'])}"
    if kind == "text":
        forbidden = f" without {_quoted(row['forbidden'])}" if row["forbidden"] else ""
        return f"a non-empty string{forbidden}"
    if kind == "table":
        return "a table"
    if kind == "choices":
        each = f"of {_quoted(row['words'])}" if row["words"] else "of strings"
        return f"a non-empty list {each}{', none twice' if row['distinct'] else ''}"
    lower, upper = row["lower"], row["upper"]
    left = "(" if row["lower_open"] or math.isinf(lower) else "["
    right = ")" if math.isinf(upper) or row.get("upper_open") else "]"
    interval = f"{left}{_bound(lower, row['integer'])}, {_bound(upper, row['integer'])}{right}"
    if kind == "numbers":
        each = "integers" if row["integer"] else "numbers"
        most = f", at most {row['most']}" if row.get("most") else ""
        return f"a non-empty list of {each} in {interval}{', none twice' if row['distinct'] else ''}{most}"
    return f"{'an integer in ' if row['integer'] else ''}{interval}"


def _bound(value: float, integer: bool) -> str:
    # A whole-number bound exactly (a seed's 4294967295, not 4.29497e+09).
    return str(int(value)) if integer and math.isfinite(value) else f"{value:g}"


def allowed(row: Mapping) -> str:
    """'allowed <range> <unit> (<description>)': what a refusal of a value of this row says is allowed."""
    unit = f" {row['unit']}" if row["unit"] else ""
    description = f" ({row['description']})" if row["description"] else ""
    return f"allowed {allowed_range(row)}{unit}{description}"


def _number_problem(row: Mapping, value) -> str | None:
    if not is_number(value):
        return "not a number"
    if not math.isfinite(value):
        return "not finite"
    if row["integer"] and float(value) != round(float(value)):
        return "not a whole number"
    below = value <= row["lower"] if row["lower_open"] else value < row["lower"]
    above = value >= row["upper"] if row.get("upper_open") else value > row["upper"]
    if below or above:
        return "out of range"
    return None


def _list_problem(row: Mapping, value, each: Callable) -> str | None:
    if not isinstance(value, list | tuple) or not value:
        return "not a non-empty list"
    refused = [f"{shown(entry)} {reason}" for entry in value if (reason := each(entry))]
    if refused:  # every refused entry, so the file is mended at once (a long list's first few)
        more = f"; and {len(refused) - 3:,} more" if len(refused) > 3 else ""
        return "; ".join(refused[:3]) + more
    if row["distinct"]:
        # 1 and 1.0 are one number twice
        keys = [float(entry) if is_number(entry) else entry for entry in value]
        twice = [shown(value[n]) for n, key in enumerate(keys) if keys.index(key) < n]
        if twice:
            return f"{', '.join(dict.fromkeys(twice))} given twice"
    if row.get("most") and len(value) > row["most"]:
        return f"{len(value):,} entries, more than {row['most']}"
    return None


def _word_problem(row: Mapping, value) -> str | None:
    if not isinstance(value, str):
        return "not a string"
    if row["words"] is not None and value not in row["words"]:
        return "not a choice"
    return row["check"](value) if row.get("check") else None


def value_problem(row: Mapping, value) -> str | None:
    """Why ``value`` cannot stand for the field ``row`` ('not a number', 'not finite', 'not a whole number', 'out
    of range', and each kind's own), or None."""
    kind = kind_of(row)
    if kind == "number":
        return _number_problem(row, value)
    if kind == "numbers":
        return _list_problem(row, value, lambda entry: _number_problem(row, entry))
    if kind == "flag":
        return None if isinstance(value, bool) else "not true or false"
    if kind == "choice":
        return None if isinstance(value, str) and value in row["words"] else "not a choice"
    if kind == "choices":
        return _list_problem(row, value, lambda entry: _word_problem(row, entry))
    if kind == "text":
        if not (isinstance(value, str) and value.strip()):
            return "not a non-empty string"
        return "holds a character not allowed" if set(value) & set(row["forbidden"]) else None
    return None if isinstance(value, dict) else "not a table"


def field_problem(where: str, key: str, value, row: Mapping) -> str | None:
    """'<where> <key> = <value> <unit>: <reason>; allowed ...' for a value its row refuses, else None."""
    reason = value_problem(row, value)
    if reason is None:
        return None
    unit = f" {row['unit']}" if row["unit"] and reason in UNIT_REASONS else ""
    return f"{where} {key} = {shown(value)}{unit}: {reason}; {allowed(row)}"


def checked_value(row: Mapping, value):
    """A value its row accepts, as the program uses it: a float (an int where whole), a list of them, or as given."""
    kind = kind_of(row)
    if kind == "number":
        # The parameter table's whole numbers (gear teeth) stay floats: they join a float vector.
        return int(value) if row["integer"] and "kind" in row else float(value)
    if kind == "numbers":
        return [int(v) if row["integer"] else float(v) for v in value]
    if kind == "choices":
        return list(value)
    return value


def check_table(where: str, values: Mapping, rows, problems: list[str], *, defaults: bool = False) -> dict:
    """The values of a table whose keys are declared rows, each checked against its row; every unknown key and
    refused value is added to ``problems``, so a file's problems are reported at once. With ``defaults``, a key
    not given or refused takes its row's default (so what follows can go on checking the rest of the file)."""
    known = {row["name"]: row for row in rows}
    checked = {}
    problems += unknown_keys(where, values, known)
    for key, value in values.items():
        if key not in known:
            continue
        if problem := field_problem(where, key, value, known[key]):
            problems.append(problem)
        else:
            checked[key] = checked_value(known[key], value)
    if defaults:
        fallback = {name: row["value"] for name, row in known.items() if row["value"] is not None}
        checked = {**fallback, **checked}
    return checked


def unknown_key(where: str, key: str, known) -> str:
    """'<where> <key>: unknown key; did you mean ...?' with the nearest known keys (else all of them)."""
    known = list(known)
    close = difflib.get_close_matches(key, known, n=3)
    hint = f"; did you mean {' or '.join(close)}?" if close else f"; known keys: {', '.join(known)}"
    return f"{where} {key}: unknown key{hint}"


def unknown_keys(where: str, keys, known) -> list[str]:
    """The refusals of the keys of ``keys`` not in ``known``, in their order: :func:`unknown_key`'s line for each
    of the first ``UNKNOWN_KEYS_SHOWN``, then one line counting the rest ('... and 299,980 more unknown keys')."""
    known = list(known)
    members = set(known)
    unknown = [key for key in keys if key not in members]
    lines = [unknown_key(where, key, known) for key in unknown[:UNKNOWN_KEYS_SHOWN]]
    if (rest := len(unknown) - UNKNOWN_KEYS_SHOWN) > 0:
        lines.append(f"{where} ... and {rest:,} more unknown keys (the first {UNKNOWN_KEYS_SHOWN} are named above)")
    return lines


def key_names(rows) -> tuple[str, ...]:
    """The keys a table of these rows holds, in their declared order."""
    return tuple(row["name"] for row in rows)

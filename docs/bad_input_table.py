"""The manual's table of bad inputs, written from the catalogue the tests run (tests/cli/bad_input_cases.toml).

The catalogue is read as data, so the manual imports nothing of the tests; tests/cli/test_bad_input_catalogue.py
fails on a case that no test runs, so each row is a case a test checks."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

CATALOGUE = Path(__file__).resolve().parents[1] / "tests" / "cli" / "bad_input_cases.toml"
# The placeholders of a case's words, as the table shows them: the run's own paths and values.
SHOWN = {"file": "F", "record": "F", "out": "OUT", "records": "DIR", "tmp": "TMP", "url": "URL", "name": "NAME",
         "size": "N", "announced": "M", "sha256": "H", "wrong_sha256": "H2"}  # fmt: skip


class _Shown(dict):
    def __missing__(self, key):
        return key.upper()


def _code(text: str) -> str:
    """``text`` as a Markdown code span that holds its backticks, and its pipes escaped for the table."""
    fence = "`" * (max((len(run) for run in re.findall(r"`+", text)), default=0) + 1)
    pad = " " if "`" in text else ""
    return f"{fence}{pad}{text.replace('|', chr(92) + '|')}{pad}{fence}"


def _words(case: dict) -> str:
    message = case["message"]
    pieces = [message] if isinstance(message, str) else message
    shown = " ... ".join(_code(piece.format_map(_Shown(SHOWN))) for piece in pieces) or "accepted"
    return f"{shown}; {case['note']}" if case.get("note") else shown


def cases(path: Path = CATALOGUE) -> list[dict]:
    return tomllib.loads(path.read_text())["case"]


def bad_input_markdown(path: Path = CATALOGUE) -> str:
    """The table: a row a case, in the catalogue's order, with the case's id (its pytest id: ``pytest -k ID``)."""
    rows = ["| input | command | exit | message | case |", "|---|---|---|---|---|"]
    for case in cases(path):
        cells = (case["input"], f"`{case['command']}`", str(case["exit"]), _words(case), f"`{case['id']}`")
        rows.append("| " + " | ".join(cell.replace("\n", " ") for cell in cells) + " |")
    return "\n".join(rows) + "\n"

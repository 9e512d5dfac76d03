"""The manual's config reference, written from the declared fields themselves: each table a file may hold, every
key with its unit, allowed range, default, meaning and source, and the words the checker answers a value past its
range with (found by asking the checker, so the page cannot say other than the program does)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import pandas as pd

from mrptmd.generated import parameters as table
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.identification import IDENTIFIED_FIELDS
from mrptmd.validation.building.similitude import SIMILITUDE_FIELDS
from mrptmd.validation.parameters import allowed_range, field_problem
from mrptmd.validation.studies.parameter_files import CONTROLLER_ROWS, LAW_DEFAULTS

COLUMNS = ("key", "unit", "allowed", "default", "meaning", "source", "a value refused")


@dataclass(frozen=True)
class ReferenceTable:
    """One table of a config file: its name, the files that take it, and its keys (columns ``COLUMNS``)."""

    name: str
    taken_by: str
    keys: pd.DataFrame

    def to_markdown(self) -> str:
        header = "| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS) + "\n"
        rows = "".join(
            "| " + " | ".join(_cell(row[column]) for column in COLUMNS) + " |\n" for _, row in self.keys.iterrows()
        )
        return f"## {self.name}\n\n{self.taken_by}\n\n{header}{rows}"


def _cell(value) -> str:
    text = "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value)
    return text.replace("|", "\\|") if text.startswith("`") else text.replace("|", "\\|").replace("*", "\\*")


def refused_value(row: Mapping) -> float:
    """A value just past a declared row's range: past its upper bound when it has one, else at or below its lower."""
    upper, lower = row["upper"], row["lower"]
    if math.isfinite(upper):
        return upper * 2 if upper > 0 else upper + 1
    return lower if row["lower_open"] else lower - 1


def _declared(name: str, rows, where: str) -> pd.DataFrame:
    records = []
    for row in rows:
        value = refused_value(row)
        records.append(
            {
                "key": f"`{row['name']}`",
                "unit": row["unit"],
                "allowed": allowed_range(row),
                "default": "" if row["value"] is None else f"{row['value']:g}",
                "meaning": row["description"],
                "source": row["source"],
                "a value refused": f"`{field_problem(where, row['name'], value, row)}`",
            }
        )
    return pd.DataFrame(records, columns=COLUMNS)


def _controller() -> pd.DataFrame:
    defaults = {**asdict(StftController()), **LAW_DEFAULTS}
    records = []
    for key, (description, kind, unit, allowed_text, source) in CONTROLLER_ROWS.items():
        default = defaults.get(key)
        records.append(
            {
                "key": f"`{key}`",
                "unit": unit,
                "allowed": allowed_text if kind in ("number", "pair") else "one of " + ", ".join(kind),
                "default": "" if default is None else str(default),
                "meaning": description,
                "source": source,
                "a value refused": "",
            }
        )
    return pd.DataFrame(records, columns=COLUMNS)


def config_reference() -> list[ReferenceTable]:
    """Every declared config table, in the order a parameter file holds them, then the building a study or a
    design identifies."""
    files = "`F` is the file as given."
    return [
        ReferenceTable(
            "`[device]`",
            f"A parameter file's device (`--params F`: validate, seismic; a design's chosen.toml). {files}",
            _declared("[device]", table.PARAMETER_TABLE, "F: [device]"),
        ),
        ReferenceTable(
            "`[building]`",
            "A parameter file's scale building (seismic only; unset storeys are identified from the device).",
            _declared("[building]", table.BUILDING_PARAMETER_TABLE, "F: [building]"),
        ),
        ReferenceTable(
            "`[controller]`",
            "A parameter file's STFT controller and current law (seismic --mode semi_active). Its checks are the "
            "controller's own (a window no shorter than its hop, a band within the record's Nyquist frequency).",
            _controller(),
        ),
        ReferenceTable(
            "`[similitude]`",
            "A parameter file's similitude between the record and the scale model (seismic only).",
            _declared("[similitude]", SIMILITUDE_FIELDS, "F: [similitude]"),
        ),
        ReferenceTable(
            "`[building]` of a study or a design",
            "The building identified from its first mode: a study's [building] (with `amplitude_factor` as in "
            "[similitude]) and its variants', a design's [building] and [[scenarios]].",
            _declared("[building]", IDENTIFIED_FIELDS, "F: [building]"),
        ),
    ]


def config_reference_markdown() -> str:
    """The config reference as the manual's page."""
    intro = (
        "# Config reference\n\n"
        "Every key of the declared config tables, written from the declarations the checker uses (this page is "
        "generated when the manual is built). The last column is what the checker answers a value past the range "
        "with; a file's problems are reported all at once, one line each, with exit status 2. The keys of a study "
        "file and of a design file beyond these are on the [studies](../studies.md) and [design](../design.md) "
        "pages.\n\n"
    )
    return intro + "\n".join(reference.to_markdown() for reference in config_reference())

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
from mrptmd.validation.design.schema import (
    BASELINE_FIELDS,
    DESIGN_FIELDS,
    LEVEL_FIELDS,
    MOTION_FIELDS,
    RECORDS_FIELDS,
    SCENARIO_FIELDS,
)
from mrptmd.validation.ensemble.config import FAMILY_FIELDS, STUDY_FIELDS, VARIANT_FIELDS
from mrptmd.validation.fields import allowed_range, field_problem, is_number, kind_of, shown
from mrptmd.validation.studies.parameter_files import CONTROLLER_ROWS, FORM_FIELDS, LAW_DEFAULTS

COLUMNS = ("key", "unit", "allowed", "default", "meaning", "source", "a value refused")


@dataclass(frozen=True)
class ReferenceTable:
    """One table of a config file: its name, the files that take it, and its keys (columns ``COLUMNS``)."""

    name: str
    taken_by: str
    keys: pd.DataFrame
    rows: tuple = ()  # the declared fields the keys are written from (none for a table checked by its own code)

    def to_markdown(self) -> str:
        header = "| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS) + "\n"
        rows = "".join(
            "| " + " | ".join(_cell(row[column]) for column in COLUMNS) + " |\n" for _, row in self.keys.iterrows()
        )
        return f"## {self.name}\n\n{self.taken_by}\n\n{header}{rows}"


def _cell(value) -> str:
    text = "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value)
    return text.replace("|", "\\|") if text.startswith("`") else text.replace("|", "\\|").replace("*", "\\*")


def refused_value(row: Mapping):
    """A value the row refuses: a number just past its range (past its upper bound when it has one, else at or
    below its lower), a word not among its words, an empty name, a table that is not one."""
    kind = kind_of(row)
    if kind in ("number", "numbers"):
        upper, lower = row["upper"], row["lower"]
        if math.isfinite(upper):
            value = upper * 2 if upper > 0 else upper + 1
        else:
            value = lower if row["lower_open"] else lower - 1
        if row["integer"]:
            value = int(value)
        return value if kind == "number" else [value]
    return {"flag": "yes", "choice": "other", "choices": ["other"], "text": "", "table": 1}[kind]


def _default(row: Mapping) -> str:
    value = row["value"]
    if value is None:
        return ""
    return f"{value:g}" if is_number(value) else shown(value)


def _declared(rows, where: str) -> pd.DataFrame:
    records = []
    for row in rows:
        records.append(
            {
                "key": f"`{row['name']}`",
                "unit": row["unit"],
                "allowed": allowed_range(row),
                "default": _default(row),
                "meaning": row["description"],
                "source": row["source"],
                "a value refused": f"`{field_problem(where, row['name'], refused_value(row), row)}`",
            }
        )
    return pd.DataFrame(records, columns=COLUMNS)


def _fields(rows, where: str) -> tuple[pd.DataFrame, tuple]:
    """A table's keys written from its declared rows, and the rows."""
    return _declared(rows, where), tuple(rows)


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
            *_fields(table.PARAMETER_TABLE, "F: [device]"),
        ),
        ReferenceTable(
            "`[building]`",
            "A parameter file's scale building (seismic only; unset storeys are identified from the device).",
            *_fields(table.BUILDING_PARAMETER_TABLE, "F: [building]"),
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
            *_fields(SIMILITUDE_FIELDS, "F: [similitude]"),
        ),
        ReferenceTable(
            "`[form]`",
            "A parameter file's damper-spring law when it is not the published element (seismic; identify writes it "
            "for a play, creep or carrier compliance): `name` and that form's own constants only.",
            *_fields(FORM_FIELDS, "F: [form]"),
        ),
        ReferenceTable(
            "`[building]` of a study or a design",
            "The building identified from its first mode: a study's [building] (with `amplitude_factor` as in "
            "[similitude]) and its variants', a design's [building] and [[scenarios]].",
            *_fields(IDENTIFIED_FIELDS, "F: [building]"),
        ),
        ReferenceTable(
            "`[study]`", "A study file's settings (`mrptmd study F`).", *_fields(STUDY_FIELDS, "F: [study]")
        ),
        ReferenceTable(
            "`[[families]]` of a study",
            "A family of synthetic motions, one table each.",
            *_fields(FAMILY_FIELDS, "F: [[families]] #1"),
        ),
        ReferenceTable(
            "`[[variants]]` of a study",
            "A device, form or building run beside the others, one table each.",
            *_fields(VARIANT_FIELDS, "F: [[variants]] #1"),
        ),
        ReferenceTable(
            "`[design]`",
            "A design file's search (`mrptmd design F`). Across keys: seed or seeds, not both; `choose` is 'knee' or "
            "an objective; a stopping rule the file sets must be able to hold within the generations.",
            *_fields(DESIGN_FIELDS, "F: [design]"),
        ),
        ReferenceTable(
            "`[baseline]` of a design",
            "The passive pendulum TMD of the chosen design's mass that the design is judged against.",
            *_fields(BASELINE_FIELDS, "F: [baseline]"),
        ),
        ReferenceTable(
            "`[[motions]]` of a design",
            "A family of synthetic motions, split by seed into design and held-out motions, one table per site.",
            *_fields(MOTION_FIELDS, "F: [[motions]] #1"),
        ),
        ReferenceTable(
            "`[records]` of a design",
            "A folder of record files joining one set.",
            *_fields(RECORDS_FIELDS, "F: [records]"),
        ),
        ReferenceTable(
            "`[levels]` of a design",
            "Each level is `name = factor` or `name = { factor = F, weight = W }` (a name without '/').",
            *_fields(LEVEL_FIELDS, "F: [levels] service"),
        ),
        ReferenceTable(
            "`[[scenarios]]` of a design",
            "A building beside the nominal one: the nominal one scaled (f_1_factor, zeta_factor), identified "
            "(the `[building]` keys) or validate's calibrated one (facts); one of the three.",
            *_fields(SCENARIO_FIELDS, "F: [[scenarios]] #1"),
        ),
    ]


def config_reference_markdown() -> str:
    """The config reference as the manual's page."""
    intro = (
        "# Config reference\n\n"
        "Every key of the declared config tables, written from the declarations the checker uses (this page is "
        "generated when the manual is built). The last column is what the checker answers a value past the range "
        "with; a file's problems are reported all at once, one line each, with exit status 2. How the keys of a "
        "study file and a design file work together is on the [studies](../studies.md) and [design](../design.md) "
        "pages; a design's `[variables]`, `[gears]` and `[constraints]` are described there.\n\n"
    )
    return intro + "\n".join(reference.to_markdown() for reference in config_reference())

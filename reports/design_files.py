"""What the design report reads: the files a search leaves in OUT (``validation.design.run`` lists them), each with
the columns the report uses, read once into ``DesignFiles``; a missing or unreadable one is an ``InputError``."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from mrptmd.base.errors import InputError, MissingInputError, read_json
from mrptmd.validation.result_files import DESIGN_FILES, DESIGN_OPTIONAL_FILES

# The files a finished search leaves and the columns each holds: the writer's declaration, read by the same.
FILES = DESIGN_FILES
OPTIONAL_FILES = DESIGN_OPTIONAL_FILES
# convergence.csv's count of each controller a generation asked: a column "asked <controller>" per controller its
# search compares (so not a fixed list), empty in the other search's rows.
ASKED = "asked "


@dataclass
class DesignFiles:
    """What a design search left in OUT, read."""

    out: Path
    facts: dict
    search: pd.DataFrame
    convergence: pd.DataFrame
    seeds: pd.DataFrame
    pareto: pd.DataFrame
    baseline: pd.DataFrame
    cells: pd.DataFrame
    records: pd.DataFrame
    mass_ratio: pd.DataFrame
    frequency_responses: pd.DataFrame
    frequency_peaks: pd.DataFrame
    comparators: pd.DataFrame
    detuning: pd.DataFrame
    paper_choices: pd.DataFrame
    verification: pd.DataFrame
    maps: pd.DataFrame
    chosen_toml: str | None

    @property
    def objectives(self) -> list[str]:
        return list(self.facts.get("objectives", {}))

    @property
    def chosen(self) -> dict | None:
        return self.facts.get("chosen")

    def comparator(self, system: str, set_name: str = "held_out") -> pd.Series | None:
        """comparators.csv's row of one system on one motion set, if it has one."""
        rows = self.comparators[(self.comparators["system"] == system) & (self.comparators["set"] == set_name)]
        return rows.iloc[0] if not rows.empty else None


def how_to_make(out: Path) -> str:
    return f"run `mrptmd design --config FILE --out {out}` first (the report reads the files a search writes)"


def _read_one(path: Path, columns: tuple[str, ...]):
    if path.suffix == ".json":  # every object in it a ``JsonFacts``: a key the report reads that it lacks is named
        try:
            return read_json(path, "the design search's file", how_to_make(path.parent))
        except InputError as err:
            problem = str(err).split(": ", 1)[-1]
            raise InputError(f"{path}: cannot be read as the design search's {path.name} ({problem})") from None
    try:
        if path.suffix == ".parquet":
            frame = pd.read_parquet(path)
        else:
            try:
                frame = pd.read_csv(path)
            except pd.errors.EmptyDataError:  # a table of no rows (an empty front) is written as one blank line
                return pd.DataFrame(columns=list(columns))
    except (ValueError, OSError, UnicodeDecodeError) as err:  # JSON, CSV and Parquet errors are ValueErrors
        raise InputError(f"{path}: cannot be read as the design search's {path.name} ({err})") from None
    missing = [c for c in columns if c not in frame.columns]
    if missing and len(frame):
        raise InputError(
            f"{path}: no column {', '.join(missing)}: not a file of this version of `mrptmd design` "
            f"({how_to_make(path.parent)})"
        )
    for column in missing:  # an empty table written without a header still answers for its columns
        frame[column] = pd.Series(dtype=object)
    return frame


def read_design(out: Path) -> DesignFiles:
    """OUT's files, or an ``InputError`` naming the missing or unreadable ones."""
    out = Path(out)
    if not out.is_dir():
        raise MissingInputError(f"{out}: no such folder, so no design search to report: {how_to_make(out)}")
    missing = [name for name in FILES if not (out / name).is_file()]
    if missing:
        names = ", ".join(str(out / name) for name in missing)
        raise MissingInputError(f"{names} {'is' if len(missing) == 1 else 'are'} missing: {how_to_make(out)}")
    read = {name: _read_one(out / name, columns) for name, columns in FILES.items()}
    for name, columns in OPTIONAL_FILES.items():
        path = out / name
        read[name] = _read_one(path, columns) if path.is_file() else pd.DataFrame(columns=list(columns))
    if not isinstance(read["design_facts.json"], dict):
        raise InputError(f"{out / 'design_facts.json'}: not the design search's facts (a JSON object)")
    toml_path = out / "chosen.toml"
    chosen_toml = toml_path.read_text() if toml_path.is_file() else None
    if chosen_toml is not None:
        try:
            tomllib.loads(chosen_toml)
        except tomllib.TOMLDecodeError as err:
            raise InputError(f"{toml_path}: not a parameter file ({err})") from None
    return DesignFiles(
        out,
        read["design_facts.json"],
        read["search.csv"],
        read["convergence.csv"],
        read["seeds.csv"],
        read["pareto.csv"],
        read["baseline.csv"],
        read["cells.csv"],
        read["records.csv"],
        read["mass_ratio.csv"],
        read["frequency_responses.csv"],
        read["frequency_peaks.csv"],
        read["comparators.csv"],
        read["detuning.csv"],
        read["paper_choices.csv"],
        read["verification.parquet"],
        read["maps.csv"],
        chosen_toml,
    )

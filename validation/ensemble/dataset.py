"""Parquet parts, the one store of rows that grow run by run: a study's results (``OUT/results/``) and a design's
evaluations (``OUT/evaluations/``, ``design.store``). A part is written under a temporary name and renamed, so a
reader (or a resumed run) never sees half a file; a later part's row of a key replaces an earlier one's. No
simulation here, so the report can read a study without importing the physics."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from mrptmd.base.errors import InputError, MissingInputError

PART_GLOB = "part-*.parquet"


PART_NAME = re.compile(r"part-(\d+)\.parquet")
# What a damaged part of a study's results asks for (a design's names its own: ``design.store``).
STUDY_REMEDY = "move it away (its tasks are run again), or start afresh with --fresh (empties the folder first)"


def _number(path: Path, remedy: str = STUDY_REMEDY) -> int:
    found = PART_NAME.fullmatch(path.name)
    if not found:
        raise InputError(f"{path}: not a part of ours (its name is not part-NUMBER.parquet); {remedy}")
    return int(found.group(1))


def parts(folder: Path, remedy: str = STUDY_REMEDY) -> list[Path]:
    """The part files of a folder, oldest (lowest number) first; a file of a part's pattern but not its name, or a
    folder under a part's name, is refused naming it."""
    found = sorted(Path(folder).glob(PART_GLOB), key=lambda p: _number(p, remedy))
    for path in found:
        if not path.is_file():
            raise InputError(f"{path}: is not a file, so not a part of ours; {remedy}")
    return found


def write_part(folder: Path, frame: pd.DataFrame) -> Path:
    """``frame`` as the folder's next part (one past the highest number there), under a temporary name, renamed."""
    number = max((_number(p) for p in Path(folder).glob(PART_GLOB)), default=-1) + 1
    target = Path(folder) / f"part-{number:05d}.parquet"
    staging = Path(folder) / f".part-{number:05d}.parquet.tmp"
    frame.to_parquet(staging, index=False)
    staging.rename(target)
    return target


def rewrite_part(part: Path, frame: pd.DataFrame) -> None:
    """A part replaced whole by ``frame`` (removed when it is empty), atomically."""
    if frame.empty:
        part.unlink()
        return
    staging = part.with_name(f".{part.name}.tmp")
    frame.to_parquet(staging, index=False)
    staging.replace(part)


def read_part(
    path: Path, columns: list[str] | None = None, what: str = "study results part", remedy: str = STUDY_REMEDY
) -> pd.DataFrame:
    """One part, or an ``InputError`` naming it, what is wrong and ``remedy``: a part is written atomically, so an
    unreadable one (truncated, not Parquet, without a column asked for) was damaged or put there by something
    else."""
    import pyarrow.parquet as pq

    try:
        names = pq.read_schema(path).names
        missing = [c for c in columns or () if c not in names]
        frame = None if missing else pd.read_parquet(path, columns=columns)
    # Anything Arrow raises on a file's bytes is the file's matter (its errors are OSErrors, ValueErrors, TypeErrors
    # and NotImplementedErrors); so is a file too large to hold.
    except (OSError, ValueError, KeyError, IndexError, TypeError, NotImplementedError, MemoryError) as err:
        text = str(err).split("\n")[0]
        raise InputError(f"{what} {path}: unreadable ({type(err).__name__}: {text[:200]}); {remedy}") from None
    if missing:
        raise InputError(f"{what} {path}: no column {', '.join(missing)}; {remedy}")
    return frame


def latest_rows(frames: list[pd.DataFrame], key: str) -> pd.DataFrame:
    """The rows of each ``key`` from the newest part that holds it: a task run again (``--retry-failed``) replaces
    its earlier rows, so a failure fixed since is not counted."""
    frame = pd.concat([f.assign(_part=k) for k, f in enumerate(frames)], ignore_index=True)
    newest = frame.groupby(key)["_part"].transform("max")
    return frame[frame["_part"] == newest].drop(columns="_part").reset_index(drop=True)


def finished_ids(results: Path, include_failed: bool = True) -> set[str]:
    """The tasks a study's results hold (the failed ones too unless told otherwise)."""
    found = parts(results)
    if not found:
        return set()
    frame = latest_rows([read_part(p, columns=["task_id", "status"]) for p in found], "task_id")
    if not include_failed:
        frame = frame[frame["status"] == "ok"]
    return set(frame["task_id"])


def read_results(out: Path) -> pd.DataFrame:
    """A study's results: every task's rows from the newest part that holds it."""
    found = parts(Path(out) / "results")
    if not found:
        raise MissingInputError(f"no study results in {Path(out) / 'results'}: run the study first")
    return latest_rows([read_part(p) for p in found], "task_id")

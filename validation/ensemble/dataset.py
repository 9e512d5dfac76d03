"""A study's dataset as files: the Parquet parts under ``OUT/results/`` read back (no simulation here, so the
report can read a study without importing the physics)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from mrptmd.base.errors import InputError, MissingInputError


def parts(results: Path) -> list[Path]:
    """The part files of a results folder, oldest (lowest number) first."""
    return sorted(Path(results).glob("part-*.parquet"), key=lambda p: int(p.stem.split("-")[1]))


def _latest(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """The rows of each task from the newest part that holds it: a task run again (``--retry-failed``) replaces
    its earlier rows, so a failure fixed since is not counted."""
    frame = pd.concat([f.assign(_part=k) for k, f in enumerate(frames)], ignore_index=True)
    newest = frame.groupby("task_id")["_part"].transform("max")
    return frame[frame["_part"] == newest].drop(columns="_part").reset_index(drop=True)


def finished_ids(results: Path, include_failed: bool = True) -> set[str]:
    found = parts(results)
    if not found:
        return set()
    frame = _latest([_read_part(p, columns=["task_id", "status"]) for p in found])
    if not include_failed:
        frame = frame[frame["status"] == "ok"]
    return set(frame["task_id"])


def read_results(out: Path) -> pd.DataFrame:
    found = parts(Path(out) / "results")
    if not found:
        raise MissingInputError(f"no study results in {Path(out) / 'results'}: run the study first")
    return _latest([_read_part(p) for p in found])


def read_part(path: Path, columns: list[str] | None = None) -> pd.DataFrame:
    return _read_part(path, columns)


def _read_part(path: Path, columns: list[str] | None = None) -> pd.DataFrame:
    # A part file is written atomically, so an unreadable one was damaged or put there by something else.
    try:
        return pd.read_parquet(path, columns=columns)
    except (OSError, ValueError, KeyError) as err:
        raise InputError(f"study results part {path}: unreadable ({type(err).__name__}: {err}); move it away") from None

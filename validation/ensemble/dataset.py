"""A study's dataset as files: the Parquet parts under ``OUT/results/`` read back (no simulation here, so the
report can read a study without importing the physics)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from mrptmd.errors import InputError, MissingInputError


def finished_ids(results: Path, include_failed: bool = True) -> set[str]:
    parts = sorted(results.glob("part-*.parquet"))
    if not parts:
        return set()
    frame = pd.concat([_read_part(p, columns=["task_id", "status"]) for p in parts], ignore_index=True)
    if not include_failed:
        frame = frame[frame["status"] == "ok"]
    return set(frame["task_id"])


def read_results(out: Path) -> pd.DataFrame:
    parts = sorted((Path(out) / "results").glob("part-*.parquet"))
    if not parts:
        raise MissingInputError(f"no study results in {Path(out) / 'results'}: run the study first")
    return pd.concat([_read_part(p) for p in parts], ignore_index=True)


def _read_part(path: Path, columns: list[str] | None = None) -> pd.DataFrame:
    # A part file is written atomically, so an unreadable one was damaged or put there by something else.
    try:
        return pd.read_parquet(path, columns=columns)
    except (OSError, ValueError, KeyError) as err:
        raise InputError(f"study results part {path}: unreadable ({type(err).__name__}: {err}); move it away") from None

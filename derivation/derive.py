"""``make derive``: run the derivation and write (or check) ``generated/``."""

from __future__ import annotations

import filecmp
import tempfile
import time
from functools import cache
from pathlib import Path

from mrptmd.base.paths import generated_folder

from .codegen import rendered_files, write_files
from .model import all_modules


def default_output_dir() -> Path:
    """The ``generated/`` folder of the project checkout being worked in (``mrptmd.base.paths``)."""
    return generated_folder()


@cache
def _files() -> tuple[tuple[str, str, int], ...]:
    # As all_modules: a second derive or --check in one process (the tests make several) writes what the first
    # rendered.
    return tuple(rendered_files(all_modules()))


def derive(out_dir: Path, log=print) -> list[tuple[Path, int]]:
    """Derive the model and write every generated module to ``out_dir``; return (path, functions)."""
    start = time.perf_counter()
    log("deriving the MR-PTMD model (Lagrange, gearbox, linearisation, comparison with the paper) ...")
    files = _files()
    log(f"  derivation done in {time.perf_counter() - start:.1f} s; writing {len(files)} files")
    written = write_files(list(files), out_dir)
    for path, count in written:
        log(f"  wrote {path} ({count} functions)")
    total = sum(count for _, count in written)
    log(f"derive: {total} generated functions in {len(written)} files, {time.perf_counter() - start:.1f} s")
    return written


def stale_files(out_dir: Path, log=print) -> list[str]:
    """Names of files in ``out_dir`` that differ from what ``derive`` writes now (missing or extra too)."""
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp)
        derive(fresh, log=log)
        expected = sorted(p.name for p in fresh.glob("*.py"))
        present = sorted(p.name for p in out_dir.glob("*.py"))
        stale = [n for n in expected if n not in present or not filecmp.cmp(fresh / n, out_dir / n, shallow=False)]
        stale += [f"{n} (not generated)" for n in present if n not in expected]
    return stale

"""Where the project's folders are: from the working directory or an explicit setting, never from where the
code happens to be installed (in a wheel, a module lies inside site-packages).

- ``MRPTMD_PROJECT``: the project folder (a checkout: its ``pyproject.toml`` names the project ``mrptmd``);
  unset, the working directory or the nearest folder above it that is one.
- ``MRPTMD_CACHE``: the compiled-library cache; unset, ``build/cache/compiled`` of the project folder, or
  outside a checkout ``$XDG_CACHE_HOME/mrptmd/compiled`` (``~/.cache/mrptmd/compiled``).
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from mrptmd.base.errors import InputError


def _is_project(folder: Path) -> bool:
    try:
        document = tomllib.loads((folder / "pyproject.toml").read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return document.get("project", {}).get("name") == "mrptmd"


def project_folder() -> Path | None:
    """The project checkout to work in ($MRPTMD_PROJECT, else the working directory or above), or None."""
    configured = os.environ.get("MRPTMD_PROJECT")
    if configured:
        folder = Path(configured).resolve()
        if not _is_project(folder):
            raise InputError(f"MRPTMD_PROJECT={configured}: not the mrptmd project folder (its pyproject.toml)")
        return folder
    here = Path.cwd().resolve()
    return next((folder for folder in (here, *here.parents) if _is_project(folder)), None)


def generated_folder() -> Path:
    """The checkout's ``generated/``, which ``mrptmd derive`` writes; outside a checkout there is none."""
    folder = project_folder()
    if folder is None:
        raise InputError(
            "not inside the mrptmd project folder (no pyproject.toml naming mrptmd here or above): run derive "
            "there, set MRPTMD_PROJECT, or give --out DIR"
        )
    return folder / "generated"


def compiled_cache() -> Path:
    """Where compiled CasADi libraries are cached (not created here)."""
    configured = os.environ.get("MRPTMD_CACHE")
    if configured:
        return Path(configured)
    folder = project_folder()
    if folder is not None:
        return folder / "build" / "cache" / "compiled"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mrptmd" / "compiled"


def remove_outputs(out: Path, names) -> list[str]:
    """Remove what a command wrote into ``out`` (files or folders, by name; ``--fresh``), nothing else; returns the
    names removed."""
    import shutil

    removed = []
    for name in names:
        path = Path(out) / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.exists() or path.is_symlink():
            path.unlink()
        else:
            continue
        removed.append(name)
    return removed

"""Output folders and the files written into them: each folder is owned by the command that first wrote there, and
every file is written aside and renamed, never through a link.

Ownership. A command's folder carries ``.mrptmd-output.json`` naming the command (validate, study, design,
calibrate, bench, export); another command into it is refused, naming both, because the two would mix their files (a
study's Parquet parts beside validate's CSVs) or one would remove the other's (validate swaps in its own ``results/``
and ``report/``, a design's ``--fresh`` removes its ``report/``). A folder written before the marker existed is known by
what its command leaves there (``SIGNATURES``). ``--fresh`` removes only its own command's files, in its own folder.

Files. ``write_atomic`` writes under a temporary name in the target's folder and renames it over the target, so an
interrupted run leaves the earlier complete file; it refuses a target that is a symbolic link (a link planted in an
output folder would otherwise send our bytes elsewhere), and the file gets the folder's usual permissions (the
umask's), not a temporary file's 0600.

Swaps. A command whose finished output is several files or folders (validate's ``results/`` and ``report/``, a
design's tables, facts, chosen parameter file and report) writes them into a staging folder inside its output
(``staging_folder``) and moves them in together (``swap_in``), so that an interrupted or failed run leaves the
earlier complete output and a finished one the new complete output, never a mix. A process killed during the swap
itself (``kill -9``, a power cut) leaves the staging folder, which says how far it got; the next run of the command
(holding the lock) calls ``clear_leftovers`` before anything else, which puts the earlier output back unless the
swap had finished.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import tempfile
from pathlib import Path

from mrptmd.base.errors import InputError

OWNER_NAME = ".mrptmd-output.json"
STAGING_PREFIX = ".staging-"
# In a staging folder: the parts a swap replaces and those the new output holds (written before the first move), and
# the mark that every part is in (after the last); an earlier part kept aside is ``previous-<part>``.
_MANIFEST = ".swap.json"
_SWAPPED = ".swapped"
COMMANDS = ("validate", "study", "design", "calibrate", "bench", "identify", "export")
# What each command leaves in its folder: how a folder without the marker is told (any one of these is enough).
SIGNATURES = {
    "validate": ("results/checks.csv", "results/facts.json"),
    "study": ("study_identity.json", "study.toml"),
    "design": ("design_facts.json", "design.toml", "evaluations"),
    "calibrate": ("posterior_facts.json", "posterior_chain.h5", "posterior_diagnostics.csv"),
    "bench": ("bench.csv", "scaling.csv"),
    "identify": ("identify_facts.json", "identified_constants.csv"),
    "export": ("mrptmd_device.h", "mrptmd_device.c"),
}


def owner(folder: Path) -> str | None:
    """The command whose output ``folder`` holds: its marker's, else the one whose files are there, else None."""
    folder = Path(folder)
    marker = folder / OWNER_NAME
    if marker.is_file() and not marker.is_symlink():
        try:
            command = json.loads(marker.read_text()).get("command")
        except (OSError, ValueError, AttributeError):
            command = None
        if command in COMMANDS:
            return command
    found = [command for command, names in SIGNATURES.items() if any((folder / n).exists() for n in names)]
    return found[0] if found else None


def claim(folder: Path, command: str) -> None:
    """Take ``folder`` for ``command`` (its marker written), or refuse it when another command's output is there."""
    if command not in COMMANDS:
        return  # a command that writes no folder of its own
    folder = Path(folder)
    found = owner(folder)
    if found is not None and found != command:
        raise InputError(
            f"{folder} holds the output of `mrptmd {found}`; `mrptmd {command}` there would mix its files with it or "
            f"remove them: give {command} another folder (--out), or remove {folder} first"
        )
    if not (folder / OWNER_NAME).is_file():
        write_atomic(folder / OWNER_NAME, json.dumps({"command": command}) + "\n")


def _permissions() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_atomic(path: Path, data: str | bytes) -> Path:
    """``data`` as ``path``: written aside in its folder and renamed over it; a symbolic link there is refused."""
    path = Path(path)
    try:
        if stat.S_ISLNK(os.lstat(path).st_mode):
            raise InputError(f"{path}: a symbolic link; mrptmd writes its own files and follows no link there")
    except FileNotFoundError:
        pass
    handle, staging = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data.encode() if isinstance(data, str) else data)
        os.chmod(staging, _permissions())
        os.replace(staging, path)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise
    return path


def copy_atomic(source: Path, path: Path) -> Path:
    """A file copied in (a config kept beside its results), written as ``write_atomic`` writes."""
    from mrptmd.base.errors import read_input

    return write_atomic(path, read_input(Path(source), "file", binary=True))


def staging_folder(out: Path) -> Path:
    """A new staging folder inside ``out`` (the same file system, so a part moves in by one rename)."""
    return Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))


def swap_in(staging: Path, out: Path, parts) -> None:
    """Each of ``parts`` (names of files or folders) from ``staging`` into ``out``, the earlier one kept aside in
    ``staging`` until all are in; a part ``staging`` lacks is taken out of ``out`` (the new output has none, so an
    earlier one would stand for it). A failure or a signal half-way puts every earlier part back, so ``out`` holds
    the earlier output or the new one; a process killed half-way is put back by ``clear_leftovers``."""
    staging, out = Path(staging), Path(out)
    parts = list(dict.fromkeys(parts))
    new = [part for part in parts if os.path.lexists(staging / part)]
    write_atomic(staging / _MANIFEST, json.dumps({"parts": parts, "new": new}) + "\n")
    try:
        for part in parts:
            if os.path.lexists(out / part):
                os.rename(out / part, staging / f"previous-{part}")
            if part in new:
                os.rename(staging / part, out / part)
        write_atomic(staging / _SWAPPED, "")
    except BaseException:
        _roll_back(staging, out)
        raise


def _roll_back(staging: Path, out: Path) -> None:
    """Every part ``swap_in`` moved, moved back; safe to repeat after it was itself cut short, since each step is
    told by where the part now is: a new part no longer in ``staging`` is in ``out``, an earlier part still aside
    is not."""
    try:
        manifest = json.loads((staging / _MANIFEST).read_text())
        parts, new = list(manifest["parts"]), set(manifest["new"])
    except (OSError, ValueError, KeyError, TypeError):
        parts, new = [], set()  # no manifest: the swap had not begun (or a staging folder of an older version)
    for part in reversed(parts):
        if part in new and not os.path.lexists(staging / part) and os.path.lexists(out / part):
            os.rename(out / part, staging / part)
    aside = [p.name[len("previous-") :] for p in staging.glob("previous-*")]
    for part in aside:
        if not os.path.lexists(out / part):
            os.rename(staging / f"previous-{part}", out / part)


def clear_leftovers(out: Path) -> list[Path]:
    """The staging folders of a run that was killed (the caller holds the lock): the earlier output put back where
    the swap had not finished, then each folder removed; returns the folders removed."""
    removed = []
    for leftover in sorted(Path(out).glob(f"{STAGING_PREFIX}*")):
        if not leftover.is_dir() or leftover.is_symlink():
            continue
        if not (leftover / _SWAPPED).exists():
            _roll_back(leftover, Path(out))
        shutil.rmtree(leftover, ignore_errors=True)
        removed.append(leftover)
    return removed

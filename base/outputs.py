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
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path

from mrptmd.base.errors import InputError

OWNER_NAME = ".mrptmd-output.json"
COMMANDS = ("validate", "study", "design", "calibrate", "bench", "export")
# What each command leaves in its folder: how a folder without the marker is told (any one of these is enough).
SIGNATURES = {
    "validate": ("results/checks.csv", "results/facts.json"),
    "study": ("study_identity.json", "study.toml"),
    "design": ("design_facts.json", "design.toml", "evaluations"),
    "calibrate": ("posterior_facts.json", "posterior_chain.h5", "posterior_diagnostics.csv"),
    "bench": ("bench.csv", "scaling.csv"),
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

"""One writer per output folder: a lock file in the folder, held for as long as a command writes there.

``output_lock(folder, command)`` creates ``folder/.mrptmd.lock`` holding the owner's pid, host, start time and
command, and keeps an exclusive ``flock`` on it until the block ends (the thread that holds it may enter it
again: the command line takes it before its heavy imports, the work it calls takes it as well). The kernel
drops that ``flock`` when its process dies however it dies (``kill -9`` too), so a second process that finds
the file:

- cannot take the ``flock``: the owner is alive; it is refused at once (``FolderLockedError``, exit 2) with the
  folder and the owner's pid, host and command;
- can take it: the owner is gone; the lock is stale, a notice names its pid and host, and it is taken over.

A lock written on another host (a shared file system) is never taken over: whether its owner lives cannot be
checked from here, so the message says which file to remove once it is known to be gone.

``terminate_as_interrupt()`` turns SIGTERM into ``Terminated`` (a ``KeyboardInterrupt``) for the block, so a
terminated run cleans up as an interrupted one does: what finished is kept, the lock is released.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import json
import os
import signal
import socket
import stat
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from mrptmd.base.errors import InputError
from mrptmd.base.outputs import claim

LOCK_NAME = ".mrptmd.lock"
_HELD: dict[str, list] = {}  # folder -> [thread, depth]: the locks this process holds, re-entered by their thread


class FolderLockedError(InputError):
    """The output folder is being written by another live process."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program stands, so it unwinds as an interrupt does."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    return True


def _owner(text: str) -> dict:
    """The owner a lock file names, or {} for an empty one or one that names none we can read (damaged, foreign)."""
    try:
        owner = json.loads(text)
    except (ValueError, RecursionError):  # not JSON, or nested past what a lock of ours ever is
        return {}
    return owner if isinstance(owner, dict) else {}


def _refuse_other_kind(folder: Path, path: Path) -> None:
    """A lock file's name held by a folder, a pipe or a device is no lock of ours: refused, naming it."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return
    except OSError as err:
        raise InputError(f"{folder}: its lock file {path} cannot be read ({err.strerror or err})") from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file"
        raise InputError(
            f"{folder}: its lock file {path} is {kind}, so no lock of ours; remove it once no mrptmd run writes "
            "there, or give another output folder"
        )


def _describe(owner: dict) -> str:
    pid, host = owner.get("pid", "?"), owner.get("host", "?")
    command, started = owner.get("command"), owner.get("started")
    return f"pid {pid} on {host}" + (f", `{command}`" if command else "") + (f", since {started}" if started else "")


def _notice(text: str) -> None:
    print(f"mrptmd: {text}", file=sys.stderr)


@contextlib.contextmanager
def output_lock(folder: str | Path, command: str, notice=_notice) -> Iterator[Path]:
    """Hold ``folder``'s lock for the block (the folder is created); refuse at once if another process holds it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    key = str(folder.resolve())
    held = _HELD.get(key)
    if held and held[0] == threading.get_ident():  # the command line took it before the work's own lock
        held[1] += 1
        try:
            yield folder / LOCK_NAME
        finally:
            held[1] -= 1
        return
    path = folder / LOCK_NAME
    host = socket.gethostname()
    _refuse_other_kind(folder, path)
    for _attempt in range(20):
        try:  # never through a link: a planted .mrptmd.lock link would have us truncate its target
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as err:
            if err.errno == errno.ELOOP:
                raise InputError(f"{path}: a symbolic link; remove it (mrptmd's lock file is its own)") from None
            raise
        try:
            _flock(fd, fcntl.LOCK_EX)
        except OSError as err:
            os.close(fd)
            if err.errno not in (errno.EAGAIN, errno.EACCES):
                raise InputError(f"{folder}: cannot lock it for writing ({err.strerror or err})") from None
            raise _locked(folder, path) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:  # its owner released it (and removed it) between our open and our flock
            same = False
        if same:
            break
        os.close(fd)
    else:
        raise InputError(f"{folder}: its lock file {path} keeps changing; is another run starting and stopping there?")
    text = os.pread(fd, 65536, 0).decode(errors="replace")
    previous = _owner(text)
    if previous.get("host") not in (None, host):
        os.close(fd)  # not ours to take over, nor to remove
        raise FolderLockedError(
            f"{folder}: locked by a run on another host ({_describe(previous)}); if that run is gone, remove {path}"
        )
    try:
        if previous:
            pid = previous.get("pid")
            state = "is no longer running" if not (isinstance(pid, int) and _alive(pid)) else "no longer holds it"
            notice(f"{folder}: taking over the stale lock of {_describe(previous)} (that process {state})")
        elif text.strip():  # no live run holds it (we took its flock), but it names no owner: damaged or foreign
            notice(f"{folder}: its lock file {path} names no owner (damaged, or not one of ours); taking it over")
        record = {
            "pid": os.getpid(),
            "host": host,
            "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
            "command": command,
        }
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(record) + "\n").encode(), 0)
        os.fsync(fd)
        _HELD[key] = [threading.get_ident(), 1]
        claim(folder, command.split()[0])  # the folder is this command's, or refused naming the one it is
        yield path
    finally:
        _HELD.pop(key, None)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)  # removed while still held: a waiter that opened it re-checks the inode and retries
        os.close(fd)


def refuse_if_locked(folder: str | Path) -> None:
    """Refuse at once if a live process holds ``folder``'s lock; creates nothing (the checks of a command's
    other inputs, and only then ``output_lock``, come after)."""
    folder = Path(folder)
    path = folder / LOCK_NAME
    if not path.is_file():
        return
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return  # released meanwhile, or unreadable: ``output_lock`` says which
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)  # held for a moment only: ``_flock`` waits that out
    except OSError as err:
        if err.errno in (errno.EAGAIN, errno.EACCES):
            raise _locked(folder, path) from None
    finally:
        os.close(fd)


def _flock(fd: int, kind: int, tries: int = 5) -> None:
    """A non-blocking ``flock``, tried a few times 20 ms apart: a probe (``refuse_if_locked``) holds it for
    microseconds, a live owner for the whole run."""
    for attempt in range(tries):
        try:
            fcntl.flock(fd, kind | fcntl.LOCK_NB)
            return
        except OSError as err:
            if err.errno not in (errno.EAGAIN, errno.EACCES) or attempt == tries - 1:
                raise
            time.sleep(0.02)


def _locked(folder: Path, path: Path) -> FolderLockedError:
    return FolderLockedError(
        f"{folder}: another mrptmd run is writing there ({_describe(_owner(_read(path)))}); wait for it to end "
        "or give another output folder (--out DIR)"
    )


def _read(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM raises ``Terminated`` in the main thread for the block; the previous handler comes back after."""

    def handler(signum, frame):
        raise Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: nothing to install
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)

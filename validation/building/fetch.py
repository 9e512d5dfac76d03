"""Download the three earthquake records (``mrptmd records fetch``), each checked against its size and SHA-256.

Each file comes from the public copy named in ``records.RECORDS`` (a raw file of a public GitHub repository at a
fixed commit; no login), or, with ``base_url``, from any mirror that serves the files under their record
filenames (``BASE/elcentro_1940_ns.dat``, ...). Each is downloaded into a hidden partial file in the target folder
(``.FILENAME.part-PID-XXXX``), its bytes counted and hashed as they come, and only when it has exactly the
record's size and SHA-256 renamed into place, so that a failed, truncated, corrupted or interrupted download
(an exception, Ctrl-C, SIGTERM) leaves nothing in the folder; a file already there with the right hash is not
downloaded again.

Every download is bounded, whatever the server does:

- in size: a body larger than the record's known size is refused as soon as it passes it (a server announcing
  another Content-Length is refused before its body is read);
- in time: ``TIMEOUT_S`` for the connection and for each read, and ``DEADLINE_S`` for the whole file, so a
  server that trickles a byte now and then fails within ``DEADLINE_S`` + ``TIMEOUT_S`` seconds.

The files are created as any other file of the folder is (mode 0666 less the umask; not 0600), so a shared
records folder stays readable to the others who use it.

A download that fails (no network, an HTTP error, a connection closed early, too many bytes, too slow, a hash
that differs) raises ``FetchError`` naming the file, the URL and the bytes expected, and how else to get the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import http.client
import os
import secrets
import tempfile
import time
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import pooch

from mrptmd.base.errors import InputError
from mrptmd.validation.building.records import RECORDS, RecordSpec

# A connection that cannot be opened, or that sends nothing, within this many seconds is a failed download (not a
# hang): the largest record is 400 kB, so a live server sends its first bytes long before.
TIMEOUT_S = 30.0
# The whole of one file, however its bytes come: 400 kB in 120 s is 3.3 kB/s, slower than any live link.
DEADLINE_S = 120.0
CHUNK_BYTES = 65536
URL_SCHEMES = ("http", "https", "ftp")
PART_INFIX = ".part-"


class FetchError(InputError):
    """A record file that could not be downloaded or whose bytes are not the expected ones."""


class _Refused(Exception):
    """A download stopped by a bound or a check of ours; its message says which."""


@dataclass(frozen=True)
class Fetched:
    name: str
    path: Path
    url: str
    downloaded: bool  # False: the file was already there with the right hash


def record_url(spec: RecordSpec, base_url: str | None = None) -> str:
    """Where ``spec``'s file is downloaded from: ``base_url`` + its filename, else its public copy."""
    if base_url is None:
        return spec.url
    return base_url.rstrip("/") + "/" + spec.filename


def check_base_url(base_url: str) -> str:
    parts = urlsplit(base_url)
    if parts.scheme not in URL_SCHEMES or not parts.netloc:
        raise InputError(
            f"--base-url {base_url}: not a URL of a server ({', '.join(URL_SCHEMES)}://HOST/...) serving the "
            f"record files under their names ({', '.join(s.filename for s in RECORDS.values())})"
        )
    return base_url


def _matches(path: Path, spec: RecordSpec) -> bool:
    return path.is_file() and pooch.file_hash(str(path), alg="sha256") == spec.sha256


def _how_else(spec: RecordSpec, base_url: str | None) -> str:
    source = f"the mirror {base_url}" if base_url else "the public copy"
    return (
        f"check the network and {source}, or give --base-url URL of a mirror serving {spec.filename}; "
        f"origin: {spec.origin}"
    )


def _writable(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise FetchError(f"records folder {folder}: cannot write there ({err.strerror or err})") from None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it exists, owned by someone else
        return True
    return True


def _remove_dead_parts(folder: Path, spec: RecordSpec) -> None:
    """The partial files a killed fetch (``kill -9``, a power cut) left for ``spec``: removed when their process is
    gone; a live fetch's are its own."""
    for part in folder.glob(f".{spec.filename}{PART_INFIX}*"):
        pid = part.name[len(f".{spec.filename}{PART_INFIX}") :].partition("-")[0]
        if pid.isdigit() and not _alive(int(pid)):
            with contextlib.suppress(OSError):
                part.unlink()


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _stream(url: str, fd: int, spec: RecordSpec) -> None:
    """``url``'s body into ``fd``: exactly ``spec.size`` bytes with ``spec.sha256``, within ``DEADLINE_S``; else
    ``_Refused`` (or the network's own ``OSError``) saying what went wrong."""
    deadline_s, timeout_s = DEADLINE_S, min(TIMEOUT_S, DEADLINE_S)
    deadline = time.monotonic() + deadline_s
    request = urllib.request.Request(url, headers={"User-Agent": "mrptmd records fetch"})
    with urllib.request.urlopen(request, timeout=timeout_s) as response:  # noqa: S310 (the scheme is checked)
        announced = response.headers.get("Content-Length")
        if announced is not None and announced.strip().isdigit() and int(announced) != spec.size:
            raise _Refused(f"the server announces {int(announced)} bytes, not the record's {spec.size}")
        read = getattr(response, "read1", response.read)  # read1: what one read brings, not a full chunk's wait
        digest, received = hashlib.sha256(), 0
        while True:
            if time.monotonic() > deadline:
                raise _Refused(f"not complete after {deadline_s:g} s ({received} of {spec.size} bytes came)")
            chunk = read(min(CHUNK_BYTES, spec.size + 1 - received))
            if not chunk:
                break
            received += len(chunk)
            if received > spec.size:
                raise _Refused(f"the server sent more than the record's {spec.size} bytes; stopped there")
            digest.update(chunk)
            _write_all(fd, chunk)
    if received < spec.size:
        raise _Refused(f"the connection closed after {received} of {spec.size} bytes")
    if digest.hexdigest() != spec.sha256:
        raise _Refused(f"its sha256 is {digest.hexdigest()}")


def _download(spec: RecordSpec, url: str, folder: Path, base_url: str | None) -> None:
    expected = f"{spec.size} bytes with sha256 {spec.sha256}"
    _remove_dead_parts(folder, spec)
    part = folder / f".{spec.filename}{PART_INFIX}{os.getpid()}-{secrets.token_hex(4)}"
    done = False
    fd = None
    try:
        # 0o666 less the umask: the folder's usual permissions (mkstemp's 0600 would hide a shared folder's files).
        fd = os.open(part, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666)
        _stream(url, fd, spec)
        os.fsync(fd)
        os.close(fd)
        fd = None
        os.replace(part, folder / spec.filename)  # replaces a link there, never writes through it
        done = True
    # urllib's errors (no network, refused, HTTP 4xx/5xx, timeouts) derive from OSError; http.client's
    # (IncompleteRead, a malformed status line) from HTTPException; a URL it cannot parse is a ValueError.
    except (_Refused, OSError, http.client.HTTPException, ValueError) as err:
        reason = " ".join(str(err).split()) or type(err).__name__
        raise FetchError(
            f"record file {spec.filename}: download from {url} failed ({reason}); expected {expected}. "
            f"{_how_else(spec, base_url)}"
        ) from None
    finally:  # every exit, Ctrl-C and SIGTERM (as KeyboardInterrupt) too: no partial file is left
        if fd is not None:
            os.close(fd)
        if not done:
            with contextlib.suppress(OSError):
                part.unlink()


def fetch_records(folder: Path, base_url: str | None = None, log: Callable[[str], None] = print) -> list[Fetched]:
    """Every record of ``RECORDS`` in ``folder``, downloaded where missing or different; ``FetchError`` lists each
    file that failed (the others are kept: each is whole and checked)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise FetchError(f"records folder {folder} is a file; a folder is needed")
    if base_url is not None:
        check_base_url(base_url)
    fetched, failures = [], []
    for spec in RECORDS.values():
        path, url = folder / spec.filename, record_url(spec, base_url)
        if _matches(path, spec):
            log(f"{spec.filename}: present, sha256 matches (not downloaded)")
            fetched.append(Fetched(spec.name, path, url, downloaded=False))
            continue
        _writable(folder)
        try:
            _download(spec, url, folder, base_url)
        except FetchError as err:
            failures.append(str(err))
            continue
        log(f"{spec.filename}: downloaded from {url}, sha256 matches")
        fetched.append(Fetched(spec.name, path, url, downloaded=True))
    if failures:
        raise FetchError("\n".join(failures))
    return fetched

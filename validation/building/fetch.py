"""Download the three earthquake records (``mrptmd records fetch``), each checked against its SHA-256.

Each file comes from the public copy named in ``records.RECORDS`` (a raw file of a public GitHub repository at a
fixed commit; no login), or, with ``base_url``, from any mirror that serves the files under their record
filenames (``BASE/elcentro_1940_ns.dat``, ...). pooch downloads each into a temporary file in the target folder,
checks its hash and only then renames it into place, so that a failed, truncated or corrupted download leaves
nothing in the folder; a file already there with the right hash is not downloaded again.

A download that fails (no network, an HTTP error, a connection closed early, a hash that differs) raises
``FetchError`` naming the file, the URL and the bytes expected, and how else to get the file.
"""

from __future__ import annotations

import contextlib
import logging
import tempfile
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
URL_SCHEMES = ("http", "https", "ftp")


class FetchError(InputError):
    """A record file that could not be downloaded or whose bytes are not the expected ones."""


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


@contextlib.contextmanager
def _quiet_pooch():
    """pooch logs each download on stderr; the command prints its own line per file."""
    logger = pooch.get_logger()
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


def _download(spec: RecordSpec, url: str, folder: Path, base_url: str | None) -> None:
    expected = f"{spec.size} bytes with sha256 {spec.sha256}"
    try:
        with _quiet_pooch():
            pooch.retrieve(
                url,
                known_hash=f"sha256:{spec.sha256}",
                fname=spec.filename,
                path=folder,
                downloader=pooch.HTTPDownloader(progressbar=False, timeout=TIMEOUT_S),
            )
    # requests' errors (no network, refused, HTTP 4xx/5xx, a connection closed before Content-Length bytes) derive
    # from OSError; pooch raises ValueError for a hash that differs (a corrupted or truncated file).
    except (OSError, ValueError) as err:
        reason = " ".join(str(err).split()) or type(err).__name__
        raise FetchError(
            f"record file {spec.filename}: download from {url} failed ({reason}); expected {expected}. "
            f"{_how_else(spec, base_url)}"
        ) from None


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

"""Synthetic accelerograms: Kanai-Tajimi filtered white noise with a Clough-Penzien high-pass and an envelope.

A stationary Gaussian white noise of one-sided density G_0 [(m/s^2)^2/Hz] is shaped in the frequency domain by

    H_KT(w) = (w_g^2 + 2i zeta_g w_g w) / (w_g^2 - w^2 + 2i zeta_g w_g w)      (the soil layer, Kanai-Tajimi)
    H_CP(w) = -w^2 / (w_f^2 - w^2 + 2i zeta_f w_f w)                          (Clough-Penzien: no drift at 0 Hz)

so its one-sided density is G(f) = G_0 |H_KT|^2 |H_CP|^2 (``density``), then multiplied by a deterministic
envelope (quadratic rise to ``rise_s``, flat to ``strong_end_s``, exponential decay) and scaled to a target PGA.
Each motion is seeded (``numpy.random.default_rng(seed)``): the same seed writes the same file, byte for byte.
``write_columns`` writes the loaders' two-column format (time [s], acceleration [g]), atomically.

A motion of a family is known by its generator inputs (``SyntheticMotion``: the site's parameters, the family's
seed and the motion's index), hashed canonically, not by its file's bytes: a study writes its file only when
one of its tasks runs (``SyntheticMotion.write``), exactly as ``write_family`` writes it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.validation.building.records import (
    DT_RANGE_S,
    MAX_ABS_ACCELERATION_G,
    MIN_DURATION_S,
    MIN_SAMPLES,
    Record,
    load_file,
)
from mrptmd.validation.fields import is_number


@dataclass(frozen=True)
class Site:
    """A site and its motion's shape: soil frequency and damping (Kanai-Tajimi), the high-pass, envelope, PGA.

    Every value is checked when the site is made. ``SITES`` holds the two of the studies; ``synthetic_record``
    takes a site of your own as well.

    Parameters
    ----------
    name : str
        The site's name (the motions' names start with it).
    site_frequency_hz, site_damping : float
        The soil layer's frequency [Hz] and damping ratio [-] (Kanai-Tajimi), each > 0.
    highpass_frequency_hz, highpass_damping : float
        The Clough-Penzien high-pass's frequency [Hz] and damping ratio [-], each > 0; it keeps the motion from
        drifting.
    duration_s : float
        The motion's length [s]: at least 2 s and 100 samples.
    rise_s, strong_end_s : float
        The envelope's quadratic rise ends at ``rise_s`` [s] and its flat strong motion at ``strong_end_s`` [s];
        0 <= ``rise_s`` <= ``strong_end_s`` <= ``duration_s``.
    decay_per_s : float
        The envelope's exponential decay rate after the strong motion [1/s], > 0.
    pga_g : float
        The peak ground acceleration each motion is scaled to [g], in (0, 10].
    dt_s : float, optional
        The sample spacing [s], in [0.0001, 1]; both frequencies must lie below its Nyquist frequency.

    Examples
    --------
    >>> import mrptmd
    >>> firm = mrptmd.SITES["firm"]
    >>> firm.site_frequency_hz, firm.duration_s, firm.pga_g
    (2.0, 30.0, 0.32)
    >>> short = mrptmd.Site(
    ...     "short", site_frequency_hz=2.0, site_damping=0.6,
    ...     highpass_frequency_hz=0.2, highpass_damping=0.6, duration_s=10.0,
    ...     rise_s=1.0, strong_end_s=4.0, decay_per_s=0.3, pga_g=0.2)
    >>> motion = mrptmd.synthetic_record(short, seed=1)
    >>> motion.name, motion.duration, motion.pga_g
    ('short_seed1', 10.0, 0.2)
    """

    name: str
    site_frequency_hz: float
    site_damping: float
    highpass_frequency_hz: float
    highpass_damping: float
    duration_s: float
    rise_s: float
    strong_end_s: float
    decay_per_s: float
    pga_g: float
    dt_s: float = 0.01

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name):
            raise InputError(f"site name = {self.name!r}: a non-empty string")
        positive = ("site_frequency_hz", "site_damping", "highpass_frequency_hz", "highpass_damping", "duration_s")
        for name in (*positive, "decay_per_s", "pga_g", "rise_s", "strong_end_s", "dt_s"):
            value = getattr(self, name)
            if not (is_number(value) and np.isfinite(value)):
                raise InputError(f"site {self.name}: {name} = {value!r} must be a finite number")
        for name in (*positive, "decay_per_s", "pga_g"):
            value = getattr(self, name)
            if not value > 0:
                raise InputError(f"site {self.name}: {name} = {value!r} must be finite and > 0")
        if not 0 <= self.rise_s <= self.strong_end_s <= self.duration_s:
            raise InputError(
                f"site {self.name}: need 0 <= rise_s ({self.rise_s}) <= strong_end_s ({self.strong_end_s}) "
                f"<= duration_s ({self.duration_s})"
            )
        lo, hi = DT_RANGE_S
        if not lo <= self.dt_s <= hi:
            raise InputError(f"site {self.name}: dt_s = {self.dt_s!r} outside [{lo:g}, {hi:g}] s")
        samples = int(round(self.duration_s / self.dt_s)) + 1
        if self.duration_s < MIN_DURATION_S or samples < MIN_SAMPLES:
            raise InputError(
                f"site {self.name}: duration_s = {self.duration_s!r} at dt_s = {self.dt_s!r} gives {samples} samples; "
                f"a motion needs at least {MIN_DURATION_S:g} s and {MIN_SAMPLES} samples (as a record does)"
            )
        nyquist = 0.5 / self.dt_s
        for name in ("site_frequency_hz", "highpass_frequency_hz"):
            if getattr(self, name) >= nyquist:
                raise InputError(
                    f"site {self.name}: {name} = {getattr(self, name)!r} must lie below the Nyquist frequency "
                    f"{nyquist:g} Hz of dt_s = {self.dt_s:g} s"
                )
        if self.pga_g > MAX_ABS_ACCELERATION_G:
            limit = MAX_ABS_ACCELERATION_G
            raise InputError(f"site {self.name}: pga_g = {self.pga_g!r} above the records' limit of {limit:g} g")


# Soft soil as at Mexico City's lake bed (the SCT record's 0.5 Hz, narrow band, long) and firm soil as at El
# Centro (broadband, 1-3 Hz, short); damping and envelope values of the kind used in the literature for each.
SITES = {
    "soft": Site("soft", 0.5, 0.1, 0.1, 0.6, 120.0, 10.0, 70.0, 0.08, 0.17),
    "firm": Site("firm", 2.0, 0.6, 0.2, 0.6, 30.0, 2.0, 12.0, 0.3, 0.32),
}


def transfer(site: Site, frequency_hz) -> np.ndarray:
    """H_KT(w) * H_CP(w) at ``frequency_hz``."""
    w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    wg, zg = 2 * np.pi * site.site_frequency_hz, site.site_damping
    wf, zf = 2 * np.pi * site.highpass_frequency_hz, site.highpass_damping
    kanai_tajimi = (wg**2 + 2j * zg * wg * w) / (wg**2 - w**2 + 2j * zg * wg * w)
    highpass = -(w**2) / (wf**2 - w**2 + 2j * zf * wf * w)
    return kanai_tajimi * highpass


def density(site: Site, frequency_hz, white_density: float) -> np.ndarray:
    """The analytical one-sided density G_0 |H_KT|^2 |H_CP|^2 of the stationary (unenveloped) motion."""
    return white_density * np.abs(transfer(site, frequency_hz)) ** 2


def envelope(site: Site, t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    rise = np.clip(t / site.rise_s, 0, 1) ** 2 if site.rise_s > 0 else np.ones_like(t)
    return np.where(t <= site.strong_end_s, rise, np.exp(-site.decay_per_s * (t - site.strong_end_s)))


def stationary(site: Site, seed: int, n: int | None = None, white_density: float = 1.0) -> np.ndarray:
    """Filtered noise without envelope or scaling [m/s^2 for G_0 in (m/s^2)^2/Hz]: what ``density`` describes."""
    n = n or int(round(site.duration_s / site.dt_s)) + 1
    rng = np.random.default_rng(seed)
    sigma = np.sqrt(white_density / (2 * site.dt_s))  # one-sided G_0 = 2 sigma^2 dt
    padded = 2 * n  # zero padding keeps the circular filter's wrap-around out of the record
    noise = np.zeros(padded)
    noise[:n] = rng.normal(0.0, sigma, n)
    spectrum = np.fft.rfft(noise) * transfer(site, np.fft.rfftfreq(padded, site.dt_s))
    return np.fft.irfft(spectrum, padded)[:n]


def motion(site: Site, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], acceleration [g]) of one motion: enveloped, scaled to the site's PGA."""
    shaped = stationary(site, seed)
    t = np.arange(shaped.size) * site.dt_s
    accel = shaped * envelope(site, t)
    return t, accel / np.abs(accel).max() * site.pga_g


def columns_text(t: np.ndarray, acceleration_g: np.ndarray) -> str:
    """The two-column text of a motion: time [s] and acceleration [g], one sample a line."""
    return "\n".join(f"{ti:.4f} {ai:.8f}" for ti, ai in zip(t, acceleration_g, strict=True)) + "\n"


def write_columns(path: Path, t: np.ndarray, acceleration_g: np.ndarray) -> Path:
    """The two-column file, written under a temporary name and renamed: a reader never sees half a file."""
    path = Path(path)
    text = columns_text(t, acceleration_g)
    handle, staging = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(staging, path)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise
    return path


@dataclass(frozen=True)
class SyntheticMotion:
    """One motion of a family by its generator inputs: the site, the family's seed and the motion's index ``k``
    (its seed is ``seed + k``, its file ``{site}_{k:03d}.txt`` in ``folder``). Nothing is made until asked."""

    site: Site
    seed: int
    index: int
    folder: Path

    @property
    def name(self) -> str:
        return f"{self.site.name}_{self.index:03d}.txt"

    @property
    def path(self) -> Path:
        return Path(self.folder) / self.name

    @property
    def sha256(self) -> str:
        """The motion's identity: its generator inputs as sorted JSON, hashed (the code is in the study's identity)."""
        key = {"synthetic": dataclasses.asdict(self.site), "seed": int(self.seed), "index": int(self.index)}
        return hashlib.sha256(json.dumps(key, sort_keys=True, separators=(",", ":")).encode()).hexdigest()

    @property
    def samples(self) -> int:
        return int(round(self.site.duration_s / self.site.dt_s)) + 1

    @property
    def dt(self) -> float:
        """The time step the loader reads from the written file (its last time as written, over the steps)."""
        n = self.samples
        last = float(f"{(n - 1) * self.site.dt_s:.4f}")
        return float(repr(last / (n - 1)))

    def write(self) -> Path:
        """Make the motion and write its two-column file (atomically); the same inputs write the same bytes."""
        Path(self.folder).mkdir(parents=True, exist_ok=True)
        return write_columns(self.path, *motion(self.site, self.seed + self.index))


def family(folder: Path, site: Site, count: int, seed: int) -> list[SyntheticMotion]:
    """The ``count`` motions of one site (seeds seed, seed + 1, ...), to be written into ``folder``: none is made."""
    return [SyntheticMotion(site, seed, k, Path(folder)) for k in range(count)]


def write_family(folder: Path, site: Site, count: int, seed: int) -> list[Path]:
    """``count`` motions of one site into ``folder`` as ``{site}_{k:03d}.txt`` (seeds seed, seed + 1, ...)."""
    return [m.write() for m in family(folder, site, count, seed)]


def read_motion(motion: SyntheticMotion | Path, sha256: str | None = None, rewrite: bool = False) -> Record:
    """A motion as a record, read once per process: a record file by its path (its SHA-256, when known, keys the
    cache, so a changed file is read again), or a synthetic motion made, written and read.

    A synthetic motion's file is written the first time a process asks for it, never taken from a file already there
    (its name, ``{site}_{k}.txt``, does not say which seed or site made it, and a folder may hold an earlier run's);
    ``rewrite`` writes it every time it is asked for (a study's task: the file is there whatever became of the
    folder since).
    """
    if isinstance(motion, SyntheticMotion):
        if rewrite:
            motion.write()
        return _synthetic(motion)
    return _record(str(motion), sha256)


@lru_cache(maxsize=512)
def _record(path: str, sha256: str | None) -> Record:
    return load_file(Path(path))


@lru_cache(maxsize=512)
def _synthetic(motion: SyntheticMotion) -> Record:
    motion.write()
    return load_file(motion.path)

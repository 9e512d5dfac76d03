"""The STFT semi-active controller (Section 3.3, Eq. 20-24).

Every ``hop_s`` the controller takes the last ``window_s`` of the top-floor absolute acceleration,
applies a Hann window h(t - tau) (Eq. 20), Fourier transforms it (Eq. 21), forms the energy density
P = |X|^2 (Eq. 22) and takes the dominant frequency as the energy-weighted mean frequency over
``band_hz`` (Eq. 23, with the integrals restricted to the band). The current follows Eq. 24 with the
published saturation: 0 A below 2.3 Hz, 3 A above 4.6 Hz (Eq. 24 itself is clipped to 0-3 A in
between). The new current takes effect ``delay_s`` after the estimate (rounded to whole hops); the
window adds about ``window_s/2`` of delay of its own. Before the first full window the current stays
at ``initial_current_a`` (the passive-on tuning). ``source`` = "ground" listens to the shaker-table
acceleration instead of the top floor's (the paper uses the top floor; the switch shows how much the
building's own resonance in that signal pulls the estimate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .building import EQ24

# What the controller listens to: the paper's top-floor acceleration, or (a switch) the table's.
SOURCES = ("top_floor", "ground")


@dataclass(frozen=True)
class StftController:
    window_s: float = 1.0
    hop_s: float = 0.05
    band_hz: tuple[float, float] = (1.0, 10.0)
    delay_s: float = 0.0
    initial_current_a: float = 1.8
    saturation_hz: tuple[float, float] = (2.3, 4.6)
    source: str = "top_floor"

    def __post_init__(self):
        if self.source not in SOURCES:
            raise ValueError(f"source = {self.source!r}: must be one of {SOURCES}")
        if not (np.isfinite(self.window_s) and self.window_s > 0):
            raise ValueError(f"window_s = {self.window_s!r}: must be > 0 s")
        if not (0 < self.hop_s <= self.window_s):
            raise ValueError(f"hop_s = {self.hop_s!r}: must be in (0, window_s = {self.window_s}] s")
        lo, hi = self.band_hz
        if not (0 <= lo < hi):
            raise ValueError(f"band_hz = {self.band_hz!r}: need 0 <= low < high [Hz]")
        if not (np.isfinite(self.delay_s) and self.delay_s >= 0):
            raise ValueError(f"delay_s = {self.delay_s!r}: must be >= 0 s")
        if not 0 <= self.initial_current_a <= 3:
            raise ValueError(f"initial_current_a = {self.initial_current_a!r}: must be in [0, 3] A")

    def dominant_frequency(self, samples, fs: float) -> float:
        """Eq. 20-23 on one window of samples at sampling rate ``fs`` [Hz]; NaN for a silent window."""
        samples = np.asarray(samples, dtype=float)
        return band_spectrum(samples.size, float(fs), tuple(self.band_hz)).centroid(samples)

    def current_for(self, frequency_hz: float) -> float:
        """Eq. 24 with the published saturation; NaN keeps the previous current."""
        lo, hi = self.saturation_hz
        if frequency_hz < lo:
            return 0.0
        if frequency_hz > hi:
            return 3.0
        a3, a2, a1, a0 = EQ24
        return float(np.clip(a3 * frequency_hz**3 + a2 * frequency_hz**2 + a1 * frequency_hz + a0, 0.0, 3.0))

    def new_schedule(self, dt: float) -> ControlSchedule:
        return ControlSchedule(self, dt)


class BandSpectrum:
    """Eq. 20-23 for windows of one length: the Hann-windowed DFT at the rfft bins inside the band only.

    Only the band's bins enter Eq. 23, so one small matrix product per hop replaces the whole FFT (the same
    numbers as ``rfft`` of the windowed, mean-removed samples at those bins). The mean is removed through
    rows themselves (removing the mean is linear), so a window is used as it lies in the signal.
    """

    def __init__(self, size: int, fs: float, band_hz: tuple[float, float]):
        freqs = np.fft.rfftfreq(size, 1.0 / fs)
        bins = np.nonzero((freqs >= band_hz[0]) & (freqs <= band_hz[1]))[0]
        phase = -2 * np.pi * np.outer(bins, np.arange(size)) / size
        window = np.hanning(size)
        rows = np.vstack([np.cos(phase) * window, np.sin(phase) * window])  # real parts, then imaginary
        self.rows = rows - rows.sum(axis=1, keepdims=True) / size  # rows @ x == rows_raw @ (x - mean(x))
        self.freqs = freqs[bins]

    def centroid(self, samples: np.ndarray) -> float:
        """The energy-weighted mean frequency of Eq. 23 [Hz]; NaN for a silent window."""
        parts = self.rows @ samples
        density = (parts * parts).reshape(2, -1).sum(axis=0)
        energy = density.sum()
        if energy <= 0:
            return float("nan")
        return float(self.freqs @ density / energy)


@lru_cache(maxsize=32)
def band_spectrum(size: int, fs: float, band_hz: tuple[float, float]) -> BandSpectrum:
    return BandSpectrum(size, fs, band_hz)


class ControlSchedule:
    """The controller's state over one run: estimates so far and the currents waiting for their delay."""

    def __init__(self, controller: StftController, dt: float):
        self.controller, self.dt = controller, dt
        self.window = max(8, int(round(controller.window_s / dt)))
        self.delay_steps = int(round(controller.delay_s / controller.hop_s)) * max(1, int(round(controller.hop_s / dt)))
        self.spectrum = band_spectrum(self.window, 1.0 / dt, tuple(controller.band_hz))
        self.current = controller.initial_current_a
        self.pending: list[tuple[int, float]] = []
        self.times: list[float] = []
        self.freqs: list[float] = []

    def observe(self, step: int, top_acceleration: np.ndarray) -> None:
        if top_acceleration.size < self.window:
            return
        f = self.spectrum.centroid(top_acceleration[-self.window :])
        self.times.append(step * self.dt)
        self.freqs.append(f)
        if math.isfinite(f):
            self.pending.append((step + self.delay_steps, self.controller.current_for(f)))

    def current_at(self, step: int) -> float:
        while self.pending and self.pending[0][0] <= step:
            self.current = self.pending.pop(0)[1]
        return self.current

    def estimates(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.times), np.array(self.freqs)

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

``AmplitudeAwareController`` keeps all of that and reads a second number off the same transform: the response
amplitude at the dominant frequency, which sets the current through I(f, A) (``current_law``) instead of Eq. 24.
``LawController`` holds any device's law, the amplitude read off the window or held at 10 mm; ``controller_for_law``
builds the controller a parameter file's ``law`` names, with the driver's largest current ``ceiling_a``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from mrptmd.base.errors import InputError, number
from mrptmd.validation.fields import is_number, shown
from mrptmd.validation.published import eq24

AMPLITUDE_ESTIMATES = ("dominant_bin", "band_energy")


class Estimate(NamedTuple):
    """What one window says: Eq. 23's frequency [Hz] and the acceleration amplitude there [signal units]."""

    frequency_hz: float
    amplitude: float

    @property
    def displacement_amplitude(self) -> float:
        """The displacement amplitude of a harmonic motion with this acceleration amplitude and frequency."""
        return self.amplitude / (2 * np.pi * self.frequency_hz) ** 2


# What the controller listens to: the paper's top-floor acceleration, or (a switch) the table's.
SOURCES = ("top_floor", "ground")


@dataclass(frozen=True)
class StftController:
    window_s: float = 1.0
    hop_s: float = 0.05
    band_hz: tuple[float, float] = (1.0, 10.0)
    delay_s: float = 0.0
    initial_current_a: float = 1.8
    saturation_hz: tuple[float, float] = eq24.SATURATION_HZ
    source: str = "top_floor"
    amplitude_estimate: str = "dominant_bin"  # recorded for every controller, used by the amplitude-aware one

    def __post_init__(self):
        problems = _setting_problems(self)
        if problems:
            raise InputError("\n".join(problems))

    def check_record(self, dt: float, samples: int, record: str = "the record") -> None:
        """Refuse settings that a record sampled every ``dt`` [s, model time] with ``samples`` samples cannot serve:
        a band above its Nyquist frequency or holding no bin of the window, a window or delay longer than it."""
        problems = []
        nyquist, duration = 0.5 / dt, dt * (samples - 1)
        lo, hi = self.band_hz
        if hi > nyquist:
            problems.append(
                f"band_hz = {self.band_hz!r} Hz: above the Nyquist frequency {nyquist:g} Hz of {record}'s "
                f"model-time sampling (every {dt:g} s); the band must end at or below {nyquist:g} Hz"
            )
        if self.window_s > duration:
            problems.append(
                f"window_s = {number(self.window_s)} s: longer than {record} ({number(duration)} s of model time); "
                "the controller would never see a full window"
            )
        elif hi <= nyquist:
            size = max(8, int(round(self.window_s / dt)))  # as ControlSchedule takes it
            freqs = np.fft.rfftfreq(size, dt)
            inside = (freqs >= lo) & (freqs <= hi)
            step = 1 / (size * dt)
            if not np.any(inside):
                problems.append(
                    f"band_hz = {self.band_hz!r} Hz holds no frequency bin of the window_s = {number(self.window_s)} s "
                    f"window (bins every {step:g} Hz): widen the band or lengthen the window"
                )
            elif not np.any(inside & (freqs > 0)):
                # The 0 Hz bin alone is the window's mean: Eq. 23 would give 0 Hz, no frequency the law can follow.
                problems.append(
                    f"band_hz = {self.band_hz!r} Hz holds only the 0 Hz bin (the window's mean) of the window_s = "
                    f"{number(self.window_s)} s window (bins every {step:g} Hz): the band must reach the first bin "
                    f"above 0, {step:g} Hz (band_hz = [{number(lo)}, {step:g}] or wider), or the window be at least "
                    f"{1 / hi:g} s long"
                )
        if self.delay_s > duration:
            problems.append(
                f"delay_s = {number(self.delay_s)} s: longer than {record} ({number(duration)} s of model time)"
            )
        if problems:
            raise InputError("\n".join(problems))

    def dominant_frequency(self, samples, fs: float) -> float:
        """Eq. 20-23 on one window of samples at sampling rate ``fs`` [Hz]; NaN for a silent window."""
        samples = np.asarray(samples, dtype=float)
        return band_spectrum(samples.size, float(fs), tuple(self.band_hz)).centroid(samples)

    def estimate(self, samples, fs: float) -> Estimate:
        """Frequency (Eq. 23) and amplitude on one window; NaN for a silent window."""
        spectrum = band_spectrum(np.size(samples), float(fs), tuple(self.band_hz))
        return spectrum.estimate(np.asarray(samples, dtype=float), self.amplitude_estimate)

    def current_from(self, estimate: Estimate) -> float:
        return self.current_for(estimate.frequency_hz)

    def current_for(self, frequency_hz: float) -> float:
        """Eq. 24 with the published saturation; NaN keeps the previous current."""
        lo, hi = self.saturation_hz
        if frequency_hz < lo:
            return 0.0
        if frequency_hz > hi:
            return 3.0
        return float(np.clip(eq24.current(frequency_hz), 0.0, 3.0))

    def new_schedule(self, dt: float) -> ControlSchedule:
        return ControlSchedule(self, dt)


# The settings a controller takes from a file or a study (the amplitude-aware controller's law is fitted, not given).
SETTINGS = tuple(StftController.__dataclass_fields__)


def _number(value) -> bool:
    return is_number(value) and math.isfinite(value)


def _frequency_range(name: str, value, problems: list[str]) -> None:
    """A (low, high) pair of frequencies [Hz] with 0 <= low < high: not reversed, not negative."""
    if not (isinstance(value, tuple | list) and len(value) == 2 and all(_number(v) for v in value)):
        problems.append(f"{name} = {shown(value)}: a pair [low, high] of finite numbers in Hz")
    elif not 0 <= value[0] < value[1]:
        problems.append(f"{name} = {shown(value)}: need 0 <= low < high [Hz] (not reversed, not negative)")


def _setting_problems(c: StftController) -> list[str]:
    """Each setting checked by type and range; every problem, each naming its setting and what is allowed."""
    problems = []
    if not (isinstance(c.source, str) and c.source in SOURCES):
        problems.append(f"source = {shown(c.source)}: must be one of {SOURCES}")
    window_ok = _number(c.window_s) and c.window_s > 0
    if not window_ok:
        problems.append(f"window_s = {shown(c.window_s)}: must be a finite number > 0 s")
    if not _number(c.hop_s):
        problems.append(f"hop_s = {shown(c.hop_s)}: must be a finite number in (0, window_s] s")
    elif window_ok and not 0 < c.hop_s <= c.window_s:
        problems.append(f"hop_s = {shown(c.hop_s)}: must be in (0, window_s = {c.window_s}] s")
    elif not c.hop_s > 0:
        problems.append(f"hop_s = {shown(c.hop_s)}: must be > 0 s")
    _frequency_range("band_hz", c.band_hz, problems)
    if not (_number(c.delay_s) and c.delay_s >= 0):
        problems.append(f"delay_s = {shown(c.delay_s)}: must be a finite number >= 0 s")
    if not (_number(c.initial_current_a) and 0 <= c.initial_current_a <= 3):
        problems.append(f"initial_current_a = {shown(c.initial_current_a)}: must be a number in [0, 3] A")
    _frequency_range("saturation_hz", c.saturation_hz, problems)
    if not (isinstance(c.amplitude_estimate, str) and c.amplitude_estimate in AMPLITUDE_ESTIMATES):
        problems.append(f"amplitude_estimate = {shown(c.amplitude_estimate)}: must be one of {AMPLITUDE_ESTIMATES}")
    return problems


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

        self.bin_hz = fs / size
        self.coherent_gain = window.sum() / 2  # |X| of a unit sinusoid on a bin
        self.power_gain = size * (window**2).sum() / 4  # its energy summed over the positive bins (Parseval)

    def _density(self, samples):
        parts = self.rows @ samples
        return (parts * parts).reshape(2, -1).sum(axis=0)

    def centroid(self, samples: np.ndarray) -> float:
        """The energy-weighted mean frequency of Eq. 23 [Hz]; NaN for a silent window."""
        return self.estimate(samples, "band_energy").frequency_hz  # band_energy: the amplitude is one square root

    def estimate(self, samples: np.ndarray, amplitude_from: str = "dominant_bin") -> Estimate:
        """Eq. 23's frequency and the amplitude of the sinusoid that would give this window's spectrum.

        ``dominant_bin``: |X| at the bin nearest the dominant frequency over the Hann window's gain at that
        frequency's offset from the bin (its scalloping, sinc(d)/(1 - d^2), corrected with the estimated
        frequency). ``band_energy``: the band's whole energy through the window's power gain (Parseval), the
        amplitude of one sinusoid carrying all of it.
        """
        density = self._density(samples)
        energy = density.sum()
        if not (energy > 0) or not self.freqs.size:  # silent, or not finite (a diverging run is refused later)
            return Estimate(float("nan"), float("nan"))
        frequency = float(self.freqs @ density / energy)
        if amplitude_from == "band_energy":
            return Estimate(frequency, float(np.sqrt(energy / self.power_gain)))
        # Scalar arithmetic: this runs every hop of every controlled simulation.
        nearest = min(max(round((frequency - self.freqs[0]) / self.bin_hz), 0), self.freqs.size - 1)
        offset = (frequency - float(self.freqs[nearest])) / self.bin_hz
        if offset == 0:
            hann_response = 1.0
        elif abs(offset) < 0.999:
            hann_response = math.sin(math.pi * offset) / (math.pi * offset) / (1 - offset**2)
        else:
            hann_response = 0.5
        return Estimate(frequency, math.sqrt(float(density[nearest])) / (self.coherent_gain * hann_response))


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
        self.amplitudes: list[float] = []

    def observe(self, step: int, top_acceleration: np.ndarray) -> None:
        if top_acceleration.size < self.window:
            return
        estimate = self.spectrum.estimate(top_acceleration[-self.window :], self.controller.amplitude_estimate)
        self.times.append(step * self.dt)
        self.freqs.append(estimate.frequency_hz)
        self.amplitudes.append(estimate.displacement_amplitude)
        if math.isfinite(estimate.frequency_hz):
            self.pending.append((step + self.delay_steps, self.controller.current_from(estimate)))

    def current_at(self, step: int) -> float:
        while self.pending and self.pending[0][0] <= step:
            self.current = self.pending.pop(0)[1]
        return self.current

    def estimates(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.times), np.array(self.freqs)

    def displacement_amplitudes(self) -> np.ndarray:
        """Per estimate: the displacement amplitude at the dominant frequency [m, for a signal in m/s^2]."""
        return np.array(self.amplitudes)


@dataclass(frozen=True)
class LawController(StftController):
    """Eq. 20-23 for the frequency, and a device's own law I(f, A) for the current, capped at ``ceiling_a``.

    ``amplitude_mm`` None reads the amplitude off the same window (the amplitude-aware controller); a number holds
    it there, as Eq. 24 holds 10 mm: ``LawController(law=law_of_a_device, amplitude_mm=10.0)`` is the paper's
    procedure (its Eq. 24 fitted to its device's 10 mm resonances) for another device. The amplitude is the top
    floor's absolute displacement at the dominant frequency, which is the base motion the damper's pendulum feels,
    the A of the device map (the law's amplitudes are in mm at the device's scale, the scale of the building
    model). The law saturates by itself, so ``saturation_hz`` is unused. ``ceiling_a`` is the driver's largest
    current (a design choice: the coil's heat grows with its square).
    """

    law: object = field(default=None, compare=False)  # current_law.CurrentLaw
    amplitude_mm: float | None = None
    ceiling_a: float = 3.0

    def __post_init__(self):
        super().__post_init__()
        if self.law is None:
            raise InputError("law: a law controller needs a current law I(f, A) (current_law.fit)")
        if self.amplitude_mm is not None and not (_number(self.amplitude_mm) and self.amplitude_mm > 0):
            raise InputError(f"amplitude_mm = {shown(self.amplitude_mm)}: a base amplitude > 0 mm, or None")
        if problems := ceiling_problems(self.ceiling_a, self.initial_current_a):
            raise InputError("\n".join(problems))

    def current_from(self, estimate: Estimate) -> float:
        amplitude = 1000.0 * estimate.displacement_amplitude if self.amplitude_mm is None else self.amplitude_mm
        return min(float(self.law.current(estimate.frequency_hz, amplitude)), self.ceiling_a)


@dataclass(frozen=True)
class AmplitudeAwareController(LawController):
    """The amplitude-aware controller: a law controller reading the amplitude off its window, up to 3 A."""


@dataclass(frozen=True)
class CeiledEq24Controller(StftController):
    """The paper's controller (Eq. 24 with its saturation) on a driver whose largest current is ``ceiling_a``.

    Eq. 24 is not a device law a ``LawController`` could hold, so the ceiling is applied to its current here; at
    3 A it changes nothing, and a 3 A run uses ``StftController`` itself (the run the paper's controller always was).
    """

    ceiling_a: float = 3.0

    def __post_init__(self):
        super().__post_init__()
        if problems := ceiling_problems(self.ceiling_a, self.initial_current_a):
            raise InputError("\n".join(problems))

    def current_from(self, estimate: Estimate) -> float:
        return min(super().current_from(estimate), self.ceiling_a)


def ceiling_problems(ceiling_a, initial_current_a, initial_from: str = "") -> list[str]:
    """The driver's largest current: in [0, 3] A, and no lower than the current a run starts at (the driver could
    not give that either; ``initial_from`` says where that current came from, e.g. " (the default)")."""
    if not (_number(ceiling_a) and 0 <= ceiling_a <= 3):
        return [f"ceiling_a = {shown(ceiling_a)}: must be a number in [0, 3] A (the driver's largest current)"]
    if _number(initial_current_a) and ceiling_a < initial_current_a <= 3:  # above 3 A: its own problem
        return [
            f"initial_current_a = {shown(initial_current_a)} A{initial_from}: above ceiling_a = {shown(ceiling_a)} A, "
            f"the driver's largest current; must be in [0, {shown(ceiling_a)}] A"
        ]
    return []


# The current laws a parameter file's [controller] may name: the paper's Eq. 24 (for the paper's device), a device's
# own law at Eq. 24's held 10 mm (the paper's procedure for another device), and its own I(f, A) read off the window.
LAWS = ("eq24", "device_10mm", "amplitude_aware")
HELD_AMPLITUDE_MM = 10.0  # the amplitude Eq. 24 was fitted at (Figures 5-6)


def controller_for_law(law: str, ceiling_a: float = 3.0, p_device=None, form=None, **settings):
    """(controller, the map its law was fitted from or None) for one of ``LAWS`` on the device ``p_device`` with the
    damper-spring law ``form`` (a ``DeviceForm``; None: the published element).

    "eq24" with a 3 A ceiling is ``StftController`` itself, the paper's run unchanged; the device laws are mapped
    and fitted here (``current_law.law_for_device``, about 0.8 s), so a changed device gets its own law.
    """
    if law not in LAWS:
        raise InputError(f"law = {shown(law)}: must be one of {', '.join(map(repr, LAWS))}")
    if law == "eq24":
        if ceiling_a == 3.0:
            return StftController(**settings), None
        return CeiledEq24Controller(**settings, ceiling_a=ceiling_a), None
    from mrptmd.validation.device.current_law import law_for_device

    fitted, table = law_for_device(p_device, device=form)
    held = HELD_AMPLITUDE_MM if law == "device_10mm" else None
    return LawController(**settings, law=fitted, amplitude_mm=held, ceiling_a=ceiling_a), table

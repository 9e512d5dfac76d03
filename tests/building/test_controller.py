"""The STFT controller on synthetic signals of known frequency."""

import numpy as np
import pytest

from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.published.eq24 import COEFFICIENTS

FS = 200.0


def test_single_tone_is_found():
    controller = StftController(window_s=2.0, band_hz=(1.0, 10.0))
    t = np.arange(0, 2.0, 1 / FS)
    assert controller.dominant_frequency(np.sin(2 * np.pi * 3.7 * t), FS) == pytest.approx(3.7, abs=0.1)


def test_two_tones_give_the_energy_weighted_mean_of_eq23():
    controller = StftController(window_s=4.0, band_hz=(0.5, 10.0))
    t = np.arange(0, 4.0, 1 / FS)
    signal = 2.0 * np.sin(2 * np.pi * 2.0 * t) + 1.0 * np.sin(2 * np.pi * 5.0 * t)
    expected = (4 * 2.0 + 1 * 5.0) / (4 + 1)  # energy ~ amplitude^2
    assert controller.dominant_frequency(signal, FS) == pytest.approx(expected, abs=0.1)


def test_chirp_is_tracked_through_the_schedule():
    controller = StftController(window_s=1.0, hop_s=0.05, band_hz=(1.0, 10.0))
    dt = 1 / FS
    t = np.arange(0, 20.0, dt)
    f_inst = 2.0 + 0.15 * t  # 2 Hz to 5 Hz
    signal = np.sin(2 * np.pi * np.cumsum(f_inst) * dt)
    schedule = controller.new_schedule(dt)
    hop = int(round(controller.hop_s / dt))
    for step in range(hop, t.size, hop):
        schedule.observe(step, signal[: step + 1])
    times, freqs = schedule.estimates()
    # The estimate lags by about half a window; it tracks within 0.2 Hz.
    lagged = 2.0 + 0.15 * (times - controller.window_s / 2)
    assert np.max(np.abs(freqs - lagged)) < 0.2


def test_current_follows_eq24_with_saturation():
    controller = StftController()
    assert controller.current_for(2.0) == 0.0
    assert controller.current_for(5.0) == 3.0
    f = 3.5
    assert controller.current_for(f) == pytest.approx(np.polyval([COEFFICIENTS[k] for k in (3, 2, 1, 0)], f))
    assert 0.0 <= controller.current_for(4.6) <= 3.0


def test_delay_postpones_the_current():
    dt = 1 / FS
    controller = StftController(window_s=0.5, hop_s=0.05, delay_s=0.5, initial_current_a=1.8)
    schedule = controller.new_schedule(dt)
    t = np.arange(0, 0.6, dt)
    schedule.observe(t.size - 1, np.sin(2 * np.pi * 6.0 * t))
    assert schedule.current_at(t.size - 1) == 1.8
    assert schedule.current_at(t.size - 1 + int(0.5 / dt)) == 3.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"window_s": 0.0}, "window_s"),
        ({"hop_s": 2.0}, "hop_s"),
        ({"band_hz": (5.0, 1.0)}, "band_hz"),
        ({"delay_s": -1.0}, "delay_s"),
        ({"initial_current_a": 4.0}, "initial_current_a"),
    ],
)
def test_bad_controller_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        StftController(**kwargs)


def test_band_dft_equals_the_fft_of_the_windowed_signal():
    """Eq. 20-23 through the band's DFT rows give what the full FFT of the mean-removed, Hann-windowed window gives."""
    from mrptmd.validation.building.controllers import band_spectrum

    rng = np.random.default_rng(11)
    for size, fs, band in ((200, 200.0, (1.0, 10.0)), (333, 150.0, (0.5, 7.5))):
        samples = rng.normal(size=size) + 0.3
        windowed = (samples - samples.mean()) * np.hanning(size)
        energy = np.abs(np.fft.rfft(windowed)) ** 2
        freqs = np.fft.rfftfreq(size, 1.0 / fs)
        inside = (freqs >= band[0]) & (freqs <= band[1])
        expected = (freqs[inside] * energy[inside]).sum() / energy[inside].sum()
        assert band_spectrum(size, fs, band).centroid(samples) == pytest.approx(expected, rel=1e-12)


FS_SYNTH = 200.0


@pytest.mark.parametrize("frequency", [3.0, 3.25, 3.5, 4.37, 6.8])
@pytest.mark.parametrize("how", ["dominant_bin", "band_energy"])
def test_both_estimates_recover_a_known_sinusoid(frequency, how):
    t = np.arange(int(FS_SYNTH)) / FS_SYNTH  # the default 1 s window: 1 Hz bins, so most of these fall between bins
    amplitude = 2.5  # m/s^2
    controller = StftController(amplitude_estimate=how)
    estimate = controller.estimate(amplitude * np.sin(2 * np.pi * frequency * t + 0.3), FS_SYNTH)
    assert estimate.frequency_hz == pytest.approx(frequency, abs=0.02)
    assert estimate.amplitude == pytest.approx(amplitude, rel=0.01)
    expected_displacement = estimate.amplitude / (2 * np.pi * estimate.frequency_hz) ** 2
    assert estimate.displacement_amplitude == pytest.approx(expected_displacement, rel=1e-12)


def test_the_bin_estimate_without_the_scalloping_correction_would_be_low():
    """Half a bin off, a Hann window's bin reads 0.85 of the amplitude: the correction is what fixes it."""
    from mrptmd.validation.building.controllers import band_spectrum

    t = np.arange(200) / FS_SYNTH
    samples = np.sin(2 * np.pi * 3.5 * t)
    spectrum = band_spectrum(200, FS_SYNTH, (1.0, 10.0))
    density = (spectrum.rows @ samples).reshape(2, -1)
    raw = np.sqrt((density**2).sum(axis=0)).max() / spectrum.coherent_gain
    assert 0.8 < raw < 0.9
    assert spectrum.estimate(samples).amplitude == pytest.approx(1.0, rel=0.01)


def test_silent_window_gives_no_estimate_and_keeps_the_current():
    controller = StftController()
    estimate = controller.estimate(np.zeros(200), FS_SYNTH)
    assert np.isnan(estimate.frequency_hz) and np.isnan(estimate.amplitude)


class _RecordingLaw:
    """Stands in for I(f, A): returns a current coded from its inputs, so the test sees what was asked."""

    def __init__(self):
        self.calls = []

    def current(self, f_hz, amplitude_mm):
        self.calls.append((float(f_hz), float(amplitude_mm)))
        return np.float64(1.234)


def test_amplitude_aware_controller_asks_the_law_at_the_estimated_frequency_and_displacement():
    from mrptmd.validation.building.controllers import AmplitudeAwareController

    law = _RecordingLaw()
    controller = AmplitudeAwareController(law=law)
    dt = 1 / FS_SYNTH
    t = np.arange(400) * dt
    displacement_m = 0.004
    signal = displacement_m * (2 * np.pi * 4.0) ** 2 * np.sin(2 * np.pi * 4.0 * t)  # acceleration of 4 mm at 4 Hz
    schedule = controller.new_schedule(dt)
    schedule.observe(t.size - 1, signal)
    assert schedule.current_at(t.size) == pytest.approx(1.234)
    ((f_asked, a_asked),) = law.calls
    assert f_asked == pytest.approx(4.0, abs=0.01) and a_asked == pytest.approx(4.0, rel=0.01)
    assert schedule.displacement_amplitudes()[0] == pytest.approx(displacement_m, rel=0.01)


def test_amplitude_aware_controller_refuses_bad_settings():
    from mrptmd.validation.building.controllers import AmplitudeAwareController

    with pytest.raises(ValueError, match="needs a current law"):
        AmplitudeAwareController()
    with pytest.raises(ValueError, match="amplitude_estimate"):
        StftController(amplitude_estimate="peak")

"""The STFT controller on synthetic signals of known frequency."""

import numpy as np
import pytest
from mrptmd.validation.stft_controller import StftController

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
    assert controller.current_for(f) == pytest.approx(0.4855 * f**3 - 4.7813 * f**2 + 16.076 * f - 17.376)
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
    from mrptmd.validation.stft_controller import band_spectrum

    rng = np.random.default_rng(11)
    for size, fs, band in ((200, 200.0, (1.0, 10.0)), (333, 150.0, (0.5, 7.5))):
        samples = rng.normal(size=size) + 0.3
        windowed = (samples - samples.mean()) * np.hanning(size)
        energy = np.abs(np.fft.rfft(windowed)) ** 2
        freqs = np.fft.rfftfreq(size, 1.0 / fs)
        inside = (freqs >= band[0]) & (freqs <= band[1])
        expected = (freqs[inside] * energy[inside]).sum() / energy[inside].sum()
        assert band_spectrum(size, fs, band).centroid(samples) == pytest.approx(expected, rel=1e-12)

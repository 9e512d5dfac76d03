"""What a test chain asks of the platform (building.platform): closed forms on a sine, and the records' own demand."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mrptmd.validation.building import platform
from mrptmd.validation.building.records import Record
from mrptmd.validation.building.simulation import G, Similitude
from mrptmd.validation.building.test_chain import IDEAL_CHAIN

UNIT = Similitude(time_scale=1.0, acceleration_scale=1.0)


def _sine(frequency_hz=2.0, amplitude_mm=5.0, duration_s=60.0, dt=0.002, ramp_s=10.0) -> Record:
    """The acceleration of a table moving x = X e(t) sin(w t), e a raised-cosine ramp up and down: it starts and
    ends at rest, so the baseline correction has no drift to remove, and a filter's start has died away in its
    middle, where the stroke is 2X."""
    t = np.arange(int(round(duration_s / dt))) * dt
    share = np.clip(np.minimum(t, duration_s - t) / ramp_s, 0.0, 1.0)
    x = 1e-3 * amplitude_mm * (0.5 - 0.5 * np.cos(np.pi * share)) * np.sin(2 * np.pi * frequency_hz * t)
    acceleration = np.gradient(np.gradient(x, dt), dt)
    return Record("sine", "test sine", Path("sine"), dt, acceleration / G)


def test_a_sine_asks_its_closed_form_stroke_velocity_and_acceleration():
    """x = X sin(w t) in the middle: a stroke of 2X, a peak velocity X w and a peak acceleration X w^2."""
    f, amplitude_mm = 2.0, 5.0
    w = 2 * math.pi * f
    found = platform.demand(_sine(f, amplitude_mm), UNIT)
    assert found["stroke_pp_mm"] == pytest.approx(2 * amplitude_mm, rel=1e-3)
    assert found["peak_displacement_mm"] == pytest.approx(amplitude_mm, rel=1e-3)
    assert found["peak_velocity_mm_s"] == pytest.approx(amplitude_mm * w, rel=1e-3)
    assert found["peak_acceleration_g"] == pytest.approx(1e-3 * amplitude_mm * w**2 / G, rel=1e-3)


@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_a_high_passed_table_moves_by_the_filters_gain_at_the_sines_frequency(ratio):
    """The second-order Butterworth high-pass at f_c passes a sine at f by r^2 / sqrt(1 + r^4), r = f / f_c: the
    stroke scales by that."""
    f = 2.0
    cutoff = f / ratio
    gain = ratio**2 / math.sqrt(1 + ratio**4)
    ideal = platform.demand(_sine(f), UNIT)
    filtered = platform.demand(_sine(f), UNIT, replace(IDEAL_CHAIN, table_highpass_hz=cutoff))
    assert filtered["stroke_pp_mm"] / ideal["stroke_pp_mm"] == pytest.approx(gain, rel=5e-3)


def test_a_constant_acceleration_offset_is_removed_and_a_drift_free_record_is_left_as_it_is():
    """The offset a_0 integrates to a_0 t^2 / 2, a displacement no table makes: the stroke is the clean record's.
    A record that ends at rest where it began has no offset to remove: its stroke is its plain double integral."""
    clean = _sine()
    offset = replace(clean, acceleration_g=clean.acceleration_g + 1e-3)
    assert platform.demand(offset, UNIT)["stroke_pp_mm"] == pytest.approx(
        platform.demand(clean, UNIT)["stroke_pp_mm"], rel=2e-3
    )
    dt = clean.dt
    plain = np.cumsum(np.cumsum(clean.acceleration_g * G) * dt) * dt
    assert platform.demand(clean, UNIT)["stroke_pp_mm"] == pytest.approx(1000 * np.ptp(plain), rel=2e-3)
    _, x, v, _ = platform.table_motion(offset, UNIT)
    assert x[0] == 0.0 and v[0] == 0.0  # from rest


def test_the_amplitude_factor_and_the_time_scale_enter_as_similitude_says():
    """Stroke ~ acceleration x time^2: twice the gain doubles it, a 1:4 time scale divides it by 16 (the
    acceleration scale 1/4 / (1/4)^2 = 4 times), so 4/16 in all."""
    record = _sine()
    base = platform.demand(record, UNIT)["stroke_pp_mm"]
    assert platform.demand(record, replace(UNIT, amplitude_factor=2.0))["stroke_pp_mm"] == pytest.approx(2 * base)
    model = platform.demand(record, Similitude())["stroke_pp_mm"]
    scale = Similitude()
    assert model == pytest.approx(base * scale.acceleration_scale * scale.time_scale**2, rel=1e-3)


def test_the_records_demand_is_the_frequency_domain_one(some_records):
    """A second method: the displacement spectrum A(w) / -w^2 with content below 0.1 Hz removed."""
    similitude = Similitude(amplitude_factor=1.3)
    for record in some_records.values():
        dt, a = similitude.scaled(record)
        n = 4 * a.size
        spectrum, f = np.fft.rfft(a, n), np.fft.rfftfreq(n, dt)
        displacement_spectrum = np.zeros_like(spectrum)
        keep = f >= 0.1
        displacement_spectrum[keep] = spectrum[keep] / -((2 * np.pi * f[keep]) ** 2)
        d = np.fft.irfft(displacement_spectrum, n)[: a.size]
        found = platform.demand(record, similitude)["stroke_pp_mm"]
        # The two methods remove a record's baseline differently (an offset from rest, content below 0.1 Hz), which
        # moves the stroke by some per cent; a method error would move it by far more.
        assert found == pytest.approx(1000 * (d.max() - d.min()), rel=0.1), record.name


@pytest.mark.parametrize("limit_mm", [2.0, 5.0, 20.0])
def test_a_stroke_limited_table_moves_s_tanh_x_over_s(limit_mm):
    """x_table = S tanh(x / S): a sine of amplitude X reaches S tanh(X / S), whatever the limit (far above it: X)."""
    amplitude_mm = 5.0
    found = platform.demand(_sine(2.0, amplitude_mm), UNIT, replace(IDEAL_CHAIN, table_stroke_mm=limit_mm))
    expected = limit_mm * math.tanh(amplitude_mm / limit_mm)
    assert found["peak_displacement_mm"] == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("limit_mm_s", [20.0, 60.0, 300.0])
def test_a_velocity_limited_table_moves_at_v_tanh_v_over_v(limit_mm_s):
    """v_table = V tanh(v / V): a sine of peak velocity X w reaches V tanh(X w / V)."""
    amplitude_mm, f = 5.0, 2.0
    peak = amplitude_mm * 2 * math.pi * f
    found = platform.demand(_sine(f, amplitude_mm), UNIT, replace(IDEAL_CHAIN, table_velocity_mm_s=limit_mm_s))
    assert found["peak_velocity_mm_s"] == pytest.approx(limit_mm_s * math.tanh(peak / limit_mm_s), rel=2e-3)


def test_platform_limits_are_refused_outside_their_range_by_name():
    from mrptmd.base.errors import InputError

    for name in ("table_stroke_mm", "table_velocity_mm_s"):
        with pytest.raises(InputError, match=name):
            replace(IDEAL_CHAIN, **{name: 0.0})

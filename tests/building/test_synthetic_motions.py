"""Synthetic motions: their spectrum against the analytical Kanai-Tajimi / Clough-Penzien density, and files."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.signal

from mrptmd.validation.building import synthetic_motions as sm
from mrptmd.validation.building.records import load_file


@pytest.mark.parametrize("site_name", ["soft", "firm"])
def test_stationary_spectrum_is_the_analytical_density(site_name):
    site = sm.SITES[site_name]
    estimates = []
    for seed in range(12):
        x = sm.stationary(site, seed, n=2**14, white_density=2.0)
        f, p = scipy.signal.welch(x, fs=1 / site.dt_s, nperseg=1024)
        estimates.append(p)
    mean = np.mean(estimates, axis=0)
    band = (f > 0.3 * site.site_frequency_hz) & (f < 10.0)
    ratio = mean[band] / sm.density(site, f[band], 2.0)
    assert np.median(ratio) == pytest.approx(1.0, abs=0.04)
    assert np.mean(np.abs(ratio - 1) < 0.2) > 0.9  # Welch's own scatter over 12 x 31 segments
    peak = f[band][np.argmax(mean[band])]
    assert abs(peak - site.site_frequency_hz) < 0.35 * site.site_frequency_hz + 0.2


def test_highpass_removes_the_low_frequencies_the_kanai_tajimi_filter_passes():
    site = sm.SITES["firm"]
    f = np.array([0.01, 0.05])
    kanai_tajimi_only = replace(site, highpass_frequency_hz=1e-6)
    assert np.all(sm.density(site, f, 1.0) < 0.01 * sm.density(kanai_tajimi_only, f, 1.0))


def test_motions_are_seeded_enveloped_scaled_and_read_back(tmp_path):
    site = replace(sm.SITES["firm"], duration_s=8.0, rise_s=1.0, strong_end_s=4.0)
    t, a = sm.motion(site, seed=3)
    assert np.abs(a).max() == pytest.approx(site.pga_g)
    assert np.abs(a[t > 7.5]).max() < np.abs(a[(t > 1) & (t < 4)]).max()  # the envelope decays
    first, second = sm.write_family(tmp_path / "a", site, 2, seed=3), sm.write_family(tmp_path / "b", site, 2, seed=3)
    assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]
    assert first[0].read_bytes() != first[1].read_bytes()
    record = load_file(first[0])
    assert record.dt == pytest.approx(site.dt_s) and record.pga_g == pytest.approx(site.pga_g, rel=1e-6)
    np.testing.assert_allclose(record.acceleration_g, a, atol=1e-8)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"site_damping": 0.0}, "site_damping"),
        ({"rise_s": 50.0}, "rise_s"),
        ({"dt_s": 5.0}, "dt_s"),
        ({"site_frequency_hz": 80.0}, "Nyquist"),
    ],
)
def test_sites_refuse_meaningless_settings(change, message):
    with pytest.raises(ValueError, match=message):
        replace(sm.SITES["firm"], **change)

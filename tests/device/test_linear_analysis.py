"""python-control models of the linear modes and the describing function of the Jenkin element."""

import numpy as np
import pytest

from mrptmd.validation.device import linear_analysis
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector


def test_mode_systems_have_the_analytic_rigid_frame_frequencies():
    p = parameter_vector({"k_a": 1.0e9, "c_a": 1.0e4})
    free, _ = linear_analysis.natural_frequencies("slip", p)
    locked, _ = linear_analysis.natural_frequencies("stick", p)
    m, g, length, k_p = 1.75, 9.81, 0.07, 1.67 * (41 / 9) ** 2
    assert free[0] == pytest.approx(np.sqrt(g / length) / (2 * np.pi), rel=1e-4)
    assert locked[0] == pytest.approx(np.sqrt((k_p + m * g * length) / (m * length**2)) / (2 * np.pi), rel=1e-4)


def test_describing_function_limits_and_dissipation():
    k_p, t_y, omega = 34.66, 0.5, 20.0
    theta_y = t_y / k_p
    k_eq, c_eq = linear_analysis.describing_function(
        [0.5 * theta_y, theta_y * (1 + 1e-9), 1e4 * theta_y], k_p, t_y, omega
    )
    assert k_eq[0] == k_p and c_eq[0] == 0
    assert k_eq[1] == pytest.approx(k_p, rel=1e-3)
    assert k_eq[2] < 1e-3 * k_p
    amplitude = 3 * theta_y
    _, c = linear_analysis.describing_function(amplitude, k_p, t_y, omega)
    hysteresis_loop = 4 * t_y * (amplitude - theta_y)
    assert np.pi * float(c) * omega * amplitude**2 == pytest.approx(hysteresis_loop, rel=1e-12)


def test_describing_function_stiffness_matches_the_first_harmonic_of_a_simulated_loop():
    """Drive the element with theta = A cos(wt) and project its torque on cos: that is k_eq*A."""
    k_p, t_y, amplitude = 10.0, 1.0, 0.35
    phase = np.linspace(0, 2 * np.pi, 20001)[:-1]
    theta = amplitude * np.cos(phase)
    slider, torque = 0.0, np.empty_like(theta)
    for _ in range(2):  # the second cycle is periodic
        for k, th in enumerate(theta):
            trial = k_p * (th - slider)
            if abs(trial) > t_y:
                slider = th - np.sign(trial) * t_y / k_p
                trial = np.sign(trial) * t_y
            torque[k] = trial
    in_phase = 2 * np.mean(torque * np.cos(phase))
    k_eq, _ = linear_analysis.describing_function(amplitude, k_p, t_y, 1.0)
    assert in_phase == pytest.approx(float(k_eq) * amplitude, rel=1e-3)


def test_equivalent_linear_resonance_is_close_to_the_time_domain_one():
    p = parameter_vector()
    freqs = np.round(np.arange(3.0, 4.01, 0.05), 2)
    _, df_abs, _ = linear_analysis.equivalent_linear_sweep(p, 1.0, freqs)
    sim = sine_response(freqs, 1.0, coupling="finite")  # the describing function is of the finite-coupling model
    assert abs(freqs[np.argmax(df_abs)] - freqs[np.argmax(sim.absolute_transmissibility)]) <= 0.15


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="mode must be"):
        linear_analysis.mode_system("locked", parameter_vector())

"""The generated MR chain against Eq. 1-5 evaluated by hand from the published coefficients."""

import math

import numpy as np

from mrptmd.generated import mr_torque
from mrptmd.validation.parameters import parameter_vector


def _by_hand(current):
    b_i = -0.0636 * current**2 + 0.5709 * current
    b_o = -0.0385 * current**2 + 0.3311 * current

    def h(b):
        return 60.7433 * b**3 + 105.8471 * b**2 + 33.5748 * b

    def tau(hh):
        return -0.7980 * hh**2 + 323.3040 * hh + 3439.95

    return 2 * math.pi * (tau(h(b_i)) * 0.01 * 0.015**2 + tau(h(b_o)) * 0.014 * 0.02**2)


def test_chain_matches_eq1_to_eq5():
    p = parameter_vector()
    for current in np.linspace(0.0, 3.0, 13):
        assert math.isclose(float(mr_torque.damper_yield_torque(current, p)), _by_hand(current), rel_tol=1e-12)


def test_zero_current_torque_comes_from_the_yield_stress_intercept():
    """Eq. 4 has tau_y(0) = 3439.95 Pa, so T_MR,y(0 A) = 2*pi*tau_0*(w_i*r_i^2 + w_o*r_o^2) > 0."""
    p = parameter_vector()
    expected = 2 * math.pi * 3439.95 * (0.01 * 0.015**2 + 0.014 * 0.02**2)
    assert math.isclose(float(mr_torque.damper_yield_torque(0.0, p)), expected, rel_tol=1e-12)
    assert math.isclose(expected, 0.16967, rel_tol=1e-4)


def test_pendulum_referred_yield_torque_uses_the_ring_ratio():
    p = parameter_vector()
    ratio = 41 / (41 + 9)
    for current in (0.0, 1.8, 3.0):
        assert math.isclose(
            float(mr_torque.pendulum_yield_torque(current, p)),
            ratio * float(mr_torque.damper_yield_torque(current, p)),
            rel_tol=1e-12,
        )
    assert math.isclose(float(mr_torque.pendulum_stiffness(p)), 1.67 * (41 / 9) ** 2, rel_tol=1e-12)


def test_torque_increases_monotonically_over_the_fitted_range():
    p = parameter_vector()
    torque = mr_torque.damper_yield_torque(np.linspace(0.0, 3.0, 301), p)
    assert np.all(np.diff(torque) > 0)

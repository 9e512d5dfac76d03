"""The CasADi least-squares fits: synthetic truth, constraints and bad input."""

import numpy as np
import pytest

from mrptmd.validation.numerics.fitting import fit_polynomial
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.published.eq24 import COEFFICIENTS as EQ24
from mrptmd.validation.studies import fit_study


def test_every_curve_fit_recovers_synthetic_truth_within_four_standard_errors():
    table = fit_study.synthetic_truth(fit_study.curve_specs(parameter_vector(), EQ24))
    assert set(table["curve"]) == {"flux_inner", "flux_outer", "field_strength", "yield_stress", "current_frequency"}
    assert table["converged"].all()
    assert (table["z_score"].abs() < 4).all(), table[["curve", "power", "z_score"]]


def test_published_samples_recover_the_published_coefficients():
    table = fit_study.published_curve_samples(fit_study.curve_specs(parameter_vector(), EQ24))
    np.testing.assert_allclose(table["fitted"], table["published"], rtol=1e-6)


def test_through_origin_drops_the_constant():
    x = np.linspace(0, 3, 20)
    fit = fit_polynomial(x, 0.5 * x - 0.06 * x**2 + 0.1, 2, through_origin=True)
    assert fit.powers == (1, 2)


def test_monotone_constraint_binds_on_a_curve_that_turns_over():
    x = np.linspace(0, 2, 40)
    y = x - 0.4 * x**2  # maximum at x = 1.25
    free = fit_polynomial(x, y, 2)
    constrained = fit_polynomial(x, y, 2, monotone="increasing")
    np.testing.assert_allclose(free.coefficients, [0, 1, -0.4], atol=1e-7)
    derivative = constrained.coefficient(1) + 2 * constrained.coefficient(2) * x
    assert np.all(derivative >= -1e-7) and constrained.active_constraints >= 1
    assert constrained.rmse > free.rmse


def test_published_yield_stress_curve_turns_over_inside_its_range():
    h, tau = fit_study.yield_stress_vertex(parameter_vector())
    assert h == pytest.approx(323.304 / (2 * 0.798))
    assert 200 < h < 205 and tau > 36000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (([0, 1, 2], [0, 1]), "same length"),
        (([0, 1, np.nan, 3], [0, 1, 2, 3]), "finite"),
        (([0, 1, 2], [0, 1, 2]), "need more samples"),
    ],
)
def test_bad_fit_input_is_refused(args, message):
    with pytest.raises(ValueError, match=message):
        fit_polynomial(*args, degree=2)


def test_unknown_monotone_option_is_refused():
    with pytest.raises(ValueError, match="monotone must be"):
        fit_polynomial(np.arange(5.0), np.arange(5.0), 1, monotone="up")

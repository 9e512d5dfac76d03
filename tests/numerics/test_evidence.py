"""The evidence routine against problems whose evidence is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.stats

from mrptmd.base.errors import InputError
from mrptmd.validation.numerics import evidence


@pytest.mark.parametrize(("ssr", "n"), [(0.45, 20), (3.0, 20), (1e-3, 3), (50.0, 20), (0.2, 1)])
def test_the_discrepancy_scale_is_integrated_out_as_quadrature_does_it(ssr, n):
    low, high = evidence.SIGMA_BOUNDS

    def integrand(sigma):
        gaussian = (2 * math.pi * sigma**2) ** (-n / 2) * math.exp(-ssr / (2 * sigma**2))
        return gaussian / (sigma * math.log(high / low))

    peak = min(max(math.sqrt(ssr / n), low), high)
    quadrature = scipy.integrate.quad(integrand, low, high, points=[peak], limit=400, epsrel=1e-12)[0]
    assert float(evidence.log_marginal_gaussian(ssr, n)) == pytest.approx(math.log(quadrature), abs=1e-8)


def test_a_residual_far_outside_every_scale_is_very_unlikely_never_nan():
    values = evidence.log_marginal_gaussian(np.array([1e4, 1e6]), 20)
    assert np.all(np.isfinite(values)) and values[1] < values[0] < -1000


def test_a_known_scale_is_the_gaussian_density_and_a_failed_run_has_no_likelihood():
    r = np.array([[0.1, -0.2, 0.3], [0.1, np.nan, 0.0]])
    groups = [evidence.Group("a", (0, 1, 2), 0.5)]
    values = evidence.grouped_log_likelihood(r, groups)
    assert values[0] == pytest.approx(scipy.stats.norm.logpdf(r[0], 0, 0.5).sum())
    assert values[1] == -np.inf


def test_laplace_is_exact_on_a_linear_gaussian_problem_from_a_point_off_its_peak():
    rng = np.random.default_rng(3)
    design = rng.normal(size=(12, 2))
    data = design @ np.array([0.3, -0.2]) + 0.1 * rng.normal(size=12)
    groups = [evidence.Group("all", tuple(range(12)), 0.1)]
    low, high = -5 * np.ones(2), 5 * np.ones(2)
    peak = np.linalg.lstsq(design, data, rcond=None)[0]
    found = evidence.laplace_log_evidence(design @ (peak + 0.01) - data, design, groups, low, high)
    curvature = design.T @ design / 0.1**2
    exact = (
        float(evidence.grouped_log_likelihood((design @ peak - data)[None], groups)[0])
        + math.log(2 * math.pi)
        - 0.5 * np.linalg.slogdet(curvature)[1]
        - 2 * math.log(10.0)
    )
    assert found == pytest.approx(exact, abs=1e-9)
    flat = np.column_stack([design[:, 0], np.zeros(12)])  # a constant the data do not see: no Gaussian
    assert math.isnan(evidence.laplace_log_evidence(design @ peak - data, flat, groups, low, high))


def test_the_sampler_finds_a_box_truncated_gaussians_evidence_within_its_error():
    mean, width = np.array([0.2, -0.3]), 0.05
    low, high = -np.ones(2), np.ones(2)

    def log_likelihood(xs):
        return scipy.stats.norm.logpdf(xs, mean, width).sum(axis=1)

    mass = scipy.stats.norm.cdf((high - mean) / width) - scipy.stats.norm.cdf((low - mean) / width)
    exact = float(np.sum(np.log(mass)) - np.sum(np.log(high - low)))  # log(1/4): the prior's density
    found = evidence.log_evidence(log_likelihood, low, high, evidence.EvidenceSettings(live=100, effective=400))
    assert found.converged and found.effective >= 400
    # four of its own standard errors (the shells' volumes carry an error the estimate does not count)
    assert abs(found.log_z - exact) <= 4 * found.error, (found.log_z, exact, found.error)
    draws = found.resample(2000)
    assert np.allclose(draws.mean(axis=0), mean, atol=0.01) and np.allclose(draws.std(axis=0), width, rtol=0.15)


def test_a_sampler_stopped_at_its_budget_says_so():
    def log_likelihood(xs):
        return scipy.stats.norm.logpdf(xs, 0.0, 0.01).sum(axis=1)

    settings = evidence.EvidenceSettings(live=50, effective=5000, batch=25, max_calls=200)
    found = evidence.log_evidence(log_likelihood, -np.ones(2), np.ones(2), settings)
    assert not found.converged and found.calls <= 200 + 25
    assert found.record()["evidence_converged"] is False


def test_the_discrepancy_draws_follow_their_conditional_posterior():
    rng = np.random.default_rng(0)
    residuals = np.tile(0.2 * rng.standard_normal(40), (20000, 1))
    group = evidence.Group("cells", tuple(range(40)))
    sigma = evidence.sigma_posterior_draws(residuals, group, rng)
    ssr = float(residuals[0] @ residuals[0])
    # 1/sigma^2 ~ Gamma(n/2, rate ssr/2) (the bounds are far): mean n/ssr, variance 2n/ssr^2
    precision = 1 / sigma**2
    assert precision.mean() == pytest.approx(40 / ssr, rel=0.02)
    assert precision.var() == pytest.approx(2 * 40 / ssr**2, rel=0.1)


@pytest.mark.parametrize("field", ["live", "effective", "batch", "max_calls"])
def test_settings_below_one_are_refused_by_name(field):
    with pytest.raises(InputError, match=field):
        evidence.EvidenceSettings(**{field: 0})


def test_bad_bounds_are_refused():
    with pytest.raises(InputError, match="sigma_bounds"):
        evidence.log_marginal_gaussian(1.0, 3, (1.0, 0.5))
    with pytest.raises(InputError, match="high > low"):
        evidence.log_evidence(lambda xs: np.zeros(len(xs)), np.ones(2), np.ones(2))

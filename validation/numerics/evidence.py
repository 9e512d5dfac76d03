"""Model evidence: the log marginal likelihood of a calibration, by nested importance sampling (nautilus).

The statistical model (the same for every problem that uses it):

- the residuals fall in groups (e.g. a record's displacement cells, its acceleration cells, the rig), each of
  independent Gaussian errors with its own scale sigma_g;
- a group's sigma_g is either fixed (a stated measurement precision: the residuals are already divided by it) or a
  model discrepancy, unknown, log-uniform on ``SIGMA_BOUNDS`` and integrated out in closed form
  (``log_marginal_gaussian``), so the sampler sees only the model's constants;
- the constants' prior is uniform inside their bounds (in log coordinates: log-uniform in the constants).

``log_evidence`` integrates that likelihood over the prior with nautilus (Lange 2023, MNRAS 525, 3181), chosen over
dynesty and UltraNest because it takes the likelihood of a whole batch of points in one call (the building runs of a
batch are one compiled call, ``building.batch``) and needs several times fewer likelihood calls for the same
evidence precision on low-dimensional problems; it is pure Python (scikit-learn's networks). Its error is the
importance-sampling error of the estimate, 1/sqrt(effective sample size); the volumes of its shells carry an error
it does not report, so a study checks the estimate with another seed (``Evidence.seed``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.special

from mrptmd.base.errors import InputError

# A discrepancy scale on log-ratios: 1 % (below any cell's transcription) to a factor of e (a model off by 170 %).
SIGMA_BOUNDS = (0.01, 1.0)


def _log_upper_gamma(a: float, x: np.ndarray) -> np.ndarray:
    """log of the regularised upper incomplete gamma Q(a, x), finite where Q underflows (its large-x asymptote)."""
    x = np.asarray(x, dtype=float)
    with np.errstate(divide="ignore"):
        direct = np.log(scipy.special.gammaincc(a, x))
    asymptote = (a - 1) * np.log(np.maximum(x, 1e-300)) - x - scipy.special.gammaln(a)
    return np.where(np.isfinite(direct), direct, asymptote)


def log_marginal_gaussian(ssr, n: int, sigma_bounds=SIGMA_BOUNDS) -> np.ndarray:
    """log of the likelihood of ``n`` iid N(0, sigma^2) residuals with sum of squares ``ssr``, sigma integrated out
    under a log-uniform prior on ``sigma_bounds``:

        int p(sigma) (2 pi sigma^2)^(-n/2) exp(-ssr / (2 sigma^2)) dsigma
            = (pi ssr)^(-n/2) Gamma(n/2) [Q(n/2, t_high) - Q(n/2, t_low)] / (2 log(high/low)),

    with t = ssr / (2 sigma^2) at the bounds and Q the regularised upper incomplete gamma."""
    low, high = sigma_bounds
    if not (0 < low < high and math.isfinite(high)):
        raise InputError(f"sigma_bounds = {sigma_bounds!r}: must be 0 < low < high < inf")
    if n < 1:
        raise InputError(f"n = {n}: a group needs at least one residual")
    ssr = np.maximum(np.asarray(ssr, dtype=float), 1e-300)
    a = 0.5 * n
    upper = _log_upper_gamma(a, ssr / (2 * high**2))  # log Q at t_high (the larger of the two Q)
    lower = _log_upper_gamma(a, ssr / (2 * low**2))
    with np.errstate(divide="ignore"):
        difference = upper + np.log1p(-np.exp(np.minimum(lower - upper, 0.0)))
    difference = np.where(lower < upper, difference, upper - 50.0)  # the two bounds' tails alike: sigma pinned
    return -a * np.log(math.pi * ssr) + scipy.special.gammaln(a) + difference - math.log(2 * math.log(high / low))


@dataclass(frozen=True)
class Group:
    """The residuals at ``indices`` of a residual vector; ``sigma`` None is a discrepancy (integrated out), a number
    is a known scale the residuals are divided by first."""

    name: str
    indices: tuple[int, ...]
    sigma: float | None = None


def grouped_log_likelihood(residuals: np.ndarray, groups, sigma_bounds=SIGMA_BOUNDS) -> np.ndarray:
    """The log-likelihood of each row of ``residuals`` (m, n) under ``groups``; a row with a non-finite residual is
    -inf (a run that failed carries no likelihood)."""
    r = np.atleast_2d(np.asarray(residuals, dtype=float))
    total = np.zeros(r.shape[0])
    for group in groups:
        part = r[:, list(group.indices)]
        count = part.shape[1]
        if group.sigma is None:
            total += log_marginal_gaussian(np.sum(part**2, axis=1), count, sigma_bounds)
        else:
            scaled = part / group.sigma
            total += -0.5 * np.sum(scaled**2, axis=1) - count * math.log(group.sigma * math.sqrt(2 * math.pi))
    return np.where(np.all(np.isfinite(r), axis=1), total, -np.inf)


def sigma_posterior_draws(residuals: np.ndarray, group: Group, rng, sigma_bounds=SIGMA_BOUNDS) -> np.ndarray:
    """Draws of a discrepancy group's sigma given the residuals of each row (its conditional posterior: 1/sigma^2 is
    Gamma(n/2, rate ssr/2), truncated to ``sigma_bounds``), one per row."""
    r = np.atleast_2d(np.asarray(residuals, dtype=float))[:, list(group.indices)]
    shape, rate = 0.5 * r.shape[1], 0.5 * np.sum(r**2, axis=1)
    low, high = sigma_bounds
    # Inverse-CDF sampling inside the truncation: precision tau in [1/high^2, 1/low^2].
    cdf_low = scipy.special.gammainc(shape, rate / high**2)
    cdf_high = scipy.special.gammainc(shape, rate / low**2)
    u = cdf_low + rng.random(r.shape[0]) * (cdf_high - cdf_low)
    tau = scipy.special.gammaincinv(shape, np.clip(u, 1e-300, 1 - 1e-16)) / np.maximum(rate, 1e-300)
    return np.clip(1 / np.sqrt(tau), low, high)


def laplace_log_evidence(residuals, jacobian, groups, low, high) -> float:
    """The Laplace approximation of the log evidence about a least-squares optimum: the grouped likelihood's
    Gauss-Newton curvature (a discrepancy group weighs as n/SSR, a known one as 1/sigma^2), one Newton step from the
    optimum to the likelihood's own peak (the least-squares weights are not the likelihood's), the uniform prior's
    volume. NaN where the curvature is singular (a constant the data do not see: no Gaussian describes it)."""
    r, jac = np.asarray(residuals, dtype=float), np.asarray(jacobian, dtype=float)
    k = jac.shape[1]
    curvature, gradient = np.zeros((k, k)), np.zeros(k)
    for group in groups:
        rows = list(group.indices)
        part, slope = r[rows], jac[rows]
        weight = len(rows) / max(float(part @ part), 1e-300) if group.sigma is None else 1 / group.sigma**2
        curvature += weight * slope.T @ slope
        gradient -= weight * slope.T @ part
    sign, log_det = np.linalg.slogdet(curvature)
    if sign <= 0 or not np.isfinite(log_det):
        return math.nan
    peak = float(grouped_log_likelihood(r[None, :], groups)[0]) + 0.5 * float(
        gradient @ np.linalg.solve(curvature, gradient)
    )
    volume = float(np.sum(np.log(np.asarray(high, dtype=float) - np.asarray(low, dtype=float))))
    return peak + 0.5 * k * math.log(2 * math.pi) - 0.5 * log_det - volume


@dataclass(frozen=True)
class EvidenceSettings:
    live: int = 400  # nautilus' live points: the resolution of its shells
    effective: int = 2000  # the effective posterior sample size the run continues to
    batch: int = 64  # points a likelihood call takes (one batched building run)
    max_calls: int = 40000  # a guard: a run that reaches it has not converged
    seed: int = 0

    def __post_init__(self):
        for name in ("live", "effective", "batch", "max_calls"):
            if getattr(self, name) < 1:
                raise InputError(f"evidence {name} = {getattr(self, name)}: must be >= 1")

    def record(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Evidence:
    log_z: float
    error: float  # the importance-sampling error of log_z: 1 / sqrt(effective sample size)
    calls: int
    effective: float
    converged: bool  # False: the run stopped at ``max_calls``
    seconds: float
    seed: int
    points: np.ndarray  # (m, k) posterior points with ...
    log_weights: np.ndarray  # (m,) their normalised log importance weights
    log_likelihoods: np.ndarray  # (m,)

    def record(self) -> dict:
        return {
            "log_evidence": self.log_z,
            "log_evidence_error": self.error,
            "evidence_calls": self.calls,
            "evidence_effective": self.effective,
            "evidence_converged": self.converged,
            "evidence_seconds": self.seconds,
            "evidence_seed": self.seed,
        }

    def resample(self, count: int, seed: int = 0) -> np.ndarray:
        """``count`` equally weighted posterior points (multinomial on the weights)."""
        rng = np.random.default_rng(seed)
        weights = np.exp(self.log_weights - np.max(self.log_weights))
        return self.points[rng.choice(len(self.points), size=count, p=weights / weights.sum())]


def log_evidence(log_likelihood_batch, low, high, settings: EvidenceSettings = EvidenceSettings(), log=None):
    """The evidence of ``log_likelihood_batch`` (xs (m, k) -> (m,)) under a uniform prior on [low, high]."""
    import nautilus

    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if low.shape != high.shape or low.ndim != 1 or not np.all(high > low):
        raise InputError("evidence bounds: low and high must be vectors of one length with high > low everywhere")
    started = time.perf_counter()

    def prior(u):
        return low + np.asarray(u) * (high - low)

    def likelihood(xs):
        values = np.asarray(log_likelihood_batch(np.atleast_2d(xs)), dtype=float)
        # nautilus' networks learn from the likelihood's values: a failed run is very unlikely, not -inf.
        return np.where(np.isfinite(values), values, -1e300)

    sampler = nautilus.Sampler(
        prior,
        likelihood,
        n_dim=low.size,
        n_live=settings.live,
        n_batch=settings.batch,
        vectorized=True,
        pass_dict=False,
        seed=settings.seed,
    )
    chunk = max(settings.batch * 10, settings.live)
    success = False
    while not success and sampler.n_like < settings.max_calls:
        target = min(sampler.n_like + chunk, settings.max_calls)
        success = sampler.run(n_eff=settings.effective, n_like_max=target, discard_exploration=True, verbose=False)
        if log is not None:
            log(f"{sampler.n_like} likelihood calls, effective sample {sampler.n_eff:.0f} of {settings.effective}")
    points, log_w, log_l = sampler.posterior()
    effective = float(sampler.n_eff)
    return Evidence(
        log_z=float(sampler.log_z),
        error=1 / math.sqrt(max(effective, 1.0)),
        calls=int(sampler.n_like),
        effective=effective,
        converged=bool(success),
        seconds=time.perf_counter() - started,
        seed=settings.seed,
        points=np.asarray(points),
        log_weights=np.asarray(log_w),
        log_likelihoods=np.asarray(log_l),
    )

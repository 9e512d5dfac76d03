"""An identification's bands by a second and a third method, on request: each constant's profile likelihood (the
others refitted at each of its values) and the posterior (emcee's chain, ArviZ's diagnostics).

The Laplace band of ``identify`` is the curvature at the optimum; a profile follows the cost where the curvature
changes (a constant near a bound, a skewed valley). With the noise scale marginalised (Jeffreys), -log L is
n/2 log SSR, so a constant's 90 % profile interval is where n/2 log(SSR/SSR_min) <= chi2(0.9, 1)/2 = 1.353. The
posterior is that likelihood with a uniform prior within the constants' bounds (``numerics.posterior``): a chain
whose R-hat exceeds ``RHAT_LIMIT`` or whose effective sample is below ``MIN_ESS`` has not converged and says so.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.stats

from mrptmd.base.errors import InputError
from mrptmd.validation.numerics.calibration import calibrate
from mrptmd.validation.numerics.posterior import diagnostics, sample
from mrptmd.validation.studies.identify import CONSTANTS, IdentifyProblem

PROFILE_POINTS = 9  # a constant's values, over its Laplace band widened WIDTH times each side
WIDTH = 3.0
PROFILE_LIMIT = float(scipy.stats.chi2.ppf(0.9, 1)) / 2  # 1.353: the 90 % profile interval's rise of -log L
PROFILE_COLUMNS = ("name", "value", "ssr", "rise", "refit_converged")
RHAT_LIMIT, MIN_ESS = 1.01, 400  # the project's convergence criteria for a chain (as calibrate's)
POSTERIOR_COLUMNS = ("name", "mean", "sd", "q05", "q50", "q95", "r_hat", "ess_bulk")


def profile(
    fit: IdentifyProblem, x_opt: np.ndarray, se: np.ndarray, progress: Callable[[str], None] | None = None
) -> tuple[pd.DataFrame, dict[str, tuple[float | None, float | None]]]:
    """Each fitted constant's profile: its value over a grid, the others refitted from the optimum at each, the
    rise of -log L; and its 90 % profile interval (None at an end the grid does not cross: beyond it)."""
    n = fit.observed.size
    best = float(np.sum(fit.misfit(x_opt) ** 2))
    rows, intervals = [], {}
    for i, name in enumerate(fit.names):
        if progress:
            progress(f"profile of {name}")
        half = WIDTH * 1.6448536269514722 * se[i] if np.isfinite(se[i]) and se[i] > 0 else 0.5
        grid = np.clip(np.linspace(x_opt[i] - half, x_opt[i] + half, PROFILE_POINTS), fit.low[i], fit.high[i])
        others = [j for j in range(len(fit.names)) if j != i]
        rises = []
        for value in np.unique(grid):

            def at(y, value=value, i=i, others=others):
                x = np.empty(len(fit.names))
                x[i], x[others] = value, y
                return fit.misfit(x)

            if others:
                found = calibrate(
                    at,
                    fit.low[others],
                    fit.high[others],
                    [x_opt[others]],
                    tolerance=1e-8,
                    max_evaluations=300,
                    diff_step=1e-4,
                    names=[fit.names[j] for j in others],
                )
                ssr, converged = float(found.cost), bool(found.converged)
            else:
                ssr, converged = float(np.sum(at(np.array([])) ** 2)), True
            rise = 0.5 * n * math.log(max(ssr, 1e-300) / max(best, 1e-300))
            rises.append((float(value), rise))
            rows.append((name, CONSTANTS[name].value(value), ssr, rise, converged))
        intervals[name] = _interval(name, rises, x_opt[i])
    return pd.DataFrame(rows, columns=PROFILE_COLUMNS), intervals


def _interval(name: str, rises: list[tuple[float, float]], x: float) -> tuple[float | None, float | None]:
    """Where the profile crosses PROFILE_LIMIT either side of the optimum (linear between grid points)."""
    points = sorted(rises)
    ends = []
    for side in (-1, 1):
        chosen = [(v, r) for v, r in points if (v - x) * side >= 0]
        chosen = chosen if side > 0 else chosen[::-1]
        end = None
        for (v0, r0), (v1, r1) in zip(chosen, chosen[1:], strict=False):
            if r0 <= PROFILE_LIMIT < r1:
                end = CONSTANTS[name].value(v0 + (PROFILE_LIMIT - r0) / (r1 - r0) * (v1 - v0))
                break
        ends.append(end)
    return ends[0], ends[1]


@dataclass(frozen=True, eq=False)
class IdentifyFactory:
    """The identification's problem as the sampler builds it (once per process). Keyed by identity in the sampler's
    cache: its problem holds tables and arrays, which have no equality a dict could use."""

    fit: IdentifyProblem
    best: tuple[float, ...]

    def build(self):
        return self.fit.problem(self.best)


def posterior(
    fit: IdentifyProblem,
    x_opt: np.ndarray,
    steps: int,
    chain_path: Path,
    walkers: int | None = None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> tuple[pd.DataFrame, bool]:
    """emcee's chain of the fitted constants from the optimum (written to ``chain_path``; a stored one continued),
    its diagnostics per constant in the constants' own units, and whether it converged."""
    if not fit.names:
        raise InputError("--posterior: nothing to sample (no constant is fitted)")
    k = len(fit.names)
    walkers = walkers or max(4 * k, 8)
    chain = sample(
        IdentifyFactory(fit, tuple(float(v) for v in x_opt)),
        walkers,
        steps,
        chain_path,
        seed=seed,
        progress=progress,
        identity={"kind": "identify", "form": fit.form},
        vectorized=False,
    )
    discard = chain.chain.shape[0] // 2  # the first half is the chain finding the posterior's bulk
    found = diagnostics(chain.chain, fit.names, discard=discard, acceptance=chain.acceptance)
    rows = []
    converged = True
    for i, name in enumerate(fit.names):
        draws = np.array([CONSTANTS[name].value(v) for v in chain.chain[discard:, :, i].ravel()])
        stats = found["constants"][name]
        r_hat, ess = stats.get("r_hat"), stats.get("ess_bulk")
        converged &= r_hat is not None and ess is not None and r_hat <= RHAT_LIMIT and ess >= MIN_ESS
        rows.append((name, float(draws.mean()), float(draws.std()), *np.quantile(draws, (0.05, 0.5, 0.95)), r_hat, ess))
    return pd.DataFrame(rows, columns=POSTERIOR_COLUMNS), bool(converged)

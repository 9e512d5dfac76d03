"""The uncertainty of a calibration: the Laplace approximation at the optimum, and an MCMC posterior.

A ``Problem`` is a calibration stated without physics: the fitted constants (``names``, in the fitted
coordinates, e.g. their logarithms, within ``low``-``high``), the residual vector of the fitted cells
(``residuals(x)``, shape (n_data,), log-ratios of ours to the published values) and the judged cells
(``predictions(x)``, shape (n_pred,), the log of our predicted values, beside ``published_predictions``,
the log of the published ones).

The statistical model, the same for every problem:

- the residuals are independent Gaussian errors of one unknown scale sigma (on the log-ratios, so a
  relative error of the same size on every cell);
- sigma is marginalised under Jeffreys' prior p(sigma) ~ 1/sigma, which leaves
  log L(x) = -n/2 * log(SSR(x)) (+ a constant), SSR the sum of squared residuals, n = n_data;
- the prior on x is uniform inside the bounds (log p = -inf outside): in log coordinates a log-uniform
  prior on the constant itself.

``laplace`` linearises at the least-squares optimum (Gauss-Newton: s^2 (J^T J)^-1, s^2 = SSR/(n-k)); cheap,
k+1 evaluations. ``sample`` runs emcee's affine-invariant ensemble sampler (no gradients), its chain in an
HDF5 file that a later call resumes. ``diagnostics`` and ``predictive_bands`` summarise a chain.

The log-probability is evaluated where ``client`` says: in this process (None) or on Dask workers, each of
which builds the problem once from a picklable factory (an object with ``build() -> Problem``, hashable,
e.g. a frozen dataclass) and keeps it for the life of the worker process.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.stats

from mrptmd.base.errors import InputError

BAND = 0.90  # the central share of the prediction bands
CHAIN_GROUP = "mcmc"  # emcee's group in the chain file
MAX_SEED = 2**32 - 1  # the largest seed np.random.RandomState takes
IDENTITY_ATTR = "mrptmd_identity"  # what the chain is of (JSON), on the chain file's root
BALL = 1e-3  # the starting ball's radius, a share of each constant's bounds


@dataclass(frozen=True)
class Problem:
    names: tuple[str, ...]
    low: np.ndarray  # (k,) bounds in the fitted coordinates
    high: np.ndarray
    residuals: Callable[[np.ndarray], np.ndarray]  # x (k,) -> (n_data,)
    predictions: Callable[[np.ndarray], np.ndarray]  # x (k,) -> (n_pred,), log of predicted values
    published_predictions: np.ndarray  # (n_pred,), log of the published values
    best: np.ndarray | None = None  # the least-squares optimum, where known
    # xs (m, k) -> (m, n_data): ``residuals`` of every row in one call, where the problem can batch them
    residuals_batch: Callable[[np.ndarray], np.ndarray] | None = None


def log_probability(problem: Problem, x) -> float:
    """Uniform prior in the bounds, iid Gaussian log-ratio errors with sigma marginalised (Jeffreys):
    -n/2 log SSR. A non-finite residual (a run that failed) is -inf: the point is rejected, never averaged."""
    x = np.asarray(x, dtype=float)
    if not (np.all(x >= problem.low) and np.all(x <= problem.high)):
        return -math.inf
    r = np.asarray(problem.residuals(x), dtype=float)
    if not np.all(np.isfinite(r)):
        return -math.inf
    return -0.5 * r.size * math.log(max(float(r @ r), 1e-300))  # an exact fit: the largest value, not +inf


def log_probability_batch(problem: Problem, xs) -> np.ndarray:
    """``log_probability`` of every row of ``xs`` (m, k), the rows inside the bounds in one ``residuals_batch`` call."""
    xs = np.atleast_2d(np.asarray(xs, dtype=float))
    out = np.full(xs.shape[0], -math.inf)
    inside = np.all((xs >= problem.low) & (xs <= problem.high), axis=1)
    if inside.any():
        residuals = np.asarray(problem.residuals_batch(xs[inside]), dtype=float)
        for i, r in zip(np.flatnonzero(inside), residuals, strict=True):
            # Row by row, as log_probability computes it, so that a batched chain is the unbatched one to the bit.
            if np.all(np.isfinite(r)):
                out[i] = -0.5 * r.size * math.log(max(float(r @ r), 1e-300))
    return out


# ----------------------------------------------------------------------------------------------------------------
# Laplace


@dataclass(frozen=True)
class Laplace:
    names: tuple[str, ...]
    x: np.ndarray  # (k,) the optimum
    ssr: float
    s2: float  # SSR / (n - k): the residual variance
    covariance: np.ndarray  # (k, k) s^2 (J^T J)^-1
    standard_errors: np.ndarray  # (k,)
    correlation: np.ndarray  # (k, k)
    predictions: np.ndarray  # (n_pred,) at the optimum
    prediction_variance: np.ndarray  # (n_pred,) from the constants' covariance only (not the residual scatter)
    prediction_sd: np.ndarray  # (n_pred,) its square root
    band_low: np.ndarray  # (n_pred,) the linearised 90 % band of the prediction
    band_high: np.ndarray
    coverage: float  # share of published predictions inside the band
    at_bounds: tuple[str, ...]  # constants within a diff step of a bound: the linearisation is one-sided there


SINGULAR = ("refuse", "pseudo_inverse")


def laplace(problem: Problem, x_opt, diff_step: float = 1e-3, singular: str = "refuse") -> Laplace:
    """Gauss-Newton covariance at ``x_opt`` and linearised 90 % bands on every predicted cell (k+1 evaluations of
    the residuals and of the predictions, forward differences of relative step ``diff_step``, turned backwards at an
    upper bound; each divided by the step actually taken).

    ``singular`` says what a J^T J the data do not fix becomes: ``"refuse"`` (an ``InputError`` naming the
    constants along its weak direction: a posterior's first step, where a band would mean nothing) or
    ``"pseudo_inverse"`` (its Moore-Penrose inverse, the weak direction given no variance: a study's report of a
    fit that has a constant at a bound, whose row is shown and whose band is the others').
    """
    if singular not in SINGULAR:
        raise InputError(f"singular = {singular!r}: allowed {', '.join(SINGULAR)}")
    x = np.asarray(x_opt, dtype=float)
    k = x.size
    r0, p0 = np.asarray(problem.residuals(x), dtype=float), np.asarray(problem.predictions(x), dtype=float)
    n = r0.size
    if n <= k:
        raise InputError(f"Laplace needs more data than constants: {n} residuals for {k} constants")
    jac, gjac, steps = np.empty((n, k)), np.empty((p0.size, k)), np.empty(k)
    for i in range(k):
        step = diff_step * max(1.0, abs(x[i]))
        xi = x.copy()
        xi[i] = x[i] + step if x[i] + step <= problem.high[i] else x[i] - step
        steps[i] = xi[i] - x[i]
        jac[:, i] = (np.asarray(problem.residuals(xi), dtype=float) - r0) / steps[i]
        gjac[:, i] = (np.asarray(problem.predictions(xi), dtype=float) - p0) / steps[i]
    for label, values in (("residuals", np.concatenate([r0, jac.ravel()])), ("predictions", gjac)):
        if not np.all(np.isfinite(values)):
            raise InputError(f"Laplace at {dict(zip(problem.names, x, strict=True))}: non-finite {label}")
    ssr = float(r0 @ r0)
    s2 = ssr / (n - k)
    information = jac.T @ jac
    if singular == "pseudo_inverse":
        covariance = s2 * np.linalg.pinv(information)
    else:
        eigenvalues, vectors = np.linalg.eigh(information)
        if eigenvalues[0] <= 1e-12 * max(eigenvalues[-1], 1e-300):
            weak = vectors[:, 0]
            names = ", ".join(
                f"{problem.names[i]} ({weak[i]:+.2f})" for i in np.argsort(-np.abs(weak)) if abs(weak[i]) >= 0.1
            )
            raise InputError(f"the data do not fix the constants at the optimum: J^T J is singular along {names}")
        covariance = s2 * np.linalg.inv(information)
    # A pseudo-inverse's rounding can leave a variance a hair below zero: none is, so none is taken as such.
    se = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):  # a weak direction's zero standard error
        correlation = covariance / np.outer(se, se)
    prediction_variance = np.clip(np.einsum("ij,jk,ik->i", gjac, covariance, gjac), 0.0, None)
    prediction_sd = np.sqrt(prediction_variance)
    z = scipy.stats.norm.ppf(0.5 + BAND / 2)
    low, high = p0 - z * prediction_sd, p0 + z * prediction_sd
    published = np.asarray(problem.published_predictions, dtype=float)
    at_bounds = tuple(
        name
        for name, xi, lo, hi, h in zip(problem.names, x, problem.low, problem.high, np.abs(steps), strict=True)
        if xi - lo < h or hi - xi < h
    )
    return Laplace(
        names=tuple(problem.names),
        x=x,
        ssr=ssr,
        s2=s2,
        covariance=covariance,
        standard_errors=se,
        correlation=correlation,
        predictions=p0,
        prediction_variance=prediction_variance,
        prediction_sd=prediction_sd,
        band_low=low,
        band_high=high,
        coverage=float(np.mean((published >= low) & (published <= high))),
        at_bounds=at_bounds,
    )


# ----------------------------------------------------------------------------------------------------------------
# Evaluation where the client says

_PROBLEMS: dict = {}  # factory -> Problem, one per process (a Dask worker's, or this one)


def problem_of(factory) -> Problem:
    """The factory's problem, built once per process: building one reads records and compiles code."""
    if factory not in _PROBLEMS:
        _PROBLEMS[factory] = factory.build()
    return _PROBLEMS[factory]


def _factory_log_probability(factory, x) -> float:
    return log_probability(problem_of(factory), x)


def _factory_predictions(factory, x) -> np.ndarray:
    return np.asarray(problem_of(factory).predictions(np.asarray(x, dtype=float)), dtype=float)


def _apply(func, chunk) -> list:
    return [func(item) for item in chunk]


class LogProbability:
    """The picklable log-probability of a factory's problem (emcee pickles it to ship it to the pool)."""

    def __init__(self, factory):
        self.factory = factory

    def __call__(self, x) -> float:
        return _factory_log_probability(self.factory, x)


class LogProbabilityBatch:
    """The log-probability of a factory's problem for a batch of walkers (emcee's ``vectorize=True``)."""

    def __init__(self, factory):
        self.factory = factory

    def __call__(self, xs) -> np.ndarray:
        return log_probability_batch(problem_of(self.factory), xs)


class DaskPool:
    """emcee's pool on a Dask client: ``map`` in order, the items in a few chunks per worker (one task per walker
    would cost more in scheduling than a cheap log-probability takes)."""

    def __init__(self, client, chunks_per_worker: int = 2):
        self.client = client
        self.chunks_per_worker = chunks_per_worker

    def map(self, func, iterable) -> list:
        items = list(iterable)
        if not items:
            return []
        workers = max(len(self.client.scheduler_info().get("workers", {})), 1)
        size = math.ceil(len(items) / (workers * self.chunks_per_worker))
        chunks = [items[i : i + size] for i in range(0, len(items), size)]
        futures = self.client.map(_apply, [func] * len(chunks), chunks, pure=False)
        return [value for chunk in self.client.gather(futures) for value in chunk]


def _map(client):
    return DaskPool(client).map if client is not None else (lambda f, items: [f(i) for i in items])


# ----------------------------------------------------------------------------------------------------------------
# Sampling


@dataclass(frozen=True)
class Chain:
    path: Path
    names: tuple[str, ...]
    chain: np.ndarray  # (steps, walkers, k)
    log_prob: np.ndarray  # (steps, walkers)
    acceptance: np.ndarray  # (walkers,) over every stored step
    steps_run: int  # by this call (0: the stored chain was long enough)
    seconds: float  # of this call's sampling
    identity: dict


@dataclass(frozen=True)
class StoredChain:
    """What a chain file holds: the ``identity`` it was started with and the steps stored (0: its first step was
    interrupted before emcee stored it)."""

    identity: dict
    steps: int


def chain_remedy(path) -> str:
    folder = Path(path).parent
    return (
        f"run calibrate again with --fresh to start the chain afresh (`mrptmd calibrate ... --out {folder} --fresh` "
        f"removes what calibrate wrote there, nothing else), or remove {path}, or write into another folder"
    )


def read_chain(chain_path) -> StoredChain | None:
    """The chain file at ``chain_path`` read back as input: None when there is none; its identity and stored steps;
    an ``InputError`` naming the file and what is wrong for a folder, a truncated or foreign file, or a chain whose
    parts disagree. A file with no stored step (empty, an HDF5 file with nothing in it, or a chain whose first step
    was interrupted, whatever its identity) holds nothing to continue: ``steps`` is 0 and the caller starts
    afresh."""
    import h5py

    path = Path(chain_path)
    if not path.exists() and not path.is_symlink():
        return None
    where, remedy = f"chain file {path}", chain_remedy(path)
    if path.is_dir():
        raise InputError(f"{where}: is a folder, not a chain file; {remedy}")
    if path.is_file() and path.stat().st_size == 0:  # created, then interrupted before HDF5 wrote a byte
        return StoredChain({}, 0)
    try:
        with h5py.File(path, "r") as f:
            group = f.get(CHAIN_GROUP)
            text = f.attrs.get(IDENTITY_ATTR)
            if group is None and text is None and not len(f) and not len(f.attrs):
                return StoredChain({}, 0)  # an HDF5 file with nothing in it: interrupted as emcee created it
            if not isinstance(group, h5py.Group):
                if text is None:
                    raise InputError(
                        f"{where}: an HDF5 file, but not a chain of mrptmd (no {CHAIN_GROUP!r} group, no identity); "
                        f"{remedy}"
                    )
                raise InputError(f"{where}: a chain's identity but no {CHAIN_GROUP!r} group (damaged); {remedy}")
            attrs = group.attrs
            steps = int(attrs.get("iteration", 0))
            if steps == 0:
                return StoredChain({}, 0)
            walkers, k = int(attrs["nwalkers"]), int(attrs["ndim"])
            shapes = {name: group[name].shape for name in ("chain", "log_prob", "accepted")}
            wanted = {"chain": (walkers, k), "log_prob": (walkers,), "accepted": (walkers,)}
            for name, shape in shapes.items():
                if tuple(shape[-len(wanted[name]) :]) != wanted[name] or (name != "accepted" and shape[0] < steps):
                    raise InputError(
                        f"{where}: its {name} is {shape}, not the {steps} steps x {walkers} walkers it says it holds "
                        f"(damaged); {remedy}"
                    )
            group["chain"][steps - 1]  # the last stored step can be read (a damaged file fails here)
    except InputError:
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as err:
        problem = "truncated" if "truncated" in str(err) else "not a chain file (HDF5) that can be read"
        raise InputError(f"{where}: {problem} ({_first_line(err)}); {remedy}") from None
    if text is None:
        raise InputError(f"{where}: {steps} steps stored but no identity (not written by mrptmd); {remedy}")
    try:
        identity = json.loads(text)
    except (TypeError, ValueError, RecursionError):
        identity = None
    if not isinstance(identity, dict):
        raise InputError(f"{where}: its identity ({IDENTITY_ATTR}) is not a JSON object; {remedy}")
    return StoredChain(identity, steps)


def _first_line(err: Exception) -> str:
    text = str(err).split("\n")[0].strip()
    return text if len(text) <= 160 else text[:157] + "..."


def read_identity(chain_path) -> dict | None:
    """What a chain file holds (the ``identity`` it was started with), or None for no file or no stored step; an
    ``InputError`` for a file that is not a readable chain (``read_chain``)."""
    stored = read_chain(chain_path)
    return stored.identity if stored is not None and stored.steps else None


def _refuse_other(path: Path, stored: dict, identity: dict) -> None:
    changed = [
        f"{key}: {stored.get(key, 'unset')!r} -> {identity.get(key, 'unset')!r}"
        for key in sorted(set(stored) | set(identity))
        if stored.get(key) != identity.get(key)
    ]
    if changed:
        raise InputError(
            f"{path} holds a chain of another problem (continuing would mix them): {'; '.join(changed)}; "
            f"{chain_remedy(path)}"
        )


def sample(
    problem_factory,
    walkers: int,
    steps: int,
    chain_path,
    client=None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
    identity: dict | None = None,
    x0=None,
    vectorized: bool | None = None,
) -> Chain:
    """emcee's ensemble sampler (stretch move, no gradients) for ``steps`` steps in all, written to ``chain_path``.

    A new chain starts in a ball of radius ``BALL`` (a share of the bounds) around ``x0`` (default: the problem's
    ``best``), clipped inside the bounds; the sampler's random state is seeded with ``seed``. A stored chain is
    continued from its last step and random state (emcee keeps both in the file), so 10 steps and then 20 in all
    give the 20 steps one call of 20 would. ``identity`` (plain JSON values: what the chain is of) is stored in the
    file with the names and walkers; a stored chain of another identity is refused, naming what differs.
    ``progress`` receives a line about every tenth of the run: steps done / total and the acceptance fraction.
    ``vectorized``: each half-step's walkers in one ``residuals_batch`` call (emcee's ``vectorize``), in this process
    only; None: so when there is no client and the problem has ``residuals_batch``. emcee draws the same random
    numbers either way, so the chain is the same wherever the batched residuals equal the single ones.
    """
    import time

    import emcee

    log = progress or (lambda _line: None)
    problem = problem_of(problem_factory)
    k = len(problem.names)
    if walkers < 2 * k:
        raise InputError(f"walkers {walkers}: allowed >= {2 * k} (twice the {k} fitted constants)")
    if steps < 1:
        raise InputError(f"steps {steps}: allowed >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed {seed!r}: allowed 0-{MAX_SEED} (an integer, NumPy's RandomState seeds)")
    path = Path(chain_path)
    full_identity = {**(identity or {}), "names": list(problem.names), "walkers": int(walkers)}
    stored = read_chain(path)
    if stored is not None and stored.steps == 0:
        log(f"{path} holds no stored step (its first step was interrupted): starting the chain afresh")
        path.unlink()
        stored = None
    if stored is not None:
        _refuse_other(path, stored.identity, full_identity)
    backend = emcee.backends.HDFBackend(str(path), name=CHAIN_GROUP)
    done = stored.steps if stored is not None else 0
    if vectorized is None:
        vectorized = client is None and problem.residuals_batch is not None
    if vectorized and client is not None:
        raise InputError("vectorized sampling runs in this process: give no client, or vectorized=False")
    if vectorized and problem.residuals_batch is None:
        raise InputError("vectorized sampling needs a problem with residuals_batch; this one has none")
    if vectorized:
        sampler = emcee.EnsembleSampler(
            walkers, k, LogProbabilityBatch(problem_factory), vectorize=True, backend=backend
        )
    else:
        pool = DaskPool(client) if client is not None else None
        sampler = emcee.EnsembleSampler(walkers, k, LogProbability(problem_factory), pool=pool, backend=backend)
    if done == 0:
        backend.reset(walkers, k)
        import h5py

        with h5py.File(path, "a") as f:
            f.attrs[IDENTITY_ATTR] = json.dumps(full_identity, sort_keys=True)
        start = problem.best if x0 is None else x0
        if start is None:
            raise InputError("no starting point: the problem has no best (least-squares) point and no x0 was given")
        rng = np.random.default_rng(seed)
        span = problem.high - problem.low
        inside = (problem.low + 1e-9 * span, problem.high - 1e-9 * span)
        ball = np.clip(np.asarray(start, dtype=float) + BALL * span * rng.standard_normal((walkers, k)), *inside)
        state = emcee.State(ball, random_state=np.random.RandomState(seed).get_state())
    else:
        state = None  # emcee continues from the stored last step and random state
        log(f"continuing the stored chain of {done} steps in {path}")
    todo = max(steps - done, 0)
    started = time.perf_counter()
    if todo:
        every = max(1, todo // 10)
        if state is None:
            state = backend.get_last_sample()
        for i, _ in enumerate(sampler.sample(state, iterations=todo, store=True), start=1):
            if i % every == 0 or i == todo:
                log(
                    f"step {done + i} of {steps}: acceptance {float(np.mean(backend.accepted / backend.iteration)):.2f}"
                )
    else:
        log(f"the stored chain has {done} steps, at least the {steps} asked for: nothing to run")
    seconds = time.perf_counter() - started
    return Chain(
        path=path,
        names=tuple(problem.names),
        chain=backend.get_chain(),
        log_prob=backend.get_log_prob(),
        acceptance=backend.accepted / backend.iteration,
        steps_run=todo,
        seconds=seconds,
        identity=full_identity,
    )


# ----------------------------------------------------------------------------------------------------------------
# Diagnostics and bands


def diagnostics(chain, names=None, discard: int = 0, acceptance=None) -> dict:
    """Per constant: mean, sd, 5/50/95 % quantiles, ArviZ's rank-normalised split R-hat and bulk and tail ESS,
    emcee's integrated autocorrelation time (``tol=0``: an estimate even from a short chain); the acceptance.

    ``chain`` is (steps, walkers, k); the first ``discard`` steps are dropped. ArviZ treats each walker as a
    chain. That is a known approximation for an ensemble sampler: the walkers are not independent (every move
    of one uses the position of another), so R-hat and ESS, which assume independent chains, are optimistic;
    the autocorrelation time (over the ensemble mean, as emcee computes it) is the sampler's own measure.
    A quantity the chain is too short for (R-hat and ESS need 4 steps per walker) is None, never NaN.
    """
    import emcee

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # ArviZ announces its 1.0 refactor on import
        import arviz

    draws = np.asarray(chain, dtype=float)[discard:]
    steps, walkers, k = draws.shape
    names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(k))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a walker that never moved: 0/0, reported as None below
        tau = emcee.autocorr.integrated_time(draws, tol=0) if steps > 1 else np.full(k, np.nan)
    out = {}
    for i, name in enumerate(names):
        per_walker = draws[:, :, i].T  # (chain, draw) as ArviZ takes it
        flat = per_walker.ravel()
        row = {
            "mean": float(flat.mean()),
            "sd": float(flat.std(ddof=1)) if flat.size > 1 else None,
            "q05": float(np.quantile(flat, 0.05)),
            "q50": float(np.quantile(flat, 0.50)),
            "q95": float(np.quantile(flat, 0.95)),
            "r_hat": None,
            "ess_bulk": None,
            "ess_tail": None,
            "autocorr_time": float(tau[i]) if np.isfinite(tau[i]) else None,
        }
        if steps >= 4:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a constant walker: ArviZ divides by zero
                values = {
                    "r_hat": arviz.rhat(per_walker),
                    "ess_bulk": arviz.ess(per_walker, method="bulk"),
                    "ess_tail": arviz.ess(per_walker, method="tail"),
                }
            row.update({key: float(v) if np.isfinite(v) else None for key, v in values.items()})
        out[name] = row
    accept = None if acceptance is None else float(np.mean(acceptance))
    return {"constants": out, "steps": steps, "walkers": walkers, "discarded": discard, "acceptance": accept}


@dataclass(frozen=True)
class Bands:
    quantiles: tuple[float, ...]
    values: np.ndarray  # (len(quantiles), n_pred): the quantiles of the predictions over the samples
    published: np.ndarray  # (n_pred,)
    inside: np.ndarray  # (n_pred,) bool: the published value within the central 90 % band
    coverage: float  # share of ``inside``
    samples: int  # posterior samples the bands are over
    failed: int  # of them, samples whose predictions were not all finite (left out, and counted here)


def thin(chain, count: int, discard: int = 0, seed: int = 0) -> np.ndarray:
    """``count`` distinct samples of the chain after ``discard`` (all of them if fewer), (count, k)."""
    flat = np.asarray(chain, dtype=float)[discard:].reshape(-1, np.shape(chain)[-1])
    if flat.shape[0] <= count:
        return flat
    return flat[np.sort(np.random.default_rng(seed).choice(flat.shape[0], count, replace=False))]


def predictive_bands(problem_or_factory, samples, quantiles=(0.05, 0.5, 0.95), client=None) -> Bands:
    """The predictions at every sample (rows of ``samples``), their ``quantiles`` per cell and the coverage: the
    share of published values inside the central 90 % band (the 5-95 % quantiles). With a client, the problem
    must be given as its factory (the workers build it)."""
    samples = np.atleast_2d(np.asarray(samples, dtype=float))
    lo, hi = 0.5 - BAND / 2, 0.5 + BAND / 2
    quantiles = tuple(sorted({*quantiles, lo, hi}))
    if isinstance(problem_or_factory, Problem):
        if client is not None:
            raise InputError("predictive_bands on Dask takes the problem's factory, not the built problem")
        problem, func = problem_or_factory, lambda x: np.asarray(problem_or_factory.predictions(x), dtype=float)
    else:
        problem = problem_of(problem_or_factory)
        func = _PredictionsOf(problem_or_factory)
    predicted = np.array(_map(client)(func, list(samples)))
    finite = np.all(np.isfinite(predicted), axis=1)
    if not finite.any():
        raise InputError(f"no finite predictions at any of the {len(samples)} samples")
    values = np.quantile(predicted[finite], quantiles, axis=0)
    published = np.asarray(problem.published_predictions, dtype=float)
    inside = (published >= values[quantiles.index(lo)]) & (published <= values[quantiles.index(hi)])
    return Bands(
        quantiles=quantiles,
        values=values,
        published=published,
        inside=inside,
        coverage=float(inside.mean()),
        samples=int(finite.sum()),
        failed=int((~finite).sum()),
    )


class _PredictionsOf:
    def __init__(self, factory):
        self.factory = factory

    def __call__(self, x) -> np.ndarray:
        return _factory_predictions(self.factory, x)

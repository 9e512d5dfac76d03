"""One calibration routine: bounded least squares from several starts, with a convergence record.

``calibrate`` takes a residual function of a parameter vector (no physics here), its bounds, several
starting points, a tolerance and an evaluation budget. Each start runs ``scipy.optimize.least_squares``
(trust-region reflective, the bounds, ``x_scale``, forward differences with the relative step ``diff_step``);
the Jacobian is ours, so every call of the residual function is counted, the finite-difference ones too,
and the budget is a budget of real evaluations: a start that reaches it stops there, at its best accepted
point, and says so (``converged`` False, ``status`` "budget"). least_squares stops on its own test (relative
cost change ``ftol``, relative step ``xtol`` or gradient ``gtol``, all set to ``tolerance``); on a
piecewise-smooth cost that can be a collapsed trust region with the cost still falling, so the start is
restarted from its end point, and it has converged when a whole restart lowers the cost by less than
``tolerance`` (relative).
The accepted iterates are the points where the Jacobian is taken; from them come the final step and the
cost change over the last iterations.

``global_calibrate`` makes it global: it screens a scrambled Sobol design over the bounds (one residual call a
point, batched where the problem can), refines the lowest points and the given starts each to its own
convergence test, and counts the starts that agree on the best optimum (converged, cost within ``AGREEMENT`` of
it). A fit whose best start stopped at its budget has not converged: it is a failed fit, never a result.
Where valleys are many and near-equal in cost, so that Sobol points refined locally land in a different valley
under each design, ``Search.method = "differential_evolution"`` screens by SciPy's differential evolution instead
(its initial population a Sobol design, seeded, unpolished; batched where the problem can): its final
population's lowest members are the refined starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.optimize

from mrptmd.base.errors import InputError

LAST_ITERATIONS = 3  # the cost change is reported over this many accepted iterations
# Two starts reach the same optimum when both converged and their costs differ by less than this share of the best
# (1e-3 of the cost is about 5e-4 of an RMS misfit, below anything the studies read), or by less than this much in
# absolute terms where the best cost is below 1 (the residuals are in units of their precision, so a cost gap of
# 1e-3 is nothing there; a relative test alone would call two fits of cost 1e-27 and 1e-26 different optima).
AGREEMENT = 1e-3


@dataclass(frozen=True)
class StartResult:
    start: np.ndarray
    x: np.ndarray
    cost: float  # sum of squared residuals
    evaluations: int
    iterations: int
    converged: bool
    status: str  # "converged: <least_squares' message>" or "budget"


@dataclass(frozen=True)
class Calibration:
    x: np.ndarray
    cost: float  # sum of squared residuals at x
    residuals: np.ndarray
    evaluations: int  # of the residual function, every start and every finite difference
    iterations: int  # accepted iterations of the best start
    final_step: float  # Euclidean length of the best start's last accepted step (parameter space)
    cost_change: float  # cost over the best start's last LAST_ITERATIONS accepted iterations: first minus last
    converged: bool
    status: str
    active_bounds: tuple[str, ...]  # "name lower" / "name upper" for each parameter at a bound
    tolerance: float
    max_evaluations: int  # the budget of each start
    diff_step: float
    names: tuple[str, ...]
    starts: tuple[StartResult, ...] = field(default_factory=tuple)
    screened: int = 0  # Sobol points whose cost chose some of the starts (``global_calibrate``)
    sobol_seed: int | None = None
    # The differential evolution's generations and whether its population met SciPy's convergence test before its
    # cap (None: no evolution). A capped evolution leaves the refinement converged but the global stage unproven.
    generations: int | None = None
    evolution_converged: bool | None = None

    @property
    def agreeing(self) -> int:
        """Starts that converged to the best optimum (cost within ``AGREEMENT`` of it)."""
        return agreeing_starts(self.starts, self.cost)

    def record(self) -> dict:
        """The convergence record as plain numbers (for JSON)."""
        return {
            "cost": self.cost,
            "evaluations": self.evaluations,
            "iterations": self.iterations,
            "final_step": self.final_step,
            "cost_change_last_iterations": self.cost_change,
            "last_iterations": LAST_ITERATIONS,
            "converged": self.converged,
            "status": self.status,
            "active_bounds": list(self.active_bounds),
            "tolerance": self.tolerance,
            "max_evaluations_per_start": self.max_evaluations,
            "diff_step": self.diff_step,
            "starts": len(self.starts),
            "starts_converged": sum(s.converged for s in self.starts),
            "starts_agreeing": self.agreeing,
            "screened": self.screened,
            "sobol_seed": self.sobol_seed,
            "agreement": AGREEMENT,
            "generations": self.generations,
            "evolution_converged": self.evolution_converged,
        }


SEARCH_METHODS = ("sobol", "differential_evolution")


@dataclass(frozen=True)
class Search:
    """How a study searches for its optima with ``global_calibrate``: one table for every study that fits."""

    # Residual calls per start (finite differences too), never fewer than one Jacobian's. A start that reaches it
    # has not converged: the budget is a guard, set well above what a fit needs.
    evaluations: int = 600
    screen: int = 32  # Sobol points over every bound, one residual call each (a power of two)
    refine: int = 2  # the lowest of them, refined as starts
    seed: int = 0  # of the Sobol design
    # Relative forward-difference step of the Jacobian, in the log space the studies fit in. The costs are smooth
    # far below 1e-5 there (deterministic runs), while their valleys are narrow: a step of 1e-3 misjudges the
    # gradient along a valley's floor by the stiff direction's curvature times the step, and the search stops on
    # its step test far from the floor (published, mechanism study: cost 96.3 at 1e-3, 94.6 at 1e-6).
    diff_step: float = 1e-6
    # The refined points' least distance from each other, as a share of the unit cube's diagonal: 0 refines the
    # lowest points whatever their place (they often lie in one valley); above it, each next start is the lowest point
    # at least this far from every one chosen, so the starts fall in different valleys (filled with the lowest left
    # where the design has too few such points).
    spread: float = 0.0
    # How the starts to refine are found: "sobol", the lowest points of one Sobol design; "differential_evolution",
    # SciPy's differential evolution over the bounds for ``generations`` at ``population`` members per constant.
    method: str = "sobol"
    generations: int = 40
    population: int = 10

    def __post_init__(self):
        if self.method not in SEARCH_METHODS:
            raise InputError(f"search method = {self.method!r}: one of {SEARCH_METHODS}")
        if self.generations < 1 or self.population < 5:
            raise InputError(f"search generations = {self.generations}, population = {self.population}: >= 1, >= 5")
        if self.evaluations < 1 or self.refine < 0 or self.screen < max(self.refine, 1) or self.diff_step <= 0:
            raise InputError(f"search {self}: evaluations >= 1, refine >= 0, screen >= refine and >= 1, diff_step > 0")
        if not 0 <= self.spread < 1:
            raise InputError(f"search spread = {self.spread!r}: must be in [0, 1) of the unit cube's diagonal")

    def robustness(self) -> Search:
        """The same search under another Sobol design and a ten times larger difference step: a conclusion that
        moves under this depends on the optimiser, not on the data."""
        return replace(self, seed=self.seed + 1, diff_step=10 * self.diff_step)

    def record(self) -> dict:
        return {
            "evaluations": self.evaluations,
            "screen": self.screen,
            "refine": self.refine,
            "seed": self.seed,
            "diff_step": self.diff_step,
            "spread": self.spread,
            "method": self.method,
            **({"generations": self.generations, "population": self.population} if self.method != "sobol" else {}),
        }


def fit_status(record: dict) -> str:
    """What a reader must know before reading a misfit (from ``Calibration.record``): the fit converged, and how
    many starts reach its cost, or it failed."""
    if not record["converged"]:
        return f"failed: {record['status']}"
    words = f"converged, {record['starts_agreeing']} of {record['starts']} starts reach its cost"
    if record.get("evolution_converged") is False:
        words += f"; its evolution stopped at {record['generations']} generations"
    return words


def same_optimum(cost: float, best_cost: float) -> bool:
    return cost <= best_cost + AGREEMENT * max(best_cost, 1.0)


def agreeing_starts(starts, best_cost: float) -> int:
    return sum(s.converged and same_optimum(s.cost, best_cost) for s in starts)


def sobol_points(lower, upper, count: int, seed: int) -> np.ndarray:
    """``count`` (a power of two, so the design keeps its balance) scrambled Sobol points inside the bounds."""
    from scipy.stats import qmc

    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if count < 1 or count & (count - 1):
        raise InputError(f"Sobol points = {count}: must be a power of two (1, 2, 4, ... 1024)")
    unit = qmc.Sobol(lower.size, scramble=True, seed=seed).random_base2(int(count).bit_length() - 1)
    return lower + unit * (upper - lower)


def global_calibrate(
    residuals,
    lower,
    upper,
    starts=(),
    search: Search = Search(),
    residuals_batch=None,
    tolerance: float = 1e-6,
    names=None,
) -> Calibration:
    """``calibrate`` from the given starts and from the ``search.refine`` lowest of ``search.screen`` Sobol points.

    ``residuals_batch`` (rows of points -> rows of residuals, the same numbers as ``residuals``) screens the design
    in one call where the problem can batch. The screening calls count in ``evaluations``.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    screen, refine, seed = search.screen, search.refine, search.seed
    chosen, evolution = [], {}
    if refine and search.method == "differential_evolution":
        points, costs, screen, evolution = _evolved(residuals, residuals_batch, lower, upper, search)
        chosen = [points[k] for k in spread_lowest(points, costs, refine, search.spread, lower, upper)]
    elif refine:
        points = sobol_points(lower, upper, screen, seed)
        found = residuals_batch(points) if residuals_batch is not None else [residuals(x) for x in points]
        costs = [screen_cost(r) for r in np.asarray(found, dtype=float)]
        chosen = [points[k] for k in spread_lowest(points, costs, refine, search.spread, lower, upper)]
    result = calibrate(
        residuals,
        lower,
        upper,
        [*starts, *chosen],
        tolerance=tolerance,
        max_evaluations=max(search.evaluations, lower.size + 1),
        diff_step=search.diff_step,
        names=names,
    )
    return replace(
        result,
        evaluations=result.evaluations + (screen if refine else 0),
        screened=screen if refine else 0,
        sobol_seed=seed if refine else None,
        **evolution,
    )


def screen_cost(r) -> float:
    """A screened point's cost: the sum of squares, a non-finite residual counted as 1e3."""
    return float(np.sum(np.where(np.isfinite(r), r, 1e3) ** 2))  # a diverged point is a high one, never a NaN


def _evolved(residuals, residuals_batch, lower, upper, search: Search):
    """(final population, its costs, residual calls, its generations and convergence) of SciPy's differential
    evolution over the bounds."""
    calls = [0]

    def cost(x):
        calls[0] += 1
        return screen_cost(residuals(x))

    def costs(xs):  # SciPy's vectorized form: one column per member
        calls[0] += xs.shape[1]
        return np.array([screen_cost(r) for r in np.asarray(residuals_batch(xs.T), dtype=float)])

    batched = residuals_batch is not None
    found = scipy.optimize.differential_evolution(
        costs if batched else cost,
        list(zip(lower, upper, strict=True)),
        maxiter=search.generations,
        popsize=search.population,
        init="sobol",
        seed=search.seed,
        polish=False,  # the refinement is ours: counted, budgeted, to its own convergence test
        tol=1e-3,
        vectorized=batched,
        updating="deferred" if batched else "immediate",
    )
    evolution = {"generations": int(found.nit), "evolution_converged": bool(found.success)}
    return found.population, list(found.population_energies), calls[0], evolution


def spread_lowest(points, costs, count: int, spread: float, lower, upper) -> list[int]:
    """Indices of ``count`` low points: the lowest, then each next-lowest at least ``spread`` of the unit cube's
    diagonal from every one chosen; where too few are that far apart, the lowest of the rest."""
    order = list(np.argsort(costs, kind="stable"))
    if spread <= 0:
        return order[:count]
    unit = (np.asarray(points, dtype=float) - lower) / (upper - lower)
    least = spread * math.sqrt(unit.shape[1])
    chosen: list[int] = []
    for k in order:
        if len(chosen) == count:
            break
        if all(np.linalg.norm(unit[k] - unit[j]) >= least for j in chosen):
            chosen.append(k)
    return chosen + [k for k in order if k not in chosen][: count - len(chosen)]


class _BudgetReached(Exception):
    pass


def calibrate(
    residuals,
    lower,
    upper,
    starts,
    tolerance: float = 1e-6,
    max_evaluations: int = 100,
    x_scale=1.0,
    diff_step: float = 1e-3,
    names=None,
) -> Calibration:
    """Minimise sum(residuals(x)**2) within [lower, upper] from every start; the lowest end point wins."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    n = lower.size
    if upper.shape != lower.shape or not np.all(lower < upper):
        raise InputError("bounds must be two vectors of one length with lower < upper")
    starts = [np.asarray(s, dtype=float) for s in starts]
    if not starts or any(s.shape != lower.shape or not np.all(np.isfinite(s)) for s in starts):
        raise InputError(f"need at least one finite start of length {n}")
    if not (tolerance > 0 and max_evaluations >= n + 1 and diff_step > 0):
        raise InputError(
            f"tolerance and diff_step must be > 0 and the budget at least {n + 1} evaluations (one Jacobian)"
        )
    names = tuple(names) if names is not None else tuple(f"x{k}" for k in range(n))
    results, histories = [], []
    for start in starts:
        results_for, history = _one_start(
            residuals, lower, upper, start, tolerance, max_evaluations, x_scale, diff_step
        )
        results.append(results_for)
        histories.append(history)
    k = int(np.argmin([r.cost for r in results]))
    if not results[k].converged:
        # A start still creeping down at its budget, a hair below one that converged, has found no other optimum:
        # the converged one stands for it (a start far below every converged one leaves the fit failed).
        reached = [i for i, r in enumerate(results) if r.converged and same_optimum(r.cost, results[k].cost)]
        k = min(reached, key=lambda i: results[i].cost) if reached else k
    best, history = results[k], histories[k]
    costs = [c for _, c, _ in history]
    points = [x for x, _, _ in history]
    final_step = float(np.linalg.norm(points[-1] - points[-2])) if len(points) > 1 else 0.0
    window = costs[-(LAST_ITERATIONS + 1) :]
    span = (upper - lower) * 1e-6
    active = tuple(
        f"{name} {side}"
        for name, x, lo, hi, s in zip(names, best.x, lower, upper, span, strict=True)
        for side, hit in (("lower", x - lo <= s), ("upper", hi - x <= s))
        if hit
    )
    return Calibration(
        x=best.x,
        cost=best.cost,
        residuals=history[-1][2],
        evaluations=sum(r.evaluations for r in results),
        iterations=best.iterations,
        final_step=final_step,
        cost_change=float(window[0] - window[-1]),
        converged=best.converged,
        status=best.status,
        active_bounds=active,
        tolerance=tolerance,
        max_evaluations=max_evaluations,
        diff_step=diff_step,
        names=names,
        starts=tuple(results),
    )


def _one_start(residuals, lower, upper, start, tolerance, budget, x_scale, diff_step):
    count = [0]
    last = {}
    history = []  # accepted iterates: (x, cost, residuals)

    def fun(x):
        if count[0] >= budget:
            raise _BudgetReached
        count[0] += 1
        r = np.asarray(residuals(np.array(x, dtype=float)), dtype=float)
        r = np.where(np.isfinite(r), r, 1e3)
        last["x"], last["r"] = np.array(x, dtype=float), r
        return r

    def jac(x):
        f0 = last["r"] if "x" in last and np.array_equal(last["x"], x) else fun(x)
        if not history or not np.array_equal(history[-1][0], x):  # a restart begins where the last one ended
            history.append((np.array(x, dtype=float), float(f0 @ f0), f0))
        out = np.empty((f0.size, x.size))
        for i in range(x.size):
            h = diff_step * max(1.0, abs(x[i]))
            step = h if x[i] + h <= upper[i] else -h
            xi = np.array(x, dtype=float)
            xi[i] += step
            out[:, i] = (fun(xi) - f0) / step
        last["x"], last["r"] = np.array(x, dtype=float), f0
        return out

    x = np.clip(start, lower + 1e-9 * (upper - lower), upper - 1e-9 * (upper - lower))
    cost, r, converged, status, restarts = np.inf, None, False, "budget", 0
    try:
        # least_squares stops when its trust region collapses, which on a piecewise-smooth cost (peaks, a slider)
        # can happen with the cost still falling: restart from its end point until a restart gains < tolerance.
        while True:
            result = scipy.optimize.least_squares(
                fun,
                x,
                jac=jac,
                bounds=(lower, upper),
                method="trf",
                x_scale=x_scale,
                ftol=tolerance,
                xtol=tolerance,
                gtol=tolerance,
                max_nfev=10 * budget,
            )
            x, r = np.array(result.x), np.asarray(result.fun)
            if not history or not np.array_equal(history[-1][0], x):
                history.append((x, float(r @ r), r))
            new_cost = float(r @ r)
            settled = result.status > 0 and cost - new_cost <= tolerance * max(new_cost, 1e-300)
            cost, restarts = min(cost, new_cost), restarts + 1
            if settled:
                converged, status = True, f"converged after {restarts} restart(s): {result.message}"
                break
            if result.status <= 0:
                status = f"stopped: {result.message}"
                break
    except _BudgetReached:
        if not history:  # not even one Jacobian: the start itself is all we have
            raise InputError(f"budget of {budget} evaluations too small for one iteration") from None
        x, _, r = history[-1]  # the accepted iterates only ever lower the cost: the last is the best
        converged, status = False, "budget"
    out = StartResult(
        start=np.array(start, dtype=float),
        x=x,
        cost=float(r @ r),
        evaluations=count[0],
        iterations=max(len(history) - 1, 0),
        converged=converged,
        status=status,
    )
    return out, history

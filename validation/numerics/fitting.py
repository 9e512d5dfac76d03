"""Least-squares curve fits on CasADi (IPOPT): coefficients, residuals and a confidence measure.

``fit_polynomial`` fits y = sum_k c_k x^k for the chosen powers, optionally forced through the origin
(omit power 0) and optionally monotone (derivative >= 0 or <= 0 at a grid of points on an interval,
linear inequality constraints on the coefficients). Standard errors come from the Gauss-Newton
covariance s^2 (J^T J)^-1 of the unconstrained problem at the solution; they are a confidence
measure, not exact when a constraint is active (``active_constraints`` says so).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from mrptmd.base.errors import InputError


@dataclass(frozen=True)
class FitResult:
    powers: tuple[int, ...]
    coefficients: np.ndarray
    standard_errors: np.ndarray
    residuals: np.ndarray
    rmse: float
    r_squared: float
    active_constraints: int
    success: bool

    def predict(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return sum(c * x**k for c, k in zip(self.coefficients, self.powers, strict=True))

    def coefficient(self, power: int) -> float:
        return float(self.coefficients[self.powers.index(power)])


def _validated(x, y, powers):
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise InputError(f"x and y must have the same length, got {x.size} and {y.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("x and y must be finite (no NaN or inf)")
    if len(set(powers)) != len(powers) or any(int(k) != k or k < 0 for k in powers):
        raise InputError(f"powers must be distinct non-negative integers, got {powers!r}")
    if x.size <= len(powers):
        raise InputError(f"need more samples ({x.size}) than coefficients ({len(powers)})")
    return x, y


def fit_polynomial(
    x,
    y,
    degree: int,
    through_origin: bool = False,
    monotone: str | None = None,
    monotone_interval: tuple[float, float] | None = None,
) -> FitResult:
    """Fit a polynomial of ``degree`` by least squares on IPOPT.

    through_origin : drop the constant term (the curve passes through (0, 0)).
    monotone : None, "increasing" or "decreasing" on ``monotone_interval`` (default: the data range).
    """
    powers = tuple(range(1 if through_origin else 0, degree + 1))
    x, y = _validated(x, y, powers)
    if monotone not in (None, "increasing", "decreasing"):
        raise InputError(f"monotone must be None, 'increasing' or 'decreasing', got {monotone!r}")
    design = np.column_stack([x**k for k in powers])
    # Scale the columns so IPOPT sees a well-conditioned problem; unscale afterwards.
    scale = np.maximum(np.abs(design).max(axis=0), 1e-300)
    design_scaled = design / scale
    coeff = ca.SX.sym("c", len(powers))
    residual = ca.DM(design_scaled) @ coeff - ca.DM(y)
    problem = {"x": coeff, "f": 0.5 * ca.sumsqr(residual)}
    lbg, ubg, n_constraints = [], [], 0
    derivative_rows = None
    if monotone:
        lo, hi = monotone_interval or (float(x.min()), float(x.max()))
        grid = np.linspace(lo, hi, 50)
        derivative_rows = np.column_stack([k * grid ** max(k - 1, 0) for k in powers]) / scale
        sign = 1.0 if monotone == "increasing" else -1.0
        problem["g"] = ca.DM(sign * derivative_rows) @ coeff
        n_constraints = grid.size
        lbg, ubg = [0.0] * n_constraints, [np.inf] * n_constraints
    solver = ca.nlpsol(
        "least_squares", "ipopt", problem, {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
    )
    start = np.linalg.lstsq(design_scaled, y, rcond=None)[0]
    solution = solver(x0=start, lbg=lbg, ubg=ubg) if monotone else solver(x0=start)
    success = bool(solver.stats()["success"])
    scaled = np.array(solution["x"]).ravel()
    coefficients = scaled / scale
    residuals = design @ coefficients - y
    dof = max(x.size - len(powers), 1)
    sigma2 = float(residuals @ residuals) / dof
    covariance = sigma2 * np.linalg.pinv(design.T @ design)
    total = float(((y - y.mean()) ** 2).sum())
    r_squared = 1.0 - float(residuals @ residuals) / total if total > 0 else 1.0
    active = 0
    if derivative_rows is not None:
        active = int(np.sum(np.abs(derivative_rows @ scaled) < 1e-8 * max(1.0, np.abs(y).max())))
    return FitResult(
        powers,
        coefficients,
        np.sqrt(np.clip(np.diag(covariance), 0, None)),
        residuals,
        float(np.sqrt(np.mean(residuals**2))),
        r_squared,
        active,
        success,
    )

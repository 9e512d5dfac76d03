"""The building's calibration to the El Centro passive-off columns of Tables 1-2, for any device.

One problem, one routine (``numerics.calibration.calibrate``): the first-mode frequency (as a factor on the
nominal one), the first-storey stiffness ratio, zeta_1 and the shaker gain, fitted in log space within
``BOUNDS`` to the log-ratios of the 20 El Centro passive-off numbers, from ``STARTS`` (the nominal building
and three others, one far off). The seismic study calibrates its building with it; the model-form study
calibrates the published device's building with it too, so the same device gives the same building.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from mrptmd.validation.building import identification, simulation
from mrptmd.validation.numerics.calibration import calibrate

NAMES = ("f_factor", "first_storey_ratio", "zeta_1", "gain")
BOUNDS = ((0.5, 2.0), (0.3, 5.0), (0.001, 0.1), (0.2, 5.0))
# Starts (f_factor, first_storey_ratio, zeta_1, gain); None for zeta_1 is the nominal building's.
STARTS = ((1.0, 1.0, None, 1.0), (0.85, 1.5, 0.005, 0.8), (1.2, 0.7, 0.03, 1.3), (0.6, 3.0, 0.05, 3.0))
TOLERANCE = 1e-4  # least_squares' ftol = xtol = gtol, and the relative cost gain of a restart that ends a start
# Relative forward-difference step in log space. The cost is a narrow valley in the first-mode frequency (a 1 % change
# of f_1 raises it by a sixth on the joint rig-and-building problem): a 1 % step gave a secant so far from the gradient
# that the trust region collapsed at the start point and least_squares reported xtol "convergence" with no iteration
# taken. At 0.1 % the peaks' piecewise smoothness does not show yet (tested on both problems: lower costs, not noise).
DIFF_STEP = 0.001
MAX_EVALUATIONS = 250  # per start
SAME_BUILDING_RTOL = 1e-3  # two calibrations give "the same building" when every constant agrees to this


def passive_off_residuals(published: pd.DataFrame, metrics: dict[str, np.ndarray]) -> np.ndarray:
    rows = published[published["record"] == "elcentro"]
    return np.array([np.log(metrics[r.quantity][r.floor - 1] / r.passive_off) for r in rows.itertuples()])


def calibrate_to_passive_off(
    record,
    published: pd.DataFrame,
    similitude: simulation.Similitude,
    controller,
    device=None,
    max_evaluations: int = MAX_EVALUATIONS,
    extra_starts=(),
    starts=STARTS,
) -> dict:
    """The calibrated building (``identification.design`` keys), its gain, cost and convergence record.

    ``extra_starts`` are further (f_factor, first_storey_ratio, zeta_1, gain) points tried after ``starts``.
    """
    nominal = identification.identify()
    low, high = np.log([b[0] for b in BOUNDS]), np.log([b[1] for b in BOUNDS])

    def unpack(z):
        f_factor, first_ratio, zeta, gain = np.exp(z)
        return nominal["f_1_hz"] * f_factor, first_ratio, zeta, gain

    def residuals(z):
        f_1, first_ratio, zeta, gain = unpack(z)
        p = identification.vector_of(identification.design(f_1, zeta, first_ratio))
        sim = replace(similitude, amplitude_factor=gain)
        run = simulation.simulate(record, "passive_off", p, sim, controller, device=device or simulation.PUBLISHED)
        return passive_off_residuals(published, simulation.floor_metrics(run))

    points = [(f, r, nominal["zeta_1"] if z is None else z, g) for f, r, z, g in (*starts, *extra_starts)]
    result = calibrate(
        residuals,
        low,
        high,
        [np.log(p) for p in points],
        tolerance=TOLERANCE,
        max_evaluations=max_evaluations,
        diff_step=DIFF_STEP,
        names=NAMES,
    )
    f_1, first_ratio, zeta, gain = unpack(result.x)
    fitted = identification.design(f_1, zeta, first_ratio)
    numbers = int((published["record"] == "elcentro").sum())
    nominal_cost = float(np.sum(residuals(np.log([1.0, 1.0, nominal["zeta_1"], 1.0])) ** 2))
    fitted.update(
        {
            "amplitude_factor": float(gain),
            "cost": result.cost,
            "evaluations": result.evaluations,
            "fitted_numbers": numbers,
            "rms_log_error": float(np.sqrt(result.cost / numbers)),
            "nominal_cost": nominal_cost,
            "nominal_rms_log_error": float(np.sqrt(nominal_cost / numbers)),
            "convergence": result.record(),
            "starts": [
                {
                    "start": k,
                    **{f"start_{n}": float(v) for n, v in zip(NAMES, np.exp(s.start), strict=True)},
                    **{n: float(v) for n, v in zip(NAMES, np.exp(s.x), strict=True)},
                    "f_1_hz": float(nominal["f_1_hz"] * np.exp(s.x[0])),
                    "cost": s.cost,
                    "evaluations": s.evaluations,
                    "iterations": s.iterations,
                    "converged": s.converged,
                    "status": s.status,
                    "best": bool(np.array_equal(s.x, result.x)),
                }
                for k, s in enumerate(result.starts)
            ],
        }
    )
    return fitted


def same_building(a: dict, b: dict, rtol: float = SAME_BUILDING_RTOL) -> tuple[bool, float]:
    """Whether two calibrated buildings agree in f_1, first-storey ratio, zeta_1 and gain; the largest difference."""
    keys = ("f_1_hz", "first_storey_ratio", "zeta_1", "amplitude_factor")
    worst = max(abs(float(a[k]) / float(b[k]) - 1) for k in keys)
    return worst <= rtol, worst

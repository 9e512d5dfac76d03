"""The curve fits of Eq. 1-4 and Eq. 24: synthetic truth first, then the published curves, then I(f).

The paper publishes no underlying data for Eq. 1-4 (the FEM flux curves of Figure 3(a) and the
manufacturer's B-H and yield-stress data are shown, not tabulated), so those fits use samples of the
published curves: they check the fitting machinery end to end, and recover the published
coefficients by construction. Every fit is first run on synthetic truth (the published coefficients)
with Gaussian noise from a fixed seed. The I(f) fit uses our own simulated resonance-current curve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from mrptmd.generated import mr_torque
from mrptmd.validation.numerics.fitting import FitResult, fit_polynomial
from mrptmd.validation.published import eq24

SEED = 20261213
NOISE_FRACTION = 0.01  # noise standard deviation as a fraction of the curve's range


@dataclass(frozen=True)
class CurveSpec:
    """A fitted curve: the published coefficients by power, its x range and the fit options."""

    name: str
    equation: str
    x_name: str
    y_name: str
    x_range: tuple[float, float]
    coefficients: dict[int, float]
    through_origin: bool
    monotone: str | None

    @property
    def degree(self) -> int:
        return max(self.coefficients)

    def evaluate(self, x):
        return sum(c * np.asarray(x, dtype=float) ** k for k, c in self.coefficients.items())


def curve_specs(p, published_eq24: dict[int, float]) -> list[CurveSpec]:
    """Eq. 1-4 from the parameter vector (so a changed coefficient flows through) and Eq. 24."""
    from mrptmd.generated.parameters import PARAM_NAMES

    v = dict(zip(PARAM_NAMES, p, strict=True))
    b_max = float(mr_torque.flux_inner(3.0, p))
    h_max = float(mr_torque.field_inner(3.0, p))
    return [
        CurveSpec(
            "flux_inner", "Eq. 1", "I [A]", "B_i [T]", (0.0, 3.0), {1: v["B_i1"], 2: v["B_i2"]}, True, "increasing"
        ),
        CurveSpec(
            "flux_outer", "Eq. 2", "I [A]", "B_o [T]", (0.0, 3.0), {1: v["B_o1"], 2: v["B_o2"]}, True, "increasing"
        ),
        CurveSpec(
            "field_strength",
            "Eq. 3",
            "B [T]",
            "H [kA/m]",
            (0.0, b_max),
            {1: v["H_1"], 2: v["H_2"], 3: v["H_3"]},
            True,
            "increasing",
        ),
        # Not constrained monotone: Eq. 4 as published turns over inside the range (see yield_stress_vertex).
        CurveSpec(
            "yield_stress",
            "Eq. 4",
            "H [kA/m]",
            "tau_y [Pa]",
            (0.0, h_max),
            {0: v["tau_0"], 1: v["tau_1"], 2: v["tau_2"]},
            False,
            None,
        ),
        CurveSpec("current_frequency", "Eq. 24", "f [Hz]", "I [A]", eq24.SATURATION_HZ, published_eq24, False, None),
    ]


def _fit(spec: CurveSpec, x, y) -> FitResult:
    return fit_polynomial(
        x, y, spec.degree, through_origin=spec.through_origin, monotone=spec.monotone, monotone_interval=spec.x_range
    )


def _rows(spec, fit, data, reference_label, reference):
    return [
        {
            "curve": spec.name,
            "equation": spec.equation,
            "data": data,
            "power": k,
            "fitted": fit.coefficient(k),
            "standard_error": float(fit.standard_errors[fit.powers.index(k)]),
            reference_label: reference[k],
            "rmse": fit.rmse,
            "r_squared": fit.r_squared,
            "converged": fit.success,
        }
        for k in fit.powers
    ]


def synthetic_truth(specs, samples=41) -> pd.DataFrame:
    """Fit noisy samples of each curve's published form; z = (fitted - truth)/standard error."""
    rng = np.random.default_rng(SEED)
    rows = []
    for spec in specs:
        x = np.linspace(*spec.x_range, samples)
        clean = spec.evaluate(x)
        noisy = clean + rng.normal(0.0, NOISE_FRACTION * np.ptp(clean), x.size)
        fit = _fit(spec, x, noisy)
        for row in _rows(
            spec, fit, f"synthetic truth + {100 * NOISE_FRACTION:g} % noise, seed {SEED}", "truth", spec.coefficients
        ):
            row["z_score"] = (row["fitted"] - row["truth"]) / row["standard_error"]
            rows.append(row)
    return pd.DataFrame(rows)


def published_curve_samples(specs, samples=31) -> pd.DataFrame:
    """Fit noise-free samples of Eq. 1-4 as published (the paper gives no underlying data)."""
    rows = []
    for spec in specs:
        if spec.name == "current_frequency":
            continue
        x = np.linspace(*spec.x_range, samples)
        fit = _fit(spec, x, spec.evaluate(x))
        rows += _rows(
            spec, fit, "samples of the published curve (no underlying data published)", "published", spec.coefficients
        )
    return pd.DataFrame(rows)


def current_frequency_fit(resonance: pd.DataFrame, spec: CurveSpec, definition: str) -> tuple[pd.DataFrame, FitResult]:
    """Cubic I(f) through our simulated resonance-current curve (``definition``), against Eq. 24."""
    curve = resonance[resonance["definition"] == definition].sort_values("current_A")
    fit = _fit(spec, curve["resonance_hz"].to_numpy(), curve["current_A"].to_numpy())
    table = pd.DataFrame(
        _rows(spec, fit, f"our simulated resonance curve ({definition})", "published", spec.coefficients)
    )
    return table, fit


def yield_stress_vertex(p) -> tuple[float, float]:
    """(H, tau_y) at the maximum of Eq. 4: beyond this field the published yield stress falls."""
    from mrptmd.generated.parameters import PARAM_NAMES

    v = dict(zip(PARAM_NAMES, p, strict=True))
    h = -v["tau_1"] / (2 * v["tau_2"])
    return h, v["tau_2"] * h**2 + v["tau_1"] * h + v["tau_0"]

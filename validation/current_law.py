"""I(f, A): the damper current that puts the resonance at f for a base amplitude A, as a CasADi B-spline.

The map (``amplitude_map``) gives the resonance f(I) at each amplitude, rising with the current. Each slice is
inverted by shape-preserving (PCHIP) interpolation, which keeps it monotone, and saturates: 0 A below the
slice's 0 A resonance, 3 A above its 3 A one, as Eq. 24 saturates. The inverses are sampled on a common
frequency grid and handed to ``casadi.interpolant`` (cubic B-spline in f and log10 A), which makes the law a
smooth CasADi Function that a controller, or the compiled core, can call. Eq. 24 is the paper's 10 mm slice;
``eq24_gaps`` says how far it is from every slice.

A plain polynomial in (f, log A) was tried first and left: with degrees up to 6 x 4 its error stayed above
0.4 A near the locked limit, where the resonance hardly moves with the current.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator

CURRENT_RANGE_A = (0.0, 3.0)


@dataclass(frozen=True)
class CurrentLaw:
    function: ca.Function  # (f [Hz], log10(A / 1 mm)) -> I [A], before clipping
    frequency_grid_hz: np.ndarray
    amplitude_grid_mm: np.ndarray

    def current(self, f_hz, amplitude_mm) -> np.ndarray:
        """I(f, A) [A], clipped to the damper's 0-3 A; A is held inside the fitted amplitude range."""
        f = np.clip(np.asarray(f_hz, dtype=float), self.frequency_grid_hz[0], self.frequency_grid_hz[-1])
        a = np.clip(np.asarray(amplitude_mm, dtype=float), self.amplitude_grid_mm[0], self.amplitude_grid_mm[-1])
        f, a = np.broadcast_arrays(f, a)
        points = np.vstack([f.ravel(), np.log10(a.ravel())])
        values = np.array(self.function(points)).reshape(f.shape)
        return np.clip(values, *CURRENT_RANGE_A)


def _slice_inverse(group: pd.DataFrame):
    ordered = group.sort_values("current_A")
    f, current = ordered["resonance_hz"].to_numpy(), ordered["current_A"].to_numpy()
    # A flat run of the resonance (a tie on the 0.01 Hz grid) keeps its first current, so f strictly rises.
    keep = np.concatenate([[True], np.diff(f) > 0])
    return PchipInterpolator(f[keep], current[keep], extrapolate=False), f[keep][0], f[keep][-1]


def fit(amplitude_map_table: pd.DataFrame, definition: str = "absolute", grid_step_hz: float = 0.05) -> CurrentLaw:
    """The law from a map with at least four amplitudes (a cubic B-spline's minimum) and four currents each."""
    rows = amplitude_map_table[amplitude_map_table["definition"] == definition]
    amplitudes = np.sort(rows["amplitude_mm"].unique())
    if amplitudes.size < 4 or rows.groupby("amplitude_mm").size().min() < 4:
        raise ValueError("the current law needs a map of at least 4 amplitudes with at least 4 currents each")
    grid = np.round(np.arange(rows["resonance_hz"].min(), rows["resonance_hz"].max() + grid_step_hz, grid_step_hz), 6)
    values = np.empty((grid.size, amplitudes.size))
    for k, amplitude in enumerate(amplitudes):
        inverse, low, high = _slice_inverse(rows[rows["amplitude_mm"] == amplitude])
        inside = np.clip(grid, low, high)
        values[:, k] = np.where(
            grid < low, CURRENT_RANGE_A[0], np.where(grid > high, CURRENT_RANGE_A[1], inverse(inside))
        )
    function = ca.interpolant(
        "current_law", "bspline", [grid.tolist(), np.log10(amplitudes).tolist()], values.ravel(order="F").tolist()
    )
    return CurrentLaw(function, grid, amplitudes)


def eq24_gaps(law: CurrentLaw, amplitude_map_table: pd.DataFrame, eq24, definition: str = "absolute") -> pd.DataFrame:
    """Per amplitude: the largest |I_Eq24(f) - I(f, A)| over 2.3-4.6 Hz, and the law's error on the map points."""
    rows = amplitude_map_table[amplitude_map_table["definition"] == definition]
    published = np.linspace(2.3, 4.6, 47)
    out = []
    for amplitude, group in rows.groupby("amplitude_mm"):
        law_published = law.current(published, amplitude)
        interior = group[(group["current_A"] > 0) & (group["current_A"] < 3)]
        law_points = law.current(interior["resonance_hz"].to_numpy(), amplitude)
        out.append(
            {
                "amplitude_mm": amplitude,
                "slice_range_hz": f"{group['resonance_hz'].min():.2f}-{group['resonance_hz'].max():.2f}",
                "eq24_max_gap_A": float(np.max(np.abs(np.clip(eq24(published), *CURRENT_RANGE_A) - law_published))),
                "law_max_error_on_map_A": float(np.max(np.abs(law_points - interior["current_A"].to_numpy()))),
            }
        )
    return pd.DataFrame(out)

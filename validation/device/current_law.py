"""I(f, A): the damper current that puts the resonance at f for a base amplitude A, fitted with CasADi.

The map (``amplitude_map``) gives the resonance f(I) at each amplitude, rising with the current. Each slice is
inverted by shape-preserving (PCHIP) interpolation and saturated: 0 A below the slice's 0 A resonance, 3 A above
its 3 A one, as Eq. 24 saturates. The law is a tensor-product B-spline over f (cubic, knots every
``knot_step_hz``) and log10 A (linear, knots at the mapped amplitudes) whose coefficients are the least-squares fit
to the saturated inverses, solved as a quadratic programme (CasADi ``conic`` with HiGHS) under

    c[i+1, j] >= c[i, j]   (a B-spline with rising coefficients rises: the law is monotone in f everywhere)
    0 <= c <= 3 A          (the convex-hull property: the law never leaves the damper's range)
    c[0, j] = 0, c[-1, j] = 3 (every slice is saturated at both ends of the frequency range)

so monotonicity and saturation hold by construction, not by luck of an interpolant. The result is a
``casadi.Function.bspline``, smooth in f, that a controller or the compiled core can call.

Linear in log A because a cubic across slices smears the saturation corners, which move with A: it put
the map's resonances back within 0.11 Hz, against 0.02 Hz for the linear blend (and an interpolating cubic in
both, tried first, was not monotone: it fell by up to 0.20 A between slices).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import pandas as pd
import scipy.sparse as sparse
from scipy.interpolate import PchipInterpolator

from mrptmd.base.errors import InputError
from mrptmd.validation.numerics.compiled import Buffered
from mrptmd.validation.published import eq24

CURRENT_RANGE_A = (0.0, 3.0)
# The coarse map a law is fitted from when no device study has mapped the device: (currents [A], amplitudes [mm]),
# five of each, about 0.8 s on the compiled core. Its law puts the map's own resonances back within about 0.1 Hz.
COARSE_MAP = ((0.0, 0.5, 1.0, 1.8, 3.0), (0.5, 2.0, 5.0, 10.0, 20.0))
DEGREE = (3, 1)  # in f, in log10 A
SMOOTHING = 1e-4  # weight of the coefficients' second differences: picks one solution where data are silent


@dataclass(frozen=True)
class CurrentLaw:
    function: ca.Function  # [f [Hz]; log10(A / 1 mm)] -> I [A]
    frequency_range_hz: tuple[float, float]
    amplitude_grid_mm: np.ndarray

    def current(self, f_hz, amplitude_mm) -> np.ndarray:
        """I(f, A) [A]; f and A are held inside the fitted ranges (outside them the law is saturated or flat)."""
        if isinstance(f_hz, float | int) and isinstance(amplitude_mm, float | int):
            return self._current_of_one(float(f_hz), float(amplitude_mm))
        f = np.clip(np.asarray(f_hz, dtype=float), *self.frequency_range_hz)
        a = np.clip(np.asarray(amplitude_mm, dtype=float), self.amplitude_grid_mm[0], self.amplitude_grid_mm[-1])
        f, a = np.broadcast_arrays(f, a)
        values = np.array(self.function(np.vstack([f.ravel(), np.log10(a.ravel())]))).reshape(f.shape)
        return np.clip(values, *CURRENT_RANGE_A)  # only rounding can leave [0, 3]: the coefficients are inside

    def _current_of_one(self, f_hz: float, amplitude_mm: float) -> np.float64:
        """The same numbers for one (f, A), without the arrays' overhead: a controller asks once per hop, and the
        array path (a DM built from a stacked array, then read back) cost 28 % of a long semi-active run
        (pyinstrument, a 120 s motion); the function bound to NumPy buffers once per thread costs 1 % of that."""
        low, high = self.frequency_range_hz
        # min(max(...)) is np.clip for one number (a NaN first stays NaN, as np.clip keeps it)
        f = min(max(f_hz, low), high)
        a = min(max(amplitude_mm, self.amplitude_grid_mm[0]), self.amplitude_grid_mm[-1])
        bound = getattr(self._bound, "function", None)
        if bound is None:  # CasADi's buffers are not shared between threads
            bound = self._bound.function = Buffered(self.function)
        bound.inputs[0][0, 0], bound.inputs[0][0, 1] = f, np.log10(a)
        value = float(bound()[0][0, 0])
        return np.float64(min(max(value, CURRENT_RANGE_A[0]), CURRENT_RANGE_A[1]))

    @cached_property
    def _bound(self) -> threading.local:
        return threading.local()

    def __getstate__(self) -> dict:
        """A law travels (to a Dask worker, a cache) without its bound buffers, which each process makes anew."""
        return {k: v for k, v in self.__dict__.items() if k != "_bound"}


def _slice_inverse(group: pd.DataFrame):
    ordered = group.sort_values("current_A")
    f, current = ordered["resonance_hz"].to_numpy(), ordered["current_A"].to_numpy()
    # f must strictly rise for the inverse: a flat run (a tie on the 0.01 Hz grid) keeps its first current, and a
    # resonance that falls back with more current (some stiff designs at small amplitude) is skipped until it
    # rises above the highest before it, so the inverse follows the rising envelope (the least current for each f).
    keep = np.concatenate([[True], f[1:] > np.maximum.accumulate(f)[:-1]])
    if keep.sum() < 2:
        # No current moves the resonance at this amplitude (the damper holds even at 0 A, or slips at every
        # current). A step law there (the least current up to that one resonance, the largest above) stalls the
        # spline's QP (HiGHS ran for minutes on such a device), so such a device has no law: a semi-active
        # candidate of it fails with this reason, and the search goes on.
        amplitude = float(ordered["amplitude_mm"].iloc[0])
        raise InputError(
            f"no current law: at {amplitude:g} mm the device's resonance does not rise with current "
            f"({', '.join(f'{v:.3g}' for v in f)} Hz over {current.min():g}-{current.max():g} A), so no current "
            "tunes it"
        )
    return PchipInterpolator(f[keep], current[keep], extrapolate=False), f[keep][0], f[keep][-1]


def _saturated_inverses(rows: pd.DataFrame, amplitudes, grid) -> np.ndarray:
    values = np.empty((grid.size, amplitudes.size))
    for k, amplitude in enumerate(amplitudes):
        inverse, low, high = _slice_inverse(rows[rows["amplitude_mm"] == amplitude])
        values[:, k] = np.where(
            grid < low, CURRENT_RANGE_A[0], np.where(grid > high, CURRENT_RANGE_A[1], inverse(np.clip(grid, low, high)))
        )
    return values


def _clamped(sites, degree):
    return [sites[0]] * degree + list(sites) + [sites[-1]] * degree


def _difference(first, second, n):
    """Sparse rows picking c[first] - c[second]."""
    rows = np.arange(first.size)
    data = np.concatenate([np.ones(first.size), -np.ones(first.size)])
    return sparse.csc_matrix((data, (np.tile(rows, 2), np.concatenate([first, second]))), shape=(first.size, n))


def fit(
    amplitude_map_table: pd.DataFrame, definition: str = "absolute", grid_step_hz: float = 0.025, knot_step_hz=0.1
) -> CurrentLaw:
    """The law from a map with at least two amplitudes and four currents each."""
    rows = amplitude_map_table[amplitude_map_table["definition"] == definition]
    amplitudes = np.sort(rows["amplitude_mm"].unique())
    if amplitudes.size < 2 or rows.groupby("amplitude_mm").size().min() < 4:
        raise InputError("the current law needs a map of at least 2 amplitudes with at least 4 currents each")
    f_low, f_high = float(rows["resonance_hz"].min()), float(rows["resonance_hz"].max())
    grid = np.linspace(f_low, f_high, int(np.ceil((f_high - f_low) / grid_step_hz)) + 1)
    values = _saturated_inverses(rows, amplitudes, grid)
    f_knots = np.linspace(f_low, f_high, max(2, int(np.ceil((f_high - f_low) / knot_step_hz)) + 1))
    knots = [_clamped(f_knots.tolist(), DEGREE[0]), _clamped(np.log10(amplitudes).tolist(), DEGREE[1])]
    n_f, n_a = (len(k) - d - 1 for k, d in zip(knots, DEGREE, strict=True))
    f_points, a_points = np.meshgrid(grid, np.log10(amplitudes), indexing="ij")
    points = np.column_stack([f_points.ravel(order="F"), a_points.ravel(order="F")]).ravel()
    # Read as CasADi's sparse matrix, not through a dense array (that conversion was half of a fit's time).
    basis = ca.MX.bspline_dual(points.tolist(), knots, list(DEGREE)).sparse()
    basis.eliminate_zeros()
    index = np.arange(n_f * n_a).reshape(n_f, n_a, order="F")  # coefficients: f fastest, as Function.bspline
    n = index.size
    rising = _difference(index[1:, :].ravel(), index[:-1, :].ravel(), n)
    curvature = [
        _difference(index[2:, :].ravel(), index[1:-1, :].ravel(), n)
        - _difference(index[1:-1, :].ravel(), index[:-2, :].ravel(), n)
    ]
    if n_a > 2:
        curvature.append(
            _difference(index[:, 2:].ravel(), index[:, 1:-1].ravel(), n)
            - _difference(index[:, 1:-1].ravel(), index[:, :-2].ravel(), n)
        )
    hessian = 2 * (basis.T @ basis + SMOOTHING * sum(d.T @ d for d in curvature))
    gradient = -2 * basis.T @ values.ravel(order="F")
    h, a = ca.DM(sparse.csc_matrix(hessian)), ca.DM(rising)
    solver = ca.conic(
        "current_law_fit", "highs", {"h": h.sparsity(), "a": a.sparsity()}, {"highs": {"output_flag": False}}
    )
    # Every slice is saturated at both ends of the range (0 A at the lowest resonance, 3 A at the highest), and a
    # clamped B-spline's end value is its end coefficient: pin those, so the law saturates exactly.
    lower, upper = np.full(n, CURRENT_RANGE_A[0]), np.full(n, CURRENT_RANGE_A[1])
    upper[index[0, :]], lower[index[-1, :]] = CURRENT_RANGE_A
    solution = solver(h=h, g=ca.DM(gradient), a=a, lba=0, uba=np.inf, lbx=lower, ubx=upper)
    if not solver.stats()["success"]:
        raise RuntimeError(f"the current law's fit did not converge: {solver.stats()['return_status']}")
    coefficients = np.array(solution["x"]).ravel()
    function = ca.Function.bspline("current_law", knots, coefficients.tolist(), list(DEGREE), 1)
    return CurrentLaw(function, (f_low, f_high), amplitudes)


def resonance_errors(law: CurrentLaw, amplitude_map_table: pd.DataFrame, definition: str = "absolute") -> pd.DataFrame:
    """For every interior map point: the law's current, and the resonance that current gives on the map's slice."""
    rows = amplitude_map_table[amplitude_map_table["definition"] == definition]
    out = []
    for amplitude, group in rows.groupby("amplitude_mm"):
        ordered = group.sort_values("current_A")
        forward = PchipInterpolator(ordered["current_A"], ordered["resonance_hz"])
        interior = ordered[(ordered["current_A"] > CURRENT_RANGE_A[0]) & (ordered["current_A"] < CURRENT_RANGE_A[1])]
        current = law.current(interior["resonance_hz"].to_numpy(), amplitude)
        out.append(
            pd.DataFrame(
                {
                    "amplitude_mm": amplitude,
                    "current_A": interior["current_A"].to_numpy(),
                    "law_current_A": current,
                    "resonance_error_hz": forward(current) - interior["resonance_hz"].to_numpy(),
                }
            )
        )
    return pd.concat(out, ignore_index=True)


def eq24_gaps(law: CurrentLaw, amplitude_map_table: pd.DataFrame, definition: str = "absolute") -> pd.DataFrame:
    """Per amplitude: the largest |I_Eq24(f) - I(f, A)| between the saturation frequencies, and the law's error on
    the map points."""
    rows = amplitude_map_table[amplitude_map_table["definition"] == definition]
    errors = resonance_errors(law, amplitude_map_table, definition)
    published = np.linspace(*eq24.SATURATION_HZ, 47)
    eq24_current = np.clip(eq24.current(published), *CURRENT_RANGE_A)
    out = []
    for amplitude, group in rows.groupby("amplitude_mm"):
        own = errors[errors["amplitude_mm"] == amplitude]
        out.append(
            {
                "amplitude_mm": amplitude,
                "slice_range_hz": f"{group['resonance_hz'].min():.2f}-{group['resonance_hz'].max():.2f}",
                "eq24_max_gap_A": float(np.max(np.abs(eq24_current - law.current(published, amplitude)))),
                "law_max_error_on_map_A": float(np.max(np.abs(own["law_current_A"] - own["current_A"]))),
                "law_max_resonance_error_hz": float(np.max(np.abs(own["resonance_error_hz"]))),
            }
        )
    return pd.DataFrame(out)


def law_for_device(p_device=None, device=None, grid=COARSE_MAP) -> tuple[CurrentLaw, pd.DataFrame]:
    """(I(f, A), the map it was fitted from) of a device: ``grid`` mapped on the compiled core, then ``fit``."""
    from mrptmd.validation.device.amplitude_map import resonance_map
    from mrptmd.validation.device.forms import PUBLISHED

    table = resonance_map(*grid, p=p_device, device=device or PUBLISHED, log=lambda *_: None)
    return fit(table), table


def laws_for_devices(ps, device=None, grid=COARSE_MAP) -> list[tuple[CurrentLaw, pd.DataFrame]]:
    """``law_for_device(p, device, grid)`` for every device parameter vector of ``ps``, in order, with the maps of
    all of them run as one batch (``map_batch.resonance_maps``): the same maps to the bit, so the same laws."""
    from mrptmd.validation.device.forms import PUBLISHED
    from mrptmd.validation.device.map_batch import resonance_maps

    return [(fit(table), table) for table in resonance_maps(*grid, list(ps), device=device or PUBLISHED)]

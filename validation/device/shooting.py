"""Periodic steady states of the sinusoidally excited MR-PTMD by shooting on the compiled one-cycle map.

For each run, Newton's method solves P(x0) = x0, where P is one excitation cycle of the fast path's
stepper (``period_map``) and its Jacobian dP/dx0 is carried through the same steps. The start is the
describing-function prediction of the rigidly coupled pendulum (``linear_analysis``): the amplitude and
phase of theta_p, and the slider angle a Jenkin element has at that phase of a harmonic swing. Runs that
Newton does not settle within ``max_newton`` iterations fall back to marching whole cycles from the last
iterate until the cycle repeats; the result reports how many did.

A steady state that never slips leaves the slider angle free (every theta_s is periodic): Newton's
least-squares step keeps it at the start's value, as a run from rest keeps it at 0. The amplitudes are
the extremes over the converged cycle, at the step ends, like the fast path's.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from mrptmd.base.errors import DivergedError, InputError
from mrptmd.generated import device_rigid
from mrptmd.validation.device import period_map
from mrptmd.validation.device.forms import PUBLISHED, DeviceForm
from mrptmd.validation.device.jenkin import describing_function, slider_angle
from mrptmd.validation.device.march import MAX_STEPS_PER_CYCLE, check_runs, stable_steps_per_cycle
from mrptmd.validation.parameters import parameter_vector

THREADS = max(1, os.cpu_count() or 1)
# Below this many runs a call is stepped in this thread: starting the threads cost more than they saved (a map of 2-16
# runs took 2-3.5 times as long on threads as serially, 2 cores; from 32 runs they were even). Same code per column,
# so the same numbers either way.
THREADED_RUNS = 32
STARTS = ("harmonic", "rest")
# Cycles marched from rest before Newton takes over (``start="rest"``): where a device has several steady states
# (a play's), the run has chosen one attractor's basin by then; Newton finishes the transient's decay.
REST_CYCLES = 20


@dataclass(frozen=True)
class ShootingStats:
    runs: int
    newton_iterations: int  # largest number of Newton iterations any run took
    fallbacks: int  # runs that needed marching after Newton
    unsettled: int  # runs still not periodic after marching (their amplitudes are the last cycle's)
    worst_residual: float  # max over runs of the scaled |P(x0) - x0|


@lru_cache(maxsize=64)
def _mapped(function: ca.Function, runs: int) -> ca.Function:
    if runs == 1:
        return function
    return function.map(runs, "thread", THREADS) if runs >= THREADED_RUNS else function.map(runs, "serial")


def _one_cycle(function: ca.Function, z: np.ndarray, steps_per_cycle: int) -> np.ndarray:
    mapped = _mapped(function, z.shape[1])
    out = ca.DM(z)
    for _ in range(steps_per_cycle // period_map.CHUNK_STEPS):
        out = mapped(out)
    return np.array(out)


def describing_function_start(
    frequency_hz, current_a, amplitude_m, p, device: DeviceForm = PUBLISHED
) -> tuple[np.ndarray, np.ndarray]:
    """(theta_p, thetad_p, theta_s) at tau = 0 for each run, shape (3, runs), and the predicted amplitude.

    Harmonic balance of the rigid pendulum with the Jenkin element's describing function: the largest
    self-consistent amplitude on a log grid (the upper branch, as a sweep from rest reaches near resonance).
    """
    omega = 2 * np.pi * frequency_hz
    # Per run, shape (runs, 1), whether p is one vector or one column per run.
    m, c, k, g = (
        np.broadcast_to(np.asarray(a, dtype=float)[0, 0], omega.shape)[:, None]
        for a in device_rigid.linear_second_order(p)
    )
    # A Bouc-Wen form starts from the Jenkin element with its constants: close enough for Newton.
    k_p, t_y = device.stiffness(p), device.yield_torque(current_a, p)
    trial = np.geomspace(1e-7, 1.5, 250)[None, :]
    k_eq, c_eq = describing_function(trial, k_p[..., None], t_y[..., None], omega[:, None])
    # x_g = X sin(wt) has the phasor -iX, so xg_ddot has i w^2 X.
    forcing = g * 1j * (omega**2 * amplitude_m)[:, None]
    response = forcing / (-(omega[:, None] ** 2) * m + 1j * omega[:, None] * (c + c_eq) + k + k_eq)
    mismatch = np.abs(response) - trial
    sign_change = np.diff(np.sign(mismatch), axis=1) != 0
    last = np.where(sign_change.any(axis=1), sign_change.shape[1] - 1 - np.argmax(sign_change[:, ::-1], axis=1), 0)
    rows = np.arange(omega.size)
    lo, hi = mismatch[rows, last], mismatch[rows, last + 1]
    fraction = np.clip(lo / np.where(lo != hi, lo - hi, 1.0), 0.0, 1.0)
    theta_complex = response[rows, last] + fraction * (response[rows, last + 1] - response[rows, last])
    amplitude = np.abs(theta_complex)
    theta0, thetad0 = theta_complex.real, -omega * theta_complex.imag
    slider = slider_angle(theta0, thetad0, amplitude, t_y / k_p)
    return np.vstack([theta0, thetad0, slider]), amplitude


def _scales(x0, x1, layout, omega):
    """Per-state scale for the convergence test: angles, rates and frame motion each on their own floor."""
    floors = np.empty(layout.n_x)
    floors[:] = 1e-7
    if layout.n_q == 2:
        floors[[0, 2]] = 1e-10  # x_a [m], xd_a [m/s]: the stiff frame moves microns
    scale = np.maximum(np.maximum(np.abs(x0), np.abs(x1)), floors[:, None])
    rate_rows = slice(layout.n_q, 2 * layout.n_q)
    scale[rate_rows] = np.maximum(scale[rate_rows], np.abs(x0[: layout.n_q]).max(axis=0) * omega)
    return scale


@dataclass(frozen=True)
class _Runs:
    """A batch prepared for the compiled map: checked inputs, the step count and the ``e`` block of z."""

    freq: np.ndarray
    current: np.ndarray
    amplitude: np.ndarray
    p: np.ndarray
    steps: int
    excitation: np.ndarray
    functions: dict
    coupling: str

    def layout(self, kind: str) -> period_map.Layout:
        return period_map.layout(self.coupling, kind == "jacobian")

    def cycle(self, kind: str, x: np.ndarray, runs: np.ndarray, extremes: np.ndarray | None = None) -> np.ndarray:
        """One excitation cycle of ``runs`` from states ``x`` (n_x, len(runs)); extremes restart unless given."""
        lay = self.layout(kind)
        z = np.zeros((lay.n_z, runs.size))
        z[: lay.n_x] = x
        if kind == "jacobian":
            z[lay.phi] = np.eye(lay.n_x).ravel(order="F")[:, None]
        z[lay.extremes] = np.array([-np.inf, np.inf, -np.inf, np.inf])[:, None] if extremes is None else extremes
        z[lay.phase] = np.array([0.0, 1.0])[:, None]
        z[lay.excitation] = self.excitation[:, runs]
        out = _one_cycle(self.functions[kind], z, self.steps)
        if not np.all(np.isfinite(out)):
            bad = int(np.argmax(~np.isfinite(out).all(axis=0)))
            k = runs[bad]
            raise DivergedError(
                f"the {self.coupling}-coupling stepper diverged at f = {self.freq[k]:g} Hz, I = {self.current[k]:g} A,"
                f" amplitude {self.amplitude[k]:g} m: non-finite state after one cycle; raise steps_per_cycle"
            )
        return out


def _prepare(
    frequency_hz, current_a, amplitude_m, p, coupling, ground_forcing, steps_per_cycle, device=PUBLISHED
) -> _Runs:
    freq, current, amplitude = check_runs(frequency_hz, current_a, amplitude_m)
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    n = period_map.N_PARAMS
    if p.shape not in ((n,), (n, freq.size)):
        raise InputError(f"p has shape {p.shape}: expected ({n},) or ({n}, {freq.size}) for {freq.size} runs")
    if not (isinstance(steps_per_cycle, int | np.integer) and steps_per_cycle >= 20):
        raise InputError(f"steps_per_cycle = {steps_per_cycle!r}: need an integer >= 20")
    p_runs = np.broadcast_to(p[:, None], (p.size, freq.size)) if p.ndim == 1 else p
    if coupling == "finite":  # the 71 Hz frame mode bounds the step, as on the NumPy path
        steps_per_cycle = max(steps_per_cycle, stable_steps_per_cycle(p, freq))
    if steps_per_cycle > MAX_STEPS_PER_CYCLE:
        raise InputError(
            f"{steps_per_cycle} steps per cycle needed to keep RK4 stable for the frame mode at {freq.min():g} Hz, "
            f"more than {MAX_STEPS_PER_CYCLE}: k_a or the masses are outside a meaningful range "
            "(or use the rigid coupling)"
        )
    chunk = period_map.CHUNK_STEPS
    steps = int(np.ceil(steps_per_cycle / chunk) * chunk)
    functions = period_map.chunk_functions(coupling, ground_forcing, device.law)
    excitation = period_map.excitation(p_runs, amplitude, freq, current, steps, device)
    return _Runs(freq, current, amplitude, p, steps, excitation, functions, coupling)


def steady_state(
    frequency_hz,
    current_a,
    amplitude_m=0.01,
    p=None,
    coupling: str = "rigid",
    ground_forcing: str = "exact",
    steps_per_cycle: int = 200,
    tolerance: float = 1e-6,
    max_newton: int = 12,
    max_march_cycles: int = 200,
    progress: Callable[[float], None] | None = None,
    device: DeviceForm = PUBLISHED,
    start: str = "harmonic",
):
    """Periodic steady state of every run; returns (relative amplitude, absolute amplitude, x0, stats).

    frequency_hz, current_a, amplitude_m : one value or one per run [Hz], [A], [m].
    p : one parameter vector or a (len(PARAM_NAMES), runs) matrix. steps_per_cycle is rounded up to a
    multiple of ``period_map.CHUNK_STEPS``. ``tolerance`` bounds the scaled residual |P(x0) - x0|;
    amplitudes then agree with a 1e-9 tolerance to about 1e-7. ``start`` is where Newton begins: ``harmonic``, the
    describing function's upper branch; ``rest``, ``REST_CYCLES`` cycles marched from rest, the steady state a test
    that starts each frequency from rest reaches (they differ only where the device has more than one).
    """
    if start not in STARTS:
        raise InputError(f"start = {start!r}: one of {STARTS}")
    batch = _prepare(frequency_hz, current_a, amplitude_m, p, coupling, ground_forcing, steps_per_cycle, device)
    runs = batch.freq.size
    lay = batch.layout("jacobian")
    x = np.zeros((lay.n_x, runs))
    lay_plain = batch.layout("plain")
    if start == "harmonic":
        guess, _ = describing_function_start(batch.freq, batch.current, batch.amplitude, batch.p, device)
        x[lay.pendulum], x[lay.n_q + lay.pendulum], x[-1] = guess
    else:
        for _ in range(REST_CYCLES):
            x = batch.cycle("plain", x, np.arange(runs))[: lay_plain.n_x]
    omega = 2 * np.pi * batch.freq
    extremes = np.zeros((4, runs))
    residual = np.full(runs, np.inf)
    active = np.arange(runs)
    iterations = 0
    while active.size and iterations < max_newton:
        iterations += 1
        out = batch.cycle("jacobian", x[:, active], active)
        x_end = out[: lay.n_x]
        r = x_end - x[:, active]
        scaled = np.abs(r / _scales(x[:, active], x_end, lay, omega[active])).max(axis=0)
        residual[active], extremes[:, active] = scaled, out[lay.extremes]
        keep = scaled > tolerance
        if progress:
            progress(1.0 - keep.sum() / runs)
        if not keep.any():
            active = active[:0]
            break
        phi = out[lay.phi][:, keep].T.reshape(-1, lay.n_x, lay.n_x).transpose(0, 2, 1)
        # Least squares: a cycle that never slips leaves theta_s free, and the minimum-norm step keeps it.
        step = -np.einsum("rij,rj->ri", np.linalg.pinv(phi - np.eye(lay.n_x), rcond=1e-10), r[:, keep].T).T
        active = active[keep]
        x[:, active] += step
    fallbacks = active.size
    cycles = 0
    while active.size and cycles < max_march_cycles:
        cycles += 1
        out = batch.cycle("plain", x[:, active], active)
        x_end = out[: lay_plain.n_x]
        scaled = np.abs((x_end - x[:, active]) / _scales(x[:, active], x_end, lay_plain, omega[active])).max(axis=0)
        residual[active], extremes[:, active], x[:, active] = scaled, out[lay_plain.extremes], x_end
        active = active[scaled > tolerance]
    stats = ShootingStats(runs, iterations, int(fallbacks), int(active.size), float(residual.max()))
    return (extremes[0] - extremes[1]) / 2, (extremes[2] - extremes[3]) / 2, x, stats


def march(
    frequency_hz,
    current_a,
    amplitude_m=0.01,
    p=None,
    coupling: str = "rigid",
    ground_forcing: str = "exact",
    steps_per_cycle: int = 200,
    cycles: int = 40,
    record_cycles: int = 1,
):
    """The compiled stepper from rest for ``cycles`` cycles, amplitudes over the last ``record_cycles``:
    what the NumPy fast path computes, for checks of how far from periodic a run from rest still is.

    Returns (relative amplitude, absolute amplitude, final state (n_x, runs)).
    """
    if not (isinstance(cycles, int) and isinstance(record_cycles, int) and 0 < record_cycles <= cycles):
        raise InputError(f"cycles = {cycles!r}, record_cycles = {record_cycles!r}: need integers 0 < record <= cycles")
    batch = _prepare(frequency_hz, current_a, amplitude_m, p, coupling, ground_forcing, steps_per_cycle)
    lay = batch.layout("plain")
    runs = np.arange(batch.freq.size)
    x = np.zeros((lay.n_x, runs.size))
    extremes = None
    for k in range(cycles):
        out = batch.cycle("plain", x, runs, extremes if k > cycles - record_cycles else None)
        x, extremes = out[: lay.n_x], out[lay.extremes]
    return (extremes[0] - extremes[1]) / 2, (extremes[2] - extremes[3]) / 2, x

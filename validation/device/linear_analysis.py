"""python-control analysis of the linear stick and slip modes, and the equivalent-linear (describing
function) prediction of the hybrid resonance.

Input of every model here is the ground acceleration; transmissibilities are per unit ground
*displacement*: X = -w^2 G(jw) X_g. Relative = |l_p*Theta| / X_g (mass relative to the frame),
absolute = |X_g + X_a + l_p*Theta| / X_g.

The describing function of the Jenkin element is in ``jenkin``; the amplitude A is found here
self-consistently.
"""

from __future__ import annotations

import control as ct
import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.generated import device_slip, device_stick, mr_torque
from mrptmd.validation.device.jenkin import describing_function

PENDULUM = 1  # index of theta_p in the coordinates


def _l_p(p):
    return float(p[device_stick.PARAM_NAMES.index("l_p")])


def mode_system(mode: str, p) -> ct.StateSpace:
    """Linear mode as a python-control system: input xg_ddot, outputs (x_a, theta_p)."""
    module = {"stick": device_stick, "slip": device_slip}.get(mode)
    if module is None:
        raise InputError(f"mode must be 'stick' or 'slip', got {mode!r}")
    a, b = module.linear_state_space(p)
    c = np.eye(4)[:2]
    return ct.ss(a, b[:, :1], c, np.zeros((2, 1)), inputs=["xg_ddot"], outputs=["x_a", "theta_p"])


def natural_frequencies(mode: str, p) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies [Hz] and damping ratios of a linear mode, ascending (python-control)."""
    wn, zeta, _ = ct.damp(mode_system(mode, p), doprint=False)
    order = np.argsort(wn)[::2]  # complex pairs appear twice
    return wn[order] / (2 * np.pi), zeta[order]


def transmissibility(system: ct.StateSpace, frequency_hz, l_p: float) -> tuple[np.ndarray, np.ndarray]:
    """(relative, absolute) displacement transmissibility of a linear system at the frequencies."""
    w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    response = ct.frequency_response(system, w).complex[:, 0, :]
    x_a, theta = -(w**2) * response[0], -(w**2) * response[1]
    return np.abs(l_p * theta), np.abs(1 + x_a + l_p * theta)


def _pendulum_response(m, c, k, g, omega, k_eq, c_eq, x0):
    """Complex (X_a, Theta) for x_g = x0: slip-mode matrices plus (k_eq, c_eq) on theta_p.

    ``omega``, ``k_eq`` and ``c_eq`` broadcast to one shape S (one response per entry); returns (2, *S).
    """
    omega = np.asarray(omega, dtype=float)

    def entry(i, j):  # Cramer's rule below: LAPACK's per-matrix overhead dominates for 10^5 2x2 systems
        return -(omega**2) * m[i, j] + 1j * omega * c[i, j] + k[i, j]

    a, b, c_ = entry(0, 0), entry(0, 1), entry(1, 0)
    d = entry(1, 1) + k_eq + 1j * omega * c_eq
    det = a * d - b * c_
    f0, f1 = (g[row, 0] * (-(omega**2) * x0) for row in (0, 1))
    return np.stack([(d * f0 - b * f1) / det, (a * f1 - c_ * f0) / det])


def equivalent_linear_sweep(p, current_a: float, frequency_hz, amplitude_m: float = 0.01):
    """Harmonic-balance transmissibility (relative, absolute) and pendulum amplitude per frequency.

    At each frequency the self-consistent amplitudes A = |Theta(A)| are found on a log grid of A; the
    largest (the upper branch, reached by a sweep from rest near resonance) is reported, else the stuck
    response where it stays below the yield angle. Every frequency at once: one (frequencies x grid) solve.
    """
    m, c, k, g = device_slip.linear_second_order(p)
    k_p = float(mr_torque.pendulum_stiffness(p))
    t_y = float(mr_torque.pendulum_yield_torque(current_a, p))
    theta_y = t_y / k_p
    l_p = _l_p(p)
    trial = np.geomspace(theta_y * (1 + 1e-9), 1.5, 600)
    omega = 2 * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    k_eq, c_eq = describing_function(trial[None, :], k_p, t_y, omega[:, None])
    mismatch = np.abs(_pendulum_response(m, c, k, g, omega[:, None], k_eq, c_eq, amplitude_m)[PENDULUM]) - trial
    crossing = np.diff(np.sign(mismatch), axis=1) != 0
    has_root = crossing.any(axis=1)
    last = crossing.shape[1] - 1 - np.argmax(crossing[:, ::-1], axis=1)
    rows = np.arange(omega.size)
    lo, hi = trial[last], trial[last + 1]
    m_lo, m_hi = mismatch[rows, last], mismatch[rows, last + 1]
    root = lo - m_lo * (hi - lo) / np.where(m_hi != m_lo, m_hi - m_lo, 1.0)
    ke, ce = describing_function(root, k_p, t_y, omega)
    yielding = _pendulum_response(m, c, k, g, omega, ke, ce, amplitude_m)
    stuck = _pendulum_response(m, c, k, g, omega, k_p, 0.0, amplitude_m)
    if not np.all(has_root | (np.abs(stuck[PENDULUM]) <= theta_y)):
        bad = omega[~(has_root | (np.abs(stuck[PENDULUM]) <= theta_y))][0] / (2 * np.pi)
        raise ArithmeticError(f"no self-consistent amplitude at {bad:g} Hz, {current_a:g} A")
    best = np.where(has_root, yielding, stuck)
    amplitude = np.abs(best[PENDULUM])
    return (
        np.abs(l_p * best[PENDULUM]) / amplitude_m,
        np.abs(amplitude_m + best[0] + l_p * best[PENDULUM]) / amplitude_m,
        amplitude,
    )

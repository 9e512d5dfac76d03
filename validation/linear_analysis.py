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
from mrptmd.generated import device_slip, device_stick, mr_torque

from .jenkin import describing_function

PENDULUM = 1  # index of theta_p in the coordinates


def _l_p(p):
    return float(p[device_stick.PARAM_NAMES.index("l_p")])


def mode_system(mode: str, p) -> ct.StateSpace:
    """Linear mode as a python-control system: input xg_ddot, outputs (x_a, theta_p)."""
    module = {"stick": device_stick, "slip": device_slip}.get(mode)
    if module is None:
        raise ValueError(f"mode must be 'stick' or 'slip', got {mode!r}")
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
    """Complex (X_a, Theta) rows for x_g = x0: slip-mode matrices plus (k_eq, c_eq) on theta_p.

    ``k_eq`` and ``c_eq`` may be arrays (one response per entry); returns shape (2, n).
    """
    k_eq, c_eq = np.atleast_1d(k_eq), np.atleast_1d(c_eq)
    dynamic = np.broadcast_to(-(omega**2) * m + 1j * omega * c + k, (k_eq.size, 2, 2)).copy()
    dynamic[:, PENDULUM, PENDULUM] += k_eq + 1j * omega * c_eq
    forcing = np.broadcast_to(g[:, 0] * (-(omega**2) * x0), (k_eq.size, 2))
    return np.linalg.solve(dynamic, forcing[..., None])[..., 0].T


def equivalent_linear_sweep(p, current_a: float, frequency_hz, amplitude_m: float = 0.01):
    """Harmonic-balance transmissibility (relative, absolute) and pendulum amplitude per frequency.

    At each frequency the self-consistent amplitudes A = |Theta(A)| are found on a log grid of A; the
    largest (the upper branch, reached by a sweep from rest near resonance) is reported.
    """
    m, c, k, g = device_slip.linear_second_order(p)
    k_p = float(mr_torque.pendulum_stiffness(p))
    t_y = float(mr_torque.pendulum_yield_torque(current_a, p))
    theta_y = t_y / k_p
    l_p = _l_p(p)
    trial = np.geomspace(theta_y * (1 + 1e-9), 1.5, 600)
    rel, absolute, amplitude = [], [], []
    for f in np.atleast_1d(np.asarray(frequency_hz, dtype=float)):
        omega = 2 * np.pi * f
        stuck = _pendulum_response(m, c, k, g, omega, k_p, 0.0, amplitude_m)[:, 0]
        candidates = [stuck] if abs(stuck[PENDULUM]) <= theta_y else []
        k_eq, c_eq = describing_function(trial, k_p, t_y, omega)
        mismatch = np.abs(_pendulum_response(m, c, k, g, omega, k_eq, c_eq, amplitude_m)[PENDULUM]) - trial
        for r in np.nonzero(np.diff(np.sign(mismatch)) != 0)[0]:
            lo, hi = trial[r], trial[r + 1]
            root = lo - mismatch[r] * (hi - lo) / (mismatch[r + 1] - mismatch[r])
            ke, ce = describing_function(root, k_p, t_y, omega)
            candidates.append(_pendulum_response(m, c, k, g, omega, ke, ce, amplitude_m)[:, 0])
        best = max(candidates, key=lambda z: abs(z[PENDULUM]))
        amplitude.append(abs(best[PENDULUM]))
        rel.append(abs(l_p * best[PENDULUM]) / amplitude_m)
        absolute.append(abs(amplitude_m + best[0] + l_p * best[PENDULUM]) / amplitude_m)
    return np.array(rel), np.array(absolute), np.array(amplitude)

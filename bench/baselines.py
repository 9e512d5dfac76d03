"""A baseline for the benchmark: one sinusoidal run with SciPy's ``solve_ivp`` and stick/slip events.

This is what a careful first implementation looks like: the generated NumPy model (finite coupling),
RK45 at tight tolerances, integration restarted at every located switch. It is timed beside the compiled
core and the NumPy fast path, and its answer is checked against the CasADi event reference.
"""

from __future__ import annotations

import numpy as np
import scipy.integrate

from mrptmd.generated import device_slip, mr_torque
from mrptmd.validation.parameters import parameter_vector

L_P = device_slip.PARAM_NAMES.index("l_p")


def sine_run_solve_ivp(frequency_hz, current_a, amplitude_m=0.01, p=None, cycles=40, record_cycles=10, rtol=1e-10):
    """(relative, absolute) transmissibility over the last ``record_cycles`` of a run from rest."""
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    k_p = float(mr_torque.pendulum_stiffness(p))
    t_y = float(mr_torque.pendulum_yield_torque(current_a, p))
    omega = 2 * np.pi * frequency_hz

    def rates(t, y, mode, theta_s):
        torque = k_p * (y[1] - theta_s) if mode == 0 else mode * t_y
        u = (-amplitude_m * omega**2 * np.sin(omega * t), torque)
        forcing = device_slip.forcing_with_torque(y[:2], y[2:], u, p)[:, 0]
        qdd = np.linalg.solve(device_slip.mass_matrix(y[:2], p), forcing)
        return np.concatenate([y[2:], qdd])

    t_end = cycles / frequency_hz
    t_grid = np.linspace(0.0, t_end, cycles * 200 + 1)
    t, y, mode, theta_s = 0.0, np.zeros(4), 0, 0.0
    times, states = [], []
    while t < t_end - 1e-12:
        if mode == 0:
            events = [lambda t, y, *a: t_y - k_p * (y[1] - a[1]), lambda t, y, *a: t_y + k_p * (y[1] - a[1])]
        else:
            events = [lambda t, y, *a: a[0] * y[3]]
        for event in events:
            event.terminal, event.direction = True, -1
        grid = t_grid[(t_grid > t) & (t_grid <= t_end)]
        solution = scipy.integrate.solve_ivp(
            rates, (t, t_end), y, "RK45", t_eval=grid, events=events, args=(mode, theta_s), rtol=rtol, atol=1e-13
        )
        times.append(solution.t)
        states.append(solution.y)
        if solution.status != 1:  # reached the end without an event
            break
        which = next(k for k, hit in enumerate(solution.t_events) if hit.size)
        t, y = float(solution.t_events[which][0]), solution.y_events[which][0]
        if mode == 0:
            mode = 1 if which == 0 else -1
        else:
            theta_s, mode = y[1] - mode * (1 - 1e-9) * t_y / k_p, 0
    t_all, y_all = np.concatenate(times), np.hstack(states)
    keep = t_all >= t_end - record_cycles / frequency_hz - 1e-12
    relative = p[L_P] * np.sin(y_all[1, keep])
    absolute = amplitude_m * np.sin(omega * t_all[keep]) + y_all[0, keep] + relative
    return np.ptp(relative) / 2 / amplitude_m, np.ptp(absolute) / 2 / amplitude_m

"""Fast path: many sinusoidally excited MR-PTMD runs integrated at once with vectorised NumPy.

Each run (one frequency, one current) takes the same number of fixed RK4 steps per excitation cycle,
so a whole frequency-by-current grid advances in lockstep on arrays. The damper-spring element is the
Jenkin element of the derivation: within a step the gearbox torque is k_p*(theta_p - theta_s) clipped
to +-T_y,p(I) (continuous in the state, so RK4 stays stable across switches); after each step a
return map moves the slider theta_s so that |k_p*(theta_p - theta_s)| <= T_y,p. Away from switches
the scheme is fourth order; a switch inside a step costs accuracy of second order in the step.

The event-located CasADi integrator (``hybrid``) is the reference this path is checked against.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mrptmd.base.errors import DivergedError, InputError
from mrptmd.generated import device_slip, device_stick, mr_torque
from mrptmd.validation.parameters import check_current, parameter_vector


@dataclass(frozen=True)
class SineBatchResult:
    """Steady-state amplitudes of a batch; arrays of shape (runs,).

    relative_amplitude : half the peak-to-peak horizontal pendulum-mass displacement relative to the
        frame, l_p*sin(theta_p) [m], over the recorded cycles.
    absolute_amplitude : the same for the absolute mass displacement x_g + x_a + l_p*sin(theta_p) [m].
    history : optional dict of arrays (steps + 1, runs): t, x_a, theta_p, thetad_p, theta_s, slipping.
    stats : the shooting backend's ShootingStats (iterations, fallbacks), else None.
    """

    frequency_hz: np.ndarray
    current_a: np.ndarray
    amplitude_m: np.ndarray
    relative_amplitude: np.ndarray
    absolute_amplitude: np.ndarray
    history: dict | None = None
    stats: object | None = None

    @property
    def relative_transmissibility(self) -> np.ndarray:
        return self.relative_amplitude / self.amplitude_m

    @property
    def absolute_transmissibility(self) -> np.ndarray:
        return self.absolute_amplitude / self.amplitude_m


def check_runs(frequency_hz, current_a, amplitude_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frequency [Hz], current [A], amplitude [m]) as arrays of one shape, each refused by name if out of range."""
    freq = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if freq.size == 0 or not np.all(np.isfinite(freq)) or np.any(freq <= 0):
        raise InputError("frequency_hz must be finite and > 0 Hz for every run")
    current = np.broadcast_to(check_current(current_a), freq.shape).astype(float)
    amplitude = np.broadcast_to(np.asarray(amplitude_m, dtype=float), freq.shape).astype(float)
    if not np.all(np.isfinite(amplitude) & (amplitude > 0)):
        raise InputError(f"amplitude_m = {amplitude_m!r} m: the base displacement amplitude must be > 0 m")
    return freq, current, amplitude


def _check_inputs(frequency_hz, current_a, amplitude_m, cycles, record_cycles, steps_per_cycle):
    freq, current, amplitude = check_runs(frequency_hz, current_a, amplitude_m)
    if not (isinstance(cycles, int) and isinstance(record_cycles, int) and 0 < record_cycles <= cycles):
        raise InputError(f"cycles = {cycles!r}, record_cycles = {record_cycles!r}: need integers 0 < record <= cycles")
    if not (isinstance(steps_per_cycle, int) and steps_per_cycle >= 20):
        raise InputError(f"steps_per_cycle = {steps_per_cycle!r}: need an integer >= 20")
    return freq, current, amplitude


GROUND_FORCING = {"exact": "forcing_with_torque", "paper": "forcing_with_torque_paper_q2"}


class _Model:
    """Right-hand side of the 2-DOF model on arrays of runs, with the clipped Jenkin torque."""

    def __init__(self, p, current, amplitude_m, omega, ground_forcing="exact"):
        self.forcing = getattr(device_slip, GROUND_FORCING[ground_forcing])
        self.p = p
        self.k_p = np.asarray(mr_torque.pendulum_stiffness(p), dtype=float)
        self.t_y = np.asarray(mr_torque.pendulum_yield_torque(current, p), dtype=float)
        self.x0 = amplitude_m
        self.omega = omega

    def ground_acceleration(self, t):
        return -self.x0 * self.omega**2 * np.sin(self.omega * t)

    def torque(self, theta_p, theta_s):
        return np.clip(self.k_p * (theta_p - theta_s), -self.t_y, self.t_y)

    def rhs(self, t, y, theta_s):
        q, qd = y[:2], y[2:]
        u = np.array([self.ground_acceleration(t), self.torque(q[1], theta_s)])
        mass = device_slip.mass_matrix(q, self.p)
        force = self.forcing(q, qd, u, self.p)[:, 0]
        det = mass[0, 0] * mass[1, 1] - mass[0, 1] * mass[1, 0]
        qdd0 = (mass[1, 1] * force[0] - mass[0, 1] * force[1]) / det
        qdd1 = (mass[0, 0] * force[1] - mass[1, 0] * force[0]) / det
        return np.array([qd[0], qd[1], qdd0, qdd1])

    def return_map(self, theta_p, theta_s):
        """Move the slider where the elastic trial torque exceeds the yield torque; flag those runs."""
        trial = self.k_p * (theta_p - theta_s)
        slipping = np.abs(trial) > self.t_y
        theta_s = np.where(slipping, theta_p - np.sign(trial) * self.t_y / self.k_p, theta_s)
        return theta_s, slipping


MAX_STEPS_PER_CYCLE = 20_000  # beyond this a batch takes many minutes: the inputs, not the integrator, are wrong

# RK4's stability interval on the imaginary axis is 2.83; keep the stiff frame mode well inside it.
_MAX_OMEGA_DT = 2.0


def stable_steps_per_cycle(p, freq) -> int:
    """Fewest steps per cycle that keep omega_max*dt <= _MAX_OMEGA_DT for the stiffest (locked) mode."""
    columns = [p] if p.ndim == 1 else [p[:, k] for k in np.unique(p, axis=1, return_index=True)[1]]
    omega_max = max(np.abs(np.linalg.eigvals(device_stick.linear_state_space(c)[0])).max() for c in columns)
    return int(np.ceil(omega_max / (_MAX_OMEGA_DT * freq.min())))


def simulate_sine_batch(
    frequency_hz,
    current_a,
    amplitude_m=0.01,
    p=None,
    cycles: int = 40,
    record_cycles: int = 10,
    steps_per_cycle: int = 400,
    keep_history: bool = False,
    progress: Callable[[float], None] | None = None,
    ground_forcing: str = "exact",
) -> SineBatchResult:
    """Integrate x_g = amplitude*sin(2*pi*f*t) base excitation for every (frequency, current) run.

    ``amplitude_m`` [m] is one value or one per run. ``ground_forcing`` "exact" uses the first-principles
    -m_p*l_p*xg_ddot*cos(theta_p) on the pendulum; "paper" the paper's Q_2 = -m_p*l_p*xg_ddot (Eq. 15).

    Starts from rest; records amplitudes over the last ``record_cycles`` of ``cycles``. ``steps_per_cycle``
    is raised where needed so that RK4 stays stable for the stiff frame mode (omega*dt <= 2).
    ``p`` is one parameter vector (len(PARAM_NAMES),) for every run, or a matrix (len(PARAM_NAMES), runs)
    with one column per run; it defaults to the nominal vector. ``progress`` gets the fraction done.
    """
    freq, current, amplitude_m = _check_inputs(
        frequency_hz, current_a, amplitude_m, cycles, record_cycles, steps_per_cycle
    )
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    n_params = len(device_slip.PARAM_NAMES)
    if p.shape not in ((n_params,), (n_params, freq.size)):
        raise InputError(
            f"p has shape {p.shape}: expected ({n_params},) or ({n_params}, {freq.size}) for {freq.size} runs"
        )
    omega = 2 * np.pi * freq
    steps_per_cycle = max(steps_per_cycle, stable_steps_per_cycle(p, freq))
    if steps_per_cycle > MAX_STEPS_PER_CYCLE:
        raise InputError(
            f"{steps_per_cycle} steps per cycle needed to keep RK4 stable for the frame mode at {freq.min():g} Hz, "
            f"more than {MAX_STEPS_PER_CYCLE}: k_a or the masses are outside a meaningful range"
        )
    dt = 1.0 / (freq * steps_per_cycle)
    if ground_forcing not in GROUND_FORCING:
        raise InputError(f"ground_forcing = {ground_forcing!r}: use one of {tuple(GROUND_FORCING)}")
    model = _Model(p, current, amplitude_m, omega, ground_forcing)
    l_p = p[device_slip.PARAM_NAMES.index("l_p")]
    runs = freq.size
    y = np.zeros((4, runs))
    theta_s = np.zeros(runs)
    n_steps = cycles * steps_per_cycle
    first_recorded = (cycles - record_cycles) * steps_per_cycle
    rel_max, rel_min = np.full(runs, -np.inf), np.full(runs, np.inf)
    abs_max, abs_min = rel_max.copy(), rel_min.copy()
    history = None
    if keep_history:
        names = ("t", "x_a", "theta_p", "thetad_p", "theta_s", "slipping")
        history = {k: np.zeros((n_steps + 1, runs)) for k in names}
    report_every = max(1, n_steps // 10)
    for n in range(n_steps):
        t = n * dt
        k1 = model.rhs(t, y, theta_s)
        k2 = model.rhs(t + dt / 2, y + dt / 2 * k1, theta_s)
        k3 = model.rhs(t + dt / 2, y + dt / 2 * k2, theta_s)
        k4 = model.rhs(t + dt, y + dt * k3, theta_s)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        theta_s, slipping = model.return_map(y[1], theta_s)
        if n + 1 >= first_recorded:
            rel = l_p * np.sin(y[1])
            absolute = amplitude_m * np.sin(omega * (t + dt)) + y[0] + rel
            rel_max, rel_min = np.maximum(rel_max, rel), np.minimum(rel_min, rel)
            abs_max, abs_min = np.maximum(abs_max, absolute), np.minimum(abs_min, absolute)
        if history is not None:
            row = n + 1
            history["t"][row] = t + dt
            history["x_a"][row], history["theta_p"][row], history["thetad_p"][row] = y[0], y[1], y[3]
            history["theta_s"][row], history["slipping"][row] = theta_s, slipping
        if progress and (n + 1) % report_every == 0:
            progress((n + 1) / n_steps)
    if not np.all(np.isfinite(y)):
        raise DivergedError("the batch integration diverged; reduce the step (raise steps_per_cycle)")
    return SineBatchResult(freq, current, amplitude_m, (rel_max - rel_min) / 2, (abs_max - abs_min) / 2, history)


def switch_times(result: SineBatchResult, p=None, run: int = 0) -> np.ndarray:
    """Stick/slip switching times of one run of a batch kept with ``keep_history``, located within the step.

    Stick -> slip: where the elastic torque k_p*(theta_p - theta_s) reaches +-T_y,p, interpolated
    linearly in the step that the return map flagged. Slip -> stick: where thetad_p crosses zero
    during a slip, interpolated linearly.
    """
    if result.history is None:
        raise InputError("switch_times needs a result simulated with keep_history=True")
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    p = p[:, run] if p.ndim == 2 else p
    h = {k: v[:, run] for k, v in result.history.items()}
    k_p = float(mr_torque.pendulum_stiffness(p))
    t_y = float(mr_torque.pendulum_yield_torque(result.current_a[run], p))
    slipping = h["slipping"].astype(bool)
    times = []
    for n in np.nonzero(slipping[1:] & ~slipping[:-1])[0] + 1:
        before = abs(k_p * (h["theta_p"][n - 1] - h["theta_s"][n - 1]))
        after = abs(k_p * (h["theta_p"][n] - h["theta_s"][n - 1]))
        frac = (t_y - before) / (after - before) if after != before else 1.0
        times.append(h["t"][n - 1] + np.clip(frac, 0.0, 1.0) * (h["t"][n] - h["t"][n - 1]))
    in_slip = slipping[:-1] | slipping[1:]
    crossing = in_slip & (np.sign(h["thetad_p"][:-1]) != np.sign(h["thetad_p"][1:])) & (h["t"][:-1] > 0)
    for n in np.nonzero(crossing)[0]:
        v0, v1 = h["thetad_p"][n], h["thetad_p"][n + 1]
        times.append(h["t"][n] + v0 / (v0 - v1) * (h["t"][n + 1] - h["t"][n]))
    return np.sort(np.array(times))

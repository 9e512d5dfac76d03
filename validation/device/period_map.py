"""The one-cycle map of the sinusoidally excited MR-PTMD as compiled CasADi Functions.

A run is one (frequency, current, amplitude, parameter vector). Its state over a cycle is packed into one
column ``z`` so that a chunk of RK4 steps is a plain ``casadi.Function.fold`` and a batch of runs is a
``map`` over columns (threads on every core):

    z = [x (n_x), Phi (n_x*n_x, only with the Jacobian), extremes (4), phase (2), e]
    x = (q, qd, theta_s)         q = (theta_p) rigid coupling, (x_a, theta_p) finite coupling
    extremes = (max, min) of the relative mass displacement l_p*sin(theta_p), then of the absolute one
    phase = (sin, cos) of 2*pi*tau, tau the time in excitation cycles
    e = (p (PARAM_NAMES), amplitude [m], frequency [Hz], k_p [N*m/rad], T_y,p [N*m], h, cos(pi*h), sin(pi*h), n_BW,
         b [rad], lambda [1/s])

with h = 1/steps_per_cycle. What is constant over a run is computed once per run (``excitation``): the
element's stiffness and yield torque from the generated MR chain, and the rotation that advances the
phase by half a step, which spares the stepper the MR chain and three sines per step.

The step is the fast path's: RK4 with the clipped element torque, the slider
theta_s held within the step, then the element's update (``hysteresis``: the Jenkin return map, or the
Bouc-Wen law of a device form, with the gear play b and the pre-yield creep rate lambda). ``Phi`` carries
d x(tau)/d x(0) through the same discrete map (its exact derivative, branch by branch), which is what Newton's
method on the period map needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.generated import device_rigid, device_slip, mr_torque
from mrptmd.validation.device import hysteresis
from mrptmd.validation.device.forms import PUBLISHED, DeviceForm
from mrptmd.validation.numerics.compiled import compiled

COUPLINGS = ("rigid", "finite")
GROUND_FORCINGS = ("exact", "paper")
N_PARAMS = len(mr_torque.PARAM_NAMES)
N_EXCITATION = N_PARAMS + 10  # p, amplitude, frequency, k_p, T_y,p, h, cos(pi*h), sin(pi*h), n_BW, b, lambda
CHUNK_STEPS = 50  # steps per compiled call (steps_per_cycle is a multiple): fewer thread start-ups per cycle
_L_P = mr_torque.PARAM_NAMES.index("l_p")


@dataclass(frozen=True)
class Layout:
    """Where each part of ``z`` sits, for one coupling."""

    n_q: int
    with_jacobian: bool

    @property
    def n_x(self) -> int:
        return 2 * self.n_q + 1

    @property
    def pendulum(self) -> int:
        return self.n_q - 1  # theta_p is the last coordinate

    @property
    def phi(self) -> slice:
        start = self.n_x
        return slice(start, start + (self.n_x**2 if self.with_jacobian else 0))

    @property
    def extremes(self) -> slice:
        return slice(self.phi.stop, self.phi.stop + 4)

    @property
    def phase(self) -> slice:
        return slice(self.extremes.stop, self.extremes.stop + 2)

    @property
    def excitation(self) -> slice:
        return slice(self.phase.stop, self.phase.stop + N_EXCITATION)

    @property
    def n_z(self) -> int:
        return self.excitation.stop


def layout(coupling: str, with_jacobian: bool) -> Layout:
    if coupling not in COUPLINGS:
        raise InputError(f"coupling = {coupling!r}: use one of {COUPLINGS}")
    return Layout(1 if coupling == "rigid" else 2, with_jacobian)


def _accelerations(coupling, ground_forcing, q, qd, xg_ddot, torque, p):
    suffix = "_paper_q2" if ground_forcing == "paper" else ""
    module = device_rigid if coupling == "rigid" else device_slip
    forcing = getattr(module, f"forcing_with_torque{suffix}_casadi")(q, qd, ca.vertcat(xg_ddot, torque), p)
    return ca.solve(module.mass_matrix_casadi(q, p), forcing)


def _step(coupling: str, ground_forcing: str, with_jacobian: bool, law: str = "jenkin") -> ca.Function:
    lay = layout(coupling, with_jacobian)
    n_q, n_x, pend = lay.n_q, lay.n_x, lay.pendulum
    z = ca.SX.sym("z", lay.n_z)
    x, extremes, phase, e = z[:n_x], z[lay.extremes], z[lay.phase], z[lay.excitation]
    p = e[:N_PARAMS]
    amplitude, frequency, k_p, t_y, h, cos_half, sin_half, exponent, gap, creep = (e[N_PARAMS + k] for k in range(10))
    omega = 2 * ca.pi * frequency
    theta_s = x[n_x - 1]

    def rate(y, sine):  # d/dtau of (q, qd): time in cycles, so every frequency shares one step h
        q, qd = y[:n_q], y[n_q:]
        torque = hysteresis.element_torque(q[pend], theta_s, k_p, t_y, gap)
        xg_ddot = -amplitude * omega**2 * sine
        return ca.vertcat(qd, _accelerations(coupling, ground_forcing, q, qd, xg_ddot, torque, p)) / frequency

    def advance(s, c):  # (sin, cos) of 2*pi*tau -> of 2*pi*(tau + h/2)
        return s * cos_half + c * sin_half, c * cos_half - s * sin_half

    sin_mid, cos_mid = advance(phase[0], phase[1])
    sin_end, cos_end = advance(sin_mid, cos_mid)
    y = x[: 2 * n_q]
    k1 = rate(y, phase[0])
    k2 = rate(y + h / 2 * k1, sin_mid)
    k3 = rate(y + h / 2 * k2, sin_mid)
    k4 = rate(y + h * k3, sin_end)
    y_next = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    duration = h / frequency  # the step in seconds, for the creep
    slider = hysteresis.slider_after_step(law, y[pend], y_next[pend], theta_s, k_p, t_y, exponent, gap, creep, duration)
    x_next = ca.vertcat(y_next, slider)
    relative = p[_L_P] * ca.sin(y_next[pend])
    frame = y_next[0] if n_q == 2 else 0
    absolute = amplitude * sin_end + frame + relative
    extremes_next = ca.vertcat(
        ca.fmax(extremes[0], relative),
        ca.fmin(extremes[1], relative),
        ca.fmax(extremes[2], absolute),
        ca.fmin(extremes[3], absolute),
    )
    parts = [x_next]
    if with_jacobian:
        phi = ca.reshape(z[lay.phi], n_x, n_x)
        parts.append(ca.vec(ca.mtimes(ca.jacobian(x_next, x), phi)))
    parts += [extremes_next, sin_end, cos_end, e]
    # Common subexpressions: the Jacobian rebuilds cos(theta_p) and friends that the step already has.
    return ca.Function("step", [z], [ca.cse(ca.vertcat(*parts))])


def excitation(
    p_runs, amplitude_m, frequency_hz, current_a, steps_per_cycle: int, device: DeviceForm = PUBLISHED
) -> np.ndarray:
    """The ``e`` block of z for each run, shape (N_EXCITATION, runs)."""
    h = np.full(np.shape(frequency_hz), 1.0 / steps_per_cycle)
    k_p = np.broadcast_to(device.stiffness(p_runs), h.shape)
    t_y = np.broadcast_to(device.yield_torque(current_a, p_runs), h.shape)
    # A float for one device, one value per run for ``forms.DeviceRuns``.
    exponent = np.broadcast_to(np.minimum(device.exponent, 1e6), h.shape)
    gap = np.broadcast_to(device.gap_rad, h.shape)
    creep = np.broadcast_to(device.creep_rate(current_a, p_runs), h.shape)
    return np.vstack(
        [p_runs, amplitude_m, frequency_hz, k_p, t_y, h, np.cos(np.pi * h), np.sin(np.pi * h), exponent, gap, creep]
    )


@cache
def chunk_functions(coupling: str, ground_forcing: str = "exact", law: str = "jenkin") -> dict[str, ca.Function]:
    """{"plain": chunk, "jacobian": chunk with Phi}: CHUNK_STEPS steps each, compiled and cached."""
    if ground_forcing not in GROUND_FORCINGS:
        raise InputError(f"ground_forcing = {ground_forcing!r}: use one of {GROUND_FORCINGS}")
    name = f"mrptmd_cycle_{coupling}_{ground_forcing}" + ("" if law == "jenkin" else f"_{law}")
    functions = []
    for kind, with_jacobian in (("plain", False), ("jacobian", True)):
        chunk = _step(coupling, ground_forcing, with_jacobian, law).fold(CHUNK_STEPS)
        z = ca.MX.sym("z", chunk.size1_in(0))
        functions.append(ca.Function(f"{name}_{kind}", [z], [chunk(z)]))
    loaded = compiled(name, functions)
    return {"plain": loaded[f"{name}_plain"], "jacobian": loaded[f"{name}_jacobian"]}

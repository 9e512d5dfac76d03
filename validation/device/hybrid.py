"""Reference path: the hybrid stick/slip MR-PTMD integrated by CasADi with located events.

State (HYBRID_STATE_NAMES): x_a, theta_p, xd_a, thetad_p, theta_s, mode, W_in, W_diss, t_event, where
mode is 0 (stick), +1 or -1 (slip in that direction), W_in and W_diss integrate the input and the
dissipated power (for the energy balance), and t_event holds the time of the last event. Time is
scaled to excitation cycles (tau = f*t) so one integrator serves every frequency.

CasADi's event support (``zero`` in the DAE plus a ``transition`` Function, experimental in 3.8) has
three pitfalls, each guarded here:

1. Events fire only where an indicator crosses from positive to negative. Every indicator is written
   to be positive while its mode is valid: in stick T_y,p -+ T_GB, in slip mode*thetad_p; indicators
   of inactive modes are held at +1.
2. After an event the indicators of the new mode must start strictly positive, or the integrator stalls
   silently. On slip -> stick the transition places the slider with a relative hysteresis EPSILON,
   |T_GB| = (1 - EPSILON)*T_y,p, so the stick indicators start at EPSILON*T_y,p > 0.
3. CVODES locates an event only within its last internal step, so on an output grid coarser than its
   steps it fails (seen here: CV_ILL_INPUT, "tout too far back") or misses the event. The default
   plugin is therefore ``erk`` (adaptive RK45), which locates events on the dense output of the step
   in which the indicator turns negative; ``plugin="cvodes"`` stays available. The output grid has
   ``points_per_cycle`` points (>= 100), and ``check_invariants`` refuses a trajectory in which an
   active-mode indicator is negative at an output point (a missed event) or |T_GB| exceeds T_y,p.

The two mechanisms of ``derivation.device_forms`` (``gap_rad`` b, the gear play; ``creep_rate_per_s`` lambda, the
Maxwell pre-yield creep) run on a second mode set, built only when one of them is on, so that the published
element keeps its integrator expression for expression. With the play the element torque is k_p*dz(e), e = theta_p
- theta_s, dz the dead zone of half-width b, and the mode FREE (|e| < b, no torque) joins stick and slip; stick is
then the engaged stick, |e| > b. Indicators, each positive while its mode is valid:

- stick: T_y,p -+ k_p*dz(e) (-> slip +-), and |e| - b (-> free);
- slip: mode*thetad_p - lambda*T_y,p/k_p (-> stick): the slider stops when the pendulum is slower than the creep
  at yield, the speed at which the compiled update's creep undoes the step's pendulum move (lambda = 0: speed
  through zero);
- free: b -+ e (-> stick, engaged on the side +-).

Each transition places theta_s strictly inside the new mode (pitfall 2): slip -> stick at |T| = (1 - EPSILON)*T_y,p
as today, stick -> free at |e| = (1 - EPSILON)*b, free -> stick at |e| = (1 + EPSILON)*b. The creep needs no event:
in stick d(theta_s)/dt = lambda*dz(e) (zero in the play), and the dashpot's power k_p*lambda*dz^2 joins W_diss.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from mrptmd.base.errors import DivergedError, InputError
from mrptmd.generated import device_forms, device_rigid, device_slip, device_stick, mr_torque
from mrptmd.validation.parameters import check_current, parameter_vector

HYBRID_STATE_NAMES = ("x_a", "theta_p", "xd_a", "thetad_p", "theta_s", "mode", "W_in", "W_diss", "t_event")
EXCITATION_NAMES = ("amplitude_m", "frequency_hz", "current_a")
MECHANISM_EXCITATION_NAMES = (*EXCITATION_NAMES, "gap_rad", "creep_rate_per_s")
EPSILON = 1e-9
FREE = 2  # the mode value of the free mode (in the play), used only by the mechanism mode set
_N_PARAMS = len(device_stick.PARAM_NAMES)


def _param(p, name):
    return p[device_stick.PARAM_NAMES.index(name)]


COUPLINGS = ("finite", "rigid")


# CasADi 3.8 writes one line to sys.stderr for every integrator built with a ``zero`` (no integrator option in its
# list turns it off): 'CasADi - <time> WARNING("Event support is experimental") [.../integrator.cpp:755]'.
_EXPERIMENTAL_EVENTS = 'WARNING("Event support is experimental")'


class _DropLine:
    """A stand-in for sys.stderr that forwards every whole line at once, but the lines containing ``needle``."""

    def __init__(self, stream, needle: str):
        self._stream, self._needle, self._partial = stream, needle, ""

    def write(self, text: str) -> int:
        lines = (self._partial + text).split("\n")
        self._partial = lines.pop()
        for line in lines:
            if self._needle not in line:
                self._stream.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        self._stream.flush()

    def close_partial(self) -> None:
        if self._partial and self._needle not in self._partial:
            self._stream.write(self._partial)
        self._partial = ""


@contextmanager
def _without_experimental_event_warning():
    """Drop CasADi's "Event support is experimental" line while an event integrator is built; all else passes.

    The project checks its events itself, so the line says nothing a run needs: ``check_invariants`` refuses a
    trajectory with a missed event (an active-mode indicator negative at an output point) or |T_GB| > T_y,p, and
    the energy balance tests (tests/device/test_integrators.py, tests/device/test_mechanism_reference.py) close
    W_in against W_diss plus the stored energy. The pitfalls behind it are the module docstring's three.
    """
    original = sys.stderr
    filtered = _DropLine(original, _EXPERIMENTAL_EVENTS)
    sys.stderr = filtered
    try:
        yield
    finally:
        filtered.close_partial()
        sys.stderr = original


def _event_integrator(name: str, plugin: str, dae: dict, grid: np.ndarray, options: dict):
    with _without_experimental_event_warning():
        return ca.integrator(name, plugin, dae, 0.0, grid, options)


def _accelerations(coupling, q, qd, xg_ddot, torque, p):
    """qdd of the finite-coupling model, or of the rigid one (x_a held at 0: the frame moves with the ground)."""
    if coupling == "finite":
        forcing = device_slip.forcing_with_torque_casadi(q, qd, ca.vertcat(xg_ddot, torque), p)
        return ca.solve(device_stick.mass_matrix_casadi(q, p), forcing)
    forcing = device_rigid.forcing_with_torque_casadi(q[1], qd[1], ca.vertcat(xg_ddot, torque), p)
    return ca.vertcat(0, forcing / device_rigid.mass_matrix_casadi(q[1], p))


@lru_cache(maxsize=8)
def _integrator(cycles: int, points_per_cycle: int, abstol: float, reltol: float, plugin: str, coupling: str):
    x = ca.SX.sym("x", len(HYBRID_STATE_NAMES))
    p = ca.SX.sym("p", _N_PARAMS)
    excitation = ca.SX.sym("e", len(EXCITATION_NAMES))
    tau = ca.SX.sym("tau")
    amplitude, freq, current = excitation[0], excitation[1], excitation[2]
    omega = 2 * ca.pi * freq
    t = tau / freq
    xg_ddot = -amplitude * omega**2 * ca.sin(omega * t)
    q, qd, theta_s, mode = x[0:2], x[2:4], x[4], x[5]
    stick = mode == 0
    t_y = mr_torque.pendulum_yield_torque_casadi(current, p)
    k_p = mr_torque.pendulum_stiffness_casadi(p)
    torque = k_p * (q[1] - theta_s)
    qdd = _accelerations(coupling, q, qd, xg_ddot, ca.if_else(stick, torque, mode * t_y), p)
    m_a, m_p, l_p = _param(p, "m_a"), _param(p, "m_p"), _param(p, "l_p")
    input_power = -xg_ddot * ((m_a + m_p) * qd[0] + m_p * l_p * ca.cos(q[1]) * qd[1])
    dissipated_power = (
        _param(p, "c_a") * qd[0] ** 2 + _param(p, "c_GB") * qd[1] ** 2 + ca.fabs(mode) * t_y * ca.fabs(qd[1])
    )
    rates = ca.vertcat(qd, qdd, ca.fabs(mode) * qd[1], 0, input_power, dissipated_power, 0)
    zero = ca.vertcat(
        ca.if_else(stick, t_y - torque, 1),
        ca.if_else(stick, t_y + torque, 1),
        ca.if_else(stick, 1, mode * qd[1]),
    )
    p_all = ca.vertcat(p, excitation)
    dae = {"x": x, "p": p_all, "t": tau, "ode": rates / freq, "zero": zero}

    index = ca.SX.sym("index")
    new_mode = ca.if_else(index == 0, 1, ca.if_else(index == 1, -1, 0))
    new_theta_s = ca.if_else(index == 2, q[1] - mode * (1 - EPSILON) * t_y / k_p, theta_s)
    post_x = ca.vertcat(x[0:4], new_theta_s, new_mode, x[6:8], t)
    transition = ca.Function(
        "transition", {"index": index, "t": tau, "x": x, "p": p_all, "post_x": post_x}, ca.event_in(), ca.event_out()
    )
    grid = np.linspace(0.0, float(cycles), cycles * points_per_cycle + 1)
    options = {
        "transition": transition,
        "max_events": 8 * cycles + 16,
        "abstol": abstol,
        "reltol": reltol,
    }
    if plugin == "cvodes":
        options["max_num_steps"] = 100000
    return _event_integrator("mrptmd_hybrid", plugin, dae, grid, options), grid


@lru_cache(maxsize=8)
def _mechanism_integrator(
    cycles: int,
    points_per_cycle: int,
    abstol: float,
    reltol: float,
    plugin: str,
    coupling: str,
    backlash: bool,
    creep: bool,
):
    """The integrator of the mode set with the gear play (``backlash``) and/or the creep (module docstring).

    b and lambda are parameters (MECHANISM_EXCITATION_NAMES), so one integrator serves every value; the flags
    only say which indicators and rates exist.
    """
    x = ca.SX.sym("x", len(HYBRID_STATE_NAMES))
    p = ca.SX.sym("p", _N_PARAMS)
    excitation = ca.SX.sym("e", len(MECHANISM_EXCITATION_NAMES))
    tau = ca.SX.sym("tau")
    amplitude, freq, current, gap, creep_rate = (excitation[k] for k in range(5))
    omega = 2 * ca.pi * freq
    t = tau / freq
    xg_ddot = -amplitude * omega**2 * ca.sin(omega * t)
    q, qd, theta_s, mode = x[0:2], x[2:4], x[4], x[5]
    stick, slip, free = mode == 0, ca.fabs(mode) == 1, mode == FREE
    t_y = mr_torque.pendulum_yield_torque_casadi(current, p)
    k_p = mr_torque.pendulum_stiffness_casadi(p)
    deflection = q[1] - theta_s
    dz = device_forms.engaged_deflection_casadi(deflection, gap) if backlash else deflection
    # k_p*dz in free as well as in stick: zero inside the play, and continuous for the stages that the step
    # locating an event evaluates just past it.
    torque = k_p * dz
    qdd = _accelerations(coupling, q, qd, xg_ddot, ca.if_else(slip, mode * t_y, torque), p)
    m_a, m_p, l_p = _param(p, "m_a"), _param(p, "m_p"), _param(p, "l_p")
    input_power = -xg_ddot * ((m_a + m_p) * qd[0] + m_p * l_p * ca.cos(q[1]) * qd[1])
    creep_speed = creep_rate * dz if creep else 0
    element_power = ca.if_else(slip, t_y * ca.fabs(qd[1]), torque * creep_speed)
    dissipated_power = _param(p, "c_a") * qd[0] ** 2 + _param(p, "c_GB") * qd[1] ** 2 + element_power
    slider_rate = ca.if_else(slip, qd[1], creep_speed)
    rates = ca.vertcat(qd, qdd, slider_rate, 0, input_power, dissipated_power, 0)
    # The slider, at yield, keeps pace with a pendulum faster than its creep at yield; slower, it sticks.
    yield_creep_speed = creep_rate * t_y / k_p if creep else 0
    zero = [
        ca.if_else(stick, t_y - torque, 1),
        ca.if_else(stick, t_y + torque, 1),
        ca.if_else(slip, mode * qd[1] - yield_creep_speed, 1),
    ]
    if backlash:
        zero += [
            ca.if_else(stick, ca.fabs(deflection) - gap, 1),
            ca.if_else(free, gap - deflection, 1),
            ca.if_else(free, gap + deflection, 1),
        ]
    p_all = ca.vertcat(p, excitation)
    dae = {"x": x, "p": p_all, "t": tau, "ode": rates / freq, "zero": ca.vertcat(*zero)}

    index = ca.SX.sym("index")
    at_yield = device_forms.slider_at_yield_casadi(q[1], mode, (1 - EPSILON) * t_y, k_p, gap if backlash else 0)
    targets = [(1, theta_s), (-1, theta_s), (0, at_yield)]
    if backlash:
        targets += [
            (FREE, q[1] - ca.sign(deflection) * (1 - EPSILON) * gap),
            (0, q[1] - (1 + EPSILON) * gap),
            (0, q[1] + (1 + EPSILON) * gap),
        ]
    new_mode, new_theta_s = mode, theta_s
    for k, (target_mode, target_theta_s) in enumerate(targets):
        new_mode = ca.if_else(index == k, target_mode, new_mode)
        new_theta_s = ca.if_else(index == k, target_theta_s, new_theta_s)
    post_x = ca.vertcat(x[0:4], new_theta_s, new_mode, x[6:8], t)
    transition = ca.Function(
        "transition", {"index": index, "t": tau, "x": x, "p": p_all, "post_x": post_x}, ca.event_in(), ca.event_out()
    )
    grid = np.linspace(0.0, float(cycles), cycles * points_per_cycle + 1)
    # The play adds up to four events a cycle (into and out of it on either side).
    options = {
        "transition": transition,
        "max_events": (16 if backlash else 8) * cycles + 16,
        "abstol": abstol,
        "reltol": reltol,
    }
    if plugin == "cvodes":
        options["max_num_steps"] = 100000
    return _event_integrator("mrptmd_hybrid_mechanism", plugin, dae, grid, options), grid


@dataclass(frozen=True)
class HybridRun:
    """One event-located run: ``states`` has shape (len(HYBRID_STATE_NAMES), points); ``t`` in seconds."""

    t: np.ndarray
    states: np.ndarray
    p: np.ndarray
    amplitude_m: float
    frequency_hz: float
    current_a: float
    gap_rad: float = 0.0  # b of the gear play [rad]
    creep_rate_per_s: float = 0.0  # lambda of the pre-yield creep [1/s]

    def state(self, name: str) -> np.ndarray:
        return self.states[HYBRID_STATE_NAMES.index(name)]

    @property
    def yield_torque(self) -> float:
        return float(mr_torque.pendulum_yield_torque(self.current_a, self.p))

    @property
    def stiffness(self) -> float:
        return float(mr_torque.pendulum_stiffness(self.p))

    def deflection(self) -> np.ndarray:
        """e = theta_p - theta_s, the element's deflection with the play [rad]."""
        return self.state("theta_p") - self.state("theta_s")

    def spring_deflection(self) -> np.ndarray:
        """dz(e): the spring's share of the deflection (e itself without the play) [rad]."""
        return np.asarray(device_forms.engaged_deflection(self.deflection(), self.gap_rad), dtype=float)

    def gearbox_torque(self) -> np.ndarray:
        mode = self.state("mode")
        elastic = self.stiffness * self.spring_deflection()
        return np.where(np.abs(mode) == 1, mode * self.yield_torque, elastic)

    def switch_times(self) -> np.ndarray:
        """Times of the located events (each mode change between output points reports its event time)."""
        changed = np.nonzero(np.diff(self.state("mode")))[0] + 1
        return self.state("t_event")[changed]

    def mechanical_energy(self) -> np.ndarray:
        """Kinetic and potential energy [J], the element's spring holding k_p*dz^2/2 (nothing in the play)."""
        q = self.states[0:2]
        qd = self.states[2:4]
        # The generated spring energy is k_p*(theta_p - u)^2/2: u = theta_p - dz gives the play's k_p*dz^2/2.
        u = np.array([np.zeros_like(self.t), self.state("theta_p") - self.spring_deflection()])
        return device_stick.kinetic_energy(q, qd, self.p) + device_stick.potential_energy(q, u, self.p)

    def energy_balance_error(self) -> float:
        """|E(t) - E(0) - W_in + W_diss| at the end, relative to the larger of W_in and W_diss."""
        energy = self.mechanical_energy()
        w_in, w_diss = self.state("W_in"), self.state("W_diss")
        residual = energy[-1] - energy[0] - w_in[-1] + w_diss[-1]
        return float(abs(residual) / max(abs(w_in[-1]), abs(w_diss[-1]), 1e-300))

    def amplitudes(self, record_cycles: int) -> tuple[float, float]:
        """Half peak-to-peak relative (l_p*sin(theta_p)) and absolute mass displacement over the last cycles [m]."""
        keep = self.t >= self.t[-1] - record_cycles / self.frequency_hz - 1e-12
        l_p = float(_param(self.p, "l_p"))
        rel = l_p * np.sin(self.state("theta_p")[keep])
        x_g = self.amplitude_m * np.sin(2 * np.pi * self.frequency_hz * self.t[keep])
        absolute = x_g + self.state("x_a")[keep] + rel
        return float(np.ptp(rel) / 2), float(np.ptp(absolute) / 2)


class MissedEventError(RuntimeError):
    """The event integrator left a mode without reporting the event (see the module docstring)."""


def check_invariants(run: HybridRun, rel_tol: float = 1e-6) -> None:
    """Refuse a trajectory with a missed event: stick torque above yield, slip against its direction (slower than
    the creep at yield), and with the play an engaged stick inside it or a free mode beyond it."""
    t_y = run.yield_torque
    mode = run.state("mode")
    torque = run.gearbox_torque()
    over = (mode == 0) & (np.abs(torque) > t_y * (1 + rel_tol) + 1e-12)
    thetad = run.state("thetad_p")
    scale = max(np.abs(thetad).max(), 1e-12)
    yield_creep_speed = run.creep_rate_per_s * t_y / run.stiffness
    backwards = (np.abs(mode) == 1) & (mode * thetad - yield_creep_speed < -rel_tol * scale)
    missed = over | backwards
    if run.gap_rad > 0:
        width = np.abs(run.deflection())
        margin = rel_tol * run.gap_rad + 1e-12
        missed |= (mode == 0) & (width < run.gap_rad - margin)
        missed |= (mode == FREE) & (width > run.gap_rad + margin)
        missed |= ~np.isin(mode, (-1, 0, 1, FREE))
    else:
        missed |= ~np.isin(mode, (-1, 0, 1))
    if missed.any():
        first = run.t[np.argmax(missed)]
        raise MissedEventError(
            f"event missed near t = {first:.6f} s (f = {run.frequency_hz} Hz, I = {run.current_a} A): "
            "refine points_per_cycle or tighten the tolerances"
        )


def simulate_sine(
    frequency_hz: float,
    current_a: float,
    amplitude_m: float = 0.01,
    p=None,
    cycles: int = 40,
    points_per_cycle: int = 200,
    abstol: float = 1e-11,
    reltol: float = 1e-10,
    plugin: str = "erk",
    coupling: str = "finite",
    gap_rad: float = 0.0,
    creep_rate_per_s: float = 0.0,
) -> HybridRun:
    """Base excitation x_g = amplitude*sin(2*pi*f*t) from rest, with located stick/slip events.

    ``coupling`` "finite" is the paper's model with the frame on k_a, c_a; "rigid" holds x_a = 0. ``gap_rad`` (b)
    and ``creep_rate_per_s`` (lambda = k_p/c(I), ``DeviceForm.creep_rate``) add the gear play and the Maxwell
    creep; with both 0 the published element's integrator runs, unchanged.
    """
    if not (np.isfinite(frequency_hz) and frequency_hz > 0):
        raise InputError(f"frequency_hz = {frequency_hz!r}: must be finite and > 0 Hz")
    if not (np.isfinite(amplitude_m) and amplitude_m > 0):
        raise InputError(f"amplitude_m = {amplitude_m!r} m: must be > 0 m")
    if points_per_cycle < 100:
        raise InputError(f"points_per_cycle = {points_per_cycle}: at least 100, or CVODES may miss events")
    current = float(check_current(current_a))
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    if plugin not in ("erk", "cvodes"):
        raise InputError(f"plugin = {plugin!r}: use 'erk' (default) or 'cvodes'")
    if coupling not in COUPLINGS:
        raise InputError(f"coupling = {coupling!r}: use one of {COUPLINGS}")
    gap_rad, creep_rate_per_s = float(gap_rad), float(creep_rate_per_s)
    if not (np.isfinite(gap_rad) and gap_rad >= 0):
        raise InputError(f"gap_rad = {gap_rad!r}: allowed [0, inf) rad, a finite play")
    if not (np.isfinite(creep_rate_per_s) and creep_rate_per_s >= 0):
        raise InputError(f"creep_rate_per_s = {creep_rate_per_s!r}: allowed [0, inf) 1/s, a finite rate")
    settings = (int(cycles), int(points_per_cycle), float(abstol), float(reltol), plugin, coupling)
    x0 = np.zeros(len(HYBRID_STATE_NAMES))
    if gap_rad == 0 and creep_rate_per_s == 0:
        integrator, grid = _integrator(*settings)
        excitation = [amplitude_m, frequency_hz, current]
    else:
        integrator, grid = _mechanism_integrator(*settings, gap_rad > 0, creep_rate_per_s > 0)
        excitation = [amplitude_m, frequency_hz, current, gap_rad, creep_rate_per_s]
        # From rest the deflection is 0, strictly inside the play when there is one.
        x0[HYBRID_STATE_NAMES.index("mode")] = FREE if gap_rad > 0 else 0
    where = f"f = {frequency_hz:g} Hz, I = {current:g} A, amplitude {amplitude_m:g} m, {coupling} coupling"
    try:
        result = integrator(x0=x0, p=np.concatenate([p, excitation]))
    except RuntimeError as err:
        # CasADi stops at its event or step limits: chattering (switches piling up) or a stiff, meaningless setting.
        first = str(err).strip().splitlines()[-1][:200]
        raise DivergedError(f"event integrator stopped ({where}): {first}") from None
    states = np.array(result["xf"])
    finite = np.isfinite(states).all(axis=0)
    if not finite.all():
        k = int(np.argmax(~finite))
        mode = {0: "stick", 1: "slip +", -1: "slip -", FREE: "free"}.get(states[5, k - 1] if k else x0[5], "unknown")
        raise DivergedError(
            f"event integrator diverged ({where}) at t = {grid[k] / frequency_hz:.4g} s in {mode}: state "
            f"{np.array2string(states[:5, k], precision=3)} is not finite"
        )
    run = HybridRun(
        grid / frequency_hz, states, p, float(amplitude_m), float(frequency_hz), current, gap_rad, creep_rate_per_s
    )
    check_invariants(run)
    return run

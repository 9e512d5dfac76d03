"""Simulation of the building with the MR-PTMD under a scaled earthquake record, in any control mode.

Integration: RK4 on the generated building model with the Jenkin element (clipped torque, return map
after each substep), a CasADi Function of one record interval unrolled with ``mapaccum`` over a controller
hop (semi-active) or a longer chunk (constant current), generated as C and compiled once (``compiled``).
Between hops the STFT controller reads the top-floor acceleration and schedules the next current. The
building without the pendulum (``no_tmd``) is linear: its exact first-order-hold response is summed mode
by mode with recursive filters, as ``scipy.signal.lsim`` computes it but without its Python loop.

``p_building`` is always the building vector (``identification.vector_of``, ``generated/building.py``'s
PARAM_NAMES): the device's entries, then the floors' and storeys' (m_f, h_f, k_1..k_5, c_1..c_5); the device
alone is ``p`` in ``device/`` (``parameters.parameter_vector``).

Modes: ``no_tmd`` (pendulum held rigid: the device is a mass on
floor 5), ``passive_off`` (0 A), ``passive_on`` (1.8 A) and ``semi_active`` (STFT control, the paper's controller
or any other with its interface, such as the amplitude-aware one); besides them ``constant_current`` at any
``current_a``.

Similitude (Section 4.2): the record's time axis is compressed by ``time_scale`` (1:4). Accelerations
are multiplied by ``acceleration_scale`` (default L/T^2 = (1/20)/(1/4)^2 = 0.8; gravity similitude
would be 1.0) and by ``amplitude_factor`` (the shaker's gain, 1 unless calibrated).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from mrptmd.base.errors import DivergedError, InputError
from mrptmd.generated import building as generated_building
from mrptmd.generated import mr_torque
from mrptmd.generated import parameters as generated_parameters
from mrptmd.validation import parameters
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.identification import DESIGN_CURRENT_A, rigid_device_matrices
from mrptmd.validation.building.records import G, Record
from mrptmd.validation.building.similitude import (  # noqa: F401 (the similitude, as the runs name it)
    LENGTH_SCALE,
    SIMILITUDE_FIELDS,
    TIME_SCALE,
    Similitude,
)
from mrptmd.validation.building.test_chain import IDEAL_CHAIN, TestChain
from mrptmd.validation.device import hysteresis
from mrptmd.validation.device.forms import PUBLISHED, DeviceForm
from mrptmd.validation.numerics import lti
from mrptmd.validation.numerics.compiled import Buffered, compiled

MODES = ("no_tmd", "passive_off", "passive_on", "semi_active")
CONSTANT_CURRENT = "constant_current"
N_Q = 6
N_X = 2 * N_Q + 1  # q, qd, theta_s
# The joints' friction reverses over this drift rate [m/s]: well below the storeys' drift rates in the tests (tens of
# mm/s), and slow enough for the RK4 substeps (F_j/v_j over a floor's mass stays below 1/h up to F_j = 1 N).
JOINT_SLIP_SPEED = 1e-3


# The device parameters the building model does not use: it holds the device's frame rigidly on the roof (the frame's
# mount, k_a and c_a, is the rig's finite coupling, which `validate` uses), so changing them changes nothing here.
UNUSED_DEVICE_PARAMETERS = ("k_a", "c_a")


def unused_device_changes(device: Mapping[str, float]) -> list[str]:
    """The device changes a building run would take and not use: each ``name = value unit`` whose value differs
    from the nominal one among ``UNUSED_DEVICE_PARAMETERS``."""
    nominal = parameters.parameter_values()
    rows = {row["name"]: row for row in generated_parameters.PARAMETER_TABLE}
    return [
        f"{name} = {float(device[name]):g} {rows[name]['unit']}"
        for name in UNUSED_DEVICE_PARAMETERS
        if name in device and float(device[name]) != nominal[name]
    ]


UNUSED_WHY = (
    "the building model holds the device's frame rigidly on the roof, so the frame's mount (k_a, c_a) changes "
    "nothing in a building run; it is the rig's finite coupling, which `mrptmd validate` uses"
)


@dataclass
class SeismicRun:
    mode: str
    t: np.ndarray
    displacement: np.ndarray  # (5, n) floor displacement relative to the table [m]
    velocity: np.ndarray  # (5, n) floor velocity relative to the table [m/s]
    acceleration: np.ndarray  # (5, n) absolute floor acceleration [m/s^2]
    theta_p: np.ndarray
    current: np.ndarray
    ground_acceleration: np.ndarray
    slip_fraction: float = 0.0  # share of record steps in which the damper slipped
    estimate_hz: np.ndarray = field(default_factory=lambda: np.array([]))
    estimate_t: np.ndarray = field(default_factory=lambda: np.array([]))
    estimate_displacement_m: np.ndarray = field(default_factory=lambda: np.array([]))
    # (n,) torque the damper-spring element puts on the pendulum [N*m] (T_GB of Eq. 16-17, the gearbox's c_GB loss
    # apart); empty for no_tmd, whose device is held rigid and has no element in play.
    element_torque: np.ndarray = field(default_factory=lambda: np.array([]))


@lru_cache(maxsize=8)
def _interval_function(substeps: int, law: str = "jenkin") -> ca.Function:
    x = ca.SX.sym("x", N_X)
    a0, a1, t_y, h = ca.SX.sym("a0"), ca.SX.sym("a1"), ca.SX.sym("T_y"), ca.SX.sym("h")
    k_p, exponent = ca.SX.sym("k_p"), ca.SX.sym("n_BW")
    gap, creep = ca.SX.sym("b"), ca.SX.sym("lambda")
    friction = ca.SX.sym("F_j")
    p_building = ca.SX.sym("p", len(generated_building.PARAM_NAMES))

    def accelerations(y, theta_s, ground):
        q, qd = y[:N_Q], y[N_Q:]
        torque = hysteresis.element_torque(q[N_Q - 1], theta_s, k_p, t_y, gap)
        force = generated_building.forcing_with_torque_casadi(q, qd, ca.vertcat(ground, torque), p_building)
        # Adds exactly zero without joint friction (F_j = 0), so the ideal chain's runs are unchanged bit for bit.
        force += generated_building.joint_friction_forces_casadi(qd, ca.vertcat(friction, JOINT_SLIP_SPEED))
        return ca.solve(generated_building.mass_matrix_casadi(q, p_building), force)

    def rhs(y, theta_s, ground):
        return ca.vertcat(y[N_Q:], accelerations(y, theta_s, ground))

    y, theta_s = x[: 2 * N_Q], x[2 * N_Q]
    sub = h / substeps
    for j in range(substeps):
        g0 = a0 + (a1 - a0) * j / substeps
        gm = a0 + (a1 - a0) * (j + 0.5) / substeps
        g1 = a0 + (a1 - a0) * (j + 1) / substeps
        k1 = rhs(y, theta_s, g0)
        k2 = rhs(y + sub / 2 * k1, theta_s, gm)
        k3 = rhs(y + sub / 2 * k2, theta_s, gm)
        k4 = rhs(y + sub * k3, theta_s, g1)
        y_next = y + sub / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        theta_s = hysteresis.slider_after_step(
            law, y[N_Q - 1], y_next[N_Q - 1], theta_s, k_p, t_y, exponent, gap, creep, sub
        )
        y = y_next
    x_next = ca.vertcat(y, theta_s)
    floor_acc = accelerations(y, theta_s, a1)[: N_Q - 1] + a1
    return ca.Function(
        "interval",
        [x, a0, a1, t_y, k_p, exponent, gap, creep, friction, p_building, h],
        [x_next, floor_acc],
        ["x", "a0", "a1", "T_y", "k_p", "n_BW", "b", "lambda", "F_j", "p", "h"],
        ["x_next", "floor_acc"],
    )


@lru_cache(maxsize=16)
def unrolled_core(substeps: int, steps: int, law: str = "jenkin") -> ca.Function:
    name = f"mrptmd_building_{law}_{substeps}x{steps}"
    unrolled = _interval_function(substeps, law).mapaccum("hop", steps)
    inputs = [ca.MX.sym(unrolled.name_in(k), unrolled.sparsity_in(k)) for k in range(unrolled.n_in())]
    return compiled(name, [ca.Function(name, inputs, unrolled(*inputs))])[name]


# Intervals per compiled call at constant current: long enough that the call overhead vanishes.
CONSTANT_CURRENT_CHUNK = 200


def substeps_for(p_building, dt: float) -> int:
    """RK4 substeps per record interval keeping omega_max*h <= 1 for the stiffest (locked) mode."""
    return _substeps_cached(np.asarray(p_building, dtype=float).tobytes(), float(dt))


@lru_cache(maxsize=256)  # calibrations and studies run one building many times: its modes once
def _substeps_cached(p_bytes: bytes, dt: float) -> int:
    p_building = np.frombuffer(p_bytes)
    m, c, k, _ = generated_building.linear_second_order(p_building)
    k = k.copy()
    k[N_Q - 1, N_Q - 1] += float(mr_torque.pendulum_stiffness(p_building[: len(mr_torque.PARAM_NAMES)]))
    omega_max = float(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(m, k))).max()))
    substeps = max(2, int(np.ceil(omega_max * dt / 1.0)))
    if not np.isfinite(omega_max) or substeps > MAX_SUBSTEPS:
        nominal = dict(zip(generated_parameters.PARAM_NAMES, generated_parameters.NOMINAL_VALUES, strict=True))
        device = dict(zip(generated_parameters.PARAM_NAMES, p_building[: len(nominal)], strict=True))
        changed = [f"{name} = {value:g}" for name, value in device.items() if value != nominal[name]]
        blame = f"the device's {', '.join(changed)}" if changed else "its storey stiffness or masses"
        raise InputError(
            f"{blame}: the stiffest mode of this building ({omega_max / (2 * np.pi):.4g} Hz) would need {substeps} RK4 "
            f"substeps per record interval of {dt:g} s, more than {MAX_SUBSTEPS} (a core that size takes minutes "
            "to compile and run); the value is outside a meaningful range for the scale building"
        )
    return substeps


# The studies here need at most 16 substeps; 64 compiles in about a minute. Past it the inputs, not the integrator,
# are wrong: a pendulum of a microgram, a spring a million times stiffer.
MAX_SUBSTEPS = 64


def _core(
    p_building, dt: float, controller: StftController | None, device: DeviceForm, chain: TestChain = IDEAL_CHAIN
) -> tuple[ca.Function, int]:
    """The compiled interval function a run uses and its steps per call: one controller hop, or a long chunk."""
    chunk = CONSTANT_CURRENT_CHUNK if controller is None else max(1, int(round(controller.hop_s / dt)))
    substeps = max(substeps_for(p_building, dt), friction_substeps(p_building, dt, chain.joint_friction_n))
    return unrolled_core(substeps, chunk, device.law), chunk


def friction_substeps(p_building, dt: float, friction_n: float) -> int:
    """Substeps keeping h*(slope of the regularised friction)/(floor mass) <= 1: the friction's stiffest rate, two
    storeys pulling one floor at 2*F_j/v_j over m_f, must stay inside RK4's stability region. Rounded up to a power of
    two: each count is a compiled core of its own, and a fit moves F_j continuously."""
    if friction_n <= 0:
        return 0
    m_f = float(np.asarray(p_building)[generated_building.PARAM_NAMES.index("m_f")])
    needed = max(1.0, dt * 2 * friction_n / (JOINT_SLIP_SPEED * m_f))
    substeps = int(2 ** np.ceil(np.log2(needed)))
    if substeps > MAX_SUBSTEPS:
        raise InputError(
            f"joint_friction_n = {friction_n:g} N needs {substeps} RK4 substeps per record interval of {dt:g} s, more "
            f"than {MAX_SUBSTEPS}: a friction that large holds the {m_f:g} kg floors still (allowed up to "
            f"{MAX_SUBSTEPS * JOINT_SLIP_SPEED * m_f / (2 * dt):.3g} N here)"
        )
    return substeps


def prepare(
    record: Record,
    mode: str,
    p_building,
    similitude: Similitude | None = None,
    controller=None,
    device=PUBLISHED,
    chain: TestChain = IDEAL_CHAIN,
):
    """Build (or load from the disk cache) the compiled core ``simulate`` would use for this run, and nothing else."""
    if mode == "no_tmd":
        return
    dt = record.dt * (similitude or Similitude()).time_scale
    controller = (controller or StftController()) if mode == "semi_active" else None
    _core(np.asarray(p_building, dtype=float), dt, controller, device, chain)


def simulate(
    record: Record,
    mode: str,
    p_building,
    similitude: Similitude | None = None,
    controller: StftController | None = None,
    current_a: float | None = None,
    device: DeviceForm = PUBLISHED,
    chain: TestChain = IDEAL_CHAIN,
) -> SeismicRun:
    """One record through the building in one mode; returns the floor histories.

    ``device`` is the damper's law (``device_forms``): the published Jenkin element unless told otherwise.
    ``chain`` is the test chain (``test_chain``): the table's tracking acts on the ground before integration, the
    accelerometers on the returned accelerations; its damping form is in ``p_building`` already.
    """
    if mode not in (*MODES, CONSTANT_CURRENT):
        raise InputError(f"mode must be one of {(*MODES, CONSTANT_CURRENT)}, got {mode!r}")
    if (mode == CONSTANT_CURRENT) != (current_a is not None):
        raise InputError(f"current_a goes with mode {CONSTANT_CURRENT!r} and only with it (got {current_a!r})")
    if current_a is not None and not (np.isfinite(current_a) and 0.0 <= current_a <= 3.0):
        raise InputError(f"current_a = {current_a!r}: must be in [0, 3] A")
    similitude = similitude or Similitude()
    dt, ground = similitude.scaled(record)
    ground = chain.table_acceleration(dt, ground)
    p_building = np.asarray(p_building, dtype=float)
    if mode == "no_tmd" and chain.joint_friction_n > 0:
        raise InputError(
            f"joint_friction_n = {chain.joint_friction_n!r} N with mode 'no_tmd': the building without the pendulum is "
            "solved as a linear system; joint friction needs an integrated mode"
        )
    if mode == "no_tmd":
        return chain.measured(_simulate_rigid(dt, ground, p_building), dt)
    controller = controller or StftController()
    fixed = {"passive_off": 0.0, "passive_on": DESIGN_CURRENT_A, CONSTANT_CURRENT: current_a}.get(mode)
    if mode == "semi_active":
        controller.check_record(dt, ground.size, f"record {record.name}")
    schedule = controller.new_schedule(dt) if mode == "semi_active" else None
    core, chunk = _core(p_building, dt, controller if schedule is not None else None, device, chain)
    n = ground.size
    padded = np.concatenate([ground, np.zeros((-(n - 1)) % chunk)])
    n_intervals = padded.size - 1
    step = Buffered(core)
    x_in, a0_in, a1_in, t_y_in, k_p_in, n_in, gap_in, creep_in, friction_in, p_in, h_in = step.inputs
    p_in[...], h_in[...] = p_building, dt
    k_p_in[...], n_in[...] = float(device.stiffness(p_building)), min(device.exponent, 1e6)
    gap_in[...], friction_in[...] = device.gap_rad, chain.joint_friction_n
    yield_torque = lru_cache(maxsize=64)(lambda current: float(device.yield_torque(current, p_building)))
    creep_rate = lru_cache(maxsize=64)(lambda current: float(device.creep_rate(current, p_building)))
    if not device.creeps:  # exactly 0 at every current: a semi-active run's ever-new currents need not ask
        creep_rate = lambda current: 0.0  # noqa: E731
    states = np.zeros((padded.size, N_X))
    accs = np.zeros((padded.size, N_Q - 1))
    currents = np.zeros(padded.size)
    top_floor = np.zeros(padded.size)
    top_floor[0] = padded[0]  # at rest the top floor moves with the table: that is what the sensor reads first
    heard = top_floor if controller.source == "top_floor" else padded
    for start in range(0, n_intervals, chunk):
        current = fixed if fixed is not None else schedule.current_at(start)
        x_in[0], t_y_in[...] = states[start], yield_torque(current)  # mapaccum takes T_y once per step
        creep_in[...] = creep_rate(current)
        a0_in[:, 0], a1_in[:, 0] = padded[start : start + chunk], padded[start + 1 : start + chunk + 1]
        xs, acc = step()
        states[start + 1 : start + chunk + 1] = xs
        accs[start + 1 : start + chunk + 1] = acc
        top_floor[start + 1 : start + chunk + 1] = accs[start + 1 : start + chunk + 1, N_Q - 2]
        currents[start : start + chunk] = current
        if schedule is not None:
            schedule.observe(start + chunk, heard[: start + chunk + 1])
    states, accs, current_trace = states[:n], accs[:n], np.concatenate([currents[:1], currents[: n - 1]])
    refuse_non_finite(mode, dt, states, accs)
    slipped = np.abs(np.diff(states[:, 2 * N_Q])) > 0
    run = SeismicRun(
        mode,
        np.arange(n) * dt,
        states[:, : N_Q - 1].T,
        states[:, N_Q : 2 * N_Q - 1].T,
        accs.T,
        states[:, N_Q - 1],
        current_trace,
        ground,
        float(slipped.mean()),
    )
    run.element_torque = _element_torques(states[:, N_Q - 1], states[:, 2 * N_Q], current_trace, device, p_building)
    if schedule is not None:
        run.estimate_t, run.estimate_hz = schedule.estimates()
        run.estimate_displacement_m = schedule.displacement_amplitudes()
    return chain.measured(run, dt)


def _element_torques(theta_p, theta_s, currents, device: DeviceForm, p_building) -> np.ndarray:
    """The element's torque on the pendulum at each sample, through the same expression the core integrates."""
    # A sample's state ends the interval run at that sample's current (``current_trace``), so its yield torque
    # is the one the return map capped it with.
    t_y = np.broadcast_to(np.asarray(device.yield_torque(currents, p_building), dtype=float), currents.shape)
    k_p = float(device.stiffness(p_building))
    torque = hysteresis.element_torque(ca.DM(theta_p), ca.DM(theta_s), k_p, ca.DM(t_y), device.gap_rad)
    return np.asarray(torque, dtype=float).ravel()


def refuse_non_finite(mode, dt, *histories):
    """A diverged run must not become a table of NaN: name the time and the state where it happened."""
    for history in histories:
        bad = ~np.isfinite(history).all(axis=1)
        if bad.any():
            first = int(np.argmax(bad))
            raise DivergedError(
                f"the {mode} simulation diverged at t = {first * dt:.4g} s (model time, sample {first}): "
                f"state {np.array2string(history[first], precision=3, max_line_width=200)} is not finite; "
                "check the record's scale and the building parameters"
            )


def _simulate_rigid(dt, ground, p_building) -> SeismicRun:
    m, c, k, g = rigid_device_matrices(p_building)
    m_inv = np.linalg.inv(m)
    n = N_Q - 1
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ k, -m_inv @ c]])
    b = np.concatenate([np.zeros(n), m_inv @ g])[:, None]
    c_out = np.block([[np.eye(2 * n)], [-m_inv @ k, -m_inv @ c]])
    d_out = np.concatenate([np.zeros(2 * n), m_inv @ g])[:, None]
    t = np.arange(ground.size) * dt
    y = lti.first_order_hold(a, b, c_out, d_out, ground, dt)
    refuse_non_finite("no_tmd", dt, y)
    return SeismicRun(
        "no_tmd",
        t,
        y[:, :n].T,
        y[:, n : 2 * n].T,
        y[:, 2 * n :].T + ground[None, :],
        np.zeros_like(t),
        np.zeros_like(t),
        ground,
    )


QUANTITIES = ("peak_disp_mm", "rms_disp_mm", "peak_acc_g", "rms_acc_g")


def floor_metrics(run: SeismicRun) -> dict[str, np.ndarray]:
    """Per floor (1..5): peak and RMS displacement relative to the table [mm], absolute acceleration [g]."""
    disp_mm = run.displacement * 1000.0
    acc_g = run.acceleration / G
    return {
        "peak_disp_mm": np.abs(disp_mm).max(axis=1),
        "rms_disp_mm": np.sqrt((disp_mm**2).mean(axis=1)),
        "peak_acc_g": np.abs(acc_g).max(axis=1),
        "rms_acc_g": np.sqrt((acc_g**2).mean(axis=1)),
    }


def benchmark_responses(run: SeismicRun, p_building) -> dict[str, float]:
    """Peak and RMS of the largest inter-storey drift ratio, floor acceleration and base shear."""
    names = generated_building.PARAM_NAMES
    h_f, k_s, c_s = (float(p_building[names.index(n)]) for n in ("h_f", "k_1", "c_1"))
    drift = np.diff(np.vstack([np.zeros_like(run.t), run.displacement]), axis=0) / h_f
    shear = k_s * run.displacement[0] + c_s * run.velocity[0]
    acc = np.abs(run.acceleration)
    return {
        "slip_fraction": run.slip_fraction,
        "peak_pendulum_angle_rad": float(np.abs(run.theta_p).max()),
        "peak_drift_ratio": float(np.abs(drift).max()),
        "rms_drift_ratio": float(np.sqrt((drift**2).mean(axis=1)).max()),
        "peak_acceleration": float(acc.max()),
        "rms_acceleration": float(np.sqrt((run.acceleration**2).mean(axis=1)).max()),
        "peak_base_shear": float(np.abs(shear).max()),
        "rms_base_shear": float(np.sqrt((shear**2).mean())),
    }


# The Ohtori-style indices the studies report, each a response over the same motion's no-TMD response.
INDICES = ("peak_drift_ratio", "rms_drift_ratio", "peak_acceleration", "rms_acceleration", "peak_base_shear")


def index_ratio(value: float, reference: float) -> float:
    """An Ohtori-style index ``value / reference``; NaN where the reference is 0 or not finite (a building the motion
    leaves at rest has no index), never a division by zero."""
    reference = float(reference)
    return float(value) / reference if math.isfinite(reference) and reference != 0 else float("nan")


def zero_references(reference: dict[str, float]) -> list[str]:
    """The indices whose no-TMD reference is 0 or not finite (their index is undefined)."""
    return [name for name in INDICES if not (math.isfinite(reference[name]) and reference[name] != 0)]


def metric_rows(run: SeismicRun, p_building, reference: dict[str, float]) -> list[tuple[str, str, float]]:
    """(quantity, floor, value) rows of a run: the Tables 1-4 quantities per floor ("1".."5"), then the indices
    against ``reference`` (``benchmark_responses`` of the no-TMD run) and the median current (floor "all")."""
    rows = []
    for quantity, values in floor_metrics(run).items():
        rows += [(quantity, str(floor + 1), float(v)) for floor, v in enumerate(values)]
    responses = benchmark_responses(run, p_building)
    rows += [(f"J_{name}", "all", index_ratio(responses[name], reference[name])) for name in INDICES]
    rows.append(("median_current_A", "all", float(np.median(run.current))))
    return rows

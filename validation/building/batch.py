"""Many parameter sets of the building through one motion in one compiled call per chunk.

A sampler or a fit asks for the same record in the same constant-current mode at many points: each point is a
building vector, a shaker gain, a device law and a test chain. ``simulate_batch`` runs them together: the compiled
chunk ``simulation.simulate`` uses (``simulation.unrolled_core``, the very same RK4 interval function) is mapped over
the runs with CasADi's ``Function.map(runs, "thread", threads)``, so one call advances every run by a chunk, each
with its own state, ground, yield torque, stick stiffness, exponent, play, creep rate and building vector.

The RK4 substep count is built into the compiled chunk, so it is one per batch: the largest any run needs
(``simulation.substeps_for``). A run whose building is softer than the batch's stiffest therefore takes more
substeps than ``simulate`` gives it alone: its result is then a little more accurate and not bit-identical to
``simulate`` (at the substeps of the stiffest run it is, to the last bit). Group the runs by
``substeps(...)`` where that matters (``MechanismProblem.residuals_batch`` does).

Only the constant-current modes are batched (``passive_off``, ``passive_on``, ``constant_current``): in
``semi_active`` the controller schedules each run's current from that run's own response, so the runs' currents
part after the first hop and a chunk cannot be shared; ``no_tmd`` is linear and has no compiled core to batch.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache

import numpy as np

from mrptmd.base.errors import DivergedError, InputError
from mrptmd.generated import building as generated_building
from mrptmd.validation.building import simulation
from mrptmd.validation.building.identification import DESIGN_CURRENT_A
from mrptmd.validation.building.records import Record
from mrptmd.validation.building.simulation import (
    CONSTANT_CURRENT,
    CONSTANT_CURRENT_CHUNK,
    N_Q,
    N_X,
    SeismicRun,
    Similitude,
)
from mrptmd.validation.building.test_chain import IDEAL_CHAIN, TestChain
from mrptmd.validation.device.forms import PUBLISHED, DeviceForm
from mrptmd.validation.numerics.compiled import Buffered

BATCHED_MODES = ("passive_off", "passive_on", CONSTANT_CURRENT)
N_P = len(generated_building.PARAM_NAMES)
MAX_THREADS = 64


@lru_cache(maxsize=32)
def _mapped(substeps: int, steps: int, law: str, runs: int, threads: int):
    core = simulation.unrolled_core(substeps, steps, law)
    # One thread is the serial map: the same evaluations in the same order, without a thread pool to start.
    return core.map(runs, "serial") if threads == 1 else core.map(runs, "thread", threads)


def _per_run(name: str, value, kind: type, runs: int) -> list:
    """``value`` as one item per run: a single ``kind`` for all, or a sequence of one (for all) or ``runs``."""
    if isinstance(value, kind):
        return [value] * runs
    if not isinstance(value, Sequence) or len(value) not in (1, runs):
        raise InputError(f"{name}: one {kind.__name__} for all runs, or a list of 1 or {runs} (one per run)")
    for i, item in enumerate(value):
        if not isinstance(item, kind):
            raise InputError(f"{name}[{i}] = {item!r}: must be a {kind.__name__}")
    return list(value) * runs if len(value) == 1 else list(value)


def substeps(record: Record, p_buildings, similitude: Similitude | None = None, chains=None) -> np.ndarray:
    """RK4 substeps per record interval each run (columns of ``p_buildings``) would take alone in ``simulate``
    (with ``chains``, one per run, their joint friction counted as ``simulate`` counts it)."""
    dt = record.dt * (similitude or Similitude()).time_scale
    p = np.asarray(p_buildings, dtype=float)
    chains = chains or [IDEAL_CHAIN] * p.shape[1]
    return np.array(
        [
            max(
                simulation.substeps_for(np.ascontiguousarray(p[:, r]), dt),
                simulation.friction_substeps(p[:, r], dt, chains[r].joint_friction_n),
            )
            for r in range(p.shape[1])
        ]
    )


def _checked(mode, p_buildings, similitude_gains, devices, chain, threads, current_a):
    if mode in ("semi_active", "no_tmd"):
        why = (
            "the controller schedules each run's current from that run's own response, so the runs' currents part "
            "after the first hop and cannot share a compiled chunk"
            if mode == "semi_active"
            else "the building without the pendulum is linear and has no compiled core to batch"
        )
        raise InputError(f"mode {mode!r} cannot be batched: {why}; run it with simulation.simulate")
    if mode not in BATCHED_MODES:
        raise InputError(f"mode must be one of {BATCHED_MODES}, got {mode!r}")
    if (mode == CONSTANT_CURRENT) != (current_a is not None):
        raise InputError(f"current_a goes with mode {CONSTANT_CURRENT!r} and only with it (got {current_a!r})")
    if current_a is not None and not (np.isfinite(current_a) and 0.0 <= current_a <= 3.0):
        raise InputError(f"current_a = {current_a!r}: must be in [0, 3] A")
    p = np.asarray(p_buildings, dtype=float)
    if p.ndim != 2 or p.shape[0] != N_P or p.shape[1] < 1:
        raise InputError(
            f"p_buildings has shape {p.shape}: must be ({N_P}, runs), one building vector per column, runs >= 1"
        )
    runs = p.shape[1]
    bad = np.argwhere(~np.isfinite(p))
    if bad.size:
        i, r = bad[0]
        raise InputError(
            f"p_buildings[{i}, {r}] ({generated_building.PARAM_NAMES[i]}) = {float(p[i, r])!r}: must be finite"
        )
    gains = np.asarray(similitude_gains, dtype=float)
    if gains.shape != (runs,):
        raise InputError(f"similitude_gains has shape {gains.shape}: must be ({runs},), one gain per run")
    for r, gain in enumerate(gains):
        if not (np.isfinite(gain) and gain > 0):
            raise InputError(f"similitude_gains[{r}] = {float(gain)!r}: must be finite and > 0")
    devices = _per_run("devices", devices, DeviceForm, runs)
    laws = sorted({d.law for d in devices})
    if len(laws) > 1:
        raise InputError(f"devices: the runs of a batch share one law (one compiled core), got {laws}")
    chains = _per_run("chain", chain, TestChain, runs)
    if threads is None:
        threads = min(runs, os.cpu_count() or 1)
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or not 1 <= threads <= MAX_THREADS:
        raise InputError(f"threads = {threads!r}: must be an integer in [1, {MAX_THREADS}] (or None: one per core)")
    return p, gains, devices, chains, int(threads)


def simulate_batch_runs(
    record: Record,
    mode: str,
    p_buildings,
    similitude_gains,
    devices: DeviceForm | Sequence[DeviceForm] = PUBLISHED,
    chain: TestChain | Sequence[TestChain] = IDEAL_CHAIN,
    threads: int | None = None,
    *,
    current_a: float | None = None,
    similitude: Similitude | None = None,
) -> list[SeismicRun]:
    """The runs of ``simulate_batch`` as ``simulation.simulate`` returns them (histories, not metrics)."""
    p, gains, devices, chains, threads = _checked(
        mode, p_buildings, similitude_gains, devices, chain, threads, current_a
    )
    runs = p.shape[1]
    base = similitude or Similitude()
    columns = [np.ascontiguousarray(p[:, r]) for r in range(runs)]
    scaled = [replace(base, amplitude_factor=float(g)).scaled(record) for g in gains]
    dt = scaled[0][0]
    grounds = np.array([chains[r].table_acceleration(dt, scaled[r][1]) for r in range(runs)])
    count = max(
        max(simulation.substeps_for(column, dt), simulation.friction_substeps(column, dt, c.joint_friction_n))
        for column, c in zip(columns, chains, strict=True)
    )
    chunk = CONSTANT_CURRENT_CHUNK
    step = Buffered(_mapped(count, chunk, devices[0].law, runs, threads))
    current = {"passive_off": 0.0, "passive_on": DESIGN_CURRENT_A, CONSTANT_CURRENT: current_a}[mode]

    # A mapped input is the runs' inputs side by side: (runs * chunk, rows) in NumPy, run-major.
    x_in, a0_in, a1_in, t_y_in, k_p_in, n_in, gap_in, creep_in, friction_in, p_in, h_in = (
        array if k == 0 else array.reshape(runs, chunk, -1) for k, array in enumerate(step.inputs)
    )
    h_in[...] = dt
    p_in[...] = p.T[:, None, :]
    for r, (device, column) in enumerate(zip(devices, columns, strict=True)):
        t_y_in[r] = float(device.yield_torque(current, column))
        k_p_in[r] = float(device.stiffness(column))
        n_in[r] = min(device.exponent, 1e6)
        gap_in[r] = device.gap_rad
        creep_in[r] = float(device.creep_rate(current, column))
        friction_in[r] = chains[r].joint_friction_n

    n = grounds.shape[1]
    padded = np.concatenate([grounds, np.zeros((runs, (-(n - 1)) % chunk))], axis=1)
    n_intervals = padded.shape[1] - 1
    # Each run's histories C-ordered as simulate holds them, so that its metrics reduce in the same order.
    states = np.zeros((runs, padded.shape[1], N_X))
    accs = np.zeros((runs, padded.shape[1], N_Q - 1))
    for start in range(0, n_intervals, chunk):
        x_in[...] = states[:, start]
        a0_in[:, :, 0], a1_in[:, :, 0] = padded[:, start : start + chunk], padded[:, start + 1 : start + chunk + 1]
        xs, acc = step()
        states[:, start + 1 : start + chunk + 1] = xs.reshape(runs, chunk, N_X)
        accs[:, start + 1 : start + chunk + 1] = acc.reshape(runs, chunk, N_Q - 1)

    out = []
    for r in range(runs):
        run_states, run_accs = states[r, :n], accs[r, :n]
        try:
            simulation.refuse_non_finite(mode, dt, run_states, run_accs)
        except DivergedError as err:
            raise DivergedError(
                f"run {r} of the batch of {runs} (similitude gain {gains[r]:g}, device {devices[r]}): {err}"
            ) from None
        slipped = np.abs(np.diff(run_states[:, 2 * N_Q])) > 0
        run = SeismicRun(
            mode,
            np.arange(n) * dt,
            run_states[:, : N_Q - 1].T,
            run_states[:, N_Q : 2 * N_Q - 1].T,
            run_accs.T,
            run_states[:, N_Q - 1],
            np.full(n, current),
            grounds[r],
            float(slipped.mean()),
        )
        out.append(chains[r].measured(run, dt))
    return out


def simulate_batch(
    record: Record,
    mode: str,
    p_buildings,
    similitude_gains,
    devices: DeviceForm | Sequence[DeviceForm] = PUBLISHED,
    chain: TestChain | Sequence[TestChain] = IDEAL_CHAIN,
    threads: int | None = None,
    *,
    current_a: float | None = None,
    similitude: Similitude | None = None,
) -> list[dict[str, np.ndarray]]:
    """``simulation.floor_metrics`` of each run: column r of ``p_buildings`` (``(len(PARAM_NAMES), runs)``) under
    ``record`` scaled by ``similitude`` (default ``Similitude()``) with its ``amplitude_factor`` replaced by
    ``similitude_gains[r]``, with ``devices[r]`` and ``chain[r]`` (each one for all runs, or one per run).

    ``threads``: CasADi's thread map over the runs (None: one per core, at most one per run; 1: serial). All runs
    take the largest RK4 substep count any of them needs (see the module docstring). A run that diverges is
    refused with ``DivergedError`` naming it.
    """
    runs = simulate_batch_runs(
        record, mode, p_buildings, similitude_gains, devices, chain, threads, current_a=current_a, similitude=similitude
    )
    return [simulation.floor_metrics(run) for run in runs]

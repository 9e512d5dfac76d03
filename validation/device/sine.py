"""One way in for sinusoidal base excitation: steady-state transmissibility of many runs, any backend.

Backends (the studies pick one by name; only this module knows how each runs):

- ``shooting`` (default): the periodic steady state by Newton on the compiled one-cycle map
  (``shooting``, ``period_map``); rigid or finite frame coupling.
- ``march``: the NumPy fast path from rest for ``cycles`` cycles (``batch``), finite coupling only;
  kept as the baseline the compiled core is measured against.
- ``event``: the CasADi event-located integrator from rest (``hybrid``), one run at a time; the reference.

Couplings: ``rigid`` holds the frame to the ground motion (the paper's "arbitrarily high" k_a, c_a as a
constraint, generated as ``device_rigid``); ``finite`` keeps k_a, c_a and the 71 Hz frame mode.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.validation.device import hybrid, shooting
from mrptmd.validation.device.forms import PUBLISHED, DeviceForm
from mrptmd.validation.device.march import SineBatchResult, check_runs, simulate_sine_batch
from mrptmd.validation.parameters import parameter_vector

BACKENDS = ("shooting", "march", "event")
COUPLINGS = ("rigid", "finite")
DEFAULT_STEPS_PER_CYCLE = {"shooting": 200, "march": 400}


def sine_response(
    frequency_hz,
    current_a,
    amplitude_m=0.01,
    p=None,
    *,
    backend: str = "shooting",
    coupling: str = "rigid",
    ground_forcing: str = "exact",
    steps_per_cycle: int | None = None,
    cycles: int = 40,
    record_cycles: int = 10,
    progress: Callable[[float], None] | None = None,
    device: DeviceForm = PUBLISHED,
    start: str = "harmonic",
) -> SineBatchResult:
    """Steady-state amplitudes of x_g = amplitude*sin(2*pi*f*t) for every (frequency, current) run.

    ``cycles`` and ``record_cycles`` apply to the backends that start from rest (march, event): the
    amplitudes are taken over the last ``record_cycles`` of ``cycles``. ``steps_per_cycle`` defaults to
    200 (shooting) or 400 (march); the event backend chooses its own steps. ``device`` (a ``DeviceForm``) runs a
    candidate device law; only the shooting backend has them. ``start`` (shooting) picks the steady state where a
    device has more than one: ``harmonic``, the describing function's upper branch, or ``rest``, the one a run from
    rest reaches (``shooting.steady_state``).
    """
    if backend not in BACKENDS:
        raise InputError(f"backend = {backend!r}: use one of {BACKENDS}")
    if coupling not in COUPLINGS:
        raise InputError(f"coupling = {coupling!r}: use one of {COUPLINGS}")
    steps = steps_per_cycle or DEFAULT_STEPS_PER_CYCLE.get(backend, 0)
    if start != "harmonic" and backend != "shooting":
        raise InputError(f"start = {start!r}: only the shooting backend takes a start (the others run from rest)")
    if device != PUBLISHED and backend != "shooting":
        raise InputError(f"device form {device.name!r}: only the shooting backend runs device forms")
    if backend == "march":
        if coupling != "finite":
            raise InputError("backend 'march' (the NumPy fast path) integrates the finite coupling only")
        return simulate_sine_batch(
            frequency_hz,
            current_a,
            amplitude_m,
            p=p,
            cycles=cycles,
            record_cycles=record_cycles,
            steps_per_cycle=steps,
            progress=progress,
            ground_forcing=ground_forcing,
        )
    freq, current, amplitude = check_runs(frequency_hz, current_a, amplitude_m)
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    if backend == "shooting":
        relative, absolute, _, stats = shooting.steady_state(
            freq, current, amplitude, p, coupling, ground_forcing, steps, progress=progress, device=device, start=start
        )
        return SineBatchResult(freq, current, amplitude, relative, absolute, stats=stats)
    if ground_forcing != "exact":
        raise InputError("backend 'event' integrates the exact ground forcing only")
    relative, absolute = np.empty(freq.size), np.empty(freq.size)
    for k in range(freq.size):
        column = p if p.ndim == 1 else p[:, k]
        run = hybrid.simulate_sine(freq[k], current[k], amplitude[k], p=column, cycles=cycles, coupling=coupling)
        relative[k], absolute[k] = run.amplitudes(record_cycles)
        if progress:
            progress((k + 1) / freq.size)
    return SineBatchResult(freq, current, amplitude, relative, absolute)

"""The test rig's resonances (Section 3.2, Figures 5-6): the peak of the absolute transmissibility at 10 mm.

Figure 6 sets the simulated resonance-current curve beside the rig's measured one (both about 2.3 Hz at 0 A and
4.6 Hz at 3 A, saturating above 2.5 A). A calibration needs these peaks for many devices, and needs them smooth in
the device's constants (a forward-difference Jacobian cannot see through a 0.01 Hz staircase) and a function of the
device alone (a fit's residual must not depend on which device was evaluated before). So every current is swept in
one batch of the compiled shooting core (threads on every core): a coarse grid over ``BAND_HZ`` at
``COARSE_STEPS_PER_CYCLE`` finds the highest peak (a response may have several: superharmonics, and the play's), a
fine grid on absolute multiples of ``FINE_STEP_HZ`` within a coarse step of it at the full step count refines it,
and the vertex of the parabola through the fine peak and its neighbours is the resonance. A peak at the top of the
band (a device stiffer than any the rig saw) is swept again over ``WIDE_BAND_HZ``, Figure 5's range.
"""

from __future__ import annotations

import numpy as np

from mrptmd.validation.device.forms import PUBLISHED, DeviceForm, DeviceRuns
from mrptmd.validation.device.sine import sine_response

RIG_AMPLITUDE_M = 0.01  # Figures 5-6: 10 mm base amplitude
BAND_HZ = (1.0, 8.0)  # the rig's resonances (2.3-4.6 Hz) with room either side: the calibrations' many sweeps
WIDE_BAND_HZ = (1.0, 12.0)  # Figure 5's sweep
COARSE_STEP_HZ, FINE_STEP_HZ = 0.2, 0.02
# The coarse sweep only ranks the peaks: half the fine sweep's RK4 steps per cycle moves a peak's height by far less
# than the 0.2 Hz grid does (the transmissibility agrees to about 1e-4 with the 200-step one), at half the cost.
COARSE_STEPS_PER_CYCLE = 100


def resonances(device: DeviceForm = PUBLISHED, currents=(0.0, 3.0), amplitude_m=RIG_AMPLITUDE_M, p=None) -> np.ndarray:
    """The absolute-transmissibility resonance [Hz] at each current, shape (len(currents),)."""
    return resonances_batch([device], currents, amplitude_m, p)[0]


def resonances_batch(devices, currents=(0.0, 3.0), amplitude_m=RIG_AMPLITUDE_M, p=None) -> np.ndarray:
    """``resonances`` of many devices, shape (len(devices), len(currents)): every device's sweeps in one compiled
    call per law (``forms.DeviceRuns``), each device's numbers those of ``resonances`` alone (a run's steady state
    is its own: the batch only shares the call)."""
    currents = np.atleast_1d(np.asarray(currents, dtype=float))
    devices = list(devices)
    out = np.empty((len(devices), currents.size))
    for law in dict.fromkeys(d.law for d in devices):
        chosen = [k for k, d in enumerate(devices) if d.law == law]
        rows = [devices[k] for k in chosen for _ in currents]
        found = _resonance_rows(rows, np.tile(currents, len(chosen)), amplitude_m, p)
        out[chosen] = found.reshape(len(chosen), currents.size)
    return out


def _resonance_rows(devices: list, currents: np.ndarray, amplitude_m, p) -> np.ndarray:
    """The resonance of each (device, current) row; a device with a peak at the band's top is swept again over the
    wide band at every one of its currents, as ``resonances`` sweeps one device."""
    peak = _coarse_peaks(BAND_HZ, currents, amplitude_m, p, devices)
    at_top = peak >= BAND_HZ[1] - 1e-9
    wide_devices = {d for d, top in zip(devices, at_top, strict=True) if top}
    again = np.array([d in wide_devices for d in devices])
    if again.any():
        chosen = np.flatnonzero(again)
        peak[chosen] = _coarse_peaks(WIDE_BAND_HZ, currents[chosen], amplitude_m, p, [devices[k] for k in chosen])
    half = int(round(COARSE_STEP_HZ / FINE_STEP_HZ))
    index = np.round(peak / FINE_STEP_HZ).astype(int)[:, None] + np.arange(-half, half + 1)[None, :]
    fine = np.clip(np.round(index * FINE_STEP_HZ, 6), WIDE_BAND_HZ[0], WIDE_BAND_HZ[1])
    response = _response(fine, currents, amplitude_m, p, devices)
    k = np.clip(np.argmax(response, axis=1), 1, fine.shape[1] - 2)
    rows = np.arange(currents.size)
    left, middle, right = (response[rows, k + j] for j in (-1, 0, 1))
    curvature = left - 2 * middle + right
    # The parabola's vertex, kept within the grid step (a flat or one-sided top falls back to the grid point).
    shift = np.where(curvature < 0, 0.5 * (left - right) / np.where(curvature < 0, curvature, -1.0), 0.0)
    return fine[rows, k] + np.clip(shift, -0.5, 0.5) * FINE_STEP_HZ


def _coarse_peaks(band, currents, amplitude_m, p, devices) -> np.ndarray:
    coarse = np.round(np.arange(band[0], band[1] + 1e-9, COARSE_STEP_HZ), 6)
    grid = np.broadcast_to(coarse, (currents.size, coarse.size))
    response = _response(grid, currents, amplitude_m, p, devices, COARSE_STEPS_PER_CYCLE)
    return grid[np.arange(grid.shape[0]), np.argmax(response, axis=1)]


def _response(frequencies, currents, amplitude_m, p, devices, steps_per_cycle=None) -> np.ndarray:
    """The absolute transmissibility of every (row, frequency), row r run by ``devices[r]``."""
    current = np.broadcast_to(currents[:, None], frequencies.shape)
    if len(set(devices)) == 1:
        device = devices[0]
    else:
        device = DeviceRuns([d for d in devices for _ in range(frequencies.shape[1])])
    result = sine_response(
        frequencies.ravel(), current.ravel(), amplitude_m, p, device=device, steps_per_cycle=steps_per_cycle
    )
    return result.absolute_transmissibility.reshape(frequencies.shape)

"""The resonance maps of many devices at once: ``amplitude_map.resonance_map`` for each, in two compiled batches.

``resonance_map`` locates each resonance amplitude by amplitude and device by device: a coarse sweep per
amplitude, a fine sweep around each peak, then one more steady state at each located peak for the pendulum's
angle; eleven calls of the compiled core for a five-amplitude map, each with its own stragglers (the few runs
Newton's method takes longest over, stepped a handful at a time). Here every (device, amplitude, current) of the
coarse sweeps is one batch and every refined point one more, so the stragglers of all slices share their calls.
The refined points the coarse sweep already ran (the peak and one coarse step either side) and the points both
readings of transmissibility ask for are run once, and the angle at a peak is read from the fine sweep's run
there instead of being run again.

The answers are ``resonance_map``'s to the bit: the shooting core's runs are independent columns (each run's
Newton iterations, and its marching if Newton does not settle, depend on its own inputs only), so a run gives the
same numbers in any batch, and the search over them (``resonance``'s grids, the first largest value) is the same.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.device.amplitude_map import MAP_COLUMNS, pendulum_angle
from mrptmd.validation.device.forms import N_DEVICE, PUBLISHED, DeviceForm
from mrptmd.validation.device.resonance import coarse_frequencies, fine_frequencies
from mrptmd.validation.device.sine import sine_response

# The table's order within an amplitude: currents rising, then the readings as ``resonance`` groups them.
_READINGS = ("absolute", "relative")


def _vectors(ps) -> np.ndarray:
    """The device parameter vectors as the columns of one (N_DEVICE, devices) matrix, refused by shape."""
    vectors = [np.asarray(p, dtype=float) for p in ps]
    for k, p in enumerate(vectors):
        if p.shape != (N_DEVICE,):
            raise InputError(f"device {k}: a parameter vector of shape {p.shape}, need ({N_DEVICE},)")
    return np.column_stack(vectors) if vectors else np.empty((N_DEVICE, 0))


class _Slices:
    """Every (device, amplitude, current) of the maps, device-major, and the steady states run for them."""

    def __init__(self, p: np.ndarray, amplitudes_mm: np.ndarray, currents: np.ndarray, device: DeviceForm):
        n_devices, per_device = p.shape[1], amplitudes_mm.size * currents.size
        self.device_of = np.repeat(np.arange(n_devices), per_device)
        self.amplitude_mm = np.tile(np.repeat(amplitudes_mm, currents.size), n_devices)
        self.current = np.tile(currents, n_devices * amplitudes_mm.size)
        self.p, self.form = p, device

    @property
    def size(self) -> int:
        return self.current.size

    def run(self, slices: np.ndarray, frequency_hz: np.ndarray) -> dict[str, np.ndarray]:
        """(amplitude [m], transmissibility) of each reading, for one run per (slice, frequency) pair."""
        if slices.size == 0:  # a fine step as coarse as the coarse one refines nothing the coarse sweep did not run
            return {key: np.empty(0) for key in ("relative_m", "relative", "absolute")}
        amplitude_m = self.amplitude_mm[slices] / 1000
        result = sine_response(
            frequency_hz, self.current[slices], amplitude_m, self.p[:, self.device_of[slices]], device=self.form
        )
        return {
            "relative_m": result.relative_amplitude,
            "relative": result.relative_transmissibility,
            "absolute": result.absolute_transmissibility,
        }


def resonance_maps(
    currents,
    amplitudes_mm,
    ps: Sequence,
    f_min=1.0,
    f_max=12.0,
    coarse_step=0.1,
    fine_step=0.01,
    device: DeviceForm = PUBLISHED,
) -> list[pd.DataFrame]:
    """For each device parameter vector of ``ps``: ``resonance_map(currents, amplitudes_mm, f_min, f_max,
    coarse_step, fine_step, p=that vector, device=device)``, the same table to the bit."""
    p = _vectors(ps)
    if p.shape[1] == 0:
        return []
    amplitudes = np.atleast_1d(np.asarray(amplitudes_mm, dtype=float))
    slices = _Slices(p, amplitudes, np.unique(np.asarray(currents, dtype=float)), device)
    coarse_f = coarse_frequencies(f_min, f_max, coarse_step)
    coarse = slices.run(np.repeat(np.arange(slices.size), coarse_f.size), np.tile(coarse_f, slices.size))
    by_slice = {key: values.reshape(slices.size, coarse_f.size) for key, values in coarse.items()}
    peaks_hz = {reading: coarse_f[np.argmax(by_slice[reading], axis=1)] for reading in _READINGS}
    fine_f = {r: fine_frequencies(peaks_hz[r], f_min, f_max, coarse_step, fine_step) for r in _READINGS}
    # Each slice's runs by frequency: the coarse ones, then the refined points not among them, run once.
    wanted = [np.setdiff1d(np.concatenate([fine_f[r][s] for r in _READINGS]), coarse_f) for s in range(slices.size)]
    new_slices = np.repeat(np.arange(slices.size), [w.size for w in wanted])
    fine = slices.run(new_slices, np.concatenate(wanted))
    starts = np.concatenate([[0], np.cumsum([w.size for w in wanted])])
    rows = []
    for s in range(slices.size):
        known_f = np.concatenate([coarse_f, wanted[s]])
        where = {f: k for k, f in enumerate(known_f)}
        known = {key: np.concatenate([by_slice[key][s], fine[key][starts[s] : starts[s + 1]]]) for key in coarse}
        for reading in _READINGS:
            index = np.array([where[f] for f in fine_f[reading][s]])
            best = index[int(np.argmax(known[reading][index]))]
            rows.append((s, reading, known_f[best], known[reading][best], known["relative_m"][best]))
    return [_table(rows, slices, k) for k in range(p.shape[1])]


def _table(rows: list, slices: _Slices, k: int) -> pd.DataFrame:
    own = [row for row in rows if slices.device_of[row[0]] == k]
    s = np.array([row[0] for row in own])
    frame = pd.DataFrame(
        {
            "current_A": slices.current[s],
            "amplitude_mm": slices.amplitude_mm[s],
            "definition": [row[1] for row in own],
            "resonance_hz": np.array([row[2] for row in own]),
            "peak_transmissibility": np.array([row[3] for row in own]),
            "pendulum_angle_rad": pendulum_angle(np.array([row[4] for row in own]), slices.p[:, k]),
        }
    )
    return frame[list(MAP_COLUMNS)]

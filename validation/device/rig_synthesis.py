"""Rig data made by the project's own simulator, in the rig formats (``rig_data``): a known device's sweep table,
damper-alone test and time history, with measurement noise. They are where an identification's truth is known (the
tests, the worked example), and they answer a question before a rig is built: would this test design identify that
constant?"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.rig_data import KINDS, RigData
from mrptmd.validation.device.rig_model import model_values

FREQUENCY_RESPONSE = [row["name"] for row in KINDS["frequency_response"][0]]
DAMPER = [row["name"] for row in KINDS["damper"][0]]


def _noisy(values: np.ndarray, noise: float, seed: int) -> np.ndarray:
    # Log-normal: a rig's error is a share of what it reads, and a transmissibility stays positive.
    return values * np.exp(np.random.default_rng(seed).normal(0.0, noise, values.size))


def sweep_table(
    device: Mapping[str, float],
    form: DeviceForm,
    currents_a: Sequence[float],
    amplitudes_mm: Sequence[float],
    frequencies_hz: Sequence[float],
    noise: float = 0.03,
    seed: int = 0,
    reading: str = "absolute",
) -> pd.DataFrame:
    """A frequency-response table of ``device`` with ``form``: every (amplitude, current, frequency), its
    transmissibility with log-normal noise of standard deviation ``noise``."""
    rows = [
        (float(f), float(current), float(amplitude), 1.0, reading)
        for amplitude in amplitudes_mm
        for current in currents_a
        for f in frequencies_hz
    ]
    frame = pd.DataFrame(rows, columns=FREQUENCY_RESPONSE)
    clean = model_values(RigData("frequency_response", Path("made"), frame), device, form)
    frame["transmissibility"] = _noisy(clean, noise, seed)
    return frame


def damper_test(
    device: Mapping[str, float],
    form: DeviceForm,
    currents_a: Sequence[float],
    amplitude_rad: float = 0.5,
    frequency_hz: float = 1.0,
    samples: int = 81,
    noise: float = 0.02,
    seed: int = 0,
) -> pd.DataFrame:
    """A damper-alone torque test: a sine rotation at each current, the yield torque at the damper with noise."""
    t = np.linspace(0.0, 2.0 / frequency_hz, samples)
    omega = 2 * np.pi * frequency_hz
    rows = [
        (amplitude_rad * np.sin(omega * ti), amplitude_rad * omega * np.cos(omega * ti), float(current), 0.0)
        for current in currents_a
        for ti in t
    ]
    frame = pd.DataFrame(rows, columns=DAMPER)
    clean = model_values(RigData("damper", Path("made"), frame), device, form)
    frame["torque_nm"] = _noisy(clean, noise, seed)
    return frame


def time_history(
    device: Mapping[str, float],
    form: DeviceForm,
    base_acceleration_m_s2: np.ndarray,
    current_a: np.ndarray,
    sample_rate_hz: float,
    noise: float = 0.02,
    seed: int = 0,
    output: str = "pendulum_angle_rad",
) -> pd.DataFrame:
    """A time history of ``device`` on a base acceleration at a current (both per sample), its pendulum angle or
    mass displacement (``output``) with white noise of ``noise`` times its RMS added."""
    acceleration = np.asarray(base_acceleration_m_s2, dtype=float)
    current = np.broadcast_to(np.asarray(current_a, dtype=float), acceleration.shape)
    frame = pd.DataFrame(
        {
            "time_s": np.arange(acceleration.size) / float(sample_rate_hz),
            "current_a": current,
            "base_acceleration_m_s2": acceleration,
            output: np.zeros(acceleration.size),
        }
    )
    clean = model_values(RigData("time_history", Path("made"), frame), device, form)
    scatter = np.random.default_rng(seed).normal(0.0, noise * float(np.sqrt(np.mean(clean**2))), clean.size)
    frame[output] = clean + scatter
    return frame

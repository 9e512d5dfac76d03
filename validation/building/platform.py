"""What a test chain asks of the shake platform: the table's stroke, velocity and acceleration for a record.

A fitted test-chain constant is a claim about the laboratory. A table high-pass of a few hertz says the platform
moved far less than the scaled record asks; read as a stroke, it must leave room for every record the platform
ran. ``demand`` turns a chain into those physical numbers so a reader can judge them: the table's acceleration as
the chain delivers it (``TestChain.table_acceleration``, model time), integrated twice. A record's own integrated
displacement drifts (its baseline is not exactly zero), so velocity and displacement are each corrected by
removing their least-squares line, the usual baseline correction of strong-motion processing; the stroke is then
the displacement's peak-to-peak range.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_trapezoid

from mrptmd.validation.building.simulation import G, Similitude
from mrptmd.validation.building.test_chain import IDEAL_CHAIN, TestChain


def _baseline_corrected(signal: np.ndarray, t: np.ndarray) -> np.ndarray:
    slope, intercept = np.polyfit(t, signal, 1)
    return signal - (slope * t + intercept)


def table_motion(record, similitude: Similitude, chain: TestChain = IDEAL_CHAIN):
    """(t [s], displacement [m], velocity [m/s], acceleration [m/s^2]) of the table, model time."""
    dt, commanded = similitude.scaled(record)
    acceleration = chain.table_acceleration(dt, commanded)
    t = dt * np.arange(acceleration.size)
    velocity = _baseline_corrected(cumulative_trapezoid(acceleration, dx=dt, initial=0.0), t)
    displacement = _baseline_corrected(cumulative_trapezoid(velocity, dx=dt, initial=0.0), t)
    return t, displacement, velocity, acceleration


def demand(record, similitude: Similitude, chain: TestChain = IDEAL_CHAIN) -> dict:
    """The table's peak-to-peak stroke [mm], peak velocity [mm/s] and peak acceleration [g] for ``record``."""
    _, displacement, velocity, acceleration = table_motion(record, similitude, chain)
    return {
        "stroke_pp_mm": 1000 * float(displacement.max() - displacement.min()),
        "peak_velocity_mm_s": 1000 * float(np.abs(velocity).max()),
        "peak_acceleration_g": float(np.abs(acceleration).max() / G),
    }

"""What a test chain asks of the shake platform: the table's stroke, velocity and acceleration for a record.

A fitted test-chain constant is a claim about the laboratory. A table high-pass of a few hertz says the platform
moved far less than the scaled record asks; read as a stroke, it must leave room for every record the platform
ran. ``demand`` turns a chain into those physical numbers so a reader can judge them: the table's acceleration as
the chain delivers it (``TestChain.table_acceleration``, model time), integrated twice from rest. A record's
baseline is not exactly zero, and a constant acceleration offset integrates to a velocity ramp and a parabolic
displacement no table makes; it is removed as the least-squares line through the origin of the velocity (the
offset's own signature, v = a_0 t), which keeps the table at rest at the start and leaves a drift-free record as
it is. The stroke is the displacement's peak-to-peak range, the peak displacement its largest excursion from where
the table started.
"""

from __future__ import annotations

import numpy as np

from mrptmd.validation.building.simulation import G, Similitude
from mrptmd.validation.building.test_chain import IDEAL_CHAIN, TestChain, kinematics


def table_motion(record, similitude: Similitude, chain: TestChain = IDEAL_CHAIN):
    """(t [s], displacement [m], velocity [m/s], acceleration [m/s^2]) of the table from rest, model time, its
    acceleration less the constant offset the velocity shows (``test_chain.kinematics``)."""
    dt, commanded = similitude.scaled(record)
    return kinematics(dt, chain.table_acceleration(dt, commanded))


def demand(record, similitude: Similitude, chain: TestChain = IDEAL_CHAIN) -> dict:
    """The table's peak-to-peak stroke [mm], peak displacement from its start [mm], peak velocity [mm/s] and peak
    acceleration [g] for ``record``."""
    _, displacement, velocity, acceleration = table_motion(record, similitude, chain)
    return {
        "stroke_pp_mm": 1000 * float(displacement.max() - displacement.min()),
        "peak_displacement_mm": 1000 * float(np.abs(displacement).max()),
        "peak_velocity_mm_s": 1000 * float(np.abs(velocity).max()),
        "peak_acceleration_g": float(np.abs(acceleration).max() / G),
    }

"""The scale model's similitude (Section 4.1): the model's time per record time and the factors on the record's
acceleration, with the declared range of each. Kept apart from the simulation so that a file's check needs no
integrator (``params --check`` answers without importing CasADi)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.validation import fields
from mrptmd.validation.building.records import G, Record

LENGTH_SCALE, TIME_SCALE = 1 / 20, 1 / 4
# What each similitude factor may be, as a parameter file's [similitude], a study's [building] amplitude_factor and
# `seismic`'s options state it: the time compression of the scale model (1 keeps the record's time; the paper's 1:4
# is 0.25) and the two acceleration factors.
SIMILITUDE_FIELDS = (
    fields.field(
        "time_scale",
        0.01,
        10.0,
        "",
        "model time per record time",
        "Section 4.1, the 1:4 time similitude",
        default=TIME_SCALE,
    ),
    fields.field(
        "acceleration_scale",
        0.0,
        10.0,
        "",
        "record acceleration scale",
        "Section 4.1: length 1:20 over time 1:4 squared",
        default=LENGTH_SCALE / TIME_SCALE**2,
    ),
    fields.field(
        "amplitude_factor",
        0.0,
        100.0,
        "",
        "shaker amplitude factor (the shaker's gain)",
        "1: the record as scaled",
        default=1.0,
    ),
)


@dataclass(frozen=True)
class Similitude:
    """The scale model's similitude: its time per record time, and the factors on the record's acceleration."""

    time_scale: float = TIME_SCALE
    acceleration_scale: float = LENGTH_SCALE / TIME_SCALE**2
    amplitude_factor: float = 1.0

    def scaled(self, record: Record) -> tuple[float, np.ndarray]:
        """(dt [s], ground acceleration [m/s^2]) on the model's time axis."""
        for name in ("time_scale", "acceleration_scale", "amplitude_factor"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"{name} = {value!r}: must be finite and > 0")
        return record.dt * self.time_scale, record.acceleration_g * G * self.acceleration_scale * self.amplitude_factor

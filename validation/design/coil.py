"""The damper's coils as a resistor: their resistance from the stated winding, and what a run's current costs.

The winding is ``published/data/coil.csv``: the paper's 120 turns per coil (Section 2.2) and the estimates the paper
does not give (the number of coils, the wire's gauge, copper's resistivity), each with its source. A turn lies in
the coil's room between the two drums (``parameters.COIL_GAP_M``), so its mean length is the circle midway between them,
pi*(r_i + r_o): a design that moves its drums moves its coil with them. With the coils in series,

    R = coils * turns * pi*(r_i + r_o) * resistivity / (pi*d^2/4)      [ohm]

and a run's current I(t) puts I^2*R into them. Only the resistive loss is counted: the coil's inductance stores and
returns energy (the simulation switches current instantly), and the driver's own losses are outside the damper.
"""

from __future__ import annotations

import math

import numpy as np

from mrptmd.generated import parameters as table
from mrptmd.validation.published.registry import Stated, load_coil

NEEDED = ("turns_per_coil", "coils", "wire_diameter_m", "resistivity_ohm_m")


def winding() -> dict[str, Stated]:
    values = load_coil()
    missing = [name for name in NEEDED if name not in values]
    if missing:
        raise ValueError(f"coil.csv: no row for {', '.join(missing)}")
    return values


def wire_length_m(p_device) -> float:
    """The wire in all the coils [m], its turns at the drums' mean radius."""
    w = winding()
    r_i, r_o = (float(p_device[table.PARAM_NAMES.index(n)]) for n in ("r_i", "r_o"))
    return w["coils"].value * w["turns_per_coil"].value * math.pi * (r_i + r_o)


def resistance_ohm(p_device) -> float:
    """The coils' resistance [ohm] for the drums of a device parameter vector."""
    w = winding()
    area = math.pi * w["wire_diameter_m"].value ** 2 / 4
    return wire_length_m(p_device) * w["resistivity_ohm_m"].value / area


def estimate_rows(p_device) -> list[dict]:
    """The resistance and what it is made of, each as (name, value, unit, source, basis): for a results table."""
    rows = [{"name": name, **vars(item)} for name, item in winding().items()]
    rows.append(
        {
            "name": "wire_length_m",
            "value": wire_length_m(p_device),
            "unit": "m",
            "source": "computed: coils * turns_per_coil * pi*(r_i + r_o)",
            "basis": "each turn at the mean radius of the coil's room between the drums",
        }
    )
    rows.append(
        {
            "name": "resistance_ohm",
            "value": resistance_ohm(p_device),
            "unit": "ohm",
            "source": "computed: wire_length_m * resistivity_ohm_m / (pi*wire_diameter_m^2/4)",
            "basis": "the coils in series, cold (20 degC)",
        }
    )
    return rows


def energy_j(t, current, resistance: float) -> float:
    """I^2*R over a run [J]. ``current[k]`` (k >= 1) is the current held over the interval ending at sample k
    (``SeismicRun.current``), so each interval counts once, at the current it ran."""
    t, current = np.asarray(t, dtype=float), np.asarray(current, dtype=float)
    if t.size < 2:
        return 0.0
    return float(resistance * np.sum(current[1:] ** 2 * np.diff(t)))


def mean_power_w(t, current, resistance: float) -> float:
    """The mean of I^2*R over a run [W] (energy over the run's duration; 0 for a run of no duration)."""
    t = np.asarray(t, dtype=float)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    return energy_j(t, current, resistance) / duration if duration > 0 else 0.0

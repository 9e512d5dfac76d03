"""The MR-PTMD parameter table: every constant with its nominal value, unit, source and allowed range.

This module is plain Python (no SymPy) so that ``make derive`` can copy the table verbatim into
``generated/parameters.py``; the numeric layer reads it from there. Order matters: it is the order
of the parameter vector ``p`` in every generated function (``PARAM_NAMES``).

Sources name the paper's section or equation. Where the paper gives no value (gravity, the frame
coupling k_a, c_a that Section 3.2 only calls "arbitrarily high"), the source says so and the
value is ours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Parameter:
    """One model constant.

    name : Python identifier, also the SymPy symbol name.
    latex : the symbol as the paper typesets it.
    value : nominal value in ``unit``.
    lower, upper : allowed range; ``lower_open`` excludes the lower bound itself.
    integer : the value must be a whole number (tooth counts).
    """

    name: str
    latex: str
    value: float
    unit: str
    source: str
    description: str
    lower: float = -math.inf
    upper: float = math.inf
    lower_open: bool = False
    integer: bool = False


_POS = dict(lower=0.0, lower_open=True)
_NONNEG = dict(lower=0.0)

PARAMETERS: tuple[Parameter, ...] = (
    # Device (Section 2.1, 2.3)
    Parameter("m_a", r"m_a", 3.2, "kg", "Section 2.1", "frame mass", **_POS),
    Parameter("m_p", r"m_p", 1.75, "kg", "Section 2.1", "pendulum mass", **_POS),
    Parameter("l_p", r"l_p", 0.070, "m", "Section 2.1", "pendulum length from the rotation axis", **_POS),
    Parameter("k_t", r"k_t", 1.67, "N*m/rad", "Section 2.1", "torsional spring stiffness (sun gear)", **_POS),
    Parameter("N_S", r"N_S", 9, "teeth", "Section 2.3, Eq. 6", "sun gear teeth", lower=1, upper=1000, integer=True),
    Parameter("N_R", r"N_R", 41, "teeth", "Section 2.3, Eq. 6", "ring gear teeth", lower=1, upper=1000, integer=True),
    Parameter(
        "c_GB",
        r"c_{GB}",
        0.015,
        "N*m*s/rad",
        "Section 2.3",
        "gearbox (gear-mesh) viscous damping on the pendulum rate",
        **_NONNEG,
    ),
    Parameter(
        "g", r"g", 9.81, "m/s^2", "not given in the paper; standard gravity", "gravitational acceleration", **_POS
    ),
    Parameter(
        "k_a",
        r"k_a",
        1.0e6,
        "N/m",
        "Section 3.2 says 'arbitrarily high'; value ours (frame mode about 71 Hz, far above 10 Hz)",
        "frame-to-floor coupling stiffness",
        **_NONNEG,
    ),
    Parameter(
        "c_a",
        r"c_a",
        2.0e2,
        "N*s/m",
        "Section 3.2 says 'arbitrarily high'; value ours (about 4.5 % of critical for the frame mode)",
        "frame-to-floor coupling damping",
        **_NONNEG,
    ),
    # Rotary MR damper geometry (Section 2.2, Eq. 5)
    Parameter("r_i", r"r_i", 0.015, "m", "Eq. 5", "inner drum radius", **_POS),
    Parameter("w_i", r"w_i", 0.010, "m", "Eq. 5", "inner drum axial length", **_POS),
    Parameter("r_o", r"r_o", 0.020, "m", "Eq. 5", "outer drum radius", **_POS),
    Parameter("w_o", r"w_o", 0.014, "m", "Eq. 5", "outer drum axial length", **_POS),
    # Curve fits of the magnetic and rheological chain (Eq. 1-4); I in A, B in T, H in kA/m, tau in Pa
    Parameter("B_i2", r"B_{i,2}", -0.0636, "T/A^2", "Eq. 1", "inner-gap flux, quadratic coefficient"),
    Parameter("B_i1", r"B_{i,1}", 0.5709, "T/A", "Eq. 1", "inner-gap flux, linear coefficient"),
    Parameter("B_o2", r"B_{o,2}", -0.0385, "T/A^2", "Eq. 2", "outer-gap flux, quadratic coefficient"),
    Parameter("B_o1", r"B_{o,1}", 0.3311, "T/A", "Eq. 2", "outer-gap flux, linear coefficient"),
    Parameter("H_3", r"H_3", 60.7433, "kA/m/T^3", "Eq. 3", "MRF B-H curve, cubic coefficient"),
    Parameter("H_2", r"H_2", 105.8471, "kA/m/T^2", "Eq. 3", "MRF B-H curve, quadratic coefficient"),
    Parameter("H_1", r"H_1", 33.5748, "kA/m/T", "Eq. 3", "MRF B-H curve, linear coefficient"),
    Parameter("tau_2", r"\tau_2", -0.7980, "Pa/(kA/m)^2", "Eq. 4", "MRF yield stress, quadratic coefficient"),
    Parameter("tau_1", r"\tau_1", 323.3040, "Pa/(kA/m)", "Eq. 4", "MRF yield stress, linear coefficient"),
    Parameter(
        "tau_0",
        r"\tau_0",
        3439.95,
        "Pa",
        "Eq. 4",
        "MRF yield stress at zero field (makes the 0 A yield torque non-zero)",
    ),
)

PARAMETER_BY_NAME: dict[str, Parameter] = {p.name: p for p in PARAMETERS}
PARAM_NAMES: tuple[str, ...] = tuple(p.name for p in PARAMETERS)

# The damper current range over which Eq. 1-2 were fitted (Section 2.2): the model's input range.
CURRENT_RANGE_A: tuple[float, float] = (0.0, 3.0)

# The scale building (Section 4.1). Storey stiffness and damping are not published: the numeric layer
# identifies them (validation/building.py); the model allows a different value for each storey.
FLOORS = 5
BUILDING_PARAMETERS: tuple[Parameter, ...] = (
    Parameter("m_f", r"m_f", 5.0, "kg", "Section 4.1", "floor mass, floor and payload (each of 5 floors)", **_POS),
    Parameter("h_f", r"h_f", 0.180, "m", "Section 4.1", "floor spacing (storey height)", **_POS),
    *(
        Parameter(
            f"k_{k}",
            f"k_{k}",
            4.3e4,
            "N/m",
            "not published; placeholder, identified in validation/building.py (1st mode = Eq. 24 at 1.8 A)",
            f"shear stiffness of storey {k} (between floors {k - 1} and {k})",
            **_POS,
        )
        for k in range(1, FLOORS + 1)
    ),
    *(
        Parameter(
            f"c_{k}",
            f"c_{k}",
            10.0,
            "N*s/m",
            "not published; placeholder, identified in validation/building.py (2 % in the 1st mode)",
            f"viscous damping of storey {k}",
            **_NONNEG,
        )
        for k in range(1, FLOORS + 1)
    ),
)
BUILDING_PARAM_NAMES: tuple[str, ...] = PARAM_NAMES + tuple(p.name for p in BUILDING_PARAMETERS)

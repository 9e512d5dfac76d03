"""The MR damper's current-to-yield-torque chain, Eq. 1-5 (Section 2.2).

    I [A] --Eq.1,2--> B_i, B_o [T] --Eq.3--> H_i, H_o [kA/m] --Eq.4--> tau_y,i, tau_y,o [Pa]
          --Eq.5--> T_MR,y [N*m] = 2*pi*(tau_y,i*w_i*r_i**2 + tau_y,o*w_o*r_o**2)

Eq. 5 is the shear yield stress acting on a drum surface 2*pi*r*w at lever arm r. The viscous part
of the Bingham torque is neglected, as the paper does. Note tau_y(0) = tau_0 > 0 (Eq. 4), so the
damper has a non-zero yield torque at 0 A.
"""

from __future__ import annotations

import sympy as sp

from .symbols import P, current


def flux_inner(i=current):
    """Eq. 1: axial-mean flux density in the inner gap, B_i(I) [T]."""
    return P["B_i2"] * i**2 + P["B_i1"] * i


def flux_outer(i=current):
    """Eq. 2: axial-mean flux density in the outer gap, B_o(I) [T]."""
    return P["B_o2"] * i**2 + P["B_o1"] * i


def field_strength(b):
    """Eq. 3: MRF B-H curve inverted, H(B) [kA/m]."""
    return P["H_3"] * b**3 + P["H_2"] * b**2 + P["H_1"] * b


def yield_stress(h):
    """Eq. 4: MRF shear yield stress tau_y(H) [Pa], H in kA/m."""
    return P["tau_2"] * h**2 + P["tau_1"] * h + P["tau_0"]


def drum_torque(tau_i, tau_o):
    """Eq. 5: yield torque of the two drums [N*m] from the two gap yield stresses."""
    return 2 * sp.pi * (tau_i * P["w_i"] * P["r_i"] ** 2 + tau_o * P["w_o"] * P["r_o"] ** 2)


def yield_torque(i=current):
    """T_MR,y(I) [N*m]: Eq. 1-5 composed, a polynomial of degree 12 in I."""
    tau_i = yield_stress(field_strength(flux_inner(i)))
    tau_o = yield_stress(field_strength(flux_outer(i)))
    return drum_torque(tau_i, tau_o)


def chain(i=current) -> dict[str, sp.Expr]:
    """Every stage of the chain as a function of I, keyed by the name the generated code uses."""
    b_i, b_o = flux_inner(i), flux_outer(i)
    h_i, h_o = field_strength(b_i), field_strength(b_o)
    tau_i, tau_o = yield_stress(h_i), yield_stress(h_o)
    return {
        "flux_inner": b_i,
        "flux_outer": b_o,
        "field_inner": h_i,
        "field_outer": h_o,
        "yield_stress_inner": tau_i,
        "yield_stress_outer": tau_o,
        "damper_yield_torque": drum_torque(tau_i, tau_o),
    }

"""SymPy symbols shared by every derivation module: one symbol per parameter, coordinate and input.

Coordinates are ``dynamicsymbols`` (functions of t) for the mechanics; ``plain`` maps them and
their derivatives to ordinary symbols for code generation and for the paper's equations.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from .parameters import PARAMETERS

t = dynamicsymbols._t


def _param_symbol(p):
    # Assumptions let SymPy simplify sqrt and sign expressions; they mirror each parameter's range.
    if p.integer:
        return sp.Symbol(p.name, positive=True, integer=True)
    if p.lower == 0.0:
        return sp.Symbol(p.name, positive=True) if p.lower_open else sp.Symbol(p.name, nonnegative=True)
    return sp.Symbol(p.name, real=True)


PARAM_SYMBOLS: dict[str, sp.Symbol] = {p.name: _param_symbol(p) for p in PARAMETERS}
P = PARAM_SYMBOLS  # short alias for formulas: P["m_p"]

# Generalised coordinates (Section 3.1): frame displacement relative to the ground and pendulum angle.
x_a, theta_p = dynamicsymbols("x_a theta_p")
# Prescribed ground (shaker) displacement.
x_g = dynamicsymbols("x_g")
# Pendulum-referred angle of the Coulomb slider (the MR damper), the hysteretic internal variable.
theta_s = dynamicsymbols("theta_s")

# Plain symbols for code generation, in state order.
xa_s, thp_s = sp.symbols("x_a theta_p", real=True)
xad_s, thpd_s = sp.symbols("xd_a thetad_p", real=True)
xadd_s, thpdd_s = sp.symbols("xdd_a thetadd_p", real=True)
xg_ddot = sp.Symbol("xg_ddot", real=True)
theta_s_s = sp.Symbol("theta_s", real=True)
current = sp.Symbol("I", nonnegative=True)
slip_sign = sp.Symbol("slip_sign", real=True)  # +1 or -1 while the damper slips
gearbox_torque = sp.Symbol("T_GB", real=True)

# Paper's own bookkeeping symbols (Eq. 8, 9, 12, 16, 17).
theta_py, theta_pmax, theta_pyold = sp.symbols("theta_py theta_pmax theta_pyold", real=True)


def plain(expr):
    """Replace time functions and their derivatives by plain symbols (highest derivative first)."""
    d = sp.diff
    mapping = {
        d(x_a, t, 2): xadd_s,
        d(theta_p, t, 2): thpdd_s,
        d(x_g, t, 2): xg_ddot,
        d(x_a, t): xad_s,
        d(theta_p, t): thpd_s,
        x_a: xa_s,
        theta_p: thp_s,
        theta_s: theta_s_s,
    }
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: plain(e))
    out = expr
    for k, v in mapping.items():
        out = out.subs(k, v)
    return out

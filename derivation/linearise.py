"""Linearisation about rest (Eq. 18-19) and first-order state-space matrices for each mode.

Linear second-order form, state q = (x_a, theta_p):

    M_lin*qdd + C_lin*qd + K_lin*q = G*u

    stick: u = (xg_ddot, theta_s)   the slider angle is an input offset of the spring
    slip:  u = (xg_ddot, T_GB)      the slider torque slip_sign*T_y,p(I) is a constant input

and first-order form with x = (x_a, theta_p, xd_a, thetad_p): xd = A*x + B*u,

    A = [[0, I], [-M^-1 K, -M^-1 C]],   B = [[0], [M^-1 G]].

Matrices come from the Jacobian of the nonlinear F at rest (q = qd = u = 0); ``small_angle`` applies
the paper's own rule (sin = theta, cos = 1, thetad^2 = 0) so the tests can check both agree.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from . import gearbox, lagrangian
from .symbols import gearbox_torque, slip_sign, theta_s_s, thp_s, thpd_s, xa_s, xad_s, xg_ddot

Q = sp.Matrix([xa_s, thp_s])
QD = sp.Matrix([xad_s, thpd_s])
LINEAR_INPUTS = {"stick": (xg_ddot, theta_s_s), "slip": (xg_ddot, gearbox_torque)}


def _forcing_with_linear_inputs(mode: str) -> tuple[sp.Matrix, sp.Matrix]:
    mass, forcing = lagrangian.equations(mode)
    if mode == "slip":
        forcing = forcing.subs(slip_sign * gearbox.T_yp, gearbox_torque)
    return mass, forcing


@cache
def second_order(mode: str) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """(M_lin, C_lin, K_lin, G) for ``mode`` by Jacobians at rest."""
    mass, forcing = _forcing_with_linear_inputs(mode)
    u = sp.Matrix(LINEAR_INPUTS[mode])
    rest = {s: 0 for s in (*Q, *QD, *u)}
    m_lin = mass.subs(rest)
    c_lin = -forcing.jacobian(QD).subs(rest)
    k_lin = -forcing.jacobian(Q).subs(rest)
    g_lin = forcing.jacobian(u).subs(rest)
    return tuple(x.applyfunc(sp.simplify) for x in (m_lin, c_lin, k_lin, g_lin))


@cache
def state_space(mode: str) -> tuple[sp.Matrix, sp.Matrix]:
    """(A, B) of xd = A*x + B*u for ``mode``, symbolic in the parameters."""
    m_lin, c_lin, k_lin, g_lin = second_order(mode)
    m_inv = m_lin.inv()
    zeros, eye = sp.zeros(2, 2), sp.eye(2)
    a = sp.Matrix(sp.BlockMatrix([[zeros, eye], [-m_inv * k_lin, -m_inv * c_lin]]))
    b = sp.Matrix(sp.BlockMatrix([[sp.zeros(2, g_lin.shape[1])], [m_inv * g_lin]]))
    return a.applyfunc(sp.simplify), b.applyfunc(sp.simplify)


@cache
def rigid_second_order() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """(M, C, K, G), 1x1 and 1x2, of the rigidly coupled pendulum about rest, u = (xg_ddot, T_GB)."""
    mass, forcing = lagrangian.rigid_equations("exact")
    q, qd, u = sp.Matrix([thp_s]), sp.Matrix([thpd_s]), sp.Matrix([xg_ddot, gearbox_torque])
    rest = {s: 0 for s in (*q, *qd, *u)}
    matrices = (mass, -forcing.jacobian(qd), -forcing.jacobian(q), forcing.jacobian(u))
    return tuple(x.subs(rest).applyfunc(sp.simplify) for x in matrices)


def small_angle(expr):
    """The paper's linearisation rule: sin(theta_p) -> theta_p, cos(theta_p) -> 1, thetad_p^2 -> 0."""
    out = expr.subs({sp.sin(thp_s): thp_s, sp.cos(thp_s): 1})
    return out.subs(thpd_s**2, 0)


def linear_residual(mode: str) -> sp.Matrix:
    """The residual M_lin*qdd + C_lin*qd + K_lin*q - G*u (compare Eq. 18-19)."""
    m_lin, c_lin, k_lin, g_lin = second_order(mode)
    u = sp.Matrix(LINEAR_INPUTS[mode])
    return (m_lin * lagrangian.QDD + c_lin * QD + k_lin * Q - g_lin * u).applyfunc(sp.expand)

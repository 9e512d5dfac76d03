"""The paper's equations typed in exactly as published (Eq. 6-9, 12, 14-19), for comparison only.

Each is a residual (left minus right side) or a right-hand side, in the same plain symbols as the
derivation. ``T_GB`` is the symbol of Eq. 15/19; Eq. 16-17 give it per state. The paper's
bookkeeping angles theta_p,y, theta_p,max, theta_p,y-old are the symbols ``theta_py``,
``theta_pmax``, ``theta_pyold``.
"""

from __future__ import annotations

import sympy as sp

from .gearbox import T_yp, theta_c, theta_r, theta_sun
from .symbols import (
    P,
    gearbox_torque,
    theta_pmax,
    theta_py,
    theta_pyold,
    thp_s,
    thpd_s,
    thpdd_s,
    xa_s,
    xad_s,
    xadd_s,
    xg_ddot,
)

m_a, m_p, l_p, k_t, N_S, N_R = (P[n] for n in ("m_a", "m_p", "l_p", "k_t", "N_S", "N_R"))
c_GB, c_a, k_a, g = P["c_GB"], P["c_a"], P["k_a"], P["g"]
# The paper writes the damper yield torque T_MR,y; the pendulum-referred T_y,p is T_MR,y*N_R/(N_R+N_S).
T_MRy = sp.Symbol("T_MRy", nonnegative=True)
theta_k, theta_MR = sp.Symbol("theta_k", real=True), sp.Symbol("theta_MR", real=True)
T_k, T_MR = sp.symbols("T_k T_MR", real=True)


def eq6():
    """Eq. 6 (kinematics), ring = pendulum, sun = spring, carrier = damper: residual."""
    return theta_r + theta_sun * N_S / N_R - theta_c * (N_R + N_S) / N_R


def eq7():
    """Eq. 7 (torque balance): residual T_k*N_R/N_S - T_MR*N_R/(N_R+N_S)."""
    return T_k * (N_R / N_S) - T_MR * (N_R / (N_R + N_S))


def eq8():
    """Eq. 8: spring angle theta_k in the pre-yield state."""
    return -(thp_s + theta_py - theta_pmax) * (N_R / N_S)


def eq9():
    """Eq. 9: damper angle theta_MR in the post-yield state."""
    return (thp_s - theta_py + theta_pyold) * (N_R / (N_R + N_S))


def eq12():
    """Eq. 12: the 'conditional' potential energy with the Coulomb pseudo-potential, sgn as a symbol."""
    sgn = sp.Symbol("sgn_thetad_p", real=True)
    return (
        T_MRy * sgn * (N_R / (N_R + N_S)) * (thp_s - theta_py + theta_pyold)
        + k_t * (thp_s + theta_py - theta_pmax) ** 2 * (N_R / N_S) ** 2 / 2
        + m_p * g * l_p * (1 - sp.cos(thp_s))
        + k_a * xa_s**2 / 2
    ), sgn


def eq14():
    """Eq. 14 (q1 = x_a), residual."""
    lhs = (m_a + m_p) * xadd_s + m_p * l_p * thpdd_s * sp.cos(thp_s) - m_p * l_p * thpd_s**2 * sp.sin(thp_s)
    lhs += c_a * xad_s + k_a * xa_s
    return lhs - (-xg_ddot * (m_a + m_p))


def eq15():
    """Eq. 15 (q2 = theta_p), residual, with T_GB a symbol."""
    lhs = m_p * l_p * xadd_s * sp.cos(thp_s) + m_p * l_p**2 * thpdd_s + c_GB * thpd_s + gearbox_torque
    lhs += m_p * g * l_p * sp.sin(thp_s)
    return lhs - (-xg_ddot * m_p * l_p)


def eq16():
    """Eq. 16: pre-yield gearbox torque."""
    return k_t * (N_R / N_S) ** 2 * (thp_s + theta_py - theta_pmax)


def eq17(sgn):
    """Eq. 17: post-yield gearbox torque, with sgn(thetad_p) given as ``sgn``."""
    return T_MRy * sgn * (N_R / (N_R + N_S))


def eq18():
    """Eq. 18 (linear, q1 = x_a), residual."""
    lhs = (m_a + m_p) * xadd_s + m_p * l_p * thpdd_s + c_a * xad_s + k_a * xa_s
    return lhs - (-xg_ddot * (m_a + m_p))


def eq19():
    """Eq. 19 (linear, q2 = theta_p), residual, with T_GB a symbol."""
    lhs = m_p * l_p * xadd_s + m_p * l_p**2 * thpdd_s + c_GB * thpd_s + gearbox_torque + m_p * g * l_p * thp_s
    return lhs - (-xg_ddot * m_p * l_p)


__all__ = [
    "T_MRy",
    "T_yp",
    "eq6",
    "eq7",
    "eq8",
    "eq9",
    "eq12",
    "eq14",
    "eq15",
    "eq16",
    "eq17",
    "eq18",
    "eq19",
]

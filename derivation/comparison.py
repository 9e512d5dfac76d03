"""Derived equations against the paper's as published (Eq. 6-9, 12, 14-19).

Each ``Comparison`` holds our expression, the paper's, their simplified difference and, where the
difference is not zero, the reason. ``agrees`` is computed from the difference, never typed. The tests
assert each difference and ``make derive`` writes the table (with LaTeX) to ``generated/equations.py``
for the report.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from . import gearbox, lagrangian, linearise, mr_torque
from . import paper_equations as paper
from .symbols import (
    P,
    current,
    gearbox_torque,
    slip_sign,
    theta_pmax,
    theta_py,
    theta_pyold,
    theta_s_s,
    thp_s,
    xg_ddot,
)

# The paper's stick-state bookkeeping in our variable: theta_s = theta_p,max - theta_p,y (gearbox docstring).
PAPER_SLIDER = {theta_s_s: theta_pmax - theta_py}


@dataclass(frozen=True)
class Comparison:
    equation: str
    title: str
    derived: sp.Expr
    published: sp.Expr
    difference: sp.Expr
    reason: str

    @property
    def agrees(self) -> bool:
        return self.difference == 0


def _compare(equation, title, derived, published, reason="") -> Comparison:
    difference = sp.simplify(sp.expand(derived - published))
    return Comparison(equation, title, derived, published, difference, reason)


def _torque_balance_residual(carrier_sign):
    balance = gearbox.torque_balance()
    return paper.eq7().subs({paper.T_k: balance[gearbox.tau_s], paper.T_MR: carrier_sign * gearbox.tau_c})


def _spring_held_during_slip():
    """Spring angle held while slipping: the elastic yield deflection, theta_k = -(N_R/N_S)*theta_p,y."""
    return -(P["N_R"] / P["N_S"]) * theta_py


@cache
def comparisons() -> tuple[Comparison, ...]:
    stick_res = lagrangian.residual("stick")
    stick_torque = gearbox.stick_torque(thp_s, theta_s_s)
    damper_angle = gearbox.damper_angle_held_spring(thp_s, _spring_held_during_slip())
    v_paper, sgn = paper.eq12()
    return (
        _compare("Eq. 6", "Willis kinematics (ring, sun, carrier)", gearbox.willis_relation(), paper.eq6()),
        _compare(
            "Eq. 7",
            "torque balance, damper torque taken as the carrier's reaction (T_MR = -tau_c)",
            _torque_balance_residual(-1),
            0,
        ),
        _compare(
            "Eq. 7 (signed)",
            "torque balance, damper torque taken as the torque applied to the carrier (T_MR = +tau_c)",
            _torque_balance_residual(+1),
            0,
            "Eq. 7 equates magnitudes: with every torque taken in one positive sense, virtual work gives "
            "tau_s*N_R/N_S = -tau_c*N_R/(N_R+N_S). The paper's T_MR is the damper's reaction torque.",
        ),
        _compare(
            "Eq. 8",
            "spring angle with the carrier locked",
            gearbox.spring_angle_locked_carrier(thp_s, theta_s_s).subs(PAPER_SLIDER),
            paper.eq8(),
        ),
        _compare(
            "Eq. 9",
            "damper angle with the spring held at its yield deflection",
            damper_angle,
            paper.eq9(),
            "A constant: Eq. 9 carries theta_p,y-old, which only sets the datum of the (accumulating) damper "
            "angle; it does not depend on theta_p and drops out of the dynamics.",
        ),
        _compare(
            "Eq. 12",
            "stick-state potential (spring, gravity, coupling; the Coulomb term is a force in our model)",
            lagrangian.plain(lagrangian.potential_energy("stick")).subs(PAPER_SLIDER),
            v_paper.subs(sgn, 0),
        ),
        _compare("Eq. 14", "nonlinear equation for q1 = x_a", stick_res[0], paper.eq14()),
        _compare(
            "Eq. 15",
            "nonlinear equation for q2 = theta_p (stick state, T_GB of Eq. 16)",
            stick_res[1],
            paper.eq15().subs(gearbox_torque, stick_torque),
            "The paper's Q_2 = -xg_ddot*m_p*l_p (Section 3.1) is the ground-acceleration inertial force "
            "without its lever-arm factor: the absolute kinematics give -xg_ddot*m_p*l_p*cos(theta_p). "
            "Equal to first order; at 0.3 rad the forcing differs by 4.5 %.",
        ),
        _compare(
            "Eq. 15 (slip)",
            "nonlinear equation for q2 = theta_p (slip state, T_GB of Eq. 17)",
            lagrangian.residual("slip")[1],
            paper.eq15().subs(gearbox_torque, gearbox.slip_torque(slip_sign)),
            "As for the stick state: cos(theta_p) on the ground forcing.",
        ),
        _compare("Eq. 16", "pre-yield gearbox torque", stick_torque.subs(PAPER_SLIDER), paper.eq16()),
        _compare(
            "Eq. 17",
            "post-yield gearbox torque, T_y,p = T_MR,y referred to the ring",
            gearbox.slip_torque(slip_sign).subs(
                gearbox.T_yp, gearbox.pendulum_yield_torque(current).subs(mr_torque.yield_torque(current), paper.T_MRy)
            ),
            paper.eq17(slip_sign),
        ),
        _compare(
            "Eq. 18",
            "linearised equation for q1 = x_a",
            linearise.linear_residual("stick")[0],
            paper.eq18(),
        ),
        _compare(
            "Eq. 19",
            "linearised equation for q2 = theta_p (stick state)",
            linearise.linear_residual("stick")[1],
            paper.eq19().subs(gearbox_torque, stick_torque),
        ),
        _compare(
            "Eq. 19 (slip)",
            "linearised equation for q2 = theta_p (slip state, slider torque T_GB as input)",
            linearise.linear_residual("slip")[1],
            paper.eq19(),
        ),
    )


_LATEX_NAMES = {
    sp.Symbol("xdd_a", real=True): r"\ddot{x}_a",
    sp.Symbol("thetadd_p", real=True): r"\ddot{\theta}_p",
    sp.Symbol("xd_a", real=True): r"\dot{x}_a",
    sp.Symbol("thetad_p", real=True): r"\dot{\theta}_p",
    xg_ddot: r"\ddot{x}_g",
    theta_pmax: r"\theta_{p,max}",
    theta_py: r"\theta_{p,y}",
    theta_pyold: r"\theta_{p,y-old}",
    theta_s_s: r"\theta_s",
    gearbox.T_yp: r"T_{y,p}",
    paper.T_MRy: r"T_{MR,y}",
    gearbox.theta_sun: r"\theta_k",
    gearbox.theta_c: r"\theta_{MR}",
    gearbox.theta_r: r"\theta_p",
    gearbox.tau_c: r"\tau_{MR}",
    gearbox.tau_s: r"\tau_k",
    gearbox.tau_r: r"\tau_p",
    slip_sign: r"\sigma",
    gearbox_torque: r"T_{GB}",
}


def latex(expr) -> str:
    names = dict(_LATEX_NAMES)
    names.update({P[p.name]: p.latex for p in _parameters()})
    return sp.latex(expr, symbol_names=names)


def _parameters():
    from .parameters import PARAMETERS

    return PARAMETERS

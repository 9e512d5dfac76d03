"""Derived Eq. 12, 14, 15, 18, 19 against the paper's as published."""

import sympy as sp

from mrptmd.derivation import lagrangian, paper_equations
from mrptmd.derivation.symbols import P, gearbox_torque, thp_s, xg_ddot


def test_eq14_and_eq12_agree(comparisons):
    assert comparisons["Eq. 14"].agrees
    assert comparisons["Eq. 12"].agrees


def test_eq15_differs_by_the_cosine_on_the_ground_forcing(comparisons):
    """Stated difference: ours - paper = m_p*l_p*xg_ddot*(cos(theta_p) - 1), in both modes."""
    expected = P["m_p"] * P["l_p"] * xg_ddot * (sp.cos(thp_s) - 1)
    for eq in ("Eq. 15", "Eq. 15 (slip)"):
        assert not comparisons[eq].agrees
        assert sp.simplify(comparisons[eq].difference - expected) == 0, eq
    # The difference vanishes to first order in theta_p, which is why Eq. 19 agrees.
    assert sp.series(expected, thp_s, 0, 2).removeO() == 0


def test_linearised_equations_agree(comparisons):
    for eq in ("Eq. 18", "Eq. 19", "Eq. 19 (slip)"):
        assert comparisons[eq].agrees, eq


def test_paper_route_reproduces_the_published_nonlinear_equations():
    """Eq. 10 with relative T (Eq. 11) and the stated Q_1, Q_2 gives Eq. 14-15 exactly: the source of the gap."""
    from mrptmd.derivation import gearbox
    from mrptmd.derivation.symbols import theta_s_s

    res = lagrangian.paper_form_residual("stick")
    stick_torque = gearbox.stick_torque(thp_s, theta_s_s)
    assert sp.simplify(res[0] - paper_equations.eq14()) == 0
    assert sp.simplify(res[1] - paper_equations.eq15().subs(gearbox_torque, stick_torque)) == 0


def test_every_difference_has_a_reason(comparisons):
    for c in comparisons.values():
        assert c.agrees or c.reason, f"{c.equation} differs from the paper without a stated reason"

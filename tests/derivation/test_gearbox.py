"""The planetary gearbox from rolling contact and virtual work against Eq. 6-9, 16-17."""

import sympy as sp

from mrptmd.derivation import gearbox, paper_equations
from mrptmd.derivation.symbols import P


def test_willis_relation_is_eq6(comparisons):
    assert comparisons["Eq. 6"].agrees
    assert sp.simplify(gearbox.willis_relation() - paper_equations.eq6()) == 0


def test_torque_balance_from_virtual_work_is_eq7_with_reaction_sign(comparisons):
    balance = gearbox.torque_balance()
    n_s, n_r = P["N_S"], P["N_R"]
    assert sp.simplify(balance[gearbox.tau_r] + gearbox.tau_c * n_r / (n_r + n_s)) == 0
    assert sp.simplify(balance[gearbox.tau_s] * n_r / n_s - balance[gearbox.tau_r]) == 0
    assert comparisons["Eq. 7"].agrees
    # Read as signed torques in one convention Eq. 7 is off by twice the carrier term: a sign convention.
    signed = comparisons["Eq. 7 (signed)"]
    assert not signed.agrees
    assert sp.simplify(signed.difference + 2 * n_r * gearbox.tau_c / (n_r + n_s)) == 0


def test_torques_of_an_ideal_planetary_sum_to_zero():
    balance = gearbox.torque_balance()
    assert sp.simplify(balance[gearbox.tau_r] + balance[gearbox.tau_s] + gearbox.tau_c) == 0


def test_pendulum_referred_element():
    assert sp.simplify(gearbox.pendulum_stiffness() - P["k_t"] * (P["N_R"] / P["N_S"]) ** 2) == 0
    t_yield = sp.Symbol("T_MRy", positive=True)
    from mrptmd.derivation import mr_torque

    referred = gearbox.pendulum_yield_torque().subs(mr_torque.yield_torque(), t_yield)
    assert sp.simplify(referred - t_yield * P["N_R"] / (P["N_R"] + P["N_S"])) == 0


def test_stick_and_slip_bookkeeping_match_eq8_eq9_eq16_eq17(comparisons):
    for eq in ("Eq. 8", "Eq. 16", "Eq. 17"):
        assert comparisons[eq].agrees, eq
    # Eq. 9 differs by its damper-angle datum only: a constant that does not involve theta_p.
    eq9 = comparisons["Eq. 9"]
    assert not eq9.agrees
    assert sp.simplify(eq9.difference + paper_equations.theta_pyold * P["N_R"] / (P["N_R"] + P["N_S"])) == 0
    assert sp.Symbol("theta_p", real=True) not in eq9.difference.free_symbols


def test_spring_energy_in_pendulum_coordinates():
    th, ths = sp.symbols("th ths", real=True)
    spring = P["k_t"] * gearbox.spring_angle_locked_carrier(th, ths) ** 2 / 2
    assert sp.simplify(sp.diff(spring, th) - gearbox.stick_torque(th, ths)) == 0

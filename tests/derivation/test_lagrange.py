"""Two independent routes to the equations of motion agree, and energy is conserved without losses."""

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from mrptmd.derivation import lagrangian
from mrptmd.derivation.symbols import P, thpd_s, xad_s, xg_ddot


def test_lagranges_method_equals_own_euler_lagrange():
    for mode in lagrangian.MODES:
        mass, forcing = lagrangian.equations(mode)
        mass_lm, forcing_lm = lagrangian.lagranges_method(mode)
        assert sp.simplify(mass - mass_lm) == sp.zeros(2, 2), mode
        assert sp.simplify(forcing - forcing_lm) == sp.zeros(2, 1), mode


def test_mass_matrix_is_symmetric_positive_definite():
    mass, _ = lagrangian.equations("stick")
    assert sp.simplify(mass - mass.T) == sp.zeros(2, 2)
    det = sp.simplify(mass.det())
    # det = m_p*l_p^2*(m_a + m_p*sin^2): positive for positive masses and length.
    assert (
        sp.simplify(
            det - P["m_p"] * P["l_p"] ** 2 * (P["m_a"] + P["m_p"] * sp.sin(sp.Symbol("theta_p", real=True)) ** 2)
        )
        == 0
    )


def _power_along_solutions(mode, lossless):
    mass, forcing = lagrangian.equations(mode)
    energy = lagrangian.total_energy_relative(mode)
    subs = {xg_ddot: 0}
    if lossless:
        subs.update({P["c_a"]: 0, P["c_GB"]: 0})
    qdd = (mass.inv() * forcing).subs(subs)
    q = sp.Matrix([sp.Symbol("x_a", real=True), sp.Symbol("theta_p", real=True)])
    qd = sp.Matrix([xad_s, thpd_s])
    grad_q = sp.Matrix([energy.diff(s) for s in q])
    grad_qd = sp.Matrix([energy.diff(s) for s in qd])
    return sp.simplify((grad_q.T * qd + grad_qd.T * qdd)[0].subs(subs))


def test_energy_is_conserved_with_no_damping_and_no_slider():
    assert _power_along_solutions("stick", lossless=True) == 0


def test_energy_falls_at_the_rayleigh_rate_with_damping():
    """dE/dt = -2D: the dissipation function Eq. 13 is the only loss in the stick mode."""
    power = _power_along_solutions("stick", lossless=False)
    assert sp.simplify(power + P["c_a"] * xad_s**2 + P["c_GB"] * thpd_s**2) == 0


def test_modes_are_known():
    import pytest

    with pytest.raises(ValueError, match="mode must be one of"):
        lagrangian.equations("locked")
    assert dynamicsymbols("x_a") in lagrangian.COORDINATES


def test_slipping_damper_dissipates_its_yield_torque_times_rate():
    """In the slip mode the only extra loss is the slider's power slip_sign*T_y,p*thetad_p."""
    from mrptmd.derivation.gearbox import T_yp
    from mrptmd.derivation.symbols import slip_sign

    power = _power_along_solutions("slip", lossless=True)
    assert sp.simplify(power + slip_sign * T_yp * thpd_s) == 0


def test_rigid_coupling_is_the_pendulum_row_with_the_frame_pinned():
    """x_a = 0 as a constraint gives the finite-coupling model's theta_p row with x_a, xd_a, xdd_a = 0."""
    from mrptmd.derivation import gearbox
    from mrptmd.derivation.symbols import gearbox_torque, slip_sign

    mass, forcing = lagrangian.equations("slip")
    pinned = {sp.Symbol("x_a", real=True): 0, xad_s: 0}
    row = forcing[1].subs(slip_sign * gearbox.T_yp, gearbox_torque).subs(pinned)
    rigid_mass, rigid_forcing = lagrangian.rigid_equations("exact")
    assert sp.simplify(rigid_mass[0, 0] - mass[1, 1]) == 0
    assert sp.simplify(rigid_forcing[0, 0] - row) == 0


def test_rigid_paper_forcing_drops_only_the_cos_on_the_ground_term():
    theta = sp.Symbol("theta_p", real=True)
    _, exact = lagrangian.rigid_equations("exact")
    _, paper = lagrangian.rigid_equations("paper")
    difference = sp.simplify(paper[0, 0] - exact[0, 0])
    assert sp.simplify(difference - P["m_p"] * P["l_p"] * xg_ddot * (sp.cos(theta) - 1)) == 0

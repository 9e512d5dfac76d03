"""Linear matrices: the paper's small-angle rule, the symbolic Jacobian and finite differences agree."""

import numpy as np
import sympy as sp

from mrptmd.derivation import lagrangian, linearise
from mrptmd.generated import device_slip, device_stick
from mrptmd.validation.parameters import parameter_vector


def test_small_angle_rule_equals_jacobian_linearisation():
    for mode in lagrangian.MODES:
        res = lagrangian.residual(mode)
        if mode == "slip":
            from mrptmd.derivation.gearbox import T_yp
            from mrptmd.derivation.symbols import gearbox_torque, slip_sign

            res = res.subs(slip_sign * T_yp, gearbox_torque)
        small = linearise.small_angle(res)
        diff = (small - linearise.linear_residual(mode)).applyfunc(sp.simplify)
        assert diff == sp.zeros(2, 1), mode


def _finite_difference_state_space(module, u_rest, p, linear_inputs, h=1e-6):
    """A, B of xd = f(x, u) by central differences of the generated nonlinear M, F at rest."""

    def rhs(x, u):
        q, qd = x[:2], x[2:]
        qdd = np.linalg.solve(module.mass_matrix(q, p), module.forcing(q, qd, u, p)[:, 0])
        return np.concatenate([qd, qdd])

    x0 = np.zeros(4)
    a = np.column_stack([(rhs(x0 + h * e, u_rest) - rhs(x0 - h * e, u_rest)) / (2 * h) for e in np.eye(4)])
    b = np.column_stack([(rhs(x0, u_rest + h * e) - rhs(x0, u_rest - h * e)) / (2 * h) for e in linear_inputs])
    return a, b


def test_stick_state_space_equals_finite_difference_jacobian():
    p = parameter_vector({"k_a": 2.0e3, "c_a": 5.0})  # a soft frame keeps the Jacobian well scaled
    a, b = device_stick.linear_state_space(p)
    a_fd, b_fd = _finite_difference_state_space(device_stick, np.zeros(2), p, np.eye(2))
    np.testing.assert_allclose(a_fd, a, rtol=1e-6, atol=1e-6 * np.abs(a).max())
    np.testing.assert_allclose(b_fd, b, rtol=1e-6, atol=1e-6 * np.abs(b).max())


def test_slip_state_space_equals_finite_difference_jacobian():
    """Slip: the linear input T_GB is slip_sign*T_y,p(I); perturb it through slip_sign at fixed I."""
    from mrptmd.generated import mr_torque

    p = parameter_vector({"k_a": 2.0e3, "c_a": 5.0})
    current = 1.5
    t_yp = float(mr_torque.pendulum_yield_torque(current, p))
    a, b = device_slip.linear_state_space(p)
    u_rest = np.array([0.0, current, 0.0])
    # d/d(T_GB) = (1/T_y,p) d/d(slip_sign); d/d(xg_ddot) directly.
    a_fd, b_fd = _finite_difference_state_space(device_slip, u_rest, p, [np.eye(3)[0], np.eye(3)[2]])
    b_fd[:, 1] /= t_yp
    np.testing.assert_allclose(a_fd, a, rtol=1e-6, atol=1e-6 * np.abs(a).max())
    np.testing.assert_allclose(b_fd, b, rtol=1e-6, atol=1e-6 * np.abs(b).max())


def test_linear_limits_bracket_the_tuning_range():
    """Rigid frame: slip is the bare pendulum sqrt(g/l), stick adds k_p; both from the generated matrices."""
    p = parameter_vector()
    values = dict(zip(device_stick.PARAM_NAMES, p, strict=True))
    m, _, k, _ = device_slip.linear_second_order(p)
    eig = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(m, k)).real)) / (2 * np.pi)
    free = np.sqrt(values["g"] / values["l_p"]) / (2 * np.pi)
    # The frame coupling is stiff but finite: the pendulum mode sits within 0.5 % of the rigid-frame value.
    assert abs(eig[0] - free) / free < 5e-3
    m, _, k, _ = device_stick.linear_second_order(p)
    eig_stick = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(m, k)).real)) / (2 * np.pi)
    k_p = values["k_t"] * (values["N_R"] / values["N_S"]) ** 2
    locked = np.sqrt((k_p + values["m_p"] * values["g"] * values["l_p"]) / (values["m_p"] * values["l_p"] ** 2))
    assert abs(eig_stick[0] - locked / (2 * np.pi)) / (locked / (2 * np.pi)) < 5e-3

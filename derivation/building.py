"""The 5-storey shear building with the MR-PTMD on its top floor (Section 4.1), by Lagrange's method.

Coordinates q = (u_1, ..., u_5, theta_p): floor displacements relative to the ground (shaker table)
and the pendulum angle. The device frame m_a is fixed to floor 5 (x_a = u_5, Eq. 14-15); each floor
has mass m_f; storey k between floors k-1 and k (floor 0 = ground) has shear stiffness k_k and viscous
damping c_k. The gearbox torque T_GB on the pendulum is an input, as in ``forcing_with_torque`` of the
device model, so both stick and slip follow from the same equations.

    floor 5  [m_f + m_a] --- pendulum m_p, l_p, c_GB, T_GB
       |  k_5, c_5
    floor 4  [m_f]
       ...
    floor 1  [m_f]
       |  k_1, c_1
    ground   x_g(t)
"""

from __future__ import annotations

from functools import cache

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from .lagrangian import pythagorean
from .parameters import FLOORS
from .symbols import P, gearbox_torque, t, theta_p, x_g, xg_ddot

FLOOR_COORDINATES = tuple(dynamicsymbols(f"u_{k}") for k in range(1, FLOORS + 1))
COORDINATES = (*FLOOR_COORDINATES, theta_p)
M_F = sp.Symbol("m_f", positive=True)
K_STOREY = tuple(sp.Symbol(f"k_{k}", positive=True) for k in range(1, FLOORS + 1))
C_STOREY = tuple(sp.Symbol(f"c_{k}", nonnegative=True) for k in range(1, FLOORS + 1))
BUILDING_SYMBOLS = {"m_f": M_F, "h_f": sp.Symbol("h_f", positive=True)}
BUILDING_SYMBOLS.update({s.name: s for s in K_STOREY + C_STOREY})

Q_PLAIN = tuple(sp.Symbol(f"u_{k}", real=True) for k in range(1, FLOORS + 1)) + (sp.Symbol("theta_p", real=True),)
QD_PLAIN = tuple(sp.Symbol(f"ud_{k}", real=True) for k in range(1, FLOORS + 1)) + (sp.Symbol("thetad_p", real=True),)
QDD_PLAIN = tuple(sp.Symbol(f"udd_{k}", real=True) for k in range(1, FLOORS + 1)) + (sp.Symbol("thetadd_p", real=True),)


def _plain(expr):
    mapping = {}
    for q, qdp, qddp in zip(COORDINATES, QD_PLAIN, QDD_PLAIN, strict=True):
        mapping[sp.diff(q, t, 2)] = qddp
        mapping[sp.diff(q, t)] = qdp
    mapping[sp.diff(x_g, t, 2)] = xg_ddot
    out = expr.subs(mapping)
    return out.subs(dict(zip(COORDINATES, Q_PLAIN, strict=True)))


def energies():
    """(T, V, D) with absolute kinetic energy, storey springs and gravity, storey and gear-mesh damping."""
    xd_g = sp.diff(x_g, t)
    u = FLOOR_COORDINATES
    ud = [sp.diff(c, t) for c in u]
    thd = sp.diff(theta_p, t)
    top_speed = xd_g + ud[-1]
    kinetic = sum(M_F * (xd_g + v) ** 2 for v in ud) / 2 + P["m_a"] * top_speed**2 / 2
    bob_vx = top_speed + P["l_p"] * sp.cos(theta_p) * thd
    bob_vy = P["l_p"] * sp.sin(theta_p) * thd
    kinetic += P["m_p"] * (bob_vx**2 + bob_vy**2) / 2
    drifts = [u[0]] + [u[k] - u[k - 1] for k in range(1, FLOORS)]
    drift_rates = [ud[0]] + [ud[k] - ud[k - 1] for k in range(1, FLOORS)]
    potential = sum(k * d**2 for k, d in zip(K_STOREY, drifts, strict=True)) / 2
    potential += P["m_p"] * P["g"] * P["l_p"] * (1 - sp.cos(theta_p))
    dissipation = sum(c * r**2 for c, r in zip(C_STOREY, drift_rates, strict=True)) / 2 + P["c_GB"] * thd**2 / 2
    return kinetic, potential, dissipation


@cache
def equations() -> tuple[sp.Matrix, sp.Matrix]:
    """(M(q, p), F(q, qd, u, p)) with u = (xg_ddot, T_GB): M*qdd = F, by Euler-Lagrange (Eq. 10)."""
    kinetic, potential, dissipation = energies()
    lagrangian = kinetic - potential
    rows = []
    for k, q in enumerate(COORDINATES):
        qd = sp.diff(q, t)
        generalised = -gearbox_torque if k == FLOORS else 0
        rows.append(
            sp.diff(sp.diff(lagrangian, qd), t) - sp.diff(lagrangian, q) + sp.diff(dissipation, qd) - generalised
        )
    residual = sp.Matrix([pythagorean(_plain(r)) for r in rows])
    qdd = sp.Matrix(QDD_PLAIN)
    mass = residual.jacobian(qdd).applyfunc(sp.simplify)
    forcing = (mass * qdd - residual).applyfunc(lambda e: sp.simplify(sp.expand(e)))
    return mass, forcing


JOINT_FRICTION = sp.Symbol("F_j", nonnegative=True)  # Coulomb friction force of each storey's joints [N]
SLIP_SPEED = sp.Symbol("v_j", positive=True)  # drift rate over which the friction reverses [m/s]


def joint_friction_forces() -> sp.Matrix:
    """Generalised forces of a Coulomb friction F_j at every storey's bolted joints, regularised as
    F_j*tanh(drift rate/v_j), from their virtual work (the pendulum's row is 0).

    A friction of fixed strength is a damping that grows as the motion shrinks: it dissipates 4*F_j*X per cycle of
    drift amplitude X, an equivalent viscous ratio that falls as 1/X, so small motions are damped the most.
    """
    u, ud = Q_PLAIN[:FLOORS], QD_PLAIN[:FLOORS]
    drifts = [u[0]] + [u[k] - u[k - 1] for k in range(1, FLOORS)]
    drift_rates = [ud[0]] + [ud[k] - ud[k - 1] for k in range(1, FLOORS)]
    forces = [JOINT_FRICTION * sp.tanh(rate / SLIP_SPEED) for rate in drift_rates]
    rows = [-sum(f * sp.diff(d, q) for f, d in zip(forces, drifts, strict=True)) for q in Q_PLAIN]
    return sp.Matrix([sp.expand(r) for r in rows])


@cache
def linear_matrices() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """(M, C, K, G) about rest with u = (xg_ddot, T_GB); the gearbox spring is not included in K."""
    mass, forcing = equations()
    q, qd = sp.Matrix(Q_PLAIN), sp.Matrix(QD_PLAIN)
    u = sp.Matrix([xg_ddot, gearbox_torque])
    rest = {s: 0 for s in (*q, *qd, *u)}
    return (
        mass.subs(rest).applyfunc(sp.simplify),
        (-forcing.jacobian(qd)).subs(rest).applyfunc(sp.simplify),
        (-forcing.jacobian(q)).subs(rest).applyfunc(sp.simplify),
        forcing.jacobian(u).subs(rest).applyfunc(sp.simplify),
    )

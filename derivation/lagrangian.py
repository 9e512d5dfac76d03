r"""The MR-PTMD equations of motion by Lagrange's method (Section 3.1), for the stick and slip modes.

Schematic (front view, Figure 4a)::

        ground (shaker), absolute displacement x_g(t)
        ====================================================
           |  k_a, c_a (frame-to-floor coupling)
        +--+--------------------------------+
        |  frame, mass m_a, displacement     |  x_a: frame relative to the ground (+ right)
        |  x_a relative to the ground        |
        |        O  pivot (ring gear)        |  theta_p: pendulum angle from the downward
        |         \                          |  vertical, + counter-clockwise (mass moves +x)
        |          \ l_p                     |
        |           ( m_p )                  |  gearbox torque T_GB opposes +theta_p
        +------------------------------------+

Coordinates q = (x_a, theta_p). The pendulum mass sits at x_g + x_a + l_p*sin(theta_p) horizontally
and -l_p*cos(theta_p) vertically, so its absolute velocity contains the ground velocity. Forces:
k_a, c_a between ground and frame; c_GB between frame and pendulum (gear mesh, Eq. 13); the gearbox
element (see ``gearbox``): a spring k_p*(theta_p - theta_s)^2/2 in the potential while the damper
sticks, a constant torque -slip_sign*T_y,p(I) on the pendulum while it slips.

``lagranges_method(mode)`` uses ``sympy.physics.mechanics.LagrangesMethod`` on these absolute
kinematics; ``euler_lagrange`` is an independent Eq. 10 implementation, used to check it and to
reproduce the paper's relative-coordinate form (Eq. 11-13 with Q of Eq. 10), which writes the
pendulum's ground forcing as -m_p*l_p*xg_ddot where the absolute kinematics give
-m_p*l_p*xg_ddot*cos(theta_p). The two agree after linearisation (Eq. 18-19).

Every public function returns expressions in plain symbols (``symbols.plain``): the residual
``M(q,p)*qdd - F(q,qd,u,p)`` is zero on solutions.
"""

from __future__ import annotations

from functools import cache

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, Lagrangian, Particle, Point, ReferenceFrame

from . import gearbox
from .symbols import (
    P,
    gearbox_torque,
    plain,
    slip_sign,
    t,
    theta_p,
    theta_s_s,
    thp_s,
    thpdd_s,
    x_a,
    x_g,
    xadd_s,
)

MODES = ("stick", "slip")
COORDINATES = (x_a, theta_p)
QDD = sp.Matrix([xadd_s, thpdd_s])


def _check_mode(mode: str) -> None:
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")


def kinetic_energy_absolute():
    """T with absolute velocities (ground velocity included) [J]."""
    xd_g, xd_a, thd = sp.diff(x_g, t), sp.diff(x_a, t), sp.diff(theta_p, t)
    frame_speed = xd_g + xd_a
    bob_vx = frame_speed + P["l_p"] * sp.cos(theta_p) * thd
    bob_vy = P["l_p"] * sp.sin(theta_p) * thd
    return (P["m_a"] * frame_speed**2 + P["m_p"] * (bob_vx**2 + bob_vy**2)) / 2


def kinetic_energy_relative():
    """Eq. 11: T with velocities relative to the ground (the paper's form) [J]."""
    xd_a, thd = sp.diff(x_a, t), sp.diff(theta_p, t)
    m_a, m_p, l_p = P["m_a"], P["m_p"], P["l_p"]
    return (m_a + m_p) * xd_a**2 / 2 + m_p * l_p * xd_a * thd * sp.cos(theta_p) + m_p * l_p**2 * thd**2 / 2


def potential_energy(mode: str):
    """V (Eq. 12 without the Coulomb pseudo-potential): spring (stick only), gravity, coupling [J]."""
    _check_mode(mode)
    gravity = P["m_p"] * P["g"] * P["l_p"] * (1 - sp.cos(theta_p))
    coupling = P["k_a"] * x_a**2 / 2
    spring = P["k_t"] * gearbox.spring_angle_locked_carrier(theta_p, theta_s_s) ** 2 / 2
    return gravity + coupling + (spring if mode == "stick" else 0)


def rayleigh_dissipation():
    """Eq. 13: D = c_a*xd_a^2/2 + c_GB*thetad_p^2/2."""
    return P["c_a"] * sp.diff(x_a, t) ** 2 / 2 + P["c_GB"] * sp.diff(theta_p, t) ** 2 / 2


def slider_generalised_forces(mode: str) -> sp.Matrix:
    """Generalised force of the slipping damper on (x_a, theta_p): -slip_sign*T_y,p on theta_p."""
    _check_mode(mode)
    if mode == "stick":
        return sp.zeros(2, 1)
    return sp.Matrix([0, -gearbox.slip_torque(slip_sign)])


def euler_lagrange(kinetic, potential, dissipation, forces, coordinates=COORDINATES) -> sp.Matrix:
    """Eq. 10: d/dt(dL/dqd) - dL/dq + dD/dqd - Q for q = ``coordinates``, in plain symbols."""
    lagrangian = kinetic - potential
    rows = []
    for k, q in enumerate(coordinates):
        qd = sp.diff(q, t)
        rows.append(sp.diff(sp.diff(lagrangian, qd), t) - sp.diff(lagrangian, q) + sp.diff(dissipation, qd) - forces[k])
    return sp.Matrix([pythagorean(plain(r)) for r in rows])


def pythagorean(expr):
    """Expanded, with sin(theta_p)^2 written as 1 - cos(theta_p)^2: the one identity the absolute kinetic
    energy needs (the bob's speed squared), at a fraction of the cost of a general ``trigsimp``."""
    return sp.expand(sp.expand(expr).subs(sp.sin(thp_s) ** 2, 1 - sp.cos(thp_s) ** 2))


@cache
def residual(mode: str) -> sp.Matrix:
    """Our equations of motion as a residual, by independent Euler-Lagrange on absolute kinematics."""
    _check_mode(mode)
    return euler_lagrange(
        kinetic_energy_absolute(),
        potential_energy(mode),
        rayleigh_dissipation(),
        slider_generalised_forces(mode),
    )


def paper_form_residual(mode: str) -> sp.Matrix:
    """Eq. 10 evaluated the paper's way: relative T (Eq. 11) and Q_1, Q_2 as Section 3.1 states them."""
    _check_mode(mode)
    q_forces = sp.Matrix([-sp.diff(x_g, t, 2) * (P["m_a"] + P["m_p"]), -sp.diff(x_g, t, 2) * P["m_p"] * P["l_p"]])
    return euler_lagrange(
        kinetic_energy_relative(),
        potential_energy(mode),
        rayleigh_dissipation(),
        q_forces + slider_generalised_forces(mode),
    )


def implicit_form(res: sp.Matrix, qdd: sp.Matrix = QDD) -> tuple[sp.Matrix, sp.Matrix]:
    """Split a residual that is linear in the accelerations into M and F with res = M*qdd - F."""
    mass = res.jacobian(qdd)
    forcing = (mass * qdd - res).applyfunc(sp.expand)
    return mass.applyfunc(sp.simplify), forcing.applyfunc(sp.simplify)


@cache
def equations(mode: str) -> tuple[sp.Matrix, sp.Matrix]:
    """(M(q, p), F(q, qd, u, p)) of our model for ``mode``, with M*qdd = F."""
    return implicit_form(residual(mode))


@cache
def lagranges_method(mode: str) -> tuple[sp.Matrix, sp.Matrix]:
    """(M, F) from ``sympy.physics.mechanics.LagrangesMethod`` on the same system, in plain symbols."""
    _check_mode(mode)
    ground = ReferenceFrame("N")
    pendulum_frame = ground.orientnew("B", "Axis", (theta_p, ground.z))
    origin = Point("O")
    origin.set_vel(ground, 0)
    frame_point = origin.locatenew("A", (x_g + x_a) * ground.x)
    frame_point.set_vel(ground, frame_point.pos_from(origin).dt(ground))
    bob_point = frame_point.locatenew("C", -P["l_p"] * pendulum_frame.y)
    bob_point.set_vel(ground, bob_point.pos_from(origin).dt(ground))
    frame_particle = Particle("frame", frame_point, P["m_a"])
    bob_particle = Particle("pendulum", bob_point, P["m_p"])
    lagrangian = Lagrangian(ground, frame_particle, bob_particle) - potential_energy(mode)
    loads = [
        (frame_point, -P["c_a"] * sp.diff(x_a, t) * ground.x),
        (pendulum_frame, -P["c_GB"] * sp.diff(theta_p, t) * ground.z),
    ]
    if mode == "slip":
        loads.append((pendulum_frame, -gearbox.slip_torque(slip_sign) * ground.z))
    method = LagrangesMethod(lagrangian, list(COORDINATES), forcelist=loads, frame=ground)
    method.form_lagranges_equations()
    mass = plain(method.mass_matrix).applyfunc(sp.simplify)
    forcing = plain(method.forcing).applyfunc(lambda e: sp.simplify(sp.expand(e)))
    return mass, forcing


def total_energy_relative(mode: str = "stick"):
    """E = T + V in the frame moving with the ground (the conserved quantity when xg_ddot = 0, D = 0)."""
    return plain(kinetic_energy_relative() + potential_energy(mode))


RIGID_QDD = sp.Matrix([thpdd_s])
GROUND_FORCINGS = ("exact", "paper")


@cache
def rigid_equations(ground_forcing: str = "exact") -> tuple[sp.Matrix, sp.Matrix]:
    """(M, F), 1x1, of the pendulum alone when the frame moves with the ground: M*thetadd_p = F.

    The coupling k_a, c_a that the paper makes "arbitrarily high" (Section 3.2) becomes the holonomic
    constraint x_a = 0; its 71 Hz frame mode, which only bounds the step, is gone. The gearbox torque
    is an input (u = (xg_ddot, T_GB)), so stick and slip follow from one equation. ``ground_forcing``
    "paper" uses the paper's Q_2 = -xg_ddot*m_p*l_p with the relative kinetic energy (Eq. 11, 15).
    """
    if ground_forcing not in GROUND_FORCINGS:
        raise ValueError(f"ground_forcing must be one of {GROUND_FORCINGS}, got {ground_forcing!r}")
    pinned = {x_a: 0}
    if ground_forcing == "exact":
        kinetic, forces = kinetic_energy_absolute(), [-gearbox_torque]
    else:
        kinetic, forces = kinetic_energy_relative(), [-sp.diff(x_g, t, 2) * P["m_p"] * P["l_p"] - gearbox_torque]
    res = euler_lagrange(
        kinetic.subs(pinned).doit(),
        potential_energy("slip").subs(pinned),
        rayleigh_dissipation().subs(pinned).doit(),
        forces,
        coordinates=(theta_p,),
    )
    return implicit_form(res, RIGID_QDD)

"""The planetary gearbox from first principles, and the damper-spring element it makes (Section 2.3).

Ports: ring gear = pendulum (theta_p), sun gear = torsional spring (theta_k), carrier = MR damper
(theta_MR). Angles and torques are positive about the same axis.

Kinematics (Willis). Pitch radii are proportional to tooth counts (common module), the planet
radius is (r_R - r_S)/2 and the carrier arm r_S + r_P. Rolling without slip at the two meshes,

    sun-planet:   r_S*w_s = r_C*w_c - r_P*w_p
    planet-ring:  r_R*w_r = r_C*w_c + r_P*w_p

eliminate the planet spin w_p and give N_S*w_s + N_R*w_r = (N_R + N_S)*w_c, which divided by N_R
and integrated is Eq. 6.

Torque balance. With massless gears and an ideal mesh, the torques applied to the three shafts do no
net virtual work on every admissible motion: tau_r*d_r + tau_s*d_s + tau_c*d_c = 0. Eliminating d_c
through the Willis relation leaves

    tau_r = -tau_c*N_R/(N_R + N_S),    tau_s = -tau_c*N_S/(N_R + N_S),

so tau_s*N_R/N_S = tau_r = -tau_c*N_R/(N_R+N_S): Eq. 7 in magnitude; the paper's T_MR is the
damper's reaction, opposite in sign to the carrier torque tau_c of this common convention.

The element seen by the pendulum. Write theta_s = theta_MR*(N_R+N_S)/N_R, the damper angle referred
to the pendulum. Then the spring angle is theta_k = -(N_R/N_S)*(theta_p - theta_s), the spring energy
k_p*(theta_p - theta_s)**2/2 with k_p = k_t*(N_R/N_S)**2, and the damper's Coulomb torque does the
virtual work -T_y,p*sgn(d theta_s)*d theta_s with T_y,p = T_MR,y*N_R/(N_R+N_S). The gearbox is a
spring k_p in series with a Coulomb slider of strength T_y,p (a Jenkin element):

    stick:  theta_s constant,               T_GB = k_p*(theta_p - theta_s),  |T_GB| <= T_y,p
    slip:   d theta_s/dt = d theta_p/dt,     T_GB = T_y,p*sgn(d theta_p/dt)

Mapping to the paper's bookkeeping: Eq. 8 and 16 are the stick state with theta_s = theta_p,max -
theta_p,y, i.e. theta_p,y is the signed elastic yield deflection T_y,p/k_p of the last slip and
theta_p,max the angle where that slip ended. Eq. 9 is the slip state with the spring held; its
theta_p,y-old only sets the datum of the damper angle and drops out of the dynamics. Eq. 17 is the slip
torque.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from . import mr_torque
from .symbols import P, current

# Angles and speeds of the three ports and the planet.
theta_r, theta_sun, theta_c = sp.symbols("theta_r theta_sun theta_c", real=True)
w_r, w_s, w_c, w_p = sp.symbols("omega_r omega_s omega_c omega_p", real=True)
tau_r, tau_s, tau_c = sp.symbols("tau_r tau_s tau_c", real=True)


@cache  # asked for by every spring and damper angle; the elimination is the same each time
def willis_relation() -> sp.Expr:
    """Kinematic constraint among ring, sun and carrier angles (expression equal to zero).

    Derived by eliminating the planet spin from the two rolling conditions; normalised like Eq. 6
    (unit coefficient on the ring angle).
    """
    n_s, n_r = P["N_S"], P["N_R"]
    module = sp.Symbol("m_gear", positive=True)
    r_s, r_r = module * n_s / 2, module * n_r / 2
    r_p = (r_r - r_s) / 2
    r_carrier = r_s + r_p
    sun_mesh = sp.Eq(r_s * w_s, r_carrier * w_c - r_p * w_p)
    ring_mesh = sp.Eq(r_r * w_r, r_carrier * w_c + r_p * w_p)
    planet_spin = sp.solve(sun_mesh, w_p)[0]
    speed_constraint = ring_mesh.lhs - ring_mesh.rhs.subs(w_p, planet_spin)
    # The constraint is linear and homogeneous in the speeds, so it integrates to the same in angles.
    angles = sp.expand(speed_constraint.subs({w_r: theta_r, w_s: theta_sun, w_c: theta_c}))
    ring_coeff = angles.coeff(theta_r)
    return sum(sp.factor(angles.coeff(th) / ring_coeff) * th for th in (theta_r, theta_sun, theta_c))


@cache
def torque_balance() -> dict[sp.Symbol, sp.Expr]:
    """Ring and sun torques in terms of the carrier torque from virtual work (massless, ideal mesh)."""
    constraint = willis_relation()
    carrier_angle = sp.solve(constraint, theta_c)[0]
    d_r, d_s = sp.symbols("delta_r delta_s", real=True)
    d_c = carrier_angle.subs({theta_r: d_r, theta_sun: d_s})
    work = sp.expand(tau_r * d_r + tau_s * d_s + tau_c * d_c)
    return sp.solve([work.coeff(d_r), work.coeff(d_s)], [tau_r, tau_s], dict=True)[0]


def spring_angle_locked_carrier(theta_p, theta_s) -> sp.Expr:
    """theta_k when the carrier sits at the pendulum-referred angle theta_s (stick)."""
    carrier = theta_s * P["N_R"] / (P["N_R"] + P["N_S"])
    return sp.solve(willis_relation().subs({theta_r: theta_p, theta_c: carrier}), theta_sun)[0]


def damper_angle_held_spring(theta_p, theta_k) -> sp.Expr:
    """theta_MR when the sun (spring) is held at theta_k (slip): Eq. 9 up to its datum."""
    return sp.solve(willis_relation().subs({theta_r: theta_p, theta_sun: theta_k}), theta_c)[0]


def pendulum_stiffness() -> sp.Expr:
    """k_p = d^2/d theta_p^2 of the spring energy with the carrier locked [N*m/rad]."""
    th, ths = sp.symbols("th ths", real=True)
    energy = P["k_t"] * spring_angle_locked_carrier(th, ths) ** 2 / 2
    return sp.factor(sp.diff(energy, th, 2))


def pendulum_yield_torque(i=current) -> sp.Expr:
    """T_y,p: the damper yield torque referred to the ring (pendulum) through the torque balance."""
    ring_per_carrier = torque_balance()[tau_r] / tau_c
    return -ring_per_carrier * mr_torque.yield_torque(i)


def stick_torque(theta_p, theta_s) -> sp.Expr:
    """Gearbox torque on the pendulum while the damper sticks: k_p*(theta_p - theta_s)."""
    return pendulum_stiffness() * (theta_p - theta_s)


# Placeholder for T_y,p(I) in the equations of motion: keeps the degree-12 polynomial of Eq. 1-5 out
# of the simplification; code generation substitutes ``pendulum_yield_torque(I)`` for it.
T_yp = sp.Symbol("T_yp", nonnegative=True)


def slip_torque(sign) -> sp.Expr:
    """Gearbox torque on the pendulum while the damper slips in direction ``sign`` (+1/-1)."""
    return sign * T_yp

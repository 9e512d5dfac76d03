"""Candidate device laws for the model-form study, derived from the same gearbox as the published element.

The published element (``gearbox``) is a spring k_p in series with a Coulomb slider of strength T_y,p(I). The
candidates change one thing each:

- **Torque scale**: T_y,p(I) -> kappa*T_y,p(I) + T_0. No torque curve of the damper is published; Eq. 5 is an
  estimate from the field and the fluid's yield stress, and the real damper may deliver a fraction of it
  (kappa) above a current-independent residual (T_0: seal and bearing friction).
- **Pre-yield compliance**: the MR fluid below yield is a solid of finite stiffness k_c at the carrier (and the
  gear train's backlash and shaft twist add to it). With the carrier held by a spring k_c to the slider, the
  energy k_t*theta_k^2/2 + k_c*(theta_c - theta_c,slider)^2/2 is minimised over the carrier angle for each
  pendulum angle (massless gears); its second derivative in theta_p is the element's stick stiffness,
  k_p*k_c,p/(k_p + k_c,p) with k_c,p = k_c*(N_R/(N_R + N_S))^2. The slider still yields at T_y,p.
- **Smooth hysteresis (Bouc-Wen)**: the slider replaced by a Bouc-Wen element in the normalised torque
  z = T/T_y,p, with beta = gamma = 1/2 so that unloading is elastic as in the Jenkin element: along the
  elastic deflection u = k_p*theta/T_y,p, dz/du = 1 - |z|^n while loading (z*du > 0), 1 while unloading. As
  n -> infinity it is the published element; smaller n rounds the corner (yield is approached, not reached).
- **Gear backlash**: a play of total width 2b between the pendulum (ring) and the element, referred to the
  pendulum. The gear side is massless, so inside the play it carries no torque and the spring relaxes; the
  play's position delta minimises the spring's energy k_p*(e - delta)^2/2 over |delta| <= b (e = theta_p -
  theta_s, the element's deflection with the play): the element torque is k_p*(e - clip(e, -b, b)), a dead zone.
  Three modes follow: free (|e| <= b, no torque), engaged-stick (torque k_p*(e -+ b), below yield) and
  engaged-slip (the slider moves so that the torque stays at T_y,p). At b = 0 it is the published element.
- **Rate-dependent pre-yield (Maxwell)**: below yield the MR fluid creeps: a dashpot c(I) = c_a + c_b*I
  (linear in current, as the series dashpot c_0 = c_0a + c_0b*u of Spencer et al. 1997) in parallel with the
  slider, so c(I)*d(theta_s)/dt = T while |T| < T_y,p. Slow, small swings creep (the element is soft), fast
  ones lock. The creep rate is lambda = k_p/c(I) [1/s]; with the pendulum held over a step of length h the
  slider relaxes exactly, theta_s(h) = theta_s + dz(e)*(1 - exp(-lambda*h)).
"""

from __future__ import annotations

import sympy as sp

from . import gearbox
from .symbols import P, current

kappa, torque_offset = sp.symbols("kappa T_0", nonnegative=True)
carrier_stiffness = sp.Symbol("k_c", positive=True)
bouc_wen_exponent = sp.Symbol("n_BW", positive=True)
normalised_torque = sp.Symbol("z", real=True)
gap = sp.Symbol("b", nonnegative=True)
creep_damping, creep_damping_per_amp = sp.symbols("c_a c_b", positive=True)
deflection = sp.Symbol("e", real=True)  # theta_p - theta_s, the element's deflection with the play [rad]
element_stiffness = sp.Symbol("k_e", positive=True)  # the element's stick stiffness at the pendulum [N*m/rad]
creep_rate_symbol, duration = sp.symbols("lambda_c h_s", nonnegative=True)

FORM_PARAM_NAMES = ("kappa", "T_0", "k_c", "n_BW", "b", "c_a", "c_b")
FORM_SYMBOLS = (kappa, torque_offset, carrier_stiffness, bouc_wen_exponent, gap, creep_damping, creep_damping_per_amp)


def scaled_yield_torque() -> sp.Expr:
    """kappa*T_y,p(I) + T_0 [N*m]."""
    return kappa * gearbox.pendulum_yield_torque(current) + torque_offset


def compliant_stiffness() -> sp.Expr:
    """Stick stiffness seen by the pendulum with a carrier spring k_c to the slider [N*m/rad].

    Carrier at theta_c, slider (the fluid's yielded position) at 0: the sun angle follows from Willis, the energy
    is minimised over theta_c, and the curvature in the pendulum angle is the element's stiffness.
    """
    th_p, th_c = sp.symbols("th_p th_c", real=True)
    sun = sp.solve(gearbox.willis_relation().subs({gearbox.theta_r: th_p, gearbox.theta_c: th_c}), gearbox.theta_sun)[0]
    energy = P["k_t"] * sun**2 / 2 + carrier_stiffness * th_c**2 / 2
    carrier_at_rest = sp.solve(sp.diff(energy, th_c), th_c)[0]
    return sp.factor(sp.diff(energy.subs(th_c, carrier_at_rest), th_p, 2))


def carrier_stiffness_referred() -> sp.Expr:
    """k_c,p: the carrier spring seen by the pendulum (the limit of ``compliant_stiffness`` without the spring)."""
    return sp.factor(sp.limit(compliant_stiffness(), P["k_t"], sp.oo))


def bouc_wen_loading_rate() -> sp.Expr:
    """dz/du while loading (z*du > 0): 1 - |z|^n."""
    return 1 - sp.Abs(normalised_torque) ** bouc_wen_exponent


def play_position() -> sp.Expr:
    """delta: where the play sits for a deflection e, the spring's energy minimised over |delta| <= b.

    The energy is convex in delta, so the constrained minimiser is the unconstrained one projected on [-b, b].
    """
    delta = sp.Symbol("delta", real=True)
    energy = element_stiffness * (deflection - delta) ** 2 / 2
    free_minimum = sp.solve(sp.diff(energy, delta), delta)[0]
    return sp.Min(sp.Max(free_minimum, -gap), gap)


def engaged_deflection() -> sp.Expr:
    """dz(e) = e - delta: the spring's share of the deflection (zero in the play), the dead zone of width 2b."""
    return deflection - play_position()


def backlash_torque() -> sp.Expr:
    """The element torque below yield with the play: k_e*dz(e) [N*m] (the slider caps it at T_y,p)."""
    return element_stiffness * engaged_deflection()


def slider_at_yield(theta_p, t_y) -> sp.Expr:
    """theta_s when the engaged element is at yield in the direction of e: k_e*(|e| - b) = T_y,p solved for theta_s."""
    theta_s = sp.Symbol("theta_s", real=True)
    s = sp.Symbol("s", real=True)  # sign of the deflection, +1 or -1
    e = theta_p - theta_s
    solution = sp.solve(sp.Eq(element_stiffness * (s * e - gap), t_y), theta_s)[0]
    # s = +-1, so 1/s = s: the printed form then has no division by a sign that is 0 where the branch is unused.
    return sp.collect(sp.expand(solution.subs(1 / s, s)), s)


def creep_rate() -> sp.Expr:
    """lambda = k_e/c(I) [1/s]: the pre-yield relaxation rate with c(I) = c_a + c_b*I."""
    return element_stiffness / (creep_damping + creep_damping_per_amp * current)


def crept_slider() -> sp.Expr:
    """theta_s after a step of length h with the pendulum held: c*d(theta_s)/dt = k_e*dz(theta_p - theta_s) solved.

    In the engaged region dz = e -+ b, so e relaxes to +-b exponentially at the rate lambda; in the play dz = 0 and the
    slider rests. Both are theta_s + dz(e0)*(1 - exp(-lambda*h)), which is what the ODE gives (checked in the tests).
    """
    t = sp.Symbol("t", nonnegative=True)
    theta_p, theta_s0 = sp.symbols("theta_p theta_s0", real=True)
    slider = sp.Function("theta_s")
    engaged_side = sp.Symbol("b_side", real=True)  # +b or -b: the side the play sits on while engaged
    ode = sp.Eq(slider(t).diff(t), creep_rate_symbol * (theta_p - slider(t) - engaged_side))
    solved = sp.dsolve(ode, slider(t), ics={slider(0): theta_s0}).rhs
    # The engaged solution moves theta_s by (e0 - b_side)*(1 - exp(-lambda*t)); e0 - b_side is dz(e0) when engaged.
    shift = sp.simplify(solved - theta_s0).subs(t, duration)
    dz = sp.Symbol("dz", real=True)
    shift = sp.simplify(shift.subs(engaged_side, theta_p - theta_s0 - dz))
    return theta_s0 + shift.subs({theta_p: deflection + theta_s0})

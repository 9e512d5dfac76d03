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
"""

from __future__ import annotations

import sympy as sp

from . import gearbox
from .symbols import P, current

kappa, torque_offset = sp.symbols("kappa T_0", nonnegative=True)
carrier_stiffness = sp.Symbol("k_c", positive=True)
bouc_wen_exponent = sp.Symbol("n_BW", positive=True)
normalised_torque = sp.Symbol("z", real=True)

FORM_PARAM_NAMES = ("kappa", "T_0", "k_c", "n_BW")
FORM_SYMBOLS = (kappa, torque_offset, carrier_stiffness, bouc_wen_exponent)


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

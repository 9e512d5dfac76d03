"""The element's hysteretic update after each integration step, for every device law (CasADi expressions).

Both steppers (device core, building) integrate the mechanics with the slider angle theta_s held over a step
and then update theta_s from the pendulum's move. Jenkin: the return map (clip the trial torque to the yield
torque). Bouc-Wen: the normalised torque z = k*(theta - theta_s)/T_y is carried along the elastic increment
du = k*(theta_new - theta_old)/T_y by ``SUBSTEPS`` RK4 steps of dz/du (1 - |z|^n while loading, 1 while
unloading; ``generated.device_forms``), kept within [-1, 1], and theta_s follows from z. For a large n the law is
stiff in u near yield; the stages are held to |z| <= 1, so the update stays within [z, z + du] and tends to the
Jenkin return map as n grows (within 1e-6 of its transmissibility at n = 200, tested); beyond n = 200 the device
form runs the Jenkin map itself (``device_forms.JENKIN_EXPONENT``).

The Jenkin law carries the gear play and the Maxwell creep of ``derivation.device_forms``: the torque is
k*dz(theta - theta_s) with the dead zone dz of half-width b, and after each step the slider first creeps (exactly,
the pendulum held at its new angle, at the rate lambda for the step's length) and then the return map caps the
engaged torque at T_y. Both are exact no-ops at b = 0 and lambda = 0 (dz(e) = e - 0 and dz - dz*exp(0) = 0 in
floating point), so the published element runs through the same code bit for bit (tested).
"""

from __future__ import annotations

import casadi as ca

from mrptmd.base.errors import InputError
from mrptmd.generated import device_forms

SUBSTEPS = 8


def _bouc_wen_rate(z, du, n):
    # A stage that overshoots |z| = 1 sees the rate of |z| = 1 (zero while loading), so every stage's rate lies
    # in [0, 1] and the step can neither run away nor oscillate about the yield surface for a large n.
    z = ca.fmin(ca.fmax(z, -1), 1)
    loading = device_forms.bouc_wen_loading_rate_casadi(z, ca.vertcat(1, 0, 1, n))
    return ca.if_else(z * du > 0, loading, 1)


def element_torque(theta, theta_s, k, t_y, gap):
    """The Jenkin element's torque on the pendulum with the gear play: k*dz(theta - theta_s), capped at T_y."""
    return ca.fmin(ca.fmax(k * device_forms.engaged_deflection_casadi(theta - theta_s, gap), -t_y), t_y)


def slider_after_step(law: str, theta_old, theta_new, theta_s, k, t_y, n, gap=0.0, creep_rate=0.0, duration=0.0):
    """theta_s at the end of a step of ``duration`` [s] in which the pendulum moved from theta_old to theta_new."""
    if law == "jenkin":
        dz = device_forms.engaged_deflection_casadi(theta_new - theta_s, gap)
        theta_s = device_forms.crept_slider_casadi(theta_s, dz, creep_rate, duration)
        trial = k * device_forms.engaged_deflection_casadi(theta_new - theta_s, gap)
        at_yield = device_forms.slider_at_yield_casadi(theta_new, ca.sign(trial), t_y, k, gap)
        return ca.if_else(ca.fabs(trial) > t_y, at_yield, theta_s)
    if law != "bouc_wen":
        raise InputError(f"law = {law!r}: use 'jenkin' or 'bouc_wen'")
    z = ca.fmin(ca.fmax(k * (theta_old - theta_s) / t_y, -1), 1)
    du = k * (theta_new - theta_old) / t_y / SUBSTEPS
    for _ in range(SUBSTEPS):
        k1 = _bouc_wen_rate(z, du, n)
        k2 = _bouc_wen_rate(z + du / 2 * k1, du, n)
        k3 = _bouc_wen_rate(z + du / 2 * k2, du, n)
        k4 = _bouc_wen_rate(z + du * k3, du, n)
        z = ca.fmin(ca.fmax(z + du / 6 * (k1 + 2 * k2 + 2 * k3 + k4), -1), 1)
    return theta_new - z * t_y / k

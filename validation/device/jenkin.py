"""The Jenkin element (a spring k_p in series with a Coulomb slider of strength T_y,p) under a harmonic swing.

Describing function, for theta = A*cos(wt) with A > theta_y = T_y,p/k_p, a = theta_y/A and cos(phi) = 1 - 2a:

    k_eq(A) = (k_p/pi)*(phi - sin(2*phi)/2)          (in-phase part of the first harmonic)
    c_eq(A, w) = 4*T_y,p*(A - theta_y)/(pi*w*A**2)   (same energy per cycle as the hysteresis loop)

and k_eq = k_p, c_eq = 0 for A <= theta_y (stuck). Free of python-control, so that the compiled core
does not pay its import.
"""

from __future__ import annotations

import numpy as np


def describing_function(amplitude, k_p: float, t_y: float, omega) -> tuple[np.ndarray, np.ndarray]:
    """(k_eq, c_eq) of the Jenkin element at pendulum amplitude ``amplitude`` [rad] and ``omega`` [rad/s]."""
    amplitude = np.asarray(amplitude, dtype=float)
    theta_y = t_y / k_p
    yielding = amplitude > theta_y
    a = np.where(yielding, theta_y / np.where(yielding, amplitude, 1.0), 1.0)
    phi = np.arccos(np.clip(1 - 2 * a, -1.0, 1.0))
    k_eq = np.where(yielding, k_p / np.pi * (phi - np.sin(2 * phi) / 2), k_p)
    safe = np.where(yielding, amplitude, 1.0)
    c_eq = np.where(yielding, 4 * t_y * (amplitude - theta_y) / (np.pi * omega * safe**2), 0.0)
    return k_eq, c_eq


def slider_angle(theta, theta_dot, amplitude, theta_y):
    """Slider angle of a Jenkin element (yield angle theta_y) at a point (theta, theta_dot) of a harmonic
    swing of ``amplitude``: stuck at the last turning point's offset, or trailing theta by theta_y."""
    falling = theta_dot < 0
    turning = np.where(falling, amplitude, -amplitude)
    stuck = np.abs(theta - turning) < 2 * theta_y
    offset = np.where(falling, 1.0, -1.0) * theta_y
    slider = np.where(stuck, turning - offset, theta + offset)
    return np.where(amplitude > theta_y, slider, 0.0)

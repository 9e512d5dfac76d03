"""Eq. 24, the paper's current-frequency law I(f) = a3 f^3 + a2 f^2 + a1 f + a0 (Section 3.3), once.

The coefficients are read from ``data/published_device.csv`` (rows ``eq24_a3`` .. ``eq24_a0``, "Eq. 24 as
printed"); nothing else writes them. ``current`` evaluates the cubic, ``frequency`` reads it backwards. The
published cubic is increasing for every f (its derivative 3 a3 f^2 + 2 a2 f + a1 has no real root), so every
current has exactly one frequency; ``frequency`` refuses coefficients for which that is not so. The saturation
(0 A below 2.3 Hz, 3 A above 4.6 Hz) belongs to the controller that uses the law, not to the cubic.
"""

from __future__ import annotations

import numpy as np

from mrptmd.validation.published.registry import load_published

POWERS = (3, 2, 1, 0)
SATURATION_HZ = (2.3, 4.6)
"""Section 3.3: 'an output of 0 A when f < 2.3 Hz and 3 A when f > 4.6 Hz' [Hz]: where the controller saturates."""
COEFFICIENTS: dict[int, float] = {k: load_published()[f"eq24_a{k}"].value for k in POWERS}
"""The published coefficients by power [A/Hz^k]."""


def current(frequency_hz):
    """Eq. 24 at ``frequency_hz`` [Hz] (a number or an array), unclipped [A]."""
    a3, a2, a1, a0 = (COEFFICIENTS[k] for k in POWERS)
    return a3 * frequency_hz**3 + a2 * frequency_hz**2 + a1 * frequency_hz + a0


def frequency(current_a: float) -> float:
    """The frequency [Hz] at which Eq. 24 gives ``current_a`` [A]: the cubic's one real root."""
    a3, a2, a1, a0 = (COEFFICIENTS[k] for k in POWERS)
    real = [r.real for r in np.roots([a3, a2, a1, a0 - current_a]) if abs(r.imag) < 1e-9]
    if len(real) != 1:
        raise ValueError(f"Eq. 24 gives {current_a} A at {len(real)} frequencies: the cubic is not increasing")
    return float(real[0])

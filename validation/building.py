"""The scale building's unknown storey stiffness and damping, identified from what the paper says.

The paper gives floor masses (5.0 kg) and spacing (180 mm) but no storey stiffness or damping. It says
the TMD at 1.8 A matches the 5th-floor (first-mode) resonance, and Eq. 24 maps 1.8 A to a TMD frequency.
So the uniform storey stiffness k_s is chosen to put the first mode of the building, with the device
held rigid on floor 5, at that frequency; the storey dampers are stiffness-proportional,
c_s = 2*zeta_1*k_s/omega_1, with an assumed zeta_1 = 2 % (a typical value for a bolted steel model).
"""

from __future__ import annotations

import numpy as np
from mrptmd.generated import building as generated_building
from mrptmd.generated import parameters as table

from .parameters import parameter_vector

EQ24 = (0.4855, -4.7813, 16.076, -17.376)  # Eq. 24, highest power first; also in data/published_device.csv
DESIGN_CURRENT_A = 1.8  # Section 4.2: passive-on, tuned to the 5th-floor resonance
ASSUMED_ZETA_1 = 0.02
_BUILDING_NAMES = tuple(r["name"] for r in table.BUILDING_PARAMETER_TABLE)


def eq24_frequency(current_a: float) -> float:
    """The frequency (Hz, within 2.3-4.7 Hz) at which Eq. 24 gives ``current_a``."""
    a3, a2, a1, a0 = EQ24
    roots = np.roots([a3, a2, a1, a0 - current_a])
    real = [r.real for r in roots if abs(r.imag) < 1e-9 and 2.0 <= r.real <= 5.0]
    if not real:
        raise ValueError(f"Eq. 24 does not reach {current_a} A between 2 and 5 Hz")
    return float(min(real))


def building_vector(k_s: float, c_s: float, device_overrides=None, m_f=None, h_f=None) -> np.ndarray:
    """The building parameter vector (BUILDING_PARAM_NAMES order) from the device vector and k_s, c_s."""
    nominal = {r["name"]: r["value"] for r in table.BUILDING_PARAMETER_TABLE}
    extra = {"m_f": m_f or nominal["m_f"], "h_f": h_f or nominal["h_f"], "k_s": k_s, "c_s": c_s}
    for name, value in extra.items():
        if not (np.isfinite(value) and value >= 0 and (value > 0 or name == "c_s")):
            raise ValueError(f"{name} = {value!r}: must be finite and positive")
    return np.concatenate([parameter_vector(device_overrides), [extra[n] for n in _BUILDING_NAMES]])


def rigid_device_matrices(p_building) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M, C, K, g) of the floors alone with the pendulum held at theta_p = 0 (the 'no TMD' building)."""
    m, c, k, g = generated_building.linear_second_order(p_building)
    return m[:5, :5], c[:5, :5], k[:5, :5], g[:5, 0]


def modal_frequencies_hz(p_building) -> np.ndarray:
    m, _, k, _ = rigid_device_matrices(p_building)
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(m, k)).real)) / (2 * np.pi)


def identify(target_hz: float | None = None, zeta_1: float = ASSUMED_ZETA_1, device_overrides=None) -> dict:
    """k_s, c_s that put the rigid-device first mode at ``target_hz`` (default Eq. 24 at 1.8 A)."""
    target = target_hz or eq24_frequency(DESIGN_CURRENT_A)
    unit = modal_frequencies_hz(building_vector(1.0, 0.0, device_overrides))[0]  # f_1 scales with sqrt(k_s)
    k_s = (target / unit) ** 2
    c_s = 2 * zeta_1 * k_s / (2 * np.pi * target)
    return {"k_s": k_s, "c_s": c_s, "f_1_hz": target, "zeta_1": zeta_1}

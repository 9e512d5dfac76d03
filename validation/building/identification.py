"""The scale building's unknown storey stiffness and damping, identified from what the paper says.

The paper gives floor masses (5.0 kg) and spacing (180 mm) but no storey stiffness or damping. It says
the TMD at 1.8 A matches the 5th-floor (first-mode) resonance, and Eq. 24 maps 1.8 A to a TMD frequency.
So the storey stiffnesses k_1..k_5 = k_ref*(r_1, 1, 1, 1, 1) are scaled to put the first mode of the
building, with the device held rigid on floor 5, at that frequency (r_1 = 1: uniform, the nominal
building); the storey dampers are stiffness-proportional, c_k = 2*zeta_1*k_k/omega_1, with an assumed
zeta_1 = 2 % (a typical value for a bolted steel model).
"""

from __future__ import annotations

import numpy as np

from mrptmd.errors import InputError
from mrptmd.generated import building as generated_building
from mrptmd.generated import parameters as table
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.published import eq24

DESIGN_CURRENT_A = 1.8  # Section 4.2: passive-on, tuned to the 5th-floor resonance
ASSUMED_ZETA_1 = 0.02
FLOORS = table.FLOORS
_BUILDING_NAMES = tuple(r["name"] for r in table.BUILDING_PARAMETER_TABLE)


def _per_storey(name, value, allow_zero):
    values = np.broadcast_to(np.asarray(value, dtype=float), (FLOORS,))
    ok = np.isfinite(values) & ((values >= 0) if allow_zero else (values > 0))
    if not ok.all():
        raise InputError(
            f"{name} = {value!r}: each storey's value must be finite and {'>= 0' if allow_zero else '> 0'}"
        )
    return values


def building_vector(stiffness, damping, device_overrides=None, m_f=None, h_f=None) -> np.ndarray:
    """The building parameter vector (BUILDING_PARAM_NAMES order).

    stiffness, damping : one value for every storey or five values (storey 1 at the ground) [N/m], [N*s/m].
    """
    nominal = {r["name"]: r["value"] for r in table.BUILDING_PARAMETER_TABLE}
    k = _per_storey("stiffness", stiffness, allow_zero=False)
    c = _per_storey("damping", damping, allow_zero=True)
    values = {"m_f": m_f or nominal["m_f"], "h_f": h_f or nominal["h_f"]}
    values.update({f"k_{i + 1}": k[i] for i in range(FLOORS)})
    values.update({f"c_{i + 1}": c[i] for i in range(FLOORS)})
    for name in ("m_f", "h_f"):
        if not (np.isfinite(values[name]) and values[name] > 0):
            raise InputError(f"{name} = {values[name]!r}: must be finite and > 0")
    return np.concatenate([parameter_vector(device_overrides), [values[n] for n in _BUILDING_NAMES]])


def rigid_device_matrices(p_building) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M, C, K, g) of the floors alone with the pendulum held at theta_p = 0 (the 'no TMD' building)."""
    m, c, k, g = generated_building.linear_second_order(p_building)
    return m[:FLOORS, :FLOORS], c[:FLOORS, :FLOORS], k[:FLOORS, :FLOORS], g[:FLOORS, 0]


def modal_frequencies_hz(p_building) -> np.ndarray:
    m, _, k, _ = rigid_device_matrices(p_building)
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(m, k)).real)) / (2 * np.pi)


def design(f_1_hz: float, zeta_1: float, first_storey_ratio: float = 1.0, device_overrides=None) -> dict:
    """Storey stiffness and damping with the first mode at ``f_1_hz`` and damping ratio ``zeta_1`` there."""
    for name, value, low in (
        ("f_1_hz", f_1_hz, 0.0),
        ("zeta_1", zeta_1, 0.0),
        ("first_storey_ratio", first_storey_ratio, 0.0),
    ):
        if not (np.isfinite(value) and value > low):
            raise InputError(f"{name} = {value!r}: must be finite and > {low:g}")
    profile = np.array([first_storey_ratio] + [1.0] * (FLOORS - 1))
    unit = modal_frequencies_hz(building_vector(profile, 0.0, device_overrides))[0]  # f_1 scales with sqrt(k)
    stiffness = profile * (f_1_hz / unit) ** 2
    damping = 2 * zeta_1 * stiffness / (2 * np.pi * f_1_hz)
    return {
        "stiffness": stiffness,
        "damping": damping,
        "f_1_hz": f_1_hz,
        "zeta_1": zeta_1,
        "first_storey_ratio": first_storey_ratio,
    }


def identify(target_hz: float | None = None, zeta_1: float = ASSUMED_ZETA_1, device_overrides=None) -> dict:
    """The nominal building: uniform storeys, first mode at ``target_hz`` (default Eq. 24 at 1.8 A)."""
    return design(target_hz or eq24.frequency(DESIGN_CURRENT_A), zeta_1, 1.0, device_overrides)


def vector_of(design_result: dict, device_overrides=None) -> np.ndarray:
    return building_vector(design_result["stiffness"], design_result["damping"], device_overrides)

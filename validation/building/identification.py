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
import scipy.linalg

from mrptmd.base.errors import InputError
from mrptmd.generated import building as generated_building
from mrptmd.generated import parameters as table
from mrptmd.validation.fields import field
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.published import eq24


class UnreachableDamping(InputError):
    """A zeta_2 that no set of storey dampers >= 0 gives on this building (the message says which are reachable)."""


DESIGN_CURRENT_A = 1.8  # Section 4.2: passive-on, tuned to the 5th-floor resonance
ASSUMED_ZETA_1 = 0.02
FLOORS = table.FLOORS
# A building identified from its first mode, as every file that gives one states it (a design's [building] and
# [[scenarios]], a study's [building] and its variants'). The first mode within the band the controller listens to
# and the integrator resolves; a damping ratio below critical with room to spare (past 0.99 no mode vibrates).
IDENTIFIED_FIELDS = (
    field(
        "f_1_hz",
        0.0,
        50.0,
        "Hz",
        "the first mode with the paper's device rigid; nominal 4.2 Hz",
        "Section 4.1: Eq. 24 at 1.8 A",
    ),
    field(
        "zeta_1",
        0.0,
        0.99,
        "",
        "the first mode's damping ratio",
        "assumed 0.02 (not published)",
        default=ASSUMED_ZETA_1,
    ),
    field(
        "first_storey_ratio",
        0.0,
        100.0,
        "",
        "the first storey's stiffness over the others'",
        "1: uniform storeys (Section 4.1)",
        default=1.0,
    ),
)
_BUILDING_NAMES = tuple(r["name"] for r in table.BUILDING_PARAMETER_TABLE)


def _per_storey(name, value, allow_zero):
    given = np.asarray(value, dtype=float)
    if given.size not in (1, FLOORS):
        raise InputError(f"{name}: {given.size} values given; one for every storey, or {FLOORS} (storey 1 first)")
    values = np.broadcast_to(given.reshape(-1) if given.size == FLOORS else given.reshape(()), (FLOORS,))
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
    # None is "the paper's"; a 0 given is refused below, never taken for the paper's value.
    values = {"m_f": nominal["m_f"] if m_f is None else m_f, "h_f": nominal["h_f"] if h_f is None else h_f}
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


def design(
    f_1_hz: float,
    zeta_1: float,
    first_storey_ratio: float = 1.0,
    device_overrides=None,
    damping: str = "modal",
    zeta_2: float | None = None,
) -> dict:
    """Storey stiffness and damping with the first mode at ``f_1_hz`` and damping ratio ``zeta_1`` there.

    ``damping``: ``"modal"`` (stiffness-proportional storey dampers, mode 2 damped at zeta_1*omega_2/omega_1) or
    ``"two_mode"`` (storey dampers redistributed to damp mode 2 at ``zeta_2`` as well, ``two_mode_damping``).
    """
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
    damping_values = 2 * zeta_1 * stiffness / (2 * np.pi * f_1_hz)
    if damping not in DAMPING_FORMS:
        raise InputError(f"damping = {damping!r}: must be one of {DAMPING_FORMS}")
    if (damping == "two_mode") != (zeta_2 is not None):
        raise InputError(f"zeta_2 goes with damping 'two_mode' and only with it (got zeta_2 = {zeta_2!r})")
    result = {
        "stiffness": stiffness,
        "damping": damping_values,
        "f_1_hz": f_1_hz,
        "zeta_1": zeta_1,
        "first_storey_ratio": first_storey_ratio,
    }
    if damping == "two_mode":
        result["damping"] = two_mode_damping(stiffness, damping_values, zeta_1, zeta_2, device_overrides)
        result.update(damping_form=damping, zeta_2=zeta_2)
    return result


DAMPING_FORMS = ("modal", "two_mode")
# Damping ratios from the eigenvalues agree with their targets to this (absolute): far below any fitted value.
_TWO_MODE_TOLERANCE = 1e-12


def damped_ratios(p_building, modes: int = 2) -> np.ndarray:
    """Damping ratios -Re(s)/|s| of the lowest ``modes`` modes of the no-TMD building (the device held rigid), from
    the eigenvalues s of its damped first-order system: exact for non-proportional damping as well."""
    m, c, k, _ = rigid_device_matrices(p_building)
    n = FLOORS
    system = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    eigenvalues = np.linalg.eigvals(system)
    oscillating = eigenvalues[eigenvalues.imag > 0]
    oscillating = oscillating[np.argsort(np.abs(oscillating))][:modes]
    return -oscillating.real / np.abs(oscillating)


def two_mode_damping(stiffness, modal_damping, zeta_1, zeta_2, device_overrides=None) -> np.ndarray:
    """Storey dampers c_k = s_k*c_modal,k giving damping ratio ``zeta_1`` at mode 1 and ``zeta_2`` at mode 2.

    Rayleigh damping (a*M + b*K) would do this, but its mass-proportional part is a dashpot from every floor to the
    table, which the scale building does not have and the model (storey dashpots c_1..c_5 only) cannot hold. So the
    stiffness-proportional dampers are redistributed over the storeys instead, by the least change that does it:
    the scale factors s = 1 + E^T*lambda with E[i, k] the share of storey k's damper in mode i's damping ratio
    (modal projection), lambda from E*s = (zeta_1, zeta_2); then lambda is corrected until the ratios from the
    damped eigenvalues (``damped_ratios``: the storey split makes the damping non-proportional) meet the targets.
    s = 1 (stiffness-proportional) is the solution for zeta_2 = zeta_1*omega_2/omega_1. Reachable zeta_2 is
    bounded by every damper staying >= 0: about 1.4 to 6 times zeta_1 on the nominal building.
    """
    if not (zeta_2 is not None and np.isfinite(zeta_2) and zeta_2 > 0):
        raise InputError(f"zeta_2 = {zeta_2!r}: must be finite and > 0")
    stiffness, modal_damping = np.asarray(stiffness, dtype=float), np.asarray(modal_damping, dtype=float)
    m, _, k, _ = rigid_device_matrices(building_vector(stiffness, modal_damping, device_overrides))
    omega_squared, shapes = scipy.linalg.eigh(k, m)  # mass-normalised mode shapes
    drifts = np.vstack([shapes[:1], np.diff(shapes, axis=0)])[:, :2]  # storey drift of modes 1 and 2
    shares = (modal_damping[:, None] * drifts**2 / (2 * np.sqrt(omega_squared[:2]))).T
    normal = shares @ shares.T
    target = np.array([zeta_1, zeta_2])
    scale = np.ones(FLOORS) + shares.T @ np.linalg.solve(normal, target - shares.sum(axis=1))
    for _ in range(50):
        if (scale < 0).any():
            raise UnreachableDamping(
                f"zeta_2 = {zeta_2!r} with zeta_1 = {zeta_1!r}: the 'two_mode' storey dampers would need a negative "
                f"damper (storey {int(np.argmin(scale)) + 1}); reachable zeta_2 is about "
                f"{_reach(shares, zeta_1)} on this building"
            )
        achieved = damped_ratios(building_vector(stiffness, scale * modal_damping, device_overrides))
        if np.abs(achieved - target).max() <= _TWO_MODE_TOLERANCE:
            return scale * modal_damping
        scale = scale + shares.T @ np.linalg.solve(normal, target - achieved)
    raise InputError(f"zeta_2 = {zeta_2!r}: the 'two_mode' storey dampers did not converge to zeta_1, zeta_2")


def _reach(shares, zeta_1) -> str:
    """The zeta_2 interval (modal projection) over which every 'two_mode' damper stays >= 0, as text."""
    normal = shares @ shares.T
    base = shares.T @ np.linalg.solve(normal, [zeta_1, 0.0]) + 1 - shares.T @ np.linalg.solve(normal, shares.sum(1))
    slope = shares.T @ np.linalg.solve(normal, [0.0, 1.0])  # scale = base + slope*zeta_2
    low = max([-b / a for a, b in zip(slope, base, strict=True) if a > 0], default=0.0)
    high = min([-b / a for a, b in zip(slope, base, strict=True) if a < 0], default=np.inf)
    return f"{low:.4g} to {high:.4g}"


def identify(target_hz: float | None = None, zeta_1: float = ASSUMED_ZETA_1, device_overrides=None) -> dict:
    """The nominal building: uniform storeys, first mode at ``target_hz`` (default Eq. 24 at 1.8 A)."""
    return design(eq24.frequency(DESIGN_CURRENT_A) if target_hz is None else target_hz, zeta_1, 1.0, device_overrides)


def vector_of(design_result: dict, device_overrides=None) -> np.ndarray:
    return building_vector(design_result["stiffness"], design_result["damping"], device_overrides)

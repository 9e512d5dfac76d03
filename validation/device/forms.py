"""The device laws of the model-form study as values: which element, with which constants.

``DeviceForm`` names a candidate (``derivation.device_forms``) and holds its constants; it gives the element's
stick stiffness and yield torque for a device parameter vector, and the law of its hysteretic update
(``hysteresis``). The published element is ``DeviceForm()``: every simulation that is not told otherwise runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrptmd.errors import InputError
from mrptmd.generated import device_forms, mr_torque

FORMS = ("published", "torque_scale", "compliance", "bouc_wen", "torque_scale_compliance")
LAWS = ("jenkin", "bouc_wen")
N_DEVICE = len(mr_torque.PARAM_NAMES)
# Beyond this exponent the Bouc-Wen element is the Jenkin element (transmissibility within 1e-6 at n = 200, tested)
# while its update grows stiff in the normalised torque: larger exponents run the Jenkin return map itself.
JENKIN_EXPONENT = 200.0


@dataclass(frozen=True)
class DeviceForm:
    name: str = "published"
    kappa: float = 1.0  # yield-torque scale on Eq. 5 [-]
    torque_offset_nm: float = 0.0  # T_0, current-independent yield torque at the pendulum [N*m]
    carrier_stiffness_nm_per_rad: float = math.inf  # k_c, pre-yield stiffness at the carrier [N*m/rad]
    exponent: float = math.inf  # n_BW of the Bouc-Wen element [-]; infinite is the Jenkin slider

    def __post_init__(self):
        if self.name not in FORMS:
            raise InputError(f"device form {self.name!r}: must be one of {FORMS}")
        checks = (
            ("kappa", self.kappa, 0.0, False),
            ("torque_offset_nm", self.torque_offset_nm, 0.0, True),
            ("carrier_stiffness_nm_per_rad", self.carrier_stiffness_nm_per_rad, 0.0, False),
            ("exponent", self.exponent, 0.0, False),
        )
        for label, value, low, closed in checks:
            if math.isnan(value) or value < low or (value == low and not closed):
                bracket = "[" if closed else "("
                raise InputError(f"{label} = {value!r}: allowed {bracket}{low:g}, inf)")

    @property
    def law(self) -> str:
        return "bouc_wen" if self.exponent <= JENKIN_EXPONENT else "jenkin"

    def q(self) -> np.ndarray:
        """The generated functions' form vector (kappa, T_0, k_c, n_BW); infinities stand in as large numbers."""
        return np.array(
            [self.kappa, self.torque_offset_nm, min(self.carrier_stiffness_nm_per_rad, 1e30), min(self.exponent, 1e6)]
        )

    def stiffness(self, p_device):
        """Stick stiffness seen by the pendulum [N*m/rad]; p may be one vector or one column per run."""
        p_device = np.asarray(p_device, dtype=float)[:N_DEVICE]
        if math.isinf(self.carrier_stiffness_nm_per_rad):
            return np.asarray(mr_torque.pendulum_stiffness(p_device), dtype=float)
        return np.asarray(device_forms.compliant_stiffness(self.q(), p_device), dtype=float)

    def yield_torque(self, current_a, p_device):
        """Yield torque seen by the pendulum at ``current_a`` [N*m] (array in, array out)."""
        p_device = np.asarray(p_device, dtype=float)[:N_DEVICE]
        return np.asarray(device_forms.scaled_yield_torque(current_a, self.q(), p_device), dtype=float)


PUBLISHED = DeviceForm()

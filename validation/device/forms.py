"""The device laws of the model-form study as values: which element, with which constants.

``DeviceForm`` names a candidate (``derivation.device_forms``) and holds its constants; it gives the element's
stick stiffness and yield torque for a device parameter vector, and the law of its hysteretic update
(``hysteresis``). The published element is ``DeviceForm()``: every simulation that is not told otherwise runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.generated import device_forms, mr_torque
from mrptmd.validation.device.form_names import FORM_CONSTANTS, FORMS

N_DEVICE = len(mr_torque.PARAM_NAMES)
# Beyond this exponent the Bouc-Wen element is the Jenkin element (transmissibility within 1e-6 at n = 200, tested)
# while its update grows stiff in the normalised torque: larger exponents run the Jenkin return map itself.
JENKIN_EXPONENT = 200.0


@dataclass(frozen=True)
class DeviceForm:
    """The damper-spring element's law and its constants (the paper's Jenkin element unless told otherwise).

    Each constant is checked when the form is made; one set away from its default on a form without it is refused,
    so that a form runs as its name says. Each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    name : str, optional
        One of ``FORMS``: ``published`` (the Jenkin element with the Eq. 1-5 yield torque), ``torque_scale``,
        ``compliance``, ``bouc_wen``, ``torque_scale_compliance``, ``backlash``, ``rate_dependent`` and their
        combinations.
    kappa : float, optional
        Yield-torque scale on Eq. 5 [-], > 0.
    torque_offset_nm : float, optional
        T_0, a current-independent yield torque at the pendulum [N m], >= 0.
    carrier_stiffness_nm_per_rad : float, optional
        k_c, the pre-yield stiffness at the carrier [N m/rad], > 0 (infinite: rigid).
    exponent : float, optional
        n_BW of the Bouc-Wen element [-], > 0 (infinite: the Jenkin slider).
    gap_rad : float, optional
        b, the half-width of the gear play referred to the pendulum [rad], finite and >= 0.
    creep_damping_nms, creep_damping_nms_per_a : float, optional
        c_a + c_b I, the pre-yield dashpot in parallel with the slider [N m s/rad] and its growth with current
        [N m s/(rad A)] (c_a infinite: none).

    Examples
    --------
    >>> import mrptmd
    >>> mrptmd.FORMS[:4]
    ('published', 'torque_scale', 'compliance', 'bouc_wen')
    >>> form = mrptmd.DeviceForm("torque_scale", kappa=0.2)
    >>> form.name, form.kappa
    ('torque_scale', 0.2)
    >>> mrptmd.DeviceForm("published", kappa=0.2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    mrptmd.base.errors.InputError: device form 'published' has no kappa ...
    """

    name: str = "published"
    kappa: float = 1.0  # yield-torque scale on Eq. 5 [-]
    torque_offset_nm: float = 0.0  # T_0, current-independent yield torque at the pendulum [N*m]
    carrier_stiffness_nm_per_rad: float = math.inf  # k_c, pre-yield stiffness at the carrier [N*m/rad]
    exponent: float = math.inf  # n_BW of the Bouc-Wen element [-]; infinite is the Jenkin slider
    gap_rad: float = 0.0  # b, half-width of the gear play referred to the pendulum [rad]
    creep_damping_nms: float = math.inf  # c_a, pre-yield dashpot at 0 A, at the pendulum [N*m*s/rad]; inf: none
    creep_damping_nms_per_a: float = 0.0  # c_b, its growth with current [N*m*s/(rad*A)]

    def __post_init__(self):
        if self.name not in FORMS:
            raise InputError(f"device form {self.name!r}: must be one of {FORMS}")
        checks = (
            ("kappa", self.kappa, 0.0, False),
            ("torque_offset_nm", self.torque_offset_nm, 0.0, True),
            ("carrier_stiffness_nm_per_rad", self.carrier_stiffness_nm_per_rad, 0.0, False),
            ("exponent", self.exponent, 0.0, False),
            ("gap_rad", self.gap_rad, 0.0, True),
            ("creep_damping_nms", self.creep_damping_nms, 0.0, False),
            ("creep_damping_nms_per_a", self.creep_damping_nms_per_a, 0.0, True),
        )
        for label, value, low, closed in checks:
            if math.isnan(value) or value < low or (value == low and not closed):
                bracket = "[" if closed else "("
                raise InputError(f"{label} = {value!r}: allowed {bracket}{low:g}, inf)")
        if math.isinf(self.gap_rad):
            raise InputError(f"gap_rad = {self.gap_rad!r}: allowed [0, inf), a finite play")
        defaults = DeviceForm.__dataclass_fields__
        foreign = [
            name
            for name in defaults
            if name != "name"
            and name not in FORM_CONSTANTS[self.name]
            and getattr(self, name) != defaults[name].default
        ]
        if foreign:
            has = ", ".join(FORM_CONSTANTS[self.name]) or "none"
            raise InputError(f"device form {self.name!r} has no {', '.join(foreign)} (its constants: {has})")
        if self.creep_damping_nms_per_a > 0 and not self.creeps:
            raise InputError(
                f"creep_damping_nms_per_a = {self.creep_damping_nms_per_a!r} without creep_damping_nms: the dashpot "
                "c_a + c_b*I needs its c_a (allowed (0, inf))"
            )

    @property
    def law(self) -> str:
        """The hysteretic update the element runs: ``bouc_wen`` for an exponent up to 200, else ``jenkin``.

        Beyond an exponent of 200 the Bouc-Wen element behaves as the Jenkin element while its update grows stiff,
        so the Jenkin return map runs instead.

        Examples
        --------
        >>> import mrptmd
        >>> mrptmd.DeviceForm().law
        'jenkin'
        >>> mrptmd.DeviceForm("bouc_wen", exponent=2.0).law
        'bouc_wen'
        """
        return "bouc_wen" if self.exponent <= JENKIN_EXPONENT else "jenkin"

    @property
    def creeps(self) -> bool:
        """Whether the element has the pre-yield dashpot (a finite ``creep_damping_nms``).

        Examples
        --------
        >>> import mrptmd
        >>> mrptmd.DeviceForm().creeps
        False
        >>> mrptmd.DeviceForm("rate_dependent", creep_damping_nms=0.5).creeps
        True
        """
        return math.isfinite(self.creep_damping_nms)

    def q(self) -> np.ndarray:
        """The generated functions' form vector (kappa, T_0, k_c, n_BW, b, c_a, c_b).

        Returns
        -------
        ndarray, shape (7,)
            The constants in that order, an infinite k_c or c_a as 1e30 and an infinite n_BW as 1e6.

        Examples
        --------
        >>> import mrptmd
        >>> mrptmd.DeviceForm("backlash", gap_rad=0.01).q()
        array([1.e+00, 0.e+00, 1.e+30, 1.e+06, 1.e-02, 1.e+30, 0.e+00])
        """
        return np.array(
            [
                self.kappa,
                self.torque_offset_nm,
                min(self.carrier_stiffness_nm_per_rad, 1e30),
                min(self.exponent, 1e6),
                self.gap_rad,
                min(self.creep_damping_nms, 1e30),
                self.creep_damping_nms_per_a,
            ]
        )

    def creep_rate(self, current_a, p_device):
        """The creep rate lambda = k_e / c(I) [1/s] at ``current_a``; exactly 0 without the creep dashpot.

        Parameters
        ----------
        current_a : float or ndarray
            Damper current [A].
        p_device : array_like
            The device parameter vector (``Device.p``).

        Returns
        -------
        ndarray
            The rate [1/s] at each current.

        Examples
        --------
        >>> import mrptmd
        >>> p = mrptmd.Device().p
        >>> float(mrptmd.DeviceForm().creep_rate(1.0, p))
        0.0
        >>> form = mrptmd.DeviceForm("rate_dependent", creep_damping_nms=0.5)
        >>> round(float(form.creep_rate(1.0, p)), 1)
        69.3
        """
        current_a = np.asarray(current_a, dtype=float)
        if not self.creeps:
            return np.zeros(np.broadcast_shapes(current_a.shape, np.shape(self.stiffness(p_device))))
        return np.asarray(device_forms.creep_rate(current_a, self.stiffness(p_device), self.q()), dtype=float)

    def stiffness(self, p_device):
        """Stick stiffness seen by the pendulum [N m/rad].

        Parameters
        ----------
        p_device : array_like
            The device parameter vector (``Device.p``), or one column per run.

        Returns
        -------
        ndarray
            The stiffness [N m/rad]: the spring's through the gearbox, k_p = k_t (N_R/N_S)^2 (Eq. 16), in series
            with the carrier spring k_c when that is finite.

        Examples
        --------
        >>> import mrptmd
        >>> p = mrptmd.Device().p
        >>> round(float(mrptmd.DeviceForm().stiffness(p)), 2)
        34.66
        >>> form = mrptmd.DeviceForm(
        ...     "compliance", carrier_stiffness_nm_per_rad=50.0)
        >>> round(float(form.stiffness(p)), 2)
        17.07
        """
        p_device = np.asarray(p_device, dtype=float)[:N_DEVICE]
        if math.isinf(self.carrier_stiffness_nm_per_rad):
            return np.asarray(mr_torque.pendulum_stiffness(p_device), dtype=float)
        return np.asarray(device_forms.compliant_stiffness(self.q(), p_device), dtype=float)

    def yield_torque(self, current_a, p_device):
        """Yield torque seen by the pendulum at ``current_a`` [N m].

        Parameters
        ----------
        current_a : float or ndarray
            Damper current [A].
        p_device : array_like
            The device parameter vector (``Device.p``).

        Returns
        -------
        ndarray
            The yield torque [N m] at each current: Eq. 5's, scaled by ``kappa``, plus ``torque_offset_nm``.

        Examples
        --------
        >>> import numpy as np
        >>> import mrptmd
        >>> p = mrptmd.Device().p
        >>> mrptmd.DeviceForm().yield_torque(np.array([0.0, 3.0]), p).round(3)
        array([0.139, 1.094])
        >>> scaled = mrptmd.DeviceForm("torque_scale", kappa=0.2)
        >>> round(float(scaled.yield_torque(1.0, p)), 3)
        0.098
        """
        p_device = np.asarray(p_device, dtype=float)[:N_DEVICE]
        return np.asarray(device_forms.scaled_yield_torque(current_a, self.q(), p_device), dtype=float)


PUBLISHED = DeviceForm()


class DeviceRuns:
    """One device per run of a batch (``shooting.steady_state``'s ``device``): many devices' sweeps in one compiled
    call. It answers what a ``DeviceForm`` answers, each run with its own device's numbers; every device must run
    the same law (the compiled step is the law's)."""

    def __init__(self, devices):
        self.devices = tuple(devices)
        if not self.devices or not all(isinstance(d, DeviceForm) for d in self.devices):
            raise InputError("DeviceRuns needs one DeviceForm per run (at least one)")
        laws = {d.law for d in self.devices}
        if len(laws) > 1:
            raise InputError(
                f"DeviceRuns: the devices run different laws ({', '.join(sorted(laws))}); batch each apart"
            )
        self.law = laws.pop()
        self._groups = {}
        for k, d in enumerate(self.devices):
            self._groups.setdefault(d, []).append(k)
        self.exponent = np.array([min(d.exponent, 1e6) for d in self.devices])
        self.gap_rad = np.array([d.gap_rad for d in self.devices])

    def __len__(self) -> int:
        return len(self.devices)

    def _per_run(self, p_device) -> np.ndarray:
        p_device = np.asarray(p_device, dtype=float)
        if p_device.ndim == 1:
            return np.broadcast_to(p_device[:, None], (p_device.size, len(self)))
        if p_device.shape[1] != len(self):
            raise InputError(f"p has {p_device.shape[1]} columns for {len(self)} devices: one per run")
        return p_device

    def _each(self, method: str, p_device, *leading) -> np.ndarray:
        p_runs = self._per_run(p_device)
        out = np.empty(len(self))
        for device, runs in self._groups.items():
            args = [np.broadcast_to(np.asarray(a, dtype=float), (len(self),))[runs] for a in leading]
            out[runs] = np.broadcast_to(getattr(device, method)(*args, p_runs[:, runs]), (len(runs),))
        return out

    def stiffness(self, p_device) -> np.ndarray:
        return self._each("stiffness", p_device)

    def yield_torque(self, current_a, p_device) -> np.ndarray:
        return self._each("yield_torque", p_device, current_a)

    def creep_rate(self, current_a, p_device) -> np.ndarray:
        return self._each("creep_rate", p_device, current_a)

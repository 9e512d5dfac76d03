"""The device of the Python API: the MR-PTMD's parameters (the paper's unless changed) and its law, with its
frequency response, its resonances at the rig's amplitude and its resonance map."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.validation.api.results import FrequencyResponse, ResonanceMap
from mrptmd.validation.device import rig
from mrptmd.validation.device.amplitude_map import resonance_map
from mrptmd.validation.device.forms import FORMS, PUBLISHED, DeviceForm
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_values, parameter_vector

FIGURE_5_CURRENTS_A = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
RIG_AMPLITUDE_MM = 1000 * rig.RIG_AMPLITUDE_M


@dataclass(frozen=True, eq=False)
class Device:
    """The MR-PTMD: the paper's device parameters unless overridden, and its damper's law.

    A device is immutable and hashable; two devices with the same overrides and form are equal.

    Parameters
    ----------
    overrides : mapping of str to float, optional
        Device parameters that differ from the paper's (``m_p``, ``l_p``, ``k_t``, ...; each checked against its
        unit's range, an unknown name refused with the nearest known one).
    form : DeviceForm or str, optional
        The damper's law: the paper's Jenkin element (the default) or a candidate (``DeviceForm("torque_scale",
        kappa=0.2)``, or a form's name for its default constants).

    Examples
    --------
    >>> import mrptmd
    >>> device = mrptmd.Device({"m_p": 2.0})
    >>> device.parameters["m_p"]
    2.0

    A form given by its name has that form's default constants:

    >>> form = mrptmd.Device(form="backlash").form
    >>> form.name, form.gap_rad
    ('backlash', 0.0)
    """

    overrides: Mapping[str, float] = field(default_factory=dict)
    form: DeviceForm = PUBLISHED

    def __post_init__(self):
        if not isinstance(self.overrides, Mapping):
            raise InputError(f"overrides = {self.overrides!r}: a mapping of parameter name to value")
        parameter_values(dict(self.overrides))  # refused here, by name, not in the first run
        # Read-only, so that a device checked once stays the device it was checked as.
        object.__setattr__(self, "overrides", MappingProxyType({k: float(v) for k, v in self.overrides.items()}))
        form = DeviceForm(self.form) if isinstance(self.form, str) else self.form
        if not isinstance(form, DeviceForm):
            raise InputError(f"form = {self.form!r}: a DeviceForm or one of its names ({', '.join(FORMS)})")
        object.__setattr__(self, "form", form)

    def __hash__(self):
        return hash((tuple(sorted(self.overrides.items())), self.form))

    def __eq__(self, other):
        if not isinstance(other, Device):
            return NotImplemented
        return dict(self.overrides) == dict(other.overrides) and self.form == other.form

    @property
    def parameters(self) -> dict[str, float]:
        """Every device parameter by name, the paper's value where not overridden.

        Examples
        --------
        The pendulum's mass [kg] as given, its length [m] the paper's:

        >>> import mrptmd
        >>> parameters = mrptmd.Device({"m_p": 2.0}).parameters
        >>> parameters["m_p"], parameters["l_p"]
        (2.0, 0.07)
        """
        return dict(parameter_values(self.overrides))

    @property
    def p(self) -> np.ndarray:
        """The checked parameter vector the generated functions take, in the order of ``parameters``.

        Examples
        --------
        >>> import mrptmd
        >>> mrptmd.Device().p.shape
        (24,)
        """
        return parameter_vector(self.overrides)

    def frequency_response(
        self, frequency_hz, current_a=FIGURE_5_CURRENTS_A, amplitude_mm: float = RIG_AMPLITUDE_MM, coupling="rigid"
    ) -> FrequencyResponse:
        """The steady state on a sine base motion at every (current, frequency).

        Each (current, frequency) is solved for its periodic steady state by the compiled solver.

        Parameters
        ----------
        frequency_hz : array_like
            Frequencies [Hz], each > 0.
        current_a : array_like, optional
            Damper currents [A], each in [0, 3]; default 0 to 3 A in steps of 0.5 A.
        amplitude_mm : float, optional
            Base displacement amplitude [mm]; default the rig's 10 mm (the paper's Figures 5-6).
        coupling : {"rigid", "finite"}, optional
            The frame held rigid (the paper's model) or its own mode kept (``k_a``, ``c_a``).

        Returns
        -------
        FrequencyResponse
            Absolute and relative transmissibility, one row per current and one column per frequency.

        Examples
        --------
        A three-frequency sweep at the ends of the current range (the defaults are the rig's amplitude and
        Figure 5's seven currents):

        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> frequencies_hz, currents_a = [2.0, 3.0, 4.0], (0.0, 3.0)
        >>> response = device.frequency_response(frequencies_hz, currents_a)
        >>> response.absolute.round(2)
        array([[1.17, 0.82, 0.44],
               [1.04, 1.09, 1.18]])
        >>> mrptmd.RIG_AMPLITUDE_MM, mrptmd.FIGURE_5_CURRENTS_A
        (10.0, (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0))
        """
        frequency = _array("frequency_hz", frequency_hz, 0.0, np.inf, "Hz", closed_low=False)
        currents = _array("current_a", current_a, 0.0, 3.0, "A")
        _positive("amplitude_mm", amplitude_mm, "mm")
        grid_current, grid_frequency = np.meshgrid(currents, frequency, indexing="ij")
        amplitude_m = float(amplitude_mm) / 1000
        runs = sine_response(
            grid_frequency.ravel(), grid_current.ravel(), amplitude_m, self.p, coupling=coupling, device=self.form
        )
        shape = grid_frequency.shape
        return FrequencyResponse(
            frequency_hz=frequency,
            current_a=currents,
            amplitude_mm=float(amplitude_mm),
            absolute=runs.absolute_transmissibility.reshape(shape),
            relative=runs.relative_transmissibility.reshape(shape),
        )

    def resonances(self, current_a=(0.0, 3.0), amplitude_mm: float = RIG_AMPLITUDE_MM):
        """The absolute-transmissibility resonance [Hz] at each current, as the paper's rig reads Figure 6.

        The highest peak of a 0.2 Hz sweep over 1-8 Hz (over 1-12 Hz when it lies at 8 Hz) is swept again on a
        0.02 Hz grid within 0.2 Hz of it, and the vertex of the parabola through the fine peak and its neighbours
        is the resonance.

        Parameters
        ----------
        current_a : array_like, optional
            Damper currents [A], each in [0, 3]; default 0 and 3 A, the ends of Figure 6.
        amplitude_mm : float, optional
            Base displacement amplitude [mm]; default the rig's 10 mm.

        Returns
        -------
        pandas.Series
            Resonance [Hz] indexed by current [A].

        Examples
        --------
        >>> import mrptmd
        >>> mrptmd.Device().resonances((0.0, 3.0)).round(2)
        current_a
        0.0    2.19
        3.0    4.69
        Name: resonance_hz, dtype: float64
        """
        import pandas as pd

        currents = _array("current_a", current_a, 0.0, 3.0, "A")
        _positive("amplitude_mm", amplitude_mm, "mm")
        found = rig.resonances(self.form, tuple(currents), float(amplitude_mm) / 1000, self.p)
        return pd.Series(found, index=pd.Index(currents, name="current_a"), name="resonance_hz")

    def resonance_map(self, current_a, amplitude_mm, f_min: float = 1.0, f_max: float = 12.0, log=None) -> ResonanceMap:
        """Resonance, peak and pendulum angle at every (current, base amplitude), both transmissibilities.

        Each resonance is the peak of a 0.1 Hz sweep over ``f_min``-``f_max`` refined on a 0.01 Hz grid; the
        pendulum angle is that of the steady state at the resonance.

        Parameters
        ----------
        current_a, amplitude_mm : array_like
            Currents [A] in [0, 3] and base amplitudes [mm], each > 0.
        f_min, f_max : float, optional
            The band searched [Hz], 0 < ``f_min`` < ``f_max``; default 1-12 Hz.
        log : callable, optional
            Progress lines (one per amplitude); none by default.

        Returns
        -------
        ResonanceMap
            One row per (current, amplitude, transmissibility).

        Examples
        --------
        One current and one amplitude, searched over a narrow band:

        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> found = device.resonance_map(0.0, 10.0, f_min=2.0, f_max=3.0)
        >>> found.to_frame()[["definition", "resonance_hz"]].round(2)
          definition  resonance_hz
        0   absolute          2.18
        1   relative          2.40
        """
        currents = _array("current_a", current_a, 0.0, 3.0, "A")
        amplitudes = _array("amplitude_mm", amplitude_mm, 0.0, np.inf, "mm", closed_low=False)
        if not 0 < f_min < f_max:
            raise InputError(f"f_min = {f_min!r}, f_max = {f_max!r}: need 0 < f_min < f_max [Hz]")
        frame = resonance_map(
            list(currents),
            list(amplitudes),
            f_min,
            f_max,
            p=self.p,
            log=log or (lambda *_: None),
            device=self.form,
        )
        return ResonanceMap(frame)


def _array(name: str, values, low: float, high: float, unit: str, closed_low: bool = True) -> np.ndarray:
    """``values`` as a 1-D float array, refused by ``name`` unless every one is finite and in its range."""
    try:
        found = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"{name} = {values!r}: numbers [{unit}]") from None
    below = found < low if closed_low else found <= low
    if found.ndim != 1 or found.size == 0 or not np.all(np.isfinite(found)) or np.any(below | (found > high)):
        bracket = "[" if closed_low else "("
        raise InputError(f"{name} = {values!r}: one or more numbers, each in {bracket}{low:g}, {high:g}] {unit}")
    return found


def _positive(name: str, value, unit: str) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float | np.floating)
        or not (np.isfinite(value) and value > 0)
    ):
        raise InputError(f"{name} = {value!r}: a finite number > 0 [{unit}]")
    return float(value)

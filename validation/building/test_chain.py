"""The test chain between the model and the paper's tables: shake table, accelerometers, the building's damping form.

``simulation.simulate`` by itself models an ideal table (it reproduces the commanded, scaled record exactly) and
ideal sensors. The tests of Section 4 had a chain in between, each part of which ``TestChain`` can switch on:

1. Shake-table tracking. The 6-DOF linear-actuator platform follows its command through its own dynamics: one
   identified low-order transfer function for all records, a second-order low-pass and a pure delay,

       H_table(s) = w_t^2 / (s^2 + 2 zeta_t w_t s + w_t^2) * exp(-s tau),   w_t = 2 pi table_hz,

   applied to the scaled ground acceleration on the model's time axis (``Similitude.scaled``). The low-pass is
   discretised exactly for an input linear between samples (first-order hold, as the integrator and
   ``numerics.lti`` take the record), the delay by linear interpolation between samples. The table is at rest
   before the record: the command is zero before its first sample, and so is the delayed signal. The run is
   integrated against the table's motion, which becomes ``run.ground_acceleration``.
2. Accelerometer chain. The ADXL203's output is low-passed by its internal 32 kOhm resistor and the external
   capacitor C_X: f_-3dB = 5 uF / C_X (ADXL103/ADXL203 data sheet, "Setting the bandwidth"; 0.1 uF gives 50 Hz),
   a first-order low-pass of cutoff ``sensor_hz``, applied to the absolute floor accelerations of the returned run
   (``run.acceleration``), started in steady state on the first sample (the sensor was reading the floor before
   the record began). Assumed: displacements are untouched. Section 4.1 says floor displacement relative to the
   table came from a laser displacement sensor (Micro-Epsilon ILD1302-100) on a column fixed to the table, not from
   the accelerometers, so Tables 1 and 3 do not pass through this filter (the laser's own dynamics are not
   modelled). The semi-active controller still hears the unfiltered top-floor acceleration inside ``simulate``.
3. Building damping form (``damping``): ``"modal"``, the stiffness-proportional storey dampers of
   ``identification.design`` (mode 2 then damped at zeta_1*omega_2/omega_1, about 3.1*zeta_1), or ``"two_mode"``,
   zeta_1 at mode 1 and ``zeta_2`` at mode 2. Rayleigh damping is not offered: its mass-proportional part is a
   dashpot from every floor to the table, which the building does not have and the model (storey dashpots
   c_1..c_5, ``generated/building.py``) cannot express, and adding one would change the compiled core of
   ``simulate``. The first-storey / upper-storey split was rejected too: on the nominal building it moves
   zeta_2 only between 2.97 and 3.11 times zeta_1. ``"two_mode"`` redistributes all five storey dampers instead
   (``identification.two_mode_damping``), reaching about 1.4 to 6 times zeta_1. This part acts on the building
   vector, not on a run: build it with ``TestChain.design`` (or ``identification.design(damping=..., zeta_2=...)``);
   ``simulate`` takes the vector as given.

4. Joint friction (``joint_friction_n``): a Coulomb friction F_j at every storey's bolted joints
   (``derivation.building.joint_friction_forces``, regularised over ``simulation.JOINT_SLIP_SPEED``), added to the
   storey dashpots. Its equivalent damping grows as the motion shrinks, which is what a building that damps the
   small Mexico City motions more than El Centro's would need. It acts in the integrated modes only.

5. Table high-pass (``table_highpass_hz``): a second-order Butterworth high-pass on the table's acceleration, for a
   stroke-limited table or a drive signal filtered to fit its stroke (the paper does not say how the records were
   prepared for the platform). It removes long periods, which the soft-site Mexico City record is made of.

6. Platform limits (``table_stroke_mm``, ``table_velocity_mm_s``): the 6-DOF linear-actuator platform's stroke or
   velocity, as a soft saturation of the table's motion (the commanded acceleration integrated from rest, its
   constant offset removed as ``kinematics`` does): a stroke limit S gives x = S tanh(x_c / S), a velocity limit V
   gives v = V tanh(v_c / V), and the table's acceleration is the exact second (first) derivative of that. A motion
   well inside a limit passes unchanged; one that reaches it is flattened there, as an actuator at its end stops or
   its valve's flow limit would flatten it. Limits in lab millimetres (model time).

The defaults are the ideal chain (``IDEAL_CHAIN``): no filter, no delay, modal damping; with it ``simulate`` returns
the very arrays it returned before the chain existed. Off states (inf, 0, None) are outside ``BOUNDS``: a fit in
log space switches a part on and then moves its constants within their range.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

import numpy as np
import scipy.signal

from mrptmd.base.errors import InputError
from mrptmd.validation.building import identification

# name -> (low, high, unit, why): the physical range of each fitted constant (model time, i.e. the lab's clock).
BOUNDS: dict[str, tuple[float, float, str, str]] = {
    "table_hz": (
        4.0,
        100.0,
        "Hz",
        "low: the building's first mode (4.2 Hz, identification.identify); a table with less bandwidth could not "
        "have produced the resonant floor-5 response of Tables 1-4. High: the Nyquist frequency of the records at "
        "the 1:4 time scale (0.02 s / 4 = 0.005 s), the most a run can resolve",
    ),
    "table_damping": (
        0.3,
        2.0,
        "-",
        "a position-controlled actuator loop: from underdamped (37 % overshoot at 0.3) to overdamped (2.0, two real "
        "poles a decade apart); outside these a tuned shaker controller would not be left in service",
    ),
    "table_delay_s": (
        1e-4,
        0.05,
        "s",
        "low: about one servo cycle of an actuator controller (10 kHz); high: 50 ms, ten samples of the model-time "
        "record, the latency of a PC-streamed command with buffering; more would show as a lag in Figures 8-9",
    ),
    "sensor_hz": (
        2.0,
        100.0,
        "Hz",
        "the ADXL203 reaches 0.5 Hz to 2.5 kHz (f = 5 uF / C_X). Low: half the building's first mode, below which "
        "the published accelerations could not show its resonance; high: the records' model-time Nyquist "
        "frequency (100 Hz), above which a run cannot resolve the filter",
    ),
    "table_highpass_hz": (
        0.1,
        4.0,
        "Hz",
        "a stroke-limited table cannot follow a record's long periods, and drive signals are high-passed to fit the "
        "stroke: from 0.1 Hz (a 2.5 s prototype period at the 1:4 time scale, nothing cut) to 4 Hz (about the "
        "building's first mode: more would have cut the resonant response Tables 1-4 show)",
    ),
    "table_stroke_mm": (
        1.0,
        100.0,
        "mm",
        "the platform's largest excursion from centre: from 1 mm (less than any record asks at the 1:4 time scale) "
        "to 100 mm (a large laboratory actuator's half stroke; the records as scaled ask 8-20 mm)",
    ),
    "table_velocity_mm_s": (
        10.0,
        1000.0,
        "mm/s",
        "the platform's largest speed: from 10 mm/s (a tenth of what El Centro asks as scaled) to 1 m/s (a fast "
        "servo-hydraulic or electric actuator; the records as scaled ask 95-255 mm/s)",
    ),
    "joint_friction_n": (
        1e-3,
        5.0,
        "N",
        "Coulomb friction of each storey's bolted joints: from 1 mN (nothing) to 5 N (a tenth of a 5 kg floor's "
        "weight, about the storey shear of the Mexico City tests: beyond it the frame would stick)",
    ),
    "zeta_2": (
        0.03,
        0.12,
        "-",
        "mode-2 damping ratio of the 'two_mode' form at the assumed zeta_1 = 2 %: the range it reaches on the "
        "nominal building with every storey damper >= 0 (0.028 to 0.123); the modal form gives 0.0615",
    ),
}
RANGES = BOUNDS

# A delay within this many samples of a whole number is that whole number: tau/dt in floating point is rarely exact
# (0.015 / 0.005 = 2.9999999999999996), and a whole-sample delay must be an exact shift.
_WHOLE_SAMPLE = 1e-9


def _check(name: str, value, low: float, high: float, low_open: bool, high_open: bool, unit: str) -> None:
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and not math.isnan(value)
    if ok:
        ok = (value > low if low_open else value >= low) and (value < high if high_open else value <= high)
    if not ok:
        interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        raise InputError(f"{name} = {value!r}: must be a number in {interval}{unit}")


@dataclass(frozen=True)
class TestChain:
    """The test chain's parts and constants; the defaults are the ideal chain. See the module docstring."""

    __test__ = False  # not a pytest test class, whatever its name

    table_hz: float = math.inf  # natural frequency of the table's second-order low-pass [Hz, model time]; inf: none
    table_damping: float = 0.7  # its damping ratio [-] (no effect while table_hz is inf)
    table_delay_s: float = 0.0  # the table's pure delay [s, model time]
    sensor_hz: float = math.inf  # accelerometer output low-pass cutoff [Hz, model time]; inf: none
    damping: str = "modal"  # building damping form: "modal" or "two_mode"
    zeta_2: float | None = None  # mode-2 damping ratio [-] of the "two_mode" form, and only of it
    joint_friction_n: float = 0.0  # Coulomb friction at each storey's joints [N]; 0: none (integrated modes only)
    table_highpass_hz: float = 0.0  # the table drive's second-order high-pass [Hz, model time]; 0: none
    table_stroke_mm: float = math.inf  # the platform's half stroke, a soft limit [mm]; inf: none
    table_velocity_mm_s: float = math.inf  # the platform's largest speed, a soft limit [mm/s]; inf: none

    def __post_init__(self):
        _check("table_hz", self.table_hz, 0.0, math.inf, True, False, " Hz (inf: no table filter)")
        _check("table_damping", self.table_damping, 0.0, 5.0, True, False, "")
        _check("table_delay_s", self.table_delay_s, 0.0, math.inf, False, True, " s")
        _check("sensor_hz", self.sensor_hz, 0.0, math.inf, True, False, " Hz (inf: no sensor filter)")
        _check("joint_friction_n", self.joint_friction_n, 0.0, math.inf, False, True, " N")
        _check("table_highpass_hz", self.table_highpass_hz, 0.0, math.inf, False, True, " Hz (0: no high-pass)")
        _check("table_stroke_mm", self.table_stroke_mm, 0.0, math.inf, True, False, " mm (inf: no stroke limit)")
        _check("table_velocity_mm_s", self.table_velocity_mm_s, 0.0, math.inf, True, False, " mm/s (inf: none)")
        if self.damping not in identification.DAMPING_FORMS:
            raise InputError(f"damping = {self.damping!r}: must be one of {identification.DAMPING_FORMS}")
        if (self.damping == "two_mode") != (self.zeta_2 is not None):
            raise InputError(f"zeta_2 goes with damping 'two_mode' and only with it (got zeta_2 = {self.zeta_2!r})")
        if self.zeta_2 is not None:
            _check("zeta_2", self.zeta_2, 0.0, 1.0, True, True, "")

    @property
    def ideal(self) -> bool:
        return self == IDEAL_CHAIN

    def check_sample_spacing(self, dt: float) -> None:
        """Refuse a filter cutoff above the Nyquist frequency of a run sampled at ``dt`` [s]: it cannot be resolved."""
        nyquist = 0.5 / dt
        for name in ("table_hz", "sensor_hz", "table_highpass_hz"):
            value = getattr(self, name)
            if math.isfinite(value) and value > nyquist:
                raise InputError(
                    f"{name} = {value:g} Hz is above the Nyquist frequency {nyquist:g} Hz of the run's sample "
                    f"spacing {dt:g} s (model time): the filter cannot be resolved"
                )

    def table_acceleration(self, dt: float, commanded: np.ndarray) -> np.ndarray:
        """The table's acceleration for the ``commanded`` one (model time, spacing ``dt``): low-pass, then delay.

        Checks both cutoffs against the Nyquist frequency first, so that a run fails before it integrates.
        """
        self.check_sample_spacing(dt)
        out = commanded
        if math.isfinite(self.table_hz):
            w = 2 * math.pi * self.table_hz
            out = _first_order_hold_filter([w * w], [1.0, 2 * self.table_damping * w, w * w], dt, out, None)
        if self.table_delay_s > 0:
            out = delayed(out, self.table_delay_s / dt)
        if self.table_highpass_hz > 0:
            w = (
                2 * math.pi * self.table_highpass_hz
            )  # a second-order Butterworth high-pass: s^2/(s^2 + sqrt2 w s + w^2)
            out = _first_order_hold_filter([1.0, 0.0, 0.0], [1.0, math.sqrt(2.0) * w, w * w], dt, out, None)
        if math.isfinite(self.table_stroke_mm) or math.isfinite(self.table_velocity_mm_s):
            out = self._limited(dt, out)
        return out

    def _limited(self, dt: float, acceleration: np.ndarray) -> np.ndarray:
        """The platform's soft stroke and velocity limits on the table's motion (see the module docstring)."""
        _, displacement, velocity, acceleration = kinematics(dt, acceleration)
        if math.isfinite(self.table_stroke_mm):
            half = self.table_stroke_mm / 1000
            u = np.tanh(displacement / half)
            squeeze = 1 - u**2  # sech^2
            acceleration = squeeze * (acceleration - 2 * u * velocity**2 / half)
            velocity = squeeze * velocity
        if math.isfinite(self.table_velocity_mm_s):
            limit = self.table_velocity_mm_s / 1000
            acceleration = acceleration * (1 - np.tanh(velocity / limit) ** 2)
        return acceleration

    def sensor_acceleration(self, dt: float, acceleration: np.ndarray) -> np.ndarray:
        """What the accelerometers read of the absolute accelerations ``acceleration`` (..., samples) at ``dt``."""
        self.check_sample_spacing(dt)
        if not math.isfinite(self.sensor_hz):
            return acceleration
        w = 2 * math.pi * self.sensor_hz
        return _first_order_hold_filter([w], [1.0, w], dt, acceleration, "steady")

    def measured(self, run, dt: float):
        """``run`` as the sensors report it: its accelerations through the sensor chain, the rest as it is."""
        if not math.isfinite(self.sensor_hz):
            return run
        return dataclasses.replace(run, acceleration=self.sensor_acceleration(dt, run.acceleration))

    def design(self, f_1_hz: float, zeta_1: float, first_storey_ratio: float = 1.0, device_overrides=None) -> dict:
        """``identification.design`` with this chain's damping form."""
        return identification.design(
            f_1_hz, zeta_1, first_storey_ratio, device_overrides, damping=self.damping, zeta_2=self.zeta_2
        )


IDEAL_CHAIN = TestChain()


def kinematics(dt: float, acceleration: np.ndarray):
    """(t, displacement [m], velocity [m/s], acceleration [m/s^2]) of a table from rest driven by ``acceleration``
    (spacing ``dt``), integrated twice with the constant acceleration offset removed: a record's baseline is not
    exactly zero, and an offset integrates to a velocity ramp no table makes; it is the least-squares line through
    the origin of the velocity (v = a_0 t), which keeps the table at rest at the start."""
    from scipy.integrate import cumulative_trapezoid

    acceleration = np.asarray(acceleration, dtype=float)
    t = dt * np.arange(acceleration.size)
    velocity = cumulative_trapezoid(acceleration, dx=dt, initial=0.0)
    offset = float(t @ velocity) / float(t @ t) if acceleration.size > 1 else 0.0
    velocity = velocity - offset * t
    displacement = cumulative_trapezoid(velocity, dx=dt, initial=0.0)
    return t, displacement, velocity, acceleration - offset


def _first_order_hold_filter(num, den, dt: float, signal: np.ndarray, start) -> np.ndarray:
    """``signal`` (..., samples) through num(s)/den(s), discretised exactly for an input linear between samples.

    ``start``: None, at rest with the input zero before the first sample; "steady", in steady state on it.
    """
    b, a, _ = scipy.signal.cont2discrete((num, den), dt, method="foh")
    b = np.ravel(b)
    signal = np.asarray(signal, dtype=float)
    if start is None:
        return scipy.signal.lfilter(b, a, signal, axis=-1)
    zi = scipy.signal.lfilter_zi(b, a)
    initial = zi * signal[..., :1]  # broadcast over the leading axes: one state per history
    return scipy.signal.lfilter(b, a, signal, axis=-1, zi=initial)[0]


def delayed(signal: np.ndarray, samples: float) -> np.ndarray:
    """``signal`` (..., n) delayed by a (fractional) number of samples: linear interpolation, zeros before the start."""
    if not (math.isfinite(samples) and samples >= 0):
        raise InputError(f"delay = {samples!r} samples: must be finite and >= 0")
    if abs(samples - round(samples)) < _WHOLE_SAMPLE:
        samples = float(round(samples))
    whole, fraction = int(math.floor(samples)), samples - math.floor(samples)
    signal = np.asarray(signal, dtype=float)
    n = signal.shape[-1]
    padded = np.concatenate([np.zeros(signal.shape[:-1] + (whole + 1,)), signal], axis=-1)
    # y[j] = (1 - f) x[j - whole] + f x[j - whole - 1]; padded[i] = x[i - whole - 1]
    later, earlier = padded[..., 1 : n + 1], padded[..., :n]
    return later if fraction == 0 else (1 - fraction) * later + fraction * earlier

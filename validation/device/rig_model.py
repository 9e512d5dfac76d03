"""What a device predicts for each row of a rig file (``rig_data``): the transmissibility of a sweep's row, the
resonance of a resonance table's, the damper's torque of a damper-alone test's, the pendulum at a time history's
sample. The one model every identification and every made rig file (``rig_synthesis``) evaluates, and each kind's
misfit."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.generated import mr_torque
from mrptmd.generated.parameters import PARAM_NAMES
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.rig import resonances
from mrptmd.validation.device.rig_data import RigData
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

# A rate below this share of a damper file's largest is the turning point of a cycle, where the torque crosses
# between its yield values through the pre-yield state the yield law does not describe: those rows are not fitted.
TURNING_RATE = 0.05
# A sweep row's steady states from two starts (rest, the harmonic start) closer than this share agree: the shooting's
# own agreement is far finer, a rig's repeatability coarser.
STEADY_STATE_SPREAD = 0.005


def torque_ratio(p) -> float:
    """Yield torque at the pendulum over the damper's own (Eq. 5 through the gearbox): one gear ratio."""
    at_damper = float(mr_torque.damper_yield_torque(3.0, p[: len(mr_torque.PARAM_NAMES)]))
    return float(DeviceForm().yield_torque(3.0, p)) / at_damper


def model_values(data: RigData, device: Mapping[str, float], form: DeviceForm) -> np.ndarray:
    """What the device predicts for each row of one file (transmissibility, resonance [Hz] or torque [N m])."""
    p = parameter_vector(device)
    rows = data.rows
    if data.kind == "frequency_response":
        runs = sine_response(
            rows["frequency_hz"].to_numpy(),
            rows["current_a"].to_numpy(),
            rows["amplitude_mm"].to_numpy() / 1000,
            p,
            device=form,
        )
        absolute = rows["reading"].to_numpy() == "absolute"
        return np.where(absolute, runs.absolute_transmissibility, runs.relative_transmissibility)
    if data.kind == "resonance":
        out = np.empty(len(rows))
        for amplitude, group in rows.groupby("amplitude_mm"):
            out[group.index] = resonances(form, group["current_a"].to_numpy(), amplitude / 1000, p)
        return out
    if data.kind == "damper":
        ratio = torque_ratio(p)
        return np.sign(rows["rate_rad_s"].to_numpy()) * form.yield_torque(rows["current_a"].to_numpy(), p) / ratio
    if data.kind == "time_history":
        return _time_history(data, p, form)
    raise InputError(f"{data.path}: {data.kind} data: no model of this kind")


def several_steady_states(data: RigData, device: Mapping[str, float], form: DeviceForm) -> np.ndarray:
    """The share by which each row's steady states from two starts differ: the one a run from rest reaches and the
    one from the describing function's upper branch. Only a frequency-response row has them (every other kind is a
    run from rest or no dynamics); above ``STEADY_STATE_SPREAD`` the row depends on the test's history (from rest,
    swept up or down), which a table does not record, so it is not a function of the constants. Two starts can show
    that a row has more than one steady state, never that it has one: with a play, a brake stronger than m g l parks
    the pendulum at whatever angle its history leaves (a continuum of states), and the rattle in the play can be
    chaotic (an independent model found both at 3 A, 3 mm, 2.3-5.4 Hz)."""
    if data.kind != "frequency_response":
        return np.zeros(len(data.rows))
    p = parameter_vector(device)
    rows = data.rows
    runs = [
        sine_response(
            rows["frequency_hz"].to_numpy(),
            rows["current_a"].to_numpy(),
            rows["amplitude_mm"].to_numpy() / 1000,
            p,
            device=form,
            start=start,
        )
        for start in ("harmonic", "rest")
    ]
    absolute = rows["reading"].to_numpy() == "absolute"
    harmonic, rest = (np.where(absolute, r.absolute_transmissibility, r.relative_transmissibility) for r in runs)
    return np.abs(np.log(rest / harmonic))


def base_acceleration(data: RigData) -> np.ndarray:
    """A time history's base acceleration [m/s^2]: as given, or the second difference of the base displacement
    (central inside, one-sided at the ends; a displacement at rest before and after its test, as a table's is)."""
    rows = data.rows
    if "base_acceleration_m_s2" in rows:
        return rows["base_acceleration_m_s2"].to_numpy(dtype=float)
    dt = float(np.median(np.diff(rows["time_s"].to_numpy())))
    displacement = rows["base_displacement_m"].to_numpy(dtype=float)
    return np.gradient(np.gradient(displacement, dt), dt)


def _time_history(data: RigData, p, form: DeviceForm) -> np.ndarray:
    """The pendulum's angle [rad] (or the mass's displacement against the frame, l_p sin(theta_p) [m]) at each
    sample: the real-time step (``realtime``) from rest at the file's rate, the base acceleration and the current held
    over each interval (zero-order hold, as a controller's samples are)."""
    from mrptmd.validation.device import realtime

    rows = data.rows
    dt = float(np.median(np.diff(rows["time_s"].to_numpy())))
    step = realtime.step_function(p, form, dt).mapaccum(len(rows) - 1)
    states = np.asarray(
        step(np.zeros(realtime.N_STATE), base_acceleration(data)[None, :-1], rows["current_a"].to_numpy()[None, :-1])
    )
    theta = np.concatenate([[0.0], states[1]])
    if "pendulum_angle_rad" in rows:
        return theta
    return float(p[list(PARAM_NAMES).index("l_p")]) * np.sin(theta)


def residuals(data: RigData, model: np.ndarray, observed: np.ndarray) -> np.ndarray:
    """A file's misfit in shares of what it measures, so that files of different kinds weigh alike: log-ratios
    of transmissibilities, resonances and torques (a torque of the wrong sign as far off as can be: not finite); a
    time history's differences over its RMS (it crosses zero)."""
    if data.kind == "time_history":
        scale = float(np.sqrt(np.mean(observed**2)))
        return (model - observed) / (scale if scale > 0 else 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.sign(model) == np.sign(observed), np.abs(model) / np.abs(observed), np.nan)
        return np.log(ratio)


def fitted_rows(data: RigData) -> np.ndarray:
    """Which rows of a file the fit uses: all, but a damper file's turning points (see ``TURNING_RATE``)."""
    if data.kind != "damper":
        return np.ones(len(data.rows), dtype=bool)
    rate = np.abs(data.rows["rate_rad_s"].to_numpy())
    return rate > TURNING_RATE * rate.max()


def measured(data: RigData) -> np.ndarray:
    """What a file measured, in the unit ``model_values`` predicts it in."""
    column = {"frequency_response": "transmissibility", "resonance": "resonance_hz", "damper": "torque_nm"}.get(
        data.kind
    )
    if column is None:  # a time history measures the pendulum one way or the other
        column = "pendulum_angle_rad" if "pendulum_angle_rad" in data.rows else "mass_displacement_m"
    return data.rows[column].to_numpy(dtype=float)

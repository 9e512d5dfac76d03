"""What a device predicts for each row of a rig file (``rig_data``): the transmissibility of a sweep's row, the
resonance of a resonance table's, the damper's torque of a damper-alone test's. The one model every identification
and every made rig file (``rig_synthesis``) evaluates."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.generated import mr_torque
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.rig import resonances
from mrptmd.validation.device.rig_data import RigData
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

# A rate below this share of a damper file's largest is the turning point of a cycle, where the torque crosses
# between its yield values through the pre-yield state the yield law does not describe: those rows are not fitted.
TURNING_RATE = 0.05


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
    raise InputError(
        f"{data.path}: {data.kind} data: not yet fitted by identify (frequency_response, resonance, damper)"
    )


def fitted_rows(data: RigData) -> np.ndarray:
    """Which rows of a file the fit uses: all, but a damper file's turning points (see ``TURNING_RATE``)."""
    if data.kind != "damper":
        return np.ones(len(data.rows), dtype=bool)
    rate = np.abs(data.rows["rate_rad_s"].to_numpy())
    return rate > TURNING_RATE * rate.max()


def measured(data: RigData) -> np.ndarray:
    column = {"frequency_response": "transmissibility", "resonance": "resonance_hz", "damper": "torque_nm"}
    return data.rows[column[data.kind]].to_numpy(dtype=float)

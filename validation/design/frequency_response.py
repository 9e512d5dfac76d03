"""The building's frequency response to ground acceleration, without and with a system's TMD (python-control).

Three linear models of the design's building (``evaluate.Setting``) and one system (a candidate dict):

- ``no_tmd``: the floors with the paper's device held rigid (``identification.rigid_device_matrices``), the no-TMD
  building every ratio of the design is taken against;
- ``locked``: the system's pendulum as a linear passive TMD, the damper locked: the device's stick mode, the
  pendulum on the torsional spring through the gearbox (the stick stiffness k_p of its ``DeviceForm``) and on the
  gearbox's viscous loss c_GB (``generated.building.linear_second_order``, whose K leaves the spring out);
- ``mr_equivalent``: the MR device equivalent-linear at a current and a stated stroke amplitude X (mm of the mass
  in its frame, so an angle theta_A = asin(X/l_p)). Where the yield angle theta_y = T_y(I)/k_p holds theta_A the
  damper never slips over the swing and the device *is* its stick mode (``locked``). Above it the element is the
  Jenkin describing function at theta_A (``device.jenkin``): the secant stiffness k_eq(theta_A) and the viscous
  c_eq = 4 T_y (theta_A - theta_y)/(pi omega theta_A^2) that takes the slider's energy per cycle. That c_eq falls
  as 1/omega (friction dissipates per cycle, not per speed); it is taken at the no-TMD building's first mode,
  where the TMD acts and the peaks lie, so that the model is one linear system. The gear play and the creep of
  some device forms are not in it: a linearisation of the published element on the form's stiffness and yield.

Outputs (input: the ground acceleration a_g): ``top_displacement``, the 5th floor's displacement relative to the
ground over a_g [s^2] (times omega^2 it is the displacement transmissibility), and ``top_acceleration``, its
absolute acceleration over a_g [-]. A no-TMD building of first-mode damping ratio zeta peaks near f_1 at about
Gamma*phi_5/(2 zeta) in absolute acceleration (tested against the modal closed form).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import control as ct
import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.generated import building as generated_building
from mrptmd.generated import parameters as table
from mrptmd.validation.building import identification
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.design import evaluate
from mrptmd.validation.design.comparators import mass_ratio
from mrptmd.validation.design.space import device_overrides
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.jenkin import describing_function
from mrptmd.validation.result_files import write_design_file

SYSTEMS = ("no_tmd", "locked", "mr_equivalent")
OUTPUTS = {
    "top_displacement": ("5th-floor displacement relative to the ground over ground acceleration", "s^2"),
    "top_acceleration": ("5th-floor absolute acceleration over ground acceleration", "-"),  # "-": a pure ratio
}
COLUMNS = ("system", "output", "frequency_hz", "magnitude", "phase_deg", "unit")
# The default band: from a quarter of the first mode to four times it, past the no-TMD building's second mode
# (2.9 f_1 for uniform storeys), on a grid fine enough to hold a 2 % damped peak (half-power width 4 % of f_1).
BAND = (0.25, 4.0)
POINTS = 1200
PENDULUM = generated_building.COORDINATE_NAMES.index("theta_p")
TOP = generated_building.COORDINATE_NAMES.index("u_5")


def linear_model(m, c, k, g, top: int) -> ct.StateSpace:
    """M q'' + C q' + K q = g a_g as a python-control system: input a_g, outputs (q_top, q_top'' + a_g)."""
    m, c, k = (np.asarray(x, dtype=float) for x in (m, c, k))
    g = np.asarray(g, dtype=float).reshape(-1)
    n = m.shape[0]
    m_inv_k, m_inv_c, m_inv_g = np.linalg.solve(m, k), np.linalg.solve(m, c), np.linalg.solve(m, g)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv_k, -m_inv_c]])
    b = np.concatenate([np.zeros(n), m_inv_g])[:, None]
    c_out = np.vstack([np.eye(2 * n)[top], a[n + top]])
    d_out = np.array([[0.0], [m_inv_g[top] + 1.0]])  # the absolute acceleration adds the ground's own
    return ct.ss(a, b, c_out, d_out, inputs=["a_g"], outputs=list(OUTPUTS))


def no_tmd_model(setting) -> ct.StateSpace:
    m, c, k, g = identification.rigid_device_matrices(setting.p_building(None))
    return linear_model(m, c, k, g, top=identification.FLOORS - 1)


def tmd_model(setting, system: dict, k_eq: float, c_eq: float) -> ct.StateSpace:
    """The building with the system's pendulum on an element of stiffness ``k_eq`` and damping ``c_eq`` (beside
    c_GB) at the pendulum [N*m/rad, N*m*s/rad]."""
    m, c, k, g = generated_building.linear_second_order(setting.p_building(device_overrides(system)))
    c, k = c.copy(), k.copy()
    k[PENDULUM, PENDULUM] += k_eq
    c[PENDULUM, PENDULUM] += c_eq
    return linear_model(m, c, k, g[:, 0], top=TOP)


@dataclass(frozen=True)
class Linearisation:
    """Which equivalent-linear element a system's MR device is at a current and a stroke, and its constants."""

    state: str  # "stick" (the damper holds over the swing: the locked model) or "slip" (the describing function)
    current_a: float
    stroke_mm: float
    theta_amplitude_rad: float
    theta_yield_rad: float
    k_eq_nm_per_rad: float
    c_eq_nms_per_rad: float  # beside the gearbox's c_GB
    reference_hz: float  # where c_eq takes the slider's energy per cycle: the no-TMD building's first mode


def _number(value) -> bool:
    return isinstance(value, int | float | np.floating) and not isinstance(value, bool) and math.isfinite(value)


def linearise(system: dict, setting, current_a: float, stroke_mm: float) -> Linearisation:
    p = setting.p_building(device_overrides(system))
    l_p = float(p[table.PARAM_NAMES.index("l_p")])
    low, high = table.CURRENT_RANGE_A
    if not (_number(current_a) and low <= current_a <= high):
        raise InputError(f"current_a = {current_a!r}: the damper's current, allowed [{low:g}, {high:g}] A")
    if not (_number(stroke_mm) and 0 < stroke_mm < 1000 * l_p):
        raise InputError(
            f"stroke_mm = {stroke_mm!r}: the pendulum's stroke amplitude, allowed (0, {1000 * l_p:g}) mm (up to its "
            "length l_p)"
        )
    form = device_form(system)
    k_p, t_y = float(form.stiffness(p)), float(form.yield_torque(current_a, p))
    theta_a, theta_y = float(np.arcsin(stroke_mm / (1000 * l_p))), t_y / k_p
    reference_hz = setting.first_mode_hz
    k_eq, c_eq = describing_function(theta_a, k_p, t_y, 2 * np.pi * reference_hz)
    state = "slip" if theta_a > theta_y else "stick"
    return Linearisation(
        state, float(current_a), float(stroke_mm), theta_a, theta_y, float(k_eq), float(c_eq), reference_hz
    )


def device_form(system: dict) -> DeviceForm:
    """The damper's law a system runs with (as ``evaluate.simulate`` runs it): a tmd's damper locked."""
    return DeviceForm(**(evaluate.LOCKED_FORM if system["controller"] == "tmd" else system.get("form", {})))


def tuned_current(system: dict, setting) -> float:
    """The current a system holds for a motion at the frequency its controller is tuned to (``Setting.target_hz``):
    its constant current (passive; 0 A for a tmd, whose damper is locked), Eq. 24 with its saturation there (the
    paper's controller), or the start its controller takes, its own law there at the held 10 mm under its ceiling
    (``evaluate.controller_for``: the passive-on tuning)."""
    kind = system["controller"]
    if kind in ("passive", "tmd"):
        return float(system["current_a"])
    if kind == "eq24":
        return StftController(**dict(setting.controller)).current_for(setting.target_hz)
    if kind == "no_tmd":
        raise InputError("controller 'no_tmd': the device is held rigid, so no current tunes it")
    law, _ = evaluate.device_law(device_overrides(system), system.get("form"))
    return float(evaluate.controller_for(system, setting, law).initial_current_a)


def default_frequencies(setting) -> np.ndarray:
    return np.geomspace(BAND[0] * setting.first_mode_hz, BAND[1] * setting.first_mode_hz, POINTS)


def _rows(name: str, model: ct.StateSpace, frequency_hz: np.ndarray) -> pd.DataFrame:
    response = ct.frequency_response(model, 2 * np.pi * frequency_hz).complex[:, 0, :]
    frames = []
    for k, (output, (_, unit)) in enumerate(OUTPUTS.items()):
        frames.append(
            pd.DataFrame(
                {
                    "system": name,
                    "output": output,
                    "frequency_hz": frequency_hz,
                    "magnitude": np.abs(response[k]),
                    "phase_deg": np.degrees(np.angle(response[k])),
                    "unit": unit,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def responses(
    system: dict, setting, *, stroke_mm: float, current_a: float | None = None, frequency_hz=None
) -> tuple[pd.DataFrame, Linearisation]:
    """The tidy frame (``COLUMNS``) of the three models of ``SYSTEMS`` at ``frequency_hz`` (default
    ``default_frequencies``), and the MR device's linearisation at ``current_a`` (default ``tuned_current``) and
    ``stroke_mm``."""
    if system["controller"] == "no_tmd":
        raise InputError("controller 'no_tmd': no TMD to linearise; its response is the 'no_tmd' model of any system")
    frequency_hz = default_frequencies(setting) if frequency_hz is None else np.asarray(frequency_hz, dtype=float)
    if frequency_hz.ndim != 1 or frequency_hz.size == 0 or not np.all(np.isfinite(frequency_hz) & (frequency_hz > 0)):
        raise InputError("frequency_hz: a non-empty list of finite frequencies > 0 Hz")
    current_a = tuned_current(system, setting) if current_a is None else current_a
    element = linearise(system, setting, current_a, stroke_mm)
    p = setting.p_building(device_overrides(system))
    k_p = float(device_form(system).stiffness(p))
    models = {
        "no_tmd": no_tmd_model(setting),
        "locked": tmd_model(setting, system, k_p, 0.0),
        "mr_equivalent": tmd_model(setting, system, element.k_eq_nm_per_rad, element.c_eq_nms_per_rad),
    }
    frame = pd.concat([_rows(name, model, frequency_hz) for name, model in models.items()], ignore_index=True)
    return frame, element


def peaks(frame: pd.DataFrame) -> pd.DataFrame:
    """The largest magnitude of each (system, output) and where it lies (over the frame's frequencies)."""
    keys = [c for c in ("design", "system", "output") if c in frame.columns]
    top = frame.loc[frame.groupby(keys, sort=False)["magnitude"].idxmax()]
    return top.rename(columns={"frequency_hz": "peak_hz", "magnitude": "peak_magnitude"})[
        [*keys, "peak_hz", "peak_magnitude", "unit"]
    ].reset_index(drop=True)


def write(out: Path, systems: dict[str, dict], setting, stroke_mm: dict[str, float]) -> tuple[Path, Path]:
    """``frequency_responses.csv`` (every design's ``responses``, a ``design`` column first) and
    ``frequency_peaks.csv`` (their ``peaks``, with each design's mu, current, stroke and linearisation) in ``out``.

    ``systems``: name -> system, no-TMD ones left out; ``stroke_mm``: name -> the stroke amplitude its MR device is
    linearised at (the median over the design's motions of its ``pendulum_stroke_mm`` is the stroke it lives at).
    """
    missing = [name for name in systems if name not in stroke_mm]
    if missing:
        raise InputError(f"stroke_mm: no stroke amplitude for {', '.join(map(repr, missing))}")
    frames, facts = [], []
    for name, system in systems.items():
        frame, element = responses(system, setting, stroke_mm=stroke_mm[name])
        frames.append(frame.assign(design=name)[["design", *COLUMNS]])
        facts.append({"design": name, "mu": mass_ratio(system, setting), **asdict(element)})
    curves = pd.concat(frames, ignore_index=True)
    summary = peaks(curves).merge(pd.DataFrame(facts), on="design")
    responses_path, peaks_path = Path(out) / "frequency_responses.csv", Path(out) / "frequency_peaks.csv"
    write_design_file(out, "frequency_responses.csv", curves)
    write_design_file(out, "frequency_peaks.csv", summary)
    return responses_path, peaks_path

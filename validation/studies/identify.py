"""An MR-PTMD identified from a rig's own tests: the constants the data can fix, fitted by the studies' calibration
routine, each with its 90 % band, and a verdict on each constant the data cannot fix and why.

What each kind of rig data informs (``rig_data``):

- a frequency-response table and a time history: the device's dynamics, so the spring ``k_t``, the gearbox damping
  ``c_GB`` and the chosen form's constants (its torque scale, play, creep or carrier compliance);
- Figure 6's resonance table: the spring and the yield law (a resonance says nothing of the damping);
- the damper alone on a torque rig: the yield law only (its torque scale and offset).

The fit is ``numerics.calibration.global_calibrate`` in the logarithms of the constants (a Sobol screen, then
trust-region least squares to its own convergence test), on each file's misfit in shares of what it measures
(``rig_model.residuals``: log-ratios of transmissibilities, resonances and torques; a time history's differences over
its RMS) so that files of different kinds weigh alike. The bands are the Gauss-Newton (Laplace)
covariance at the optimum with the noise variance estimated from the residuals (``numerics.posterior.laplace``), at
the first difference step below which it stops moving (``settled_laplace``). A fit with a play starts from the play
screen instead (``identify_play``), and a sweep row whose steady state at the identified device depends on where a run
starts (from rest, from the harmonic start) leaves no constant identified: a table does not say how the rig reached
it.

A constant is *identified* when the fit converged, at least two of its starts agree on the lowest optimum (one alone
is a valley among several), it is not at a bound, its 90 % band spans less than a factor
``IDENTIFIED_SPAN`` and no other fitted constant moves with it (|correlation| below ``CONFOUNDED``); otherwise the
verdict says which of these failed. A constant no file informs is held at its value, with its source.

The form's torque scale and offset are carried into a parameter file exactly: Eq. 5 is linear in the yield-stress
coefficients, so kappa scales tau_0, tau_1 and tau_2, and an offset at the pendulum is a constant yield stress.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.generated import parameters as table
from mrptmd.validation.device.forms import FORM_CONSTANTS, FORMS, DeviceForm
from mrptmd.validation.device.rig_data import RigData
from mrptmd.validation.device.rig_model import (
    STEADY_STATE_SPREAD,
    TURNING_RATE,
    fitted_rows,
    measured,
    model_values,
    residuals,
    several_steady_states,
    torque_ratio,
)
from mrptmd.validation.numerics.calibration import Calibration, Search, global_calibrate
from mrptmd.validation.numerics.posterior import Laplace, Problem, laplace
from mrptmd.validation.parameters import parameter_values, parameter_vector
from mrptmd.validation.studies.identify_play import PLAY, PLAY_SCREEN, PlayScreen, PlayStarts, play_starts

DYNAMIC = frozenset(("frequency_response", "time_history"))
IDENTIFIED_SPAN = 2.0  # a 90 % band narrower than high/low = 2 fixes a constant; wider, the data leave it loose
CONFOUNDED = 0.98  # two constants this correlated move together: the data fix their combination, not each
# Rows beyond the constants: the noise is estimated from them, and from fewer a band has no estimate to rest on (a
# Student t quantile for 2 degrees of freedom is 2.9 against the normal 1.6: the band would be half its true width).
MIN_FREEDOM = 5
SEARCH = Search(evaluations=400, screen=16, refine=2, seed=0, diff_step=1e-4)
# The difference steps Laplace's bands are tried at, and the share by which two in a row may differ and be settled.
BAND_STEPS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
BAND_SETTLED = 0.05


@dataclass(frozen=True)
class Constant:
    """A constant an identification may fit: where it lives (a device parameter or a form constant), its bounds
    (the fit's, in its unit), the data kinds that inform it."""

    name: str
    unit: str
    description: str
    low: float
    high: float
    home: str  # "device" or "form"
    informed_by: frozenset[str]
    # Fitted in its logarithm (a positive constant, known to a factor), or as it is where none is a value the data may
    # want (no offset, no play): a log coordinate would put a floor under it and bias the others to make up for it.
    scale: str = "log"

    def coordinate(self, value: float) -> float:
        return math.log(value) if self.scale == "log" else float(value)

    def value(self, coordinate: float) -> float:
        return math.exp(coordinate) if self.scale == "log" else float(coordinate)


CONSTANTS = {
    c.name: c
    for c in (
        Constant("k_t", "N*m/rad", "torsional spring stiffness", 0.05, 50.0, "device", DYNAMIC | {"resonance"}),
        Constant("c_GB", "N*m*s/rad", "gearbox viscous damping on the pendulum rate", 1e-5, 1.0, "device", DYNAMIC),
        Constant("kappa", "", "MR torque scale on Eq. 5", 0.02, 20.0, "form", DYNAMIC | {"resonance", "damper"}),
        Constant(
            "torque_offset_nm",
            "N*m",
            "current-independent yield torque at the pendulum",
            0.0,
            2.0,
            "form",
            DYNAMIC | {"damper"},
            "linear",
        ),
        Constant("gap_rad", "rad", "half-width of the gear play at the pendulum", 0.0, 0.2, "form", DYNAMIC, "linear"),
        Constant("creep_damping_nms", "N*m*s/rad", "pre-yield creep dashpot at 0 A", 1e-3, 1e3, "form", DYNAMIC),
        Constant("carrier_stiffness_nm_per_rad", "N*m/rad", "pre-yield carrier stiffness", 0.1, 1e4, "form", DYNAMIC),
    )
}
DEFAULT_FORM = "torque_scale"


@dataclass(frozen=True)
class Verdict:
    name: str
    fitted: bool
    identified: bool
    reason: str


@dataclass(frozen=True)
class Identification:
    """The identified device: every constant's value, band and verdict (``constants``: one row each), the form, the
    fit's convergence record, and each data row beside the identified model (``residuals``)."""

    form: DeviceForm
    device: dict[str, float]  # the device parameter overrides, the identified ones among them
    constants: pd.DataFrame
    residuals: pd.DataFrame
    calibration: Calibration | None
    kinds: tuple[str, ...]
    notes: tuple[str, ...] = field(default=())
    x: np.ndarray | None = None  # the optimum in the fit's coordinates
    standard_errors: np.ndarray | None = None  # Laplace's, in the fit's coordinates
    # On request (``identify_uncertainty``): each constant's profile, the posterior's summary and whether its chain
    # converged.
    profiles: pd.DataFrame | None = None
    posterior: pd.DataFrame | None = None
    posterior_converged: bool | None = None
    play_search: PlayStarts | None = None  # how a fit with a play found its starts

    @property
    def converged(self) -> bool:
        return self.calibration is not None and self.calibration.converged

    @property
    def unidentified(self) -> tuple[str, ...]:
        rows = self.constants[self.constants["fitted"] & ~self.constants["identified"]]
        return tuple(rows["name"])


def fitted_constants(form: str, kinds: Sequence[str]) -> tuple[list[str], dict[str, str]]:
    """The constants these data and this form let a fit try, and why each other is held."""
    if form not in FORMS:
        raise InputError(f"form {form!r}: one of {', '.join(FORMS)}")
    kinds = set(kinds)
    fitted, held = [], {}
    for name, constant in CONSTANTS.items():
        if constant.home == "form" and name not in FORM_CONSTANTS[form]:
            held[name] = f"not a constant of the {form} form"
        elif not constant.informed_by & kinds:
            given = ", ".join(sorted(kinds))
            held[name] = f"no {given} data informs it ({', '.join(sorted(constant.informed_by))} would)"
        else:
            fitted.append(name)
    for name in FORM_CONSTANTS[form]:
        if name not in CONSTANTS:
            held[name] = "held at its default (the identification does not fit it)"
    return fitted, held


def _device_and_form(names, values, base: Mapping[str, float], form: str) -> tuple[dict, DeviceForm]:
    device = dict(base)
    constants = {}
    for name, value in zip(names, values, strict=True):
        (device if CONSTANTS[name].home == "device" else constants)[name] = float(value)
    return device, DeviceForm(form, **constants)


def _check_data(files: Sequence[RigData]) -> None:
    if not files:
        raise InputError("identify needs at least one rig file (--rig FILE)")
    for data in files:
        if data.kind == "resonance" and (data.rows["reading"] != "absolute").any():
            raise InputError(
                f"{data.path}: column reading: relative resonances are not modelled; the rig's resonance is read "
                "from the absolute transmissibility (Figure 6)"
            )
        if data.kind == "damper" and fitted_rows(data).sum() < 2:
            raise InputError(f"{data.path}: fewer than 2 rows turning faster than {TURNING_RATE:.0%} of the largest")


@dataclass(frozen=True)
class IdentifyProblem:
    """What a fit of rig files minimises: the fitted constants (``names``), their bounds and start in the fit's
    coordinates (``CONSTANTS[name].coordinate``), each file's misfit and the model's values of the fitted rows."""

    files: tuple[RigData, ...]
    form: str
    base: dict[str, float]
    names: tuple[str, ...]
    held: dict[str, str]
    low: np.ndarray
    high: np.ndarray
    start: np.ndarray
    used: tuple[np.ndarray, ...]
    observed: np.ndarray

    def values(self, x) -> np.ndarray:
        """The constants' values at the fit's coordinates ``x``."""
        return np.array([CONSTANTS[n].value(xi) for n, xi in zip(self.names, x, strict=True)])

    def device(self, x) -> tuple[dict, DeviceForm]:
        return _device_and_form(self.names, self.values(x), self.base, self.form)

    def predict(self, x) -> np.ndarray:
        device, device_form = self.device(x)
        return np.concatenate(
            [model_values(data, device, device_form)[rows] for data, rows in zip(self.files, self.used, strict=True)]
        )

    def misfit(self, x) -> np.ndarray:
        try:
            device, device_form = self.device(x)
            return np.concatenate(
                [
                    residuals(data, model_values(data, device, device_form)[rows], measured(data)[rows])
                    for data, rows in zip(self.files, self.used, strict=True)
                ]
            )
        except InputError:
            return np.full(self.observed.size, np.nan)  # a device the solver cannot run: the fit steps away from it

    def problem(self, best=None) -> Problem:
        """As the posterior's routines take it (``numerics.posterior.Problem``)."""
        best = None if best is None else np.asarray(best, dtype=float)
        return Problem(self.names, self.low, self.high, self.misfit, self.predict, self.observed, best)


def identify_problem(files: Sequence[RigData], form: str, base: Mapping[str, float] | None) -> IdentifyProblem:
    """The fit these files, this form and this device make (every file and value checked first)."""
    files = tuple(files)
    _check_data(files)
    base = {name: float(value) for name, value in (base or {}).items()}
    parameter_values(base)  # each checked by name, unit and range before any work
    kinds = tuple(dict.fromkeys(data.kind for data in files))
    names, held = fitted_constants(form, kinds)
    nominal = {**dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True)), **base}
    start = []
    for name in names:
        constant = CONSTANTS[name]
        value = nominal[name] if constant.home == "device" else getattr(DeviceForm(form), name)
        if not math.isfinite(value) or (value <= 0 and constant.scale == "log"):
            value = math.sqrt(constant.low * constant.high)
        start.append(constant.coordinate(min(max(value, constant.low), constant.high)))
    used = tuple(fitted_rows(data) for data in files)
    return IdentifyProblem(
        files,
        form,
        base,
        tuple(names),
        held,
        np.array([CONSTANTS[n].coordinate(CONSTANTS[n].low) for n in names]),
        np.array([CONSTANTS[n].coordinate(CONSTANTS[n].high) for n in names]),
        np.array(start),
        used,
        np.concatenate([measured(data)[rows] for data, rows in zip(files, used, strict=True)]),
    )


def identify(
    files: Sequence[RigData],
    form: str = DEFAULT_FORM,
    base: Mapping[str, float] | None = None,
    search: Search = SEARCH,
    progress: Callable[[str], None] | None = None,
    play_screen: PlayScreen = PLAY_SCREEN,
) -> Identification:
    """Fit the constants the rig files inform, for the device ``base`` (the paper's, with these overrides: the
    pendulum's mass and length, the gears, which a rig's tests hold), with the damper law ``form``. A fit with a play
    starts from the play screen (``identify_play``) rather than a Sobol design over every bound."""
    fit = identify_problem(files, form, base)
    names, x, calibration, play = fit.names, fit.start, None, None
    if names:
        if progress:
            progress(f"fitting {', '.join(names)} ({form}) to {fit.observed.size} rows of {len(fit.files)} file(s)")
        if PLAY in names:
            scales = [CONSTANTS[n].scale for n in names]
            play = play_starts(fit.misfit, names, fit.low, fit.high, x, scales, search, play_screen, progress)
            calibration = global_calibrate(
                fit.misfit,
                fit.low,
                fit.high,
                starts=play.starts,
                search=replace(search, refine=0, diff_step=play_screen.diff_step),
                names=names,
            )
        else:
            calibration = global_calibrate(fit.misfit, fit.low, fit.high, starts=[x], search=search, names=names)
        x = calibration.x
    device, device_form = fit.device(x)
    verdicts, bands, se = _verdicts(fit, x, calibration, _history_dependent_rows(fit, device, device_form))
    nominal = {**dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True)), **fit.base}
    constants = _constant_table(names, fit.held, x, bands, verdicts, nominal, form)
    table_rows = _residual_table(fit.files, fit.used, device, device_form)
    kinds = tuple(dict.fromkeys(data.kind for data in fit.files))
    notes = _design_notes(fit.files)
    return Identification(
        device_form, device, constants, table_rows, calibration, kinds, notes, x, se, play_search=play
    )


def settled_laplace(problem: Problem, x) -> tuple[Laplace, bool]:
    """Laplace's bands at the first difference step below which they stop moving (``BAND_STEPS``, each a tenth of
    the last), and whether they did. A step far wider than a band measures a secant across it: a play's band is a few
    microradians, and a step of 1e-4 rad made its band five times too narrow (the truth outside it by 6 of them)."""
    last = None
    for step in BAND_STEPS:
        found = laplace(problem, x, diff_step=step, singular="pseudo_inverse")
        se = found.standard_errors
        if last is not None and np.allclose(se, last, rtol=BAND_SETTLED, atol=0.0, equal_nan=True):
            return found, True
        last = se
    return found, False


def _history_dependent_rows(fit: IdentifyProblem, device, device_form) -> tuple[int, int, float]:
    """(fitted sweep rows whose steady state at the identified device depends on where a run starts, fitted sweep
    rows, the largest spread between starts): such a row's reading depends on how the rig reached it (``rig_model``)."""
    several, sweep_rows, spread = 0, 0, 0.0
    for data, rows in zip(fit.files, fit.used, strict=True):
        if data.kind != "frequency_response":
            continue
        try:
            shares = several_steady_states(data, device, device_form)[rows]
        except InputError:  # not solved from both starts: whether the rows have one steady state is not known
            shares = np.full(int(rows.sum()), np.inf)
        several += int((shares > STEADY_STATE_SPREAD).sum())
        sweep_rows += int(rows.sum())
        spread = max(spread, float(shares.max(initial=0.0)))
    return several, sweep_rows, spread


def _spread_words(spread: float) -> str:
    if not math.isfinite(spread):
        return "the run from one of the two starts, from rest and from the harmonic start, failed"
    return f"from rest and from the harmonic start they differ by up to {math.expm1(spread):.0%}"


def _verdicts(fit: IdentifyProblem, x, calibration, history=(0, 0, 0.0)):
    """Each fitted constant's 90 % band (in the fit's coordinates) and verdict; ``history`` is
    ``_history_dependent_rows``'s count."""
    names, low, high, observed = fit.names, fit.low, fit.high, fit.observed
    if not names:
        return {}, {}, np.array([])
    k = len(names)
    bands, verdicts = {}, {}
    problem = fit.problem()
    try:
        found, settled = settled_laplace(problem, x)
        se, correlation = found.standard_errors, found.correlation
    except InputError as err:  # too few rows for the constants, or a run that failed at a difference step
        verdicts = {n: Verdict(n, True, False, str(err)) for n in names}
        return verdicts, {n: (math.nan, math.nan) for n in names}, np.full(k, np.nan)
    z = 1.6448536269514722  # the two-sided 90 % normal quantile
    for i, name in enumerate(names):
        # A band does not reach past what the constant can be (no negative play), though the normal one would.
        bands[name] = (max(x[i] - z * se[i], low[i]), min(x[i] + z * se[i], high[i]))
        constant = CONSTANTS[name]
        if not np.isfinite(se[i]):
            span = math.inf
        elif constant.scale == "log":
            span = math.exp(2 * z * se[i])
        else:  # the band's ends as a ratio, as a log constant's: one that reaches down to 0 spans any factor
            lower_end = x[i] - z * se[i]
            span = (x[i] + z * se[i]) / lower_end if lower_end > 0 else math.inf
        partners = [
            (names[j], correlation[i, j])
            for j in range(k)
            if j != i and np.isfinite(correlation[i, j]) and abs(correlation[i, j]) >= CONFOUNDED
        ]
        step = max(abs(x[i]), 1.0) * SEARCH.diff_step
        if calibration is not None and not calibration.converged:
            reason = f"the fit did not converge ({calibration.status}): no constant is a result"
        elif history[0]:
            reason = (
                f"at {history[0]} of {history[1]} sweep rows the identified device's steady state depends on where a "
                f"run starts ({_spread_words(history[2])}):"
                " a table does not say how the rig reached it, so no constant is a result (a time history from rest "
                "does)"
            )
        elif not settled:
            reason = (
                f"its band moved with the difference step down to {BAND_STEPS[-1]:g} (by more than "
                f"{BAND_SETTLED:.0%}): the cost is not smooth at the band's scale, so the band is no result"
            )
        elif calibration is not None and len(calibration.starts) >= 2 and calibration.agreeing < 2:
            # One start's optimum and no other's: the valley is one of several, and a band around it says nothing of
            # the others (a play's sweep: its costs are rough, and the lowest start can be far from the truth).
            reason = (
                f"the fit's starts found different optima ({calibration.agreeing} of {len(calibration.starts)} "
                "agree on the lowest): the global optimum is not established, so no band is a result"
            )
        elif observed.size - k < MIN_FREEDOM:
            reason = (
                f"{observed.size} rows for {k} constants leave {observed.size - k} to estimate the noise from "
                f"(identified from {MIN_FREEDOM}): the fit passes through the data, its band is no band"
            )
        elif x[i] - low[i] < 10 * step or high[i] - x[i] < 10 * step:
            side = "lower" if x[i] - low[i] < 10 * step else "upper"
            reason = (
                f"at its {side} bound ({constant.value(low[i] if side == 'lower' else high[i]):.4g}): the data push it "
                "there (the fit wants it past the bound, or none of it)"
            )
        elif se[i] == 0 or not np.isfinite(se[i]):
            reason = "the data do not move the fit along it (no variance from them)"
        elif partners:
            with_ = ", ".join(f"{n} (r = {r:+.3f})" for n, r in partners)
            reason = f"moves with {with_}: the data fix their combination, not each"
        elif constant.scale == "linear" and x[i] - z * se[i] <= low[i]:
            reason = f"its 90 % band reaches {constant.value(low[i]):g}: the data cannot tell it from none"
        elif span >= IDENTIFIED_SPAN:
            reason = f"its 90 % band spans a factor {span:.3g} (identified below {IDENTIFIED_SPAN:g})"
        else:
            reason = ""
        verdicts[name] = Verdict(name, True, reason == "", reason or "identified")
    return verdicts, bands, se


def _constant_table(names, held, x, bands, verdicts, nominal, form) -> pd.DataFrame:
    rows = []
    for i, name in enumerate(names):
        c = CONSTANTS[name]
        lo, hi = bands.get(name, (math.nan, math.nan))
        v = verdicts[name]
        rows.append(
            {
                "name": name,
                "unit": c.unit,
                "description": c.description,
                "fitted": True,
                "identified": v.identified,
                "value": c.value(x[i]),
                "low_90": c.value(lo),
                "high_90": c.value(hi),
                "verdict": v.reason,
                "source": "identified from the rig files",
            }
        )
    form_defaults = DeviceForm(form)
    rows_by_name = {row["name"]: row for row in table.PARAMETER_TABLE}
    for name, why in held.items():
        if name not in CONSTANTS and name not in FORM_CONSTANTS.get(form, ()):
            continue
        home = CONSTANTS[name].home if name in CONSTANTS else "form"
        if home == "form" and name not in FORM_CONSTANTS[form]:
            continue  # not the chosen form's: nothing to hold
        value = nominal[name] if home == "device" else getattr(form_defaults, name)
        source = rows_by_name[name]["source"] if home == "device" else f"the {form} form's default"
        unit = CONSTANTS[name].unit if name in CONSTANTS else ""
        description = CONSTANTS[name].description if name in CONSTANTS else name
        rows.append(
            {
                "name": name,
                "unit": unit,
                "description": description,
                "fitted": False,
                "identified": False,
                "value": float(value),
                "low_90": math.nan,
                "high_90": math.nan,
                "verdict": f"held: {why}",
                "source": source,
            }
        )
    return pd.DataFrame(rows, columns=CONSTANT_COLUMNS)


CONSTANT_COLUMNS = (
    "name",
    "unit",
    "description",
    "fitted",
    "identified",
    "value",
    "low_90",
    "high_90",
    "verdict",
    "source",
)
RESIDUAL_COLUMNS = ("file", "kind", "row", "x_name", "x", "group", "fitted", "measured", "model", "misfit")
# What a report draws each kind's rows against, and how it groups them into curves.
AXES = {
    "frequency_response": ("frequency_hz", lambda r: f"{r.current_a:g} A, {r.amplitude_mm:g} mm, {r.reading}"),
    "resonance": ("current_a", lambda r: f"{r.amplitude_mm:g} mm"),
    "damper": ("rate_rad_s", lambda r: f"{r.current_a:g} A"),
    "time_history": ("time_s", lambda r: "the test"),
}


def _residual_table(files, used, device, form) -> pd.DataFrame:
    frames = []
    for data, rows in zip(files, used, strict=True):
        model, observed = model_values(data, device, form), measured(data)
        x_name, group = AXES[data.kind]
        frames.append(
            pd.DataFrame(
                {
                    "file": data.path.name,
                    "kind": data.kind,
                    "row": np.arange(len(observed)),
                    "x_name": x_name,
                    "x": data.rows[x_name].to_numpy(dtype=float),
                    "group": [group(r) for r in data.rows.itertuples()],
                    "fitted": rows,
                    "measured": observed,
                    "model": model,
                    "misfit": residuals(data, model, observed),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)[list(RESIDUAL_COLUMNS)]


def _design_notes(files) -> tuple[str, ...]:
    """What the tests' design leaves out, said before any verdict: one current cannot show the yield law's growth
    with current, one amplitude cannot show what depends on amplitude (the play, the yielding's share of a cycle)."""
    dynamic = [d for d in files if d.kind in (*DYNAMIC, "resonance")]
    notes = []
    if dynamic:
        currents = np.unique(np.concatenate([d.currents() for d in dynamic]))
        swept = [d.amplitudes() for d in dynamic if d.kind != "time_history"]  # a history's amplitude is its own
        amplitudes = np.unique(np.concatenate(swept)) if swept else np.array([])
        if currents.size < 2:
            notes.append(
                f"one current ({currents[0]:g} A): the tests cannot tell the spring from the damper's yield law, "
                "whose change with current is what separates them"
            )
        if amplitudes.size == 1:
            notes.append(
                f"one base amplitude ({amplitudes[0]:g} mm): what depends on amplitude (a play, the share of a "
                "cycle the damper yields) is seen at one point only"
            )
    return tuple(notes)


def parameter_file_device(result: Identification) -> dict[str, float]:
    """The identified device as [device] values of a parameter file: the fitted device constants, and the form's
    torque scale and offset carried into Eq. 5's yield-stress coefficients (exactly: Eq. 5 is linear in them)."""
    values = dict(parameter_values(result.device))
    device = {name: values[name] for name in result.device}
    form = result.form
    if form.kappa != 1.0 or form.torque_offset_nm:
        p = parameter_vector(result.device)
        ratio = torque_ratio(p)
        # A constant yield stress tau adds 2 pi tau (w_i r_i^2 + w_o r_o^2) at the damper: the offset's share of it.
        area = 2 * math.pi * (values["w_i"] * values["r_i"] ** 2 + values["w_o"] * values["r_o"] ** 2)
        for name in ("tau_2", "tau_1", "tau_0"):
            device[name] = values[name] * form.kappa
        device["tau_0"] += form.torque_offset_nm / ratio / area
    return device

"""One calibration problem per candidate mechanism: the rig and the El Centro passive columns together.

A mechanism is a device law (``device.forms``: the published element, the torque scale, gear backlash, Maxwell
pre-yield creep and their combinations) with, optionally, parts of the test chain (``building.test_chain``). Its
fitted constants are the building's four (first-mode frequency factor, first-storey stiffness ratio, zeta_1,
shaker gain; the bounds of ``building.calibration``), the device's and the chain's, all fitted in log space.

The data it is fitted on (Section 3.2 and Tables 1-2):
- the 40 El Centro passive-off and passive-on numbers, as log-ratios divided by ``CELL_SCALE``;
- the rig's 10 mm resonances at 0 A and 3 A (2.3 and 4.6 Hz) and 2.5 A equal to 3 A, each as a difference in Hz
  divided by its stated precision (``published_device.csv``: 0.05 Hz, half the 0.1 Hz the text gives).
``CELL_SCALE`` sets how a miss on a table cell weighs against a miss on the rig. The published element's building
fits the 20 El Centro passive-off numbers to an RMS log error of 0.14 (the seismic study's calibration), so a cell
is given a scale of 0.15: a rig miss of one stated precision weighs as much as a cell off by 15 %. It is a switch
(``cell_scale``), and the report shows each fit's rig and table misfits apart, so the weighting can be judged.

Everything else (El Centro semi-active and all of Mexico City, 80 numbers) is a prediction: ``predictions(x)``
gives their logarithms in the order of ``published_predictions``, never used by the fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.building import batch, calibration, identification, simulation, test_chain
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.test_chain import IDEAL_CHAIN, TestChain
from mrptmd.validation.device import rig
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.published.registry import load_published, load_published_tables
from mrptmd.validation.studies import cells
from mrptmd.validation.studies.cells import FITTED_ON, PREDICTED

CELL_SCALE = 0.15
RIG_CURRENTS_A = (0.0, 2.5, 3.0)
# (name, lower, upper): the building calibration's bounds, so that every study searches the same buildings.
BUILDING = tuple((name, low, high) for name, (low, high) in zip(calibration.NAMES, calibration.BOUNDS, strict=True))
# The discrepancy classes of the likelihood: a model's error on a displacement and on an acceleration differ.
DISCREPANCY_CLASS = {
    "peak_disp_mm": "displacement",
    "rms_disp_mm": "displacement",
    "peak_acc_g": "acceleration",
    "rms_acc_g": "acceleration",
}
RIG_CACHE = 4096  # devices whose rig resonances a problem keeps
NON_FINITE_RESIDUAL = 10.0  # a diverged or silent run: a log-ratio of 10 (a factor of 22 000), never a NaN


@dataclass(frozen=True)
class Mechanism:
    """A candidate: the device form, its fitted constants and the chain's, each (attribute, lower, upper, start)."""

    name: str
    form: str
    description: str
    device: tuple[tuple[str, float, float, float], ...] = ()
    chain: tuple[tuple[str, float, float, float], ...] = ()
    fixed_chain: dict = field(default_factory=dict)
    parents: tuple[str, ...] = ()  # the mechanisms this one extends: its search also starts from their optima
    # The one measurement that would confirm or exclude this mechanism, which the paper does not report.
    decided_by: str = ""

    @property
    def parts(self) -> str:
        chain = [name for name, *_ in self.chain]
        return "; ".join(filter(None, [self.form, ", ".join(chain) and f"test chain: {', '.join(chain)}"]))


GAP = ("gap_rad", 1e-4, 0.2, 0.01)  # b [rad]: 0.006 deg (a fine gear's play) to 11 deg (a loose printed train)
KAPPA, OFFSET = ("kappa", 0.01, 3.0, 0.5), ("torque_offset_nm", 1e-4, 1.0, 0.02)
# c_a, c_b [N*m*s/rad, per A]: creep rates k_p/c from 0.3/s (locks at every test frequency) to 3000/s (always creeps).
CREEP = (("creep_damping_nms", 0.01, 100.0, 1.0), ("creep_damping_nms_per_a", 1e-3, 100.0, 1.0))
# Where each constant is nearest to leaving its parent mechanism unchanged: a child's search starts there from the
# parent's optimum, so that a mechanism that extends another can only fit as well or better.
NEUTRAL = {
    "gap_rad": 1e-4,
    "kappa": 1.0,
    "torque_offset_nm": 1e-4,
    "creep_damping_nms": 100.0,
    "creep_damping_nms_per_a": 1e-3,
    # Inside their upper bounds (the runs' Nyquist frequency, where a filter is refused): 90 % of it.
    "sensor_hz": 0.9 * test_chain.BOUNDS["sensor_hz"][1],
    "table_hz": 0.9 * test_chain.BOUNDS["table_hz"][1],
    "table_delay_s": test_chain.BOUNDS["table_delay_s"][0],
    "joint_friction_n": test_chain.BOUNDS["joint_friction_n"][0],
    "table_highpass_hz": test_chain.BOUNDS["table_highpass_hz"][0],
    # At their upper bounds the records as scaled stay well inside them (tanh(x/S) within 1-2 % of x/S).
    "table_stroke_mm": test_chain.BOUNDS["table_stroke_mm"][1],
    "table_velocity_mm_s": test_chain.BOUNDS["table_velocity_mm_s"][1],
    "zeta_2_ratio": 3.1,
}


def _chain_constant(name: str, start: float) -> tuple[str, float, float, float]:
    low, high, *_ = test_chain.BOUNDS[name]  # the chain's physical ranges live with the chain
    return name, low, high, start


SENSOR = (_chain_constant("sensor_hz", 20.0),)
FRICTION = (_chain_constant("joint_friction_n", 0.5),)
HIGHPASS = (_chain_constant("table_highpass_hz", 1.0),)
STROKE = (_chain_constant("table_stroke_mm", 10.0),)
VELOCITY = (_chain_constant("table_velocity_mm_s", 100.0),)
# zeta_2 as a multiple of the fitted zeta_1: the 'two_mode' form reaches about 1.6-5.7 times zeta_1 on the calibrated
# buildings with every storey damper >= 0 (outside, a point is refused as unreachable); the modal form gives 3.1.
ZETA_2_RATIO = (("zeta_2_ratio", 2.0, 5.0, 3.1),)
TABLE = (_chain_constant("table_hz", 20.0), _chain_constant("table_delay_s", 0.005))

MECHANISMS = (
    Mechanism(
        "published",
        "published",
        "Jenkin element with the Eq. 1-5 yield torque (the derived model)",
        decided_by="nothing beyond the paper's own: it is the reference every other candidate extends",
    ),
    Mechanism(
        "torque_scale",
        "torque_scale",
        "Jenkin element, yield torque kappa*T_Eq5(I) + T_0",
        (KAPPA, OFFSET),
        parents=("published",),
        decided_by="the damper's yield torque at 0, 1.8 and 3 A measured on a torque rig (kappa and T_0 read directly)",
    ),
    Mechanism(
        "backlash",
        "backlash",
        "gear play of half-width b in series with the Jenkin element",
        (GAP,),
        parents=("published",),
        decided_by="the gear train's play: the ring's free rotation with the carrier locked, read by a dial gauge",
    ),
    Mechanism(
        "rate_dependent",
        "rate_dependent",
        "Maxwell pre-yield creep, dashpot c_a + c_b*I",
        CREEP,
        parents=("published",),
        decided_by=(
            "a rig sweep at two rates of the same small amplitude: creep moves the resonance with frequency, "
            "a yield element does not"
        ),
    ),
    Mechanism(
        "backlash_torque_scale",
        "backlash_torque_scale",
        "gear play and the torque scale",
        (GAP, KAPPA, OFFSET),
        parents=("backlash", "torque_scale"),
        decided_by="the gear train's play and the damper's yield torque, each measured directly",
    ),
    Mechanism(
        "backlash_rate_dependent",
        "backlash_rate_dependent",
        "gear play and the pre-yield creep",
        (GAP, *CREEP),
        parents=("backlash", "rate_dependent"),
        decided_by="the gear train's play, and a rig sweep at two rates of the same small amplitude",
    ),
    # The test-chain parts on the derived element: they ask whether the chain, not the device, explains the tables
    # (and a fit without the device's constants moves no rig resonance, so it costs a tenth as much).
    Mechanism(
        "accelerometer_lowpass",
        "published",
        "the derived element, and a first-order low-pass on the accelerometers",
        (),
        SENSOR,
        parents=("published",),
        decided_by="the capacitor C_X on the ADXL203 boards (f = 5 uF / C_X)",
    ),
    Mechanism(
        "table_tracking",
        "published",
        "the derived element, and the shake table's tracking (second-order low-pass, damping 0.7, and a delay)",
        (),
        TABLE,
        {"table_damping": 0.7},
        parents=("published",),
        decided_by="the table's own acceleration recorded during a test, beside its command",
    ),
    Mechanism(
        "joint_friction",
        "published",
        "the derived element, and Coulomb friction at every storey's joints (damping that grows as motions shrink)",
        (),
        FRICTION,
        parents=("published",),
        decided_by="free decay of the bare building at two amplitudes: friction damps the smaller one more",
    ),
    Mechanism(
        "table_highpass",
        "published",
        "the derived element, and a table that cannot follow long periods (a high-pass on its motion)",
        (),
        HIGHPASS,
        parents=("published",),
        decided_by=(
            "the table's recorded acceleration under Mexico City, or the drive file played: does it hold the "
            "record's long periods?"
        ),
    ),
    Mechanism(
        "table_stroke",
        "published",
        "the derived element, and a platform whose stroke is limited (a soft end stop at +-S)",
        (),
        STROKE,
        parents=("published",),
        decided_by="the platform's stroke, and the table's recorded displacement under Mexico City",
    ),
    Mechanism(
        "table_velocity",
        "published",
        "the derived element, and a platform whose speed is limited (a soft limit at +-V)",
        (),
        VELOCITY,
        parents=("published",),
        decided_by="the platform's speed limit, and the table's recorded velocity under Mexico City",
    ),
    Mechanism(
        "two_mode_damping",
        "published",
        "the derived element, and the building's damping set at its first two modes (zeta_2 fitted)",
        (),
        ZETA_2_RATIO,
        {"damping": "two_mode"},
        parents=("published",),
        decided_by="the bare building's second-mode damping, from a sine sweep or free decay about 12-13 Hz",
    ),
)
BY_NAME = {m.name: m for m in MECHANISMS}


def mechanism(name: str) -> Mechanism:
    if name not in BY_NAME:
        import difflib

        close = difflib.get_close_matches(name, BY_NAME, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InputError(f"mechanism {name!r}{hint}: one of {tuple(BY_NAME)}")
    return BY_NAME[name]


@dataclass(frozen=True)
class Model:
    """A point of a mechanism's search: the building, the shaker gain, the device and the test chain."""

    design: dict
    gain: float
    device: DeviceForm
    chain: TestChain

    @property
    def p_building(self) -> np.ndarray:
        return identification.vector_of(self.design)


class MechanismProblem:
    """The calibration problem of one mechanism on loaded records (``residuals``, ``predictions``, bounds in log)."""

    def __init__(self, mechanism: Mechanism, loaded: dict, cell_scale: float = CELL_SCALE, fold: str = "study"):
        if fold not in FOLDS:
            raise InputError(f"fold = {fold!r}: one of {', '.join(FOLDS)}")
        if not {"elcentro", "mexico"} <= set(loaded):
            raise InputError("the mechanism study needs the El Centro and Mexico City records")
        if not (math.isfinite(cell_scale) and cell_scale > 0):
            raise InputError(f"cell_scale = {cell_scale!r}: must be finite and > 0")
        self.mechanism, self.loaded, self.cell_scale = mechanism, loaded, cell_scale
        constants = (*((n, lo, hi) for n, lo, hi in BUILDING), *mechanism.device, *mechanism.chain)
        self.names = tuple(c[0] for c in constants)
        self.low, self.high = np.log([c[1] for c in constants]), np.log([c[2] for c in constants])
        published_tables = load_published_tables()
        self.fold = FOLDS[fold]
        self.fitted = self.fold.fitted(published_tables)
        self.fitted_keys = tuple(dict.fromkeys(key for key, *_ in self.fitted))
        self.judged = self.fold.judged(published_tables)
        self.predicted = cells.targets(published_tables, PREDICTED)
        self._fitted_theirs = np.array([t[3] for t in self.fitted])
        self.published_predictions = np.log([t[3] for t in self.predicted])
        device = load_published()
        self.rig_targets = (
            (device["resonance_0A"].value, device["resonance_0A"].tolerance),
            (device["resonance_3A"].value, device["resonance_3A"].tolerance),
            (device["resonance_2p5_vs_3A"].value, device["resonance_2p5_vs_3A"].tolerance),
        )
        self.nominal_f1 = identification.identify()["f_1_hz"]
        self.controller = StftController()
        self._rig = {}  # DeviceForm -> its rig resonances: the building's constants do not move them

    @property
    def n_data(self) -> int:
        return len(self.fitted) + len(self.rig_targets)

    def start(self, building: dict) -> np.ndarray:
        """From a calibrated building (``building.calibration``'s keys) and the mechanism's own starts."""
        point = [
            building["f_1_hz"] / self.nominal_f1,
            building["first_storey_ratio"],
            building["zeta_1"],
            building["amplitude_factor"],
        ]
        point += [c[3] for c in (*self.mechanism.device, *self.mechanism.chain)]
        return np.clip(np.log(point), self.low, self.high)

    def spread(self, parent_names, parent_x, points: int = 3) -> list[np.ndarray]:
        """A parent's optimum with the new constants at ``points`` places across their ranges (evenly in log,
        the ends left out): a constant with several valleys is searched from each side."""
        known = dict(zip(parent_names, np.asarray(parent_x, dtype=float), strict=True))
        new = [k for k, name in enumerate(self.names) if name not in known]
        base = self.extend(parent_names, parent_x)
        out = []
        for share in (np.arange(points) + 0.5) / points:
            x = base.copy()
            x[new] = self.low[new] + share * (self.high[new] - self.low[new])
            out.append(x)
        return out

    def extend(self, parent_names, parent_x, neutral: bool = True) -> np.ndarray:
        """A parent mechanism's optimum as a point of this one: its constants kept, the new ones at ``NEUTRAL`` (the
        parent's own fit) or, with ``neutral`` False, at the mechanism's starts (where a constant at its bound has no
        gradient to leave it by, the search must begin inside)."""
        known = dict(zip(parent_names, np.asarray(parent_x, dtype=float), strict=True))
        starts = {c[0]: c[3] for c in (*self.mechanism.device, *self.mechanism.chain)}
        fill = NEUTRAL if neutral else starts
        point = [known.get(name, math.log(fill.get(name, 1.0))) for name in self.names]
        return np.clip(point, self.low, self.high)

    def device(self, x) -> DeviceForm:
        """The device at ``x`` alone: the rig needs nothing else, so it is there where the building cannot be built."""
        values = dict(zip(self.names, np.exp(np.asarray(x, dtype=float)), strict=True))
        return DeviceForm(self.mechanism.form, **{c[0]: float(values[c[0]]) for c in self.mechanism.device})

    def unpack(self, x) -> Model:
        values = dict(zip(self.names, np.exp(np.asarray(x, dtype=float)), strict=True))
        f_factor, ratio, zeta, gain = (values.pop(n) for n in calibration.NAMES)
        device = self.device(x)
        for c in self.mechanism.device:
            values.pop(c[0])
        if "zeta_2_ratio" in values:
            values["zeta_2"] = values.pop("zeta_2_ratio") * zeta
        chain = replace(IDEAL_CHAIN, **self.mechanism.fixed_chain, **{n: float(v) for n, v in values.items()})
        design = chain.design(self.nominal_f1 * f_factor, float(zeta), float(ratio))
        return Model(design, float(gain), device, chain)

    def _resonances(self, device: DeviceForm) -> tuple[float, ...]:
        return self._resonances_of([device])[0]

    def _resonances_of(self, devices) -> list[tuple[float, ...]]:
        """The rig's resonances of every device, those not yet known in one batched sweep (``rig.resonances_batch``:
        each device's numbers are those it has alone)."""
        missing = list(dict.fromkeys(d for d in devices if d not in self._rig))
        if missing:
            if len(self._rig) + len(missing) > RIG_CACHE:
                self._rig.clear()  # a sampler's devices rarely repeat: a bounded memory, not a clever one
            found = rig.resonances_batch(missing, RIG_CURRENTS_A)
            self._rig.update({d: tuple(float(f) for f in row) for d, row in zip(missing, found, strict=True)})
        return [self._rig[d] for d in devices]

    def resonances(self, model: Model) -> dict[float, float]:
        """The rig's 10 mm resonances [Hz] at ``RIG_CURRENTS_A`` (cached: the building's constants do not move them)."""
        return dict(zip(RIG_CURRENTS_A, self._resonances(model.device), strict=True))

    def metrics(self, model: Model, keys) -> dict:
        """{(record, mode): floor metrics} of the model's runs."""
        similitude = simulation.Similitude(amplitude_factor=model.gain)
        p = model.p_building
        out = {}
        for record, mode in keys:
            run = simulation.simulate(
                self.loaded[record], mode, p, similitude, self.controller, device=model.device, chain=model.chain
            )
            out[(record, mode)] = simulation.floor_metrics(run)
        return out

    def _logs(self, metrics: dict, targets) -> np.ndarray:
        ours = np.array([metrics[key][quantity][floor] for key, quantity, floor, _ in targets])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log(ours)

    def _model_or_none(self, x) -> Model | None:
        """The model at ``x``, or None where its damping form cannot be built (a zeta_2 no storey dampers reach)."""
        try:
            return self.unpack(x)
        except identification.UnreachableDamping:
            return None

    def cell_residuals(self, x) -> np.ndarray:
        """log(ours/theirs) of the 40 fitted cells (unscaled)."""
        model = self._model_or_none(x)
        if model is None:
            return np.full(len(self.fitted), NON_FINITE_RESIDUAL)
        r = self._logs(self.metrics(model, self.fitted_keys), self.fitted) - np.log(self._fitted_theirs)
        return np.where(np.isfinite(r), r, NON_FINITE_RESIDUAL)

    def rig_residuals(self, x) -> np.ndarray:
        """(f_0A - 2.3, f_3A - 4.6, f_3A - f_2.5A) over their stated precision."""
        return self._rig_residuals_of(self._resonances(self.device(x)))

    def _rig_residuals_of(self, resonances) -> np.ndarray:
        f = dict(zip(RIG_CURRENTS_A, resonances, strict=True))
        ours = (f[0.0], f[3.0], f[3.0] - f[2.5])
        return np.array([(o - value) / tol for o, (value, tol) in zip(ours, self.rig_targets, strict=True)])

    def residuals(self, x) -> np.ndarray:
        return np.concatenate([self.cell_residuals(x) / self.cell_scale, self.rig_residuals(x)])

    def residuals_batch(self, xs, threads: int | None = None) -> np.ndarray:
        """``residuals`` of every row of ``xs`` (runs, k), the same numbers, with the fitted El Centro runs of all rows
        batched (``building.batch``). Rows are batched by their RK4 substep count, so that each run takes the
        substeps ``simulate`` gives it alone and the residuals are those of ``residuals``, not merely close."""
        xs = np.asarray(xs, dtype=float)
        if xs.ndim != 2 or xs.shape[0] < 1 or xs.shape[1] != len(self.names):
            raise InputError(f"xs has shape {xs.shape}: must be (runs >= 1, {len(self.names)}), one point per row")
        self._resonances_of([self.device(x) for x in xs])  # every row's rig in one batch, then read from the cache
        every = [self._model_or_none(x) for x in xs]
        built = [i for i, m in enumerate(every) if m is not None]  # an unreachable damping form: its row is refused
        out = np.full((len(xs), self.n_data), NON_FINITE_RESIDUAL / self.cell_scale)
        for row in set(range(len(xs))) - set(built):  # the rig is the device's alone: as ``residuals`` gives it
            out[row, len(self.fitted) :] = self.rig_residuals(xs[row])
        if not built:
            return out
        models = [every[i] for i in built]
        metrics = [{} for _ in models]
        p = np.column_stack([m.p_building for m in models])
        chains = [m.chain for m in models]
        for record, mode in self.fitted_keys:
            counts = batch.substeps(self.loaded[record], p, chains=chains)
            keys = [(int(c), m.device.law) for c, m in zip(counts, models, strict=True)]
            for group in sorted(set(keys)):
                rows = [i for i, key in enumerate(keys) if key == group]
                found = batch.simulate_batch(
                    self.loaded[record],
                    mode,
                    p[:, rows],
                    [models[i].gain for i in rows],
                    [models[i].device for i in rows],
                    [models[i].chain for i in rows],
                    threads,
                )
                for i, floors in zip(rows, found, strict=True):
                    metrics[i][(record, mode)] = floors
        for i, row in enumerate(built):
            logs = self._logs(metrics[i], self.fitted) - np.log(self._fitted_theirs)
            logs = np.where(np.isfinite(logs), logs, NON_FINITE_RESIDUAL)
            out[row] = np.concatenate([logs / self.cell_scale, self.rig_residuals(xs[row])])
        return out

    def likelihood_groups(self) -> tuple:
        """The likelihood's groups (``numerics.evidence``): the fitted cells' displacements and their accelerations,
        each with its own discrepancy scale (integrated out), and the rig at its stated precision (its residuals are in
        units of it). A quantity class, not a record: the El Centro cells cannot tell a scale for Mexico City apart."""
        from mrptmd.validation.numerics.evidence import Group

        classes = [DISCREPANCY_CLASS[quantity] for _, quantity, _, _ in self.fitted]
        groups = [Group(name, tuple(k for k, c in enumerate(classes) if c == name)) for name in dict.fromkeys(classes)]
        rig = tuple(range(len(self.fitted), self.n_data))
        return (*groups, Group("rig", rig, 1.0))

    def unscaled(self, residuals) -> np.ndarray:
        """``residuals`` rows with the cells as log-ratios again (the rig stays in units of its precision)."""
        r = np.array(residuals, dtype=float, ndmin=2)
        r[:, : len(self.fitted)] *= self.cell_scale
        return r

    def log_likelihood_batch(self, xs) -> np.ndarray:
        """The log-likelihood (``likelihood_groups``) of every row of ``xs``, one batched building run."""
        from mrptmd.validation.numerics.evidence import grouped_log_likelihood

        return grouped_log_likelihood(self.unscaled(self.residuals_batch(xs)), self.likelihood_groups())

    def predictions(self, x) -> np.ndarray:
        """log of the 80 predicted cells (``published_predictions``' order)."""
        model = self._model_or_none(x)
        if model is None:
            return self.published_predictions + NON_FINITE_RESIDUAL
        r = self._logs(self.metrics(model, PREDICTED), self.predicted)
        return np.where(np.isfinite(r), r, self.published_predictions + NON_FINITE_RESIDUAL)

    def judged_error(self, x) -> float:
        """The RMS log error of the fold's judged cells at ``x`` (cells it was not fitted on)."""
        model = self._model_or_none(x)
        if model is None:
            return math.nan
        keys = tuple(dict.fromkeys(key for key, *_ in self.judged))
        logs = self._logs(self.metrics(model, keys), self.judged) - np.log([t[3] for t in self.judged])
        return float(np.sqrt(np.mean(logs**2))) if np.all(np.isfinite(logs)) else math.nan

    def all_metrics(self, x) -> dict:
        return self.metrics(self.unpack(x), (*FITTED_ON, *PREDICTED))

    def cell_rows(self, metrics: dict) -> pd.DataFrame:
        """Every cell, fitted and predicted, as ``model_form_profiles.csv`` has them."""
        published = load_published_tables()
        _, fitted = cells.cell_residuals(published, metrics, FITTED_ON)
        _, predicted = cells.cell_residuals(published, metrics, PREDICTED)
        rows = [{**r, "role": "fitted"} for r in fitted] + [{**r, "role": "prediction"} for r in predicted]
        return pd.DataFrame(rows)


@dataclass(frozen=True)
class Fold:
    """Which published cells a fit sees and which judge it: the passive columns of ``fitted_on`` less the tables
    ``left_out``, judged on those of ``judged_on`` in the tables ``judged_tables`` (all of them where empty)."""

    name: str
    fitted_on: tuple
    judged_on: tuple = ()
    left_out: tuple = ()
    judged_tables: tuple = ()

    def fitted(self, published: pd.DataFrame) -> list:
        return [t for t in cells.targets(published, self.fitted_on) if _table(t) not in self.left_out]

    def judged(self, published: pd.DataFrame) -> list:
        every = cells.targets(published, self.judged_on)
        return [t for t in every if not self.judged_tables or _table(t) in self.judged_tables]


def _table(target) -> str:
    (record, _), quantity, *_ = target
    return cells.TABLE_OF[(record, quantity)]


PASSIVE = ("passive_off", "passive_on")
BOTH_PASSIVE = tuple((record, mode) for record in ("elcentro", "mexico") for mode in PASSIVE)
# The study's own fit (El Centro to Mexico City), its reverse, and each table of the passive columns left out in
# turn (fitted on the other three): the cross-validation folds. The semi-active columns stay predictions throughout.
FOLDS = {
    "study": Fold("study", FITTED_ON, tuple(("mexico", mode) for mode in PASSIVE)),
    "mexico_to_elcentro": Fold("mexico_to_elcentro", tuple(("mexico", m) for m in PASSIVE), FITTED_ON),
    **{
        f"without_table_{k}": Fold(f"without_table_{k}", BOTH_PASSIVE, BOTH_PASSIVE, (f"Table {k}",), (f"Table {k}",))
        for k in (1, 2, 3, 4)
    },
}


@dataclass(frozen=True)
class ProblemFactory:
    """What a Dask worker needs to build a problem: picklable, the problem itself is built (and cached) there."""

    mechanism: str
    records_folder: str
    cell_scale: float = CELL_SCALE
    fold: str = "study"

    def build(self) -> MechanismProblem:
        return _built(self)


@lru_cache(maxsize=8)
def _built(factory: ProblemFactory) -> MechanismProblem:
    from pathlib import Path

    from mrptmd.validation.building.records import load_record

    folder = Path(factory.records_folder)
    loaded = {name: load_record(name, folder) for name in ("elcentro", "mexico")}
    return MechanismProblem(mechanism(factory.mechanism), loaded, factory.cell_scale, factory.fold)

"""One candidate through the building on a set of motions: its per-motion quantities (``metrics.QUANTITIES``).

Runs on a Dask worker (or in process). What a worker builds once is cached per process: the motions read or made,
the no-TMD reference of each motion, and the current law of each device (its resonance map over current and
amplitude on the compiled steady-state core, ``current_law.law_for_device``, then fitted). A candidate that cannot
be run (parameters the table refuses, a diverged simulation) comes back as a failure with its reason, never as a
raise: one bad corner of the space must not stop a search.

A system is a candidate dict: device parameters by their parameter-table names, ``controller`` and ``current_a``,
and optionally ``form`` (``DeviceForm`` constants). Controllers: "passive" (constant current_a), "stft" and
"amplitude_aware", "tmd" (``space.CONTROLLERS``), "eq24" (the paper's controller with the paper's Eq. 24: for the
paper's device) and "no_tmd" (the device held rigid).

A candidate is judged on cells: each a building scenario (``Setting``: the nominal building, or one detuned from
it, or the calibrated one) at an intensity level (a factor on every motion's scale). The controllers are tuned to
the nominal building (``Setting.tuning_hz``): a scenario is the building the device meets, not the one it was
designed for.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from mrptmd.base.errors import InputError, read_input
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import HELD_AMPLITUDE_MM, LawController, StftController
from mrptmd.validation.building.records import Record
from mrptmd.validation.building.synthetic_motions import SyntheticMotion, read_motion
from mrptmd.validation.design import demands, metrics
from mrptmd.validation.design.space import device_overrides, geometry_violation
from mrptmd.validation.device import current_law
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.parameters import COIL_GAP_M, parameter_vector

SYSTEM_CONTROLLERS = ("passive", "stft", "amplitude_aware", "tmd", "eq24", "no_tmd")
# A tmd's damper: the yield torque times 1e9, so the element never slips (the pendulum on the spring and c_GB).
LOCKED_FORM = {"name": "torque_scale", "kappa": 1e9}
# Past horizontal the pendulum would strike its frame (Figure 1): a run beyond it describes no device.
MAX_SWING_DEG = 90.0


@dataclass(frozen=True)
class RecordMotion:
    """A record file of the design's motions, known by its bytes."""

    path: Path
    sha256: str

    @property
    def name(self) -> str:
        return Path(self.path).name


class RecordChangedError(InputError):
    """A record file whose bytes are not those checked with the design file: a run on it would judge a motion the
    checks never saw. Raised, never stored as a failed evaluation (the file, not the candidate, is at fault)."""


def record_digest(path: Path) -> str:
    return hashlib.sha256(read_input(Path(path), "record file", binary=True)).hexdigest()


def check_unchanged(motion: RecordMotion, when: str) -> None:
    """Refuse ``motion`` if its file's bytes are no longer the ones checked (their SHA-256 kept in it)."""
    now = record_digest(motion.path)
    if now != motion.sha256:
        raise RecordChangedError(
            f"{motion.path}: this [records] file changed {when}: SHA-256 {motion.sha256} as checked, {now} now, "
            "so the judgement would read other bytes than were checked; put the checked file back and run again to "
            "resume, or run again to check the changed file and judge on it (what was evaluated on the motion set "
            "without it is reused)"
        )


@dataclass(frozen=True)
class Setting:
    """The building the design is for and how motions reach it: fixed for every candidate of a search."""

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    m_f: float
    h_f: float
    amplitude_factor: float = 1.0
    time_scale: float = simulation.TIME_SCALE
    acceleration_scale: float = simulation.LENGTH_SCALE / simulation.TIME_SCALE**2
    controller: tuple = ()  # StftController settings as (name, value) pairs (hashable: workers cache by setting)
    # The building the controllers are tuned to (the nominal one's first mode); None: this building's own.
    tuning_hz: float | None = None

    def p_building(self, device: dict | None) -> np.ndarray:
        return identification.building_vector(self.stiffness, self.damping, device or None, m_f=self.m_f, h_f=self.h_f)

    def similitude(self, scale: float) -> simulation.Similitude:
        return simulation.Similitude(self.time_scale, self.acceleration_scale, self.amplitude_factor * scale)

    def played_pga_g(self, pga_g: float, scale: float) -> float:
        """A motion's PGA [g] at ``scale`` as the shaker plays it (its gain too)."""
        return pga_g * scale * self.amplitude_factor

    @property
    def first_mode_hz(self) -> float:
        """The building's first mode with the paper's device held rigid (the no-TMD building)."""
        return float(identification.modal_frequencies_hz(self.p_building(None))[0])

    def scaled(self, f_1_factor: float, zeta_factor: float = 1.0) -> Setting:
        """This building with its modes' frequencies times ``f_1_factor`` (every storey stiffness times its square,
        every damper times it, so the damping ratios are kept) and its dampers times ``zeta_factor`` besides; the
        controllers stay tuned to this building."""
        return dataclasses.replace(
            self,
            stiffness=tuple(k * f_1_factor**2 for k in self.stiffness),
            damping=tuple(c * f_1_factor * zeta_factor for c in self.damping),
            tuning_hz=self.target_hz,
        )

    @property
    def target_hz(self) -> float:
        """The frequency a controller's starting current is tuned to."""
        return self.first_mode_hz if self.tuning_hz is None else float(self.tuning_hz)


@dataclass(frozen=True)
class Cell:
    """One building scenario at one intensity level: what a candidate's per-motion quantities are taken in."""

    scenario: str
    level: str
    setting: Setting
    factor: float  # on every motion's scale

    @property
    def label(self) -> str:
        return f"{self.level}/{self.scenario}"


def motion_record(motion) -> Record:
    """A design motion as a record (a record file, or a synthetic motion written the first time a process needs it);
    a record file is read once per process, when its bytes are checked against those the design file was checked
    with."""
    if isinstance(motion, RecordMotion):
        return _checked_record(motion)
    return read_motion(motion if isinstance(motion, SyntheticMotion) else motion.path, getattr(motion, "sha256", None))


@lru_cache(maxsize=512)
def _checked_record(motion: RecordMotion) -> Record:
    check_unchanged(motion, "since the design file was checked")
    return read_motion(motion.path, motion.sha256)


@lru_cache(maxsize=1024)
def reference(setting: Setting, motion, scale: float) -> tuple[dict, np.ndarray]:
    """(benchmark responses, floor metrics) of the no-TMD building under a motion at a scale."""
    p = setting.p_building(None)
    run = simulation.simulate(motion_record(motion), "no_tmd", p, setting.similitude(scale))
    return simulation.benchmark_responses(run, p), simulation.floor_metrics(run)


def device_law(device: dict, form: dict | None = None) -> tuple[current_law.CurrentLaw, object]:
    return _device_law(tuple(sorted(device.items())), tuple(sorted((form or {}).items())))


@lru_cache(maxsize=64)
def _device_law(device_items: tuple, form_items: tuple):
    form = DeviceForm(**dict(form_items)) if form_items else None
    # The batched map of one device: law_for_device's law to the bit, 1.3-1.6 times faster (make bench).
    return current_law.laws_for_devices([parameter_vector(dict(device_items))], form)[0]


def forget_cached() -> None:
    """Forget what this module keeps per process between candidates: each device's current law (its resonance map,
    fitted) and the no-TMD reference of each motion (``make bench`` times evaluations without them)."""
    _device_law.cache_clear()
    reference.cache_clear()


def tuning_range(map_table) -> tuple[float, float]:
    """The 10 mm resonances [Hz] at 0 A and 3 A of a device's map (absolute transmissibility)."""
    rows = map_table[(map_table["definition"] == "absolute") & (map_table["amplitude_mm"] == HELD_AMPLITUDE_MM)]
    by_current = rows.set_index("current_A")["resonance_hz"]
    return float(by_current.loc[by_current.index.min()]), float(by_current.loc[by_current.index.max()])


def controller_for(system: dict, setting: Setting, law=None):
    kind = system["controller"]
    if kind == "eq24":
        return StftController(**dict(setting.controller))
    ceiling = float(system["current_a"])
    tuned = float(law.current(setting.target_hz, HELD_AMPLITUDE_MM))  # the passive-on tuning, as 1.8 A was
    return LawController(
        **{**dict(setting.controller), "initial_current_a": min(ceiling, tuned)},
        law=law,
        amplitude_mm=HELD_AMPLITUDE_MM if kind == "stft" else None,
        ceiling_a=ceiling,
    )


def simulate(system: dict, setting: Setting, motion, scale: float = 1.0, law=None) -> simulation.SeismicRun:
    """One system through the building under one motion."""
    kind = system["controller"]
    if kind not in SYSTEM_CONTROLLERS:
        raise InputError(f"controller {kind!r}: one of {', '.join(SYSTEM_CONTROLLERS)}")
    device = device_overrides(system)
    p = setting.p_building(device)
    record, similitude = motion_record(motion), setting.similitude(scale)
    form = DeviceForm(**system.get("form", {}))
    if kind == "no_tmd":
        return simulation.simulate(record, "no_tmd", p, similitude)
    if kind == "tmd":
        locked = DeviceForm(**LOCKED_FORM)
        return simulation.simulate(record, simulation.CONSTANT_CURRENT, p, similitude, current_a=0.0, device=locked)
    if kind == "passive":
        current = float(system["current_a"])
        return simulation.simulate(record, simulation.CONSTANT_CURRENT, p, similitude, current_a=current, device=form)
    if kind != "eq24" and law is None:
        law, _ = device_law(device, system.get("form"))
    return simulation.simulate(record, "semi_active", p, similitude, controller_for(system, setting, law), device=form)


def motion_quantities(
    run: simulation.SeismicRun, setting: Setting, motion, scale: float, system: dict
) -> dict[str, float]:
    """The per-motion quantities of a run of ``system`` (``metrics.QUANTITIES``): the building's as ratios against
    the no-TMD reference, the device's (``demands``) in their units."""
    reference_responses, reference_floors = reference(setting, motion, scale)
    p = setting.p_building(None)
    ours = simulation.benchmark_responses(run, p)
    floors = simulation.floor_metrics(run)
    ratio = simulation.index_ratio
    return {
        "rms_disp_top": ratio(floors["rms_disp_mm"][-1], reference_floors["rms_disp_mm"][-1]),
        "peak_disp_top": ratio(floors["peak_disp_mm"][-1], reference_floors["peak_disp_mm"][-1]),
        "peak_drift": ratio(ours["peak_drift_ratio"], reference_responses["peak_drift_ratio"]),
        "peak_acc": ratio(ours["peak_acceleration"], reference_responses["peak_acceleration"]),
        "rms_acc_top": ratio(floors["rms_acc_g"][-1], reference_floors["rms_acc_g"][-1]),
        "pendulum_angle_deg": float(np.degrees(np.abs(run.theta_p).max())),
        "peak_current_a": float(np.max(run.current)),
        "current_range_a": float(np.max(run.current) - np.min(run.current)),
        **demands.device_demands(run, system),
    }


def floor_rows(run: simulation.SeismicRun, setting: Setting) -> list[tuple[str, int, float]]:
    """(quantity, floor, value) of the floor profiles: peak displacement [mm], peak acceleration [g], peak drift."""
    floors = simulation.floor_metrics(run)
    h_f = setting.h_f
    drift = np.abs(np.diff(np.vstack([np.zeros_like(run.t), run.displacement]), axis=0)).max(axis=1) / h_f
    rows = [("peak_disp_mm", k + 1, float(v)) for k, v in enumerate(floors["peak_disp_mm"])]
    rows += [("peak_acc_g", k + 1, float(v)) for k, v in enumerate(floors["peak_acc_g"])]
    rows += [("peak_drift_ratio", k + 1, float(v)) for k, v in enumerate(drift)]
    return rows


@dataclass
class Evaluation:
    """What one candidate did on a set of motions in every cell."""

    status: str  # "ok" or "failed"
    reason: str
    seconds: float
    per_cell: dict[str, dict[str, list[float]]]  # cell label -> quantity -> one value per motion, in the set's order
    motions: list[str]
    tuning_hz: tuple[float, float] = (float("nan"), float("nan"))  # 10 mm resonance at 0 A and 3 A (semi-active)


def evaluate(candidate: dict, cells: tuple[Cell, ...], motions: tuple) -> Evaluation:
    """A candidate on every (motion, scale) of a set in every cell (each scale times the cell's factor); a failure
    is an Evaluation with its reason, never a raise."""
    started = time.perf_counter()
    per_cell: dict[str, dict[str, list[float]]] = {c.label: {q: [] for q in metrics.QUANTITIES} for c in cells}
    names = [m.name for m, _ in motions]
    tuning = (float("nan"), float("nan"))

    def failed(reason):
        return Evaluation("failed", reason, time.perf_counter() - started, {}, names, tuning)

    gap = geometry_violation(candidate)
    if gap > 0:  # drums that leave the coil no room: not a device, so not simulated
        room = 1000 * (COIL_GAP_M - gap)
        return failed(f"unbuildable: r_o - r_i = {room:.3g} mm, below the coil's {1000 * COIL_GAP_M:g} mm")
    try:
        law = None
        if candidate["controller"] in ("stft", "amplitude_aware"):
            law, table = device_law(device_overrides(candidate), candidate.get("form"))
            tuning = tuning_range(table)
        for cell in cells:
            for motion, scale in motions:
                run = simulate(candidate, cell.setting, motion, scale * cell.factor, law)
                quantities = motion_quantities(run, cell.setting, motion, scale * cell.factor, candidate)
                for quantity, value in quantities.items():
                    per_cell[cell.label][quantity].append(value)
    except RecordChangedError:
        raise
    except (InputError, OSError) as err:
        return failed(f"{type(err).__name__}: {err}")
    except Exception as err:  # a bug of ours, or a corner the model cannot hold: the search goes on without it
        return failed(f"internal error ({type(err).__name__}: {err})")
    swing = max((max(q["pendulum_angle_deg"], default=0.0) for q in per_cell.values()), default=0.0)
    if swing > MAX_SWING_DEG:  # the model's pendulum may go round; the device's cannot, so the result is not one
        return failed(f"the pendulum swung to {swing:.0f} deg, past the {MAX_SWING_DEG:g} deg the frame allows")
    bad = sorted({q for values in per_cell.values() for q, v in values.items() if not np.all(np.isfinite(v))})
    if bad:  # a motion that leaves the no-TMD building at rest has no ratio: say so rather than rank a NaN
        return failed(f"not finite: {', '.join(bad)} (a motion the no-TMD building does not respond to?)")
    return Evaluation("ok", "", time.perf_counter() - started, per_cell, names, tuning)


def verification_rows(system: dict, setting: Setting, motions: tuple, factor: float) -> list[tuple]:
    """(motion, pga_g, quantity, floor, value) rows of one system on every motion at ``factor`` times its scale: the
    per-motion quantities (floor 0) and the floor profiles. A failure raises (the verification is not a search)."""
    rows = []
    law = None
    if system["controller"] in ("stft", "amplitude_aware"):
        law, _ = device_law(device_overrides(system), system.get("form"))
    for motion, scale in motions:
        record = motion_record(motion)
        run = simulate(system, setting, motion, scale * factor, law)
        pga = float(setting.played_pga_g(record.pga_g, scale * factor))
        if system["controller"] != "no_tmd":
            rows += [
                (motion.name, pga, q, 0, v)
                for q, v in motion_quantities(run, setting, motion, scale * factor, system).items()
            ]
        rows += [(motion.name, pga, q, floor, v) for q, floor, v in floor_rows(run, setting)]
    return rows

"""One study task on a worker: a motion at a scale, one controller, one parameter variant -> rows of metrics.

A task also runs the same motion's no-TMD building (a few milliseconds, linear) for the Ohtori-style indices,
so that every task stands alone and any subset of a study can run, fail or resume independently. What a
worker builds once (records read, the building vector, current laws) is cached per process. A synthetic motion
is made here, when its task runs: its two-column file is written into the study's ``motions/`` (atomically, the
bytes ``write_family`` writes) and read back as a record file is.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import AmplitudeAwareController, StftController
from mrptmd.validation.building.records import Record
from mrptmd.validation.building.synthetic_motions import read_motion
from mrptmd.validation.ensemble.config import Task, parse_controller

ROW_COLUMNS = (
    "task_id",
    "motion",
    "source",
    "scale",
    "pga_g",
    "controller",
    "variant",
    "quantity",
    "floor",
    "value",
    "status",
    "reason",
)


def motion_record(task: Task) -> Record:
    """The task's motion as a record: a record file read (once per worker), or a synthetic motion written into its
    study's folder (each time one of its tasks runs: the file is there whatever became of the folder) and read."""
    if task.synthetic is None:
        return read_motion(task.motion, task.motion_sha256)
    return read_motion(task.synthetic, rewrite=True)


def building_design(config_building: dict, device: dict) -> tuple[np.ndarray, float]:
    """(building parameter vector, shaker gain) of a study's [building] table with a variant's device overrides."""
    return _building_design(tuple(sorted(config_building.items())), tuple(sorted(device.items())))


@lru_cache(maxsize=64)  # every task of a variant asks for the same building: its modes are solved once per worker
def _building_design(config_items: tuple, device_items: tuple) -> tuple[np.ndarray, float]:
    config_building, device = dict(config_items), dict(device_items)
    nominal = identification.identify(device_overrides=device or None)
    design = identification.design(
        config_building.get("f_1_hz", nominal["f_1_hz"]),
        config_building.get("zeta_1", nominal["zeta_1"]),
        config_building.get("first_storey_ratio", 1.0),
        device_overrides=device or None,
    )
    return identification.vector_of(design, device or None), float(config_building.get("amplitude_factor", 1.0))


@lru_cache(maxsize=8)
def _law(map_csv: str):
    from io import StringIO

    from mrptmd.validation.device import current_law

    return current_law.fit(pd.read_csv(StringIO(map_csv)))


def _controller(name: str, law_map_csv: str | None):
    if name == "amplitude_aware":
        if law_map_csv is None:
            raise InputError("the amplitude-aware controller needs a resonance map (the study maps one first)")
        return AmplitudeAwareController(law=_law(law_map_csv))
    return StftController()


def source_of(motion: Path) -> str:
    """'record' for a record file, else the synthetic family (the site) the file name starts with."""
    from mrptmd.validation.building.synthetic_motions import SITES

    prefix = motion.stem.split("_")[0]
    return prefix if prefix in SITES and motion.stem[len(prefix) :].lstrip("_").isdigit() else "record"


def run(task: Task, config_building: dict | None = None, law_map_csv: str | None = None) -> pd.DataFrame:
    """Metric rows of one task; a failure becomes one row with status 'failed' and its reason, never a raise.

    The building is the task's own (``task.building``, part of its id); ``config_building``, if given, must be
    the study's [building] the task was made with."""
    if config_building is not None and dict(config_building) != task.study_building:
        raise RuntimeError(f"task {task.id} was made with [building] {task.study_building}, not {config_building}")
    base = {
        "task_id": task.id,
        "motion": task.motion.name,
        "source": source_of(task.motion),
        "scale": float(task.scale),
        "controller": task.controller,
        "variant": task.variant.name,
    }
    try:
        record = motion_record(task)
        base["pga_g"] = record.pga_g * task.scale
        p, gain = building_design(task.building, task.variant.device)
        similitude = simulation.Similitude(amplitude_factor=gain * task.scale)
        device = task.variant.device_form()
        kind, current = parse_controller(task.controller)
        reference = simulation.simulate(record, "no_tmd", p, similitude)
        if kind == "no_tmd":
            run_ = reference
        elif kind == "passive":
            run_ = simulation.simulate(
                record, simulation.CONSTANT_CURRENT, p, similitude, current_a=current, device=device
            )
        elif kind in ("passive_off", "passive_on"):
            run_ = simulation.simulate(record, kind, p, similitude, device=device)
        else:
            controller = _controller(kind, law_map_csv)
            run_ = simulation.simulate(record, "semi_active", p, similitude, controller, device=device)
        rows = _metric_rows(run_, reference, p)
    except (InputError, OSError) as err:
        return _failed(base, f"{type(err).__name__}: {err}")
    except Exception as err:  # a bug of ours: one task's failure must not stop the study nor print on the worker
        return _failed(base, f"internal error ({type(err).__name__}: {err}); a bug")
    quantity, floor, value = (list(column) for column in zip(*rows, strict=True))
    n = len(rows)
    columns = {key: [base_value] * n for key, base_value in base.items()}  # one frame built at once, not cell by cell
    columns |= {"quantity": quantity, "floor": floor, "value": value, "status": ["ok"] * n, "reason": [""] * n}
    return pd.DataFrame(columns)[list(ROW_COLUMNS)]


def _failed(base: dict, reason: str) -> pd.DataFrame:
    row = {**base, "pga_g": base.get("pga_g", float("nan")), "quantity": "", "floor": "", "value": float("nan")}
    return pd.DataFrame([{**row, "status": "failed", "reason": reason}], columns=list(ROW_COLUMNS))


def _metric_rows(run, reference, p) -> list[tuple]:
    """The studies' common rows (``simulation.metric_rows``) and a study's extras: drift per storey, base shear."""
    baseline = simulation.benchmark_responses(reference, p)
    undefined = simulation.zero_references(baseline)
    if undefined:  # a motion that leaves the building at rest: its indices would be 0/0
        raise InputError(
            f"the no-TMD run of this motion has {', '.join(f'{n} = {baseline[n]:g}' for n in undefined)}: "
            "the building does not move, so its Ohtori indices are undefined"
        )
    rows = simulation.metric_rows(run, p, baseline)
    h_f = float(p[simulation.generated_building.PARAM_NAMES.index("h_f")])
    drift = np.abs(np.diff(np.vstack([np.zeros_like(run.t), run.displacement]), axis=0)).max(axis=1) / h_f
    rows += [("peak_drift_ratio", str(k + 1), float(v)) for k, v in enumerate(drift)]
    ours = simulation.benchmark_responses(run, p)
    rows.append(("peak_base_shear_N", "all", ours["peak_base_shear"]))
    rows.append(("max_peak_drift_ratio", "all", ours["peak_drift_ratio"]))
    return rows

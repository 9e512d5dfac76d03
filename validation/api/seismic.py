"""A seismic run of the Python API: one record through the scale building in one mode, with every controller the
command line has, and each setting's source said."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.errors import InputError
from mrptmd.validation.api.building import Building
from mrptmd.validation.api.device import Device
from mrptmd.validation.api.results import SeismicResult
from mrptmd.validation.building import simulation
from mrptmd.validation.building.controllers import LAWS, StftController, controller_for_law
from mrptmd.validation.building.records import (
    RECORDS,
    G,
    Record,
    find_records,
    load_file,
    load_record,
    needs_records,
)

MODES = (*simulation.MODES, simulation.CONSTANT_CURRENT)
METRIC_UNITS = {"peak_disp_mm": "mm", "rms_disp_mm": "mm", "peak_acc_g": "g", "rms_acc_g": "g"}


def record(name_or_path, records: str | PathLike | None = None) -> Record:
    """A published record by name (``elcentro``, ``mexico``, ``northridge``: read from ``records``, else the
    ``MRPTMD_RECORDS`` folder, else ``../shared/records``) or any record file by its path (PEER ``.AT2``, the
    Peknold text format, or two columns of time [s] and acceleration [g])."""
    if isinstance(name_or_path, Record):
        return name_or_path
    text = str(name_or_path)
    if text in RECORDS:
        folder, why = find_records(records)
        if folder is None:
            raise InputError(needs_records(f"record {text!r}", why))
        return load_record(text, folder)
    path = Path(text)
    if not path.is_file():
        raise InputError(f"record {text!r}: neither a published record ({', '.join(RECORDS)}) nor a file")
    return load_file(path)


def synthetic_record(site="firm", seed: int = 0) -> Record:
    """A synthetic ground motion (a Kanai-Tajimi filtered, high-passed, enveloped white noise) of one of ``SITES``
    (``firm``, ``soft``) or a ``Site``; the same site and seed give the same motion."""
    from mrptmd.validation.building.synthetic_motions import SITES, Site, motion

    if not isinstance(site, Site):
        if site not in SITES:
            raise InputError(f"site = {site!r}: one of {', '.join(SITES)}, or a Site")
        site = SITES[site]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed = {seed!r}: a whole number >= 0")
    _, acceleration_g = motion(site, seed)
    return Record(
        name=f"{site.name}_seed{seed}",
        description=f"synthetic {site.name}-site motion, seed {seed}, PGA {site.pga_g:g} g",
        path=Path(f"<synthetic {site.name}, seed {seed}>"),
        dt=site.dt_s,
        acceleration_g=acceleration_g,
    )


def seismic(
    motion,
    mode: str = "semi_active",
    building: Building | None = None,
    device: Device | None = None,
    *,
    law: str = "eq24",
    ceiling_a: float = 3.0,
    window_s: float | None = None,
    delay_s: float | None = None,
    current_a: float | None = None,
    records: str | PathLike | None = None,
) -> SeismicResult:
    """One record through the building in one mode.

    Parameters
    ----------
    motion : str, path or Record
        A published record's name, a record file, or a loaded ``Record``.
    mode : str, optional
        ``no_tmd`` (the device held rigid), ``passive_off`` (0 A), ``passive_on`` (3 A), ``semi_active`` (the
        controller; the default) or ``constant_current`` (``current_a``).
    building : Building, optional
        Default: identified from the device (``Building.identified``), as the paper's Tables 1-4 building.
    device : Device, optional
        Default: the paper's.
    law, ceiling_a : optional
        The semi-active controller's current law (one of ``LAWS``; ``eq24`` is the paper's) and its ceiling [A].
    window_s, delay_s : float, optional
        The controller's STFT window and delay [s, model time]; the controller's defaults unless given.
    current_a : float, optional
        The constant current [A] of ``constant_current``, in [0, 3]; only with that mode.
    records : path, optional
        The folder of the published records.

    Returns
    -------
    SeismicResult
    """
    if mode not in MODES:
        raise InputError(f"mode = {mode!r}: one of {', '.join(MODES)}")
    given = {"law": law != "eq24", "ceiling_a": ceiling_a != 3.0, "window_s": window_s is not None}
    given["delay_s"] = delay_s is not None
    if mode != "semi_active" and any(given.values()):
        named = ", ".join(name for name, was in given.items() if was)
        raise InputError(f"{named}: controller settings apply to mode 'semi_active' only (mode {mode!r} runs none)")
    if law not in LAWS:
        raise InputError(f"law = {law!r}: one of {', '.join(LAWS)}")
    device = device or Device()
    building = building or Building.identified(device=device)
    motion = record(motion, records)
    defaults = StftController()
    settings = {
        "window_s": defaults.window_s if window_s is None else float(window_s),
        "delay_s": defaults.delay_s if delay_s is None else float(delay_s),
    }
    sources = {
        "record": f"{motion.name} ({motion.path})",
        "mode": mode,
        "device": "the paper's" if not device.overrides else f"the paper's with {device.overrides}",
        "device form": device.form.name,
        "building": building.source,
        "amplitude_factor": f"{building.amplitude_factor:g} (the building's)",
    }
    controller = None
    if mode == "semi_active":
        controller, _ = controller_for_law(law, ceiling_a, device.p, **settings)
        controller.check_record(motion.dt * simulation.Similitude().time_scale, motion.acceleration_g.size, motion.name)
        sources.update(
            {
                "law": f"{law}{'' if given['law'] else ' (the default)'}",
                "ceiling_a": f"{ceiling_a:g}{'' if given['ceiling_a'] else ' (the default)'}",
                **{k: f"{v:g}{'' if given[k] else ' (the default)'}" for k, v in settings.items()},
            }
        )
    if current_a is not None:
        sources["current_a"] = f"{current_a:g}"
    similitude = simulation.Similitude(amplitude_factor=building.amplitude_factor)
    # The reference without a TMD holds the paper's device rigid, as Tables 1-4 and every design ratio do.
    held = Device() if mode == "no_tmd" else device
    run = simulation.simulate(
        motion, mode, building.vector(held), similitude, controller or StftController(), current_a, device=device.form
    )
    metrics = simulation.floor_metrics(run)
    frame = pd.DataFrame({"floor": np.arange(1, run.displacement.shape[0] + 1), **metrics})
    frame.attrs["units"] = dict(METRIC_UNITS)
    return SeismicResult(
        record=motion.name,
        mode=mode,
        t=run.t,
        histories={"displacement_mm": 1000 * run.displacement, "acceleration_g": run.acceleration / G},
        current_a=run.current,
        metrics=frame,
        sources=sources,
        slip_fraction=run.slip_fraction,
    )

"""A seismic run of the Python API: one record through the scale building in one mode, with every controller the
command line has, and each setting's source said."""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.api.building import Building
from mrptmd.validation.api.device import Device
from mrptmd.validation.api.results import SeismicResult
from mrptmd.validation.building import simulation
from mrptmd.validation.building.controllers import LAWS, StftController, controller_for_law
from mrptmd.validation.building.records import (
    DT_RANGE_S,
    MAX_ABS_ACCELERATION_G,
    RECORDS,
    G,
    Record,
    check_motion,
    find_records,
    load_file,
    load_record,
    needs_records,
)

MODES = (*simulation.MODES, simulation.CONSTANT_CURRENT)
METRIC_UNITS = {"peak_disp_mm": "mm", "rms_disp_mm": "mm", "peak_acc_g": "g", "rms_acc_g": "g"}


def record(name_or_path, records: str | PathLike | None = None) -> Record:
    """A published record by name, or any record file by its path.

    A file's format is told by its content: PEER ``.AT2``, the Peknold text format, or two columns of time [s] and
    acceleration [g]. A ``Record`` given is checked as a file's record would be and returned.

    Parameters
    ----------
    name_or_path : str, path or Record
        One of ``RECORDS`` (``elcentro``, ``mexico``, ``northridge``), a record file, or a ``Record``.
    records : path, optional
        The folder of the published records; default the ``MRPTMD_RECORDS`` folder, else ``../shared/records``
        beside the project (a published record without one is refused, saying where to put the files).

    Returns
    -------
    Record
        The record, checked: finite, within +-10 g, a record's sample spacing, at least 100 samples over 2 s, and
        some motion.

    Examples
    --------
    A two-column file (``mrptmd.record("elcentro")`` reads the published El Centro record the same way, from the
    records folder):

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import mrptmd
    >>> list(mrptmd.RECORDS)
    ['elcentro', 'mexico', 'northridge']
    >>> folder = tempfile.TemporaryDirectory()
    >>> path = Path(folder.name) / "sine.txt"
    >>> t = np.arange(501) * 0.01
    >>> np.savetxt(path, np.column_stack([t, 0.1 * np.sin(2 * np.pi * 1.5 * t)]))
    >>> motion = mrptmd.record(path)
    >>> motion.name, motion.dt, motion.duration, motion.pga_g
    ('sine', 0.01, 5.0, 0.1)
    >>> folder.cleanup()
    """
    if isinstance(name_or_path, Record):
        return _checked(name_or_path)
    text = str(name_or_path)
    if text in RECORDS:
        folder, why = find_records(records)
        if folder is None:
            raise InputError(needs_records(f"record {text!r}", why))
        return load_record(text, folder, published_only=False)
    path = Path(text)
    if not path.is_file():
        raise InputError(f"record {text!r}: neither a published record ({', '.join(RECORDS)}) nor a file")
    return load_file(path)


def record_from_array(acceleration_g, dt: float, name: str = "my_motion") -> Record:
    """A record from numbers, checked as a file's would be.

    Parameters
    ----------
    acceleration_g : array_like
        One row of ground acceleration [g], finite and within +-10 g, with some motion.
    dt : float
        The sample spacing [s], in [0.0001, 1]; at least 100 samples over 2 s in all.
    name : str, optional
        The record's name (in results and titles).

    Returns
    -------
    Record
        The record; its ``path`` is ``<name>``.

    Examples
    --------
    >>> import numpy as np
    >>> import mrptmd
    >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
    >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
    >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
    >>> motion.name, motion.duration, motion.pga_g
    ('sine', 5.0, 0.1)
    >>> mrptmd.record_from_array(np.zeros(501), dt=0.01)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    mrptmd.validation.building.records.RecordFormatError: <my_motion>: no motion...
    """
    values = np.asarray(acceleration_g, dtype=float) if _numbers(acceleration_g) else None
    if values is None:
        raise InputError(f"acceleration_g = {acceleration_g!r}: a 1-D array of numbers [g]")
    return _checked(Record(str(name), f"{name} (given as an array)", Path(f"<{name}>"), dt, values))


def _numbers(values) -> bool:
    try:
        np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _checked(motion: Record) -> Record:
    """A record made in Python refused as its file would be: one row of finite values within +-10 g, a sample
    spacing of a record, enough samples and motion."""
    if not _numbers(motion.acceleration_g):
        raise InputError(f"record {motion.name}: acceleration_g must be numbers [g]")
    values = np.asarray(motion.acceleration_g, dtype=float)
    if values.ndim != 1:
        raise InputError(f"record {motion.name}: acceleration_g has shape {values.shape}; one row of samples [g]")
    if not np.all(np.isfinite(values)):
        raise InputError(f"record {motion.name}: sample {int(np.flatnonzero(~np.isfinite(values))[0])} is not finite")
    if np.abs(values).max() > MAX_ABS_ACCELERATION_G:
        raise InputError(
            f"record {motion.name}: |acceleration| up to {np.abs(values).max():g} g, outside "
            f"+-{MAX_ABS_ACCELERATION_G:g} g: not a record in g"
        )
    lo, hi = DT_RANGE_S
    if isinstance(motion.dt, bool) or not _numbers(motion.dt) or not lo <= float(motion.dt) <= hi:
        raise InputError(f"record {motion.name}: dt = {motion.dt!r} s outside [{lo:g}, {hi:g}] s of records")
    check_motion(motion.path, float(motion.dt), values)
    return motion


def synthetic_record(site="firm", seed: int = 0) -> Record:
    """A synthetic ground motion of a site: Kanai-Tajimi filtered, high-passed, enveloped white noise.

    The noise is filtered by the site's soil (Kanai-Tajimi) and a Clough-Penzien high-pass, multiplied by the
    site's envelope and scaled to its peak ground acceleration; the same site and seed give the same motion.

    Parameters
    ----------
    site : str or Site, optional
        One of ``SITES`` (``firm``, the default, or ``soft``) or a ``Site`` of your own.
    seed : int, optional
        The noise's seed, >= 0.

    Returns
    -------
    Record
        The motion, named ``<site>_seed<seed>``, sampled every ``site.dt_s`` [s] over ``site.duration_s`` [s].

    Examples
    --------
    >>> import mrptmd
    >>> sorted(mrptmd.SITES)
    ['firm', 'soft']
    >>> motion = mrptmd.synthetic_record("firm", seed=7)
    >>> motion.name, motion.dt, motion.duration, motion.pga_g
    ('firm_seed7', 0.01, 30.0, 0.32)
    """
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
    no_tmd_device: str | None = None,
    controller_settings: Mapping | None = None,
    time_scale: float | None = None,
    acceleration_scale: float | None = None,
    records: str | PathLike | None = None,
) -> SeismicResult:
    """One record through the building in one mode.

    Parameters
    ----------
    motion : str, path or Record
        A published record's name, a record file, or a ``Record`` (``record_from_array``, ``synthetic_record``).
    mode : str, optional
        One of ``MODES``: ``no_tmd`` (a device held rigid), ``passive_off`` (0 A), ``passive_on`` (1.8 A, the
        paper's tuning), ``semi_active`` (the controller; the default) or ``constant_current`` (``current_a``).
    building : Building, optional
        Default: identified for the device (``Building.identified``), as the paper's Tables 1-4 building.
    device : Device, optional
        Default: the building's own (the device its storeys were found carrying), else the paper's.
    law, ceiling_a : optional
        The semi-active controller's current law (one of ``LAWS``; ``eq24`` is the paper's) and its ceiling [A].
    window_s, delay_s : float, optional
        The controller's STFT window and delay [s, model time]: the window from one controller hop (0.05 s) to the
        record's length, the delay 0 or at least one hop; the controller's defaults (1 s, 0 s) unless given.
    current_a : float, optional
        The constant current [A] of ``constant_current``, in [0, 3]; only with that mode.
    no_tmd_device : {"paper", "own"}, optional
        ``no_tmd`` only: hold the paper's device rigid (the default: the no-TMD building of Tables 1-4 and of every
        design ratio) or this run's own.
    controller_settings : mapping, optional
        The semi-active controller's other settings (``StftController``'s fields: ``hop_s``, ``band_hz``, ...).
    time_scale, acceleration_scale : float, optional
        The similitude's factors on the record's time and acceleration, each > 0; default the paper's: time x 0.25
        (1:4) and acceleration x 0.8 (the 1:20 length scale over the time scale squared). The building's
        ``amplitude_factor`` multiplies the acceleration too.
    records : path, optional
        The folder of the published records.

    Returns
    -------
    SeismicResult
        The floors' histories and metrics, the current, and each setting's source.

    Examples
    --------
    A 5 s sine as the ground motion, under the paper's controller:

    >>> import numpy as np
    >>> import mrptmd
    >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
    >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
    >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
    >>> run = mrptmd.seismic(motion, "semi_active")
    >>> top = run.to_frame().iloc[-1]  # the top floor
    >>> round(float(top["peak_disp_mm"]), 1)
    2.8
    >>> run.sources["law"], run.sources["window_s"]
    ('eq24 (the default)', '1 (the default)')
    >>> mrptmd.MODES
    ('no_tmd', 'passive_off', 'passive_on', 'semi_active', 'constant_current')
    >>> mrptmd.LAWS
    ('eq24', 'device_10mm', 'amplitude_aware')
    """
    if mode not in MODES:
        raise InputError(f"mode = {mode!r}: one of {', '.join(MODES)}")
    given = {"law": law != "eq24", "ceiling_a": ceiling_a != 3.0, "window_s": window_s is not None}
    given["delay_s"] = delay_s is not None
    given["controller_settings"] = bool(controller_settings)
    if mode != "semi_active" and any(given.values()):
        named = ", ".join(name for name, was in given.items() if was)
        raise InputError(f"{named}: controller settings apply to mode 'semi_active' only (mode {mode!r} runs none)")
    if law not in LAWS:
        raise InputError(f"law = {law!r}: one of {', '.join(LAWS)}")
    if (mode == simulation.CONSTANT_CURRENT) != (current_a is not None):
        raise InputError(f"current_a goes with mode 'constant_current' and only with it (mode {mode!r})")
    if current_a is not None and (
        isinstance(current_a, bool) or not isinstance(current_a, int | float) or not 0 <= current_a <= 3
    ):
        raise InputError(f"current_a = {current_a!r}: the damper's current, in [0, 3] A")
    if no_tmd_device is not None and mode != "no_tmd":
        raise InputError(f"no_tmd_device = {no_tmd_device!r}: only with mode 'no_tmd' (mode {mode!r} runs the device)")
    if no_tmd_device not in (None, "paper", "own"):
        raise InputError(f"no_tmd_device = {no_tmd_device!r}: 'paper' or 'own'")
    device_given = device is not None
    device = device or (building.device if building is not None else Device())
    unused = simulation.unused_device_changes(dict(device.overrides))
    if unused:
        raise InputError(f"{', '.join(unused)}: {simulation.UNUSED_WHY}")
    building = building or Building.identified(device=device)
    motion = record(motion, records)
    sources = {
        "record": f"{motion.name} ({motion.path})",
        "mode": mode,
        "device": "the paper's" if not device.overrides else f"the paper's with {dict(device.overrides)}",
        "device form": device.form.name,
        "building": building.source,
        "amplitude_factor": f"{building.amplitude_factor:g} (the building's)",
    }
    if device != building.device:
        sources["building"] += "; its storeys were found carrying another device than this run's"
    held = device
    if mode == "no_tmd":
        if (no_tmd_device or "paper") == "paper":
            if device_given and (device.overrides or device.form != Device().form):
                raise InputError(
                    "device: mode 'no_tmd' holds the paper's device rigid (the no-TMD building of Tables 1-4); give "
                    "no_tmd_device='own' to hold this device rigid instead"
                )
            held = Device()
        sources["held rigid"] = "the paper's device" if held == Device() else "this run's device"
    defaults = simulation.Similitude()
    similitude = simulation.Similitude(
        defaults.time_scale if time_scale is None else time_scale,
        defaults.acceleration_scale if acceleration_scale is None else acceleration_scale,
        building.amplitude_factor,
    )
    similitude.scaled(motion)  # each factor refused by name here, before a controller is mapped
    controller, law_map = None, None
    if mode == "semi_active":
        controller, law_map = _controller(
            motion,
            similitude,
            law,
            ceiling_a,
            window_s,
            delay_s,
            dict(controller_settings or {}),
            device,
            given,
            sources,
        )
    if current_a is not None:
        sources["current_a"] = f"{current_a:g}"
    run = simulation.simulate(
        motion, mode, building.vector(held), similitude, controller or StftController(), current_a, device=device.form
    )
    metrics = simulation.floor_metrics(run)
    frame = pd.DataFrame({"floor": np.arange(1, run.displacement.shape[0] + 1), **metrics})
    frame.attrs["units"] = dict(METRIC_UNITS)
    histories = {"displacement_mm": 1000 * run.displacement, "acceleration_g": run.acceleration / G}
    for values in (run.t, run.current, *histories.values()):
        values.setflags(write=False)  # a result is what the run gave
    notices = ()
    if mode == "semi_active" and run.current.size and np.ptp(run.current) == 0:
        notices = (
            f"the controller never changed the current (held {run.current[0]:g} A throughout): this run is the "
            f"constant-current one at {run.current[0]:g} A, whatever its settings",
        )
    return SeismicResult(
        record=motion.name,
        mode=mode,
        t=run.t,
        histories=histories,
        current_a=run.current,
        metrics=frame,
        sources=sources,
        slip_fraction=run.slip_fraction,
        controller=controller,
        law_map=law_map,
        notices=notices,
    )


def never_acts(first_s: float, duration_s: float) -> str:
    """Why a window and a delay that reach the record's end leave a semi-active run passive."""
    return (
        f"the first current would be set at {first_s:g} s, at or after the end of the record's {duration_s:g} s of "
        f"model time, so the controller would never act; allowed window + delay below {duration_s:g} s"
    )


def _controller(motion, similitude, law, ceiling_a, window_s, delay_s, settings, device, given, sources):
    """(the semi-active controller of the run, the map its law was fitted from or None), each setting refused as
    the command line refuses it."""
    defaults = StftController(**settings)
    hop = defaults.hop_s
    model_dt = motion.dt * similitude.time_scale
    duration = model_dt * (motion.acceleration_g.size - 1)
    window = defaults.window_s if window_s is None else window_s
    delay = defaults.delay_s if delay_s is None else delay_s
    for name, value in (("window_s", window), ("delay_s", delay), ("ceiling_a", ceiling_a)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise InputError(f"{name} = {value!r}: a number")
    if not hop <= window <= duration:
        raise InputError(f"window_s = {window!r}: allowed [{hop:g}, {duration:g}] s (one controller hop to the record)")
    if not 0 <= delay <= duration:
        raise InputError(f"delay_s = {delay!r}: allowed [0, {duration:g}] s (up to the record's length)")
    if 0 < delay < hop:
        raise InputError(f"delay_s = {delay!r}: shorter than one controller hop ({hop:g} s), it would round to 0")
    if window + delay >= duration:
        raise InputError(f"window_s = {window:g} s with delay_s = {delay:g} s: {never_acts(window + delay, duration)}")
    if not 0 < ceiling_a <= 3:
        raise InputError(f"ceiling_a = {ceiling_a!r}: allowed (0, 3] A")
    timing = {"window_s": float(window), "delay_s": float(delay)}
    StftController(**{**settings, **timing}).check_record(model_dt, motion.acceleration_g.size, f"record {motion.name}")
    controller, law_map = controller_for_law(law, ceiling_a, device.p, device.form, **{**settings, **timing})
    sources.update(
        {
            "law": f"{law}{'' if given['law'] else ' (the default)'}",
            "ceiling_a": f"{ceiling_a:g}{'' if given['ceiling_a'] else ' (the default)'}",
            **{k: f"{v:g}{'' if given[k] else ' (the default)'}" for k, v in timing.items()},
            **{k: repr(v) for k, v in settings.items()},
        }
    )
    return controller, law_map

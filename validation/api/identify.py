"""Identify a device from a rig's own tests: ``mrptmd.identify`` (and ``mrptmd identify``), its typed result, and
the folder it writes (the constants with their bands and verdicts, each data row beside the model, the parameter
file that every command takes, the facts)."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.validation.device.form_names import form_constants
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.rig_data import RigData, load_rig
from mrptmd.validation.studies import identify as identification
from mrptmd.validation.studies.identify import Identification

COMMAND = "identify"
# The files of an identify folder, swapped in together (the report among them).
OUTPUTS = (
    "identified_constants.csv",
    "identified_residuals.csv",
    "identified.toml",
    "identify_facts.json",
    "identify_profiles.csv",
    "identify_posterior.csv",
    "report",
)
IDENTIFIED_PARAMETERS = "identified.toml"
CHAIN = "identify_chain.h5"  # written in place as the chain runs (a rerun continues it), not swapped


@dataclass(frozen=True)
class IdentifyResult:
    """The device identified from rig files: each constant's value, 90 % band and verdict, and the fit.

    Made by :func:`identify`; each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    identification : Identification
        The study's result: the constants table, the residuals, the form, the convergence record.
    files : tuple of Path
        The rig files, as given.
    out : Path or None
        The folder written (None: nothing written).

    Examples
    --------
    A damper-alone torque test made from a torque scale of 0.6 (with 2 % noise), identified:

    >>> import pathlib, tempfile, mrptmd
    >>> from mrptmd.validation.device.rig_synthesis import damper_test
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "damper.csv"
    ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
    ...     test.to_csv(path, index=False)
    ...     found = mrptmd.identify([path])
    >>> found.converged, found.form.name, round(found.form.kappa, 2)
    (True, 'torque_scale', 0.6)
    """

    identification: Identification
    files: tuple[Path, ...]
    out: Path | None = None

    @property
    def converged(self) -> bool:
        """Whether the fit met its convergence test (a fit that did not is no result).

        Returns
        -------
        bool
            True when the calibration converged.

        Examples
        --------
        >>> import pathlib, tempfile, mrptmd
        >>> from mrptmd.validation.device.rig_synthesis import damper_test
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = pathlib.Path(folder) / "damper.csv"
        ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
        ...     test.to_csv(path, index=False)
        ...     found = mrptmd.identify([path])
        >>> found.converged
        True
        """
        return self.identification.converged

    @property
    def device(self) -> dict[str, float]:
        """The identified device as a parameter file's [device] values (the form's torque scale carried into Eq. 5).

        Returns
        -------
        dict of str to float
            Device parameters by name, those that differ from the paper's.

        Examples
        --------
        >>> import pathlib, tempfile, mrptmd
        >>> from mrptmd.validation.device.rig_synthesis import damper_test
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = pathlib.Path(folder) / "damper.csv"
        ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
        ...     test.to_csv(path, index=False)
        ...     found = mrptmd.identify([path])
        >>> sorted(found.device)  # the torque scale carried into Eq. 5's yield-stress coefficients
        ['tau_0', 'tau_1', 'tau_2']
        """
        return identification.parameter_file_device(self.identification)

    @property
    def form(self) -> DeviceForm:
        """The identified damper law.

        Returns
        -------
        DeviceForm
            The chosen form with its fitted constants.

        Examples
        --------
        >>> import pathlib, tempfile, mrptmd
        >>> from mrptmd.validation.device.rig_synthesis import damper_test
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = pathlib.Path(folder) / "damper.csv"
        ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
        ...     test.to_csv(path, index=False)
        ...     found = mrptmd.identify([path])
        >>> found.form.name
        'torque_scale'
        """
        return self.identification.form

    def to_frame(self) -> pd.DataFrame:
        """Every constant: fitted or held, identified or not and why, value, 90 % band, unit and source.

        Returns
        -------
        pandas.DataFrame
            Columns ``name``, ``unit``, ``description``, ``fitted``, ``identified``, ``value``, ``low_90``,
            ``high_90``, ``verdict``, ``source``.

        Examples
        --------
        >>> import pathlib, tempfile, mrptmd
        >>> from mrptmd.validation.device.rig_synthesis import damper_test
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = pathlib.Path(folder) / "damper.csv"
        ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
        ...     test.to_csv(path, index=False)
        ...     found = mrptmd.identify([path])
        >>> frame = found.to_frame().set_index("name")
        >>> bool(frame.loc["kappa", "identified"]), frame.loc["k_t", "verdict"][:30]
        (True, 'held: no damper data informs i')
        """
        return self.identification.constants.copy()

    def plot(self, file: str | None = None, ax=None):
        """One rig file's rows (points) and the identified model (lines) against what the rows vary.

        The rows are drawn against frequency, current, rate or time (as the file's kind varies them), a curve per
        current and amplitude.

        Parameters
        ----------
        file : str, optional
            The file's name (default: the first file).
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new figure).

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.

        Examples
        --------
        >>> import pathlib, tempfile, mrptmd
        >>> from mrptmd.validation.device.rig_synthesis import damper_test
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = pathlib.Path(folder) / "damper.csv"
        ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
        ...     test.to_csv(path, index=False)
        ...     found = mrptmd.identify([path])
        >>> ax = found.plot()
        >>> ax.get_xlabel(), len(ax.lines)  # three currents: rows and model each
        ('rate_rad_s', 6)
        """
        import matplotlib.pyplot as plt

        rows = self.identification.residuals
        names = list(dict.fromkeys(rows["file"]))
        name = names[0] if file is None else file
        if name not in names:
            raise InputError(f"file = {file!r}: one of {', '.join(names)}")
        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4.2))
        chosen = rows[rows["file"] == name]
        for k, (group, curve) in enumerate(chosen.groupby("group", sort=False)):
            curve = curve.sort_values("x")
            ax.plot(curve["x"], curve["measured"], f"C{k % 10}.", ms=4, label=f"{group} (rig)")
            ax.plot(curve["x"], curve["model"], f"C{k % 10}-", lw=1.0)
        ax.set(xlabel=chosen["x_name"].iat[0], title=f"{name}: the rig (points) and the identified model (lines)")
        ax.legend(fontsize=7)
        return ax


def identify(
    rig: Sequence[str | Path | RigData],
    form: str = identification.DEFAULT_FORM,
    device: Mapping[str, float] | None = None,
    out: str | Path | None = None,
    finish=None,
    profiles: bool = False,
    posterior_steps: int = 0,
    progress=None,
) -> IdentifyResult:
    """Fit the constants a rig's tests inform; say which the data do not identify and why.

    Parameters
    ----------
    rig : sequence of str, Path or RigData
        Rig files (CSV, or HDF5 for a time history), each a frequency-response table, a resonance table, a time
        history or a damper-alone torque test, told by its columns.
    form : str, optional
        The damper law whose constants are fitted (default ``torque_scale``: Eq. 5 scaled).
    device : mapping of str to float, optional
        What the rig's device has of its own that its tests do not fit (the pendulum's mass and length, the gears),
        over the paper's.
    out : str or Path, optional
        A folder to write the constants, the residuals, the parameter file and the facts into (swapped in whole).
    finish : callable, optional
        Called with the staging folder before the swap, to add to the output (the command line draws the report).
    profiles : bool, optional
        Also each fitted constant's profile likelihood and its 90 % interval (the others refitted at each value).
    posterior_steps : int, optional
        Also emcee's chain of that many steps (``out`` needed: the chain is written there, and a rerun continues
        it), its diagnostics and 5-95 % quantiles.
    progress : callable, optional
        Called with a line at each stage.

    Returns
    -------
    IdentifyResult
        The constants with their bands and verdicts, and the fit.

    Examples
    --------
    >>> import pathlib, tempfile, mrptmd
    >>> from mrptmd.validation.device.rig_synthesis import damper_test
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "damper.csv"
    ...     test = damper_test({}, mrptmd.DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=1)
    ...     test.to_csv(path, index=False)
    ...     found = mrptmd.identify([path])
    >>> frame = found.to_frame().set_index("name")
    >>> round(float(frame.loc["kappa", "value"]), 2), bool(frame.loc["kappa", "identified"])
    (0.6, True)
    """
    from mrptmd.base.locks import refuse_if_locked
    from mrptmd.base.outputs import claim

    files = tuple(item if isinstance(item, RigData) else load_rig(item) for item in rig)
    folder = Path(out) if out is not None else None
    if folder is not None:  # refused before the fit, not after it
        refuse_if_locked(str(folder))
        if folder.is_dir():
            claim(folder, COMMAND)
    if not (isinstance(posterior_steps, int) and not isinstance(posterior_steps, bool) and posterior_steps >= 0):
        raise InputError(f"posterior_steps = {posterior_steps!r}: an integer >= 0 (0: no posterior)")
    if posterior_steps and folder is None:
        raise InputError("a posterior needs an output folder (out): its chain is written there")
    result = identification.identify(files, form, dict(device or {}), progress=progress)
    if profiles or posterior_steps:
        result = _uncertainty(result, files, form, dict(device or {}), profiles, posterior_steps, folder, progress)
    paths = tuple(data.path for data in files)
    if folder is not None:
        write_outputs(result, paths, folder, finish)
    return IdentifyResult(result, paths, folder)


def _uncertainty(result, files, form, device, profiles, steps, folder, progress) -> Identification:
    """The identification with its profiles and its posterior beside Laplace's bands, as asked."""
    from mrptmd.validation.studies import identify_uncertainty as uncertainty

    if result.x is None or not len(result.x):
        return result
    fit = identification.identify_problem(files, form, device)
    constants = result.constants.copy()
    changes = {}
    if profiles:
        rows, intervals = uncertainty.profile(fit, result.x, result.standard_errors, progress)
        constants["profile_low_90"] = constants["name"].map(lambda n: (intervals.get(n) or (None, None))[0])
        constants["profile_high_90"] = constants["name"].map(lambda n: (intervals.get(n) or (None, None))[1])
        changes["profiles"] = rows
    if steps:
        folder.mkdir(parents=True, exist_ok=True)
        summary, converged = uncertainty.posterior(fit, result.x, steps, folder / CHAIN, progress=progress)
        by_name = summary.set_index("name")
        constants["posterior_q05"] = constants["name"].map(by_name["q05"])
        constants["posterior_q95"] = constants["name"].map(by_name["q95"])
        changes.update(posterior=summary, posterior_converged=converged)
    return dataclasses.replace(result, constants=constants, **changes)


SCALE_CONSTANTS = ("kappa", "torque_offset_nm")
# A form with a torque scale, written without it: its scale and offset are carried into Eq. 5's coefficients.
CARRIED_FORM = {
    "torque_scale": "published",
    "backlash_torque_scale": "backlash",
    "torque_scale_compliance": "compliance",
}


def parameter_text(result: Identification, files: Sequence[Path]) -> str:
    """The identified device as a parameter file (``mrptmd params`` format): its [device] values with their sources,
    and a [form] table with the law's own constants (a play, creep or carrier compliance) where it has them."""
    values = identification.parameter_file_device(result)
    fitted = set(result.constants.loc[result.constants["fitted"], "name"])
    lines = [
        "# A device identified by `mrptmd identify` from " + ", ".join(Path(f).name for f in files) + ".",
        "# mrptmd params --check FILE checks it; seismic --params FILE runs it, validate --params FILE its [device].",
    ]
    if not result.converged:
        lines.append("# THE FIT DID NOT CONVERGE: these values are no result (see identify_facts.json).")
    identified = set(result.constants.loc[result.constants["identified"], "name"])
    loose = [name for name in result.constants.loc[result.constants["fitted"], "name"] if name not in identified]
    if loose:
        lines.append(
            f"# NOT IDENTIFIED: {', '.join(loose)}: the fit's values, not results (each one's verdict is beside it and "
            "in identified_constants.csv)."
        )
    verdicts = dict(zip(result.constants["name"], result.constants["verdict"], strict=True))

    def label(name):
        if name not in fitted:
            return "held: the form's default"
        return "identified" if name in identified else f"fitted, NOT identified: {verdicts[name]}"

    lines += ["", "[device]"]
    for name, value in values.items():
        why = (
            label(name) if name in fitted else ("from the form's torque scale" if name.startswith("tau_") else "given")
        )
        lines.append(f"# {why}")
        lines.append(f"{name} = {value!r}")
    # A constant at its form's "none" (an infinite stiffness or dashpot: not fitted, held at the default) is left out:
    # the form's default is that value. The torque scale and offset are in the tau coefficients above.
    carried = [name for name in form_constants(result.form) if name not in SCALE_CONSTANTS]
    if carried:
        name = CARRIED_FORM.get(result.form.name, result.form.name)
        lines += ["", "[form]", "# the damper-spring element's law: what [device] cannot hold", f'name = "{name}"']
        for constant in carried:
            lines.append(f"# {label(constant)}")
            lines.append(f"{constant} = {float(getattr(result.form, constant))!r}")
    return "\n".join(lines) + "\n"


def _play_search(result: Identification) -> dict | None:
    play = result.play_search
    if play is None:
        return None
    names = result.constants.loc[result.constants["fitted"], "name"]
    play_free = {n: identification.CONSTANTS[n].value(x) for n, x in zip(names, play.play_free, strict=True)}
    return {
        "cells": play.cells,
        "rounds": play.rounds,
        "evaluations": play.evaluations,
        "starts": len(play.starts),
        "play_free": play_free,
        "play_free_converged": play.play_free_converged,
    }


def facts(result: Identification, files: Sequence[Path]) -> dict:
    calibration = result.calibration
    return {
        "files": [str(f) for f in files],
        "kinds": list(result.kinds),
        "form": result.form.name,
        "converged": result.converged,
        "calibration": calibration.record() if calibration is not None else None,
        "identified": [str(n) for n in result.constants.loc[result.constants["identified"], "name"]],
        "not_identified": list(result.unidentified),
        "notes": list(result.notes),
        "posterior_converged": result.posterior_converged,
        "play_search": _play_search(result),
        "device": {k: float(v) for k, v in identification.parameter_file_device(result).items()},
    }


def write_outputs(result: Identification, files: Sequence[Path], out: Path, finish=None) -> None:
    """Every output written aside and swapped in whole: an interrupted run leaves the earlier output. ``finish``
    (the command line's report) is called with the staging folder once the files are in it."""
    from mrptmd.base.locks import output_lock
    from mrptmd.base.outputs import claim, clear_leftovers

    with output_lock(out, COMMAND):
        claim(out, COMMAND)
        clear_leftovers(out)
        _write_staged(result, files, out, finish)


def _write_staged(result: Identification, files: Sequence[Path], out: Path, finish) -> None:
    from mrptmd.base.outputs import staging_folder, swap_in, write_atomic

    staging = staging_folder(out)
    try:
        result.constants.to_csv(staging / "identified_constants.csv", index=False)
        result.residuals.to_csv(staging / "identified_residuals.csv", index=False)
        if result.profiles is not None:
            result.profiles.to_csv(staging / "identify_profiles.csv", index=False)
        if result.posterior is not None:
            result.posterior.to_csv(staging / "identify_posterior.csv", index=False)
        write_atomic(staging / IDENTIFIED_PARAMETERS, parameter_text(result, files))
        write_atomic(staging / "identify_facts.json", json.dumps(_plain(facts(result, files)), indent=1) + "\n")
        if finish is not None:
            finish(staging)
        swap_in(staging, out, OUTPUTS)
    finally:
        import shutil

        shutil.rmtree(staging, ignore_errors=True)


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return _plain(value.item())
    return value


def check_form(form: str) -> None:
    if form not in identification.FORMS:
        raise InputError(f"--form {form}: one of {', '.join(identification.FORMS)}")

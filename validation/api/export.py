"""Export of the Python API: a device's step as standalone C for real-time hybrid simulation (``export_c``), the one
writer the command line's ``export --c`` calls too (it names its options, the API its arguments)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.validation.api.calibration import argument, writable_folder
from mrptmd.validation.api.device import Device
from mrptmd.validation.device import realtime
from mrptmd.validation.device.forms import DeviceForm

DEFAULT_DT = realtime.DEFAULT_DT
COMMAND = "export"


@dataclass(frozen=True)
class CExport:
    """The files of an exported device step and what they were made for.

    Made by ``export_c``; each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    folder : Path
        Where the files are.
    header, source, harness : Path
        ``mrptmd_device.h`` (the interface), ``mrptmd_device.c`` (the step) and ``harness.c`` (a program calling it:
        the states of a record read from standard input, or ``--bench N`` for the time of one step).
    dt : float
        The interval of one call [s].
    substeps : int
        RK4 substeps per interval.
    form : DeviceForm
        The damper's law.
    parameters : dict of str to float
        The device parameters baked in, in the generated functions' order (SI units).

    Examples
    --------
    >>> import tempfile, mrptmd
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     found = mrptmd.export_c(folder, mrptmd.Device({"m_p": 2.0}), dt=0.001)
    >>> found.form.name, found.dt, found.substeps, found.parameters["m_p"]
    ('published', 0.001, 2, 2.0)
    """

    folder: Path
    header: Path
    source: Path
    harness: Path
    dt: float
    substeps: int
    form: DeviceForm
    parameters: dict

    @property
    def files(self) -> tuple[Path, Path, Path]:
        """The three files written, header first.

        Examples
        --------
        >>> import tempfile, mrptmd
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     [path.name for path in mrptmd.export_c(folder).files]
        ['mrptmd_device.h', 'mrptmd_device.c', 'harness.c']
        """
        return self.header, self.source, self.harness

    def to_frame(self):
        """The parameters baked in, one row each.

        Returns
        -------
        pandas.DataFrame
            Columns ``name`` and ``value`` (SI units), in the generated functions' order.

        Examples
        --------
        >>> import tempfile, mrptmd
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     frame = mrptmd.export_c(folder).to_frame()
        >>> frame.head(3)
          name  value
        0  m_a   3.20
        1  m_p   1.75
        2  l_p   0.07
        """
        import pandas as pd

        return pd.DataFrame({"name": list(self.parameters), "value": list(self.parameters.values())})

    def step(self):
        """The same step in Python, the ``casadi.Function`` the C was generated from.

        Returns
        -------
        casadi.Function
            (x (5), xg_ddot [m/s^2], current [A]) -> the state after one interval (5), the parameters baked in.

        Examples
        --------
        >>> import tempfile, mrptmd
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     step = mrptmd.export_c(folder).step()
        >>> moved = step([0, 0, 0, 0, 0], 1.0, 0.0)  # 1 m/s^2 from rest, for 1/4096 s
        >>> float(moved[2]) < 0  # the frame lags the floor
        True
        """
        p = np.array(list(self.parameters.values()), dtype=float)
        return realtime.step_function(p, self.form, self.dt)


def _generator() -> str:
    from importlib import metadata

    import casadi

    try:
        version = metadata.version("mrptmd")
    except metadata.PackageNotFoundError:
        version = "unknown"
    return f"mrptmd {version} (mrptmd export --c / mrptmd.export_c) with CasADi {casadi.__version__}"


def export_c(
    folder,
    device: Device | None = None,
    dt: float = DEFAULT_DT,
    named: Callable[[str, object], str] = argument,
    log=None,
) -> CExport:
    """Write a device's step as plain C for real-time hybrid simulation into ``folder``.

    The step is one fixed interval ``dt`` of the pendulum, the gearbox and the damper's element on the frame's mount,
    its inputs the base acceleration and the current. Every device form is supported (each through the same generated
    expressions). The folder is the command ``export``'s own: one holding another command's output is refused, and
    each file is written aside and renamed.

    Parameters
    ----------
    folder : path
        The output folder (created).
    device : Device, optional
        The device and its form (default: the paper's, its Jenkin element).
    dt : float, optional
        The interval [s], > 0 and at most what 64 RK4 substeps keep stable for the device's fastest mode
        (default 1/4096 s, a 4096 Hz loop).
    named : callable, optional
        How a message names a setting, ``named(name, value)``: the argument (``dt = 0.5``) by default; the command
        line passes its options' names.
    log : callable, optional
        Told one line of what was written (default: nothing said).

    Returns
    -------
    CExport
        The files written, dt, the substeps, the form and the parameters.

    Examples
    --------
    >>> import tempfile, mrptmd
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     found = mrptmd.export_c(folder, dt=1 / 4096)
    ...     [path.name for path in found.files], found.substeps
    (['mrptmd_device.h', 'mrptmd_device.c', 'harness.c'], 2)
    >>> mrptmd.export_c("unused", dt=0.5)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    mrptmd.base.errors.InputError: dt = 0.5 s: allowed (0, 0.114...] s (at most 64 RK4 substeps ...)
    """
    from mrptmd.base.locks import output_lock, refuse_if_locked
    from mrptmd.base.outputs import write_atomic

    device = Device() if device is None else device
    if not isinstance(device, Device):
        raise InputError(f"{named('device', device)}: a mrptmd.Device")
    real = not isinstance(dt, bool) and isinstance(dt, int | float | np.floating)
    shown = named("dt", float(dt) if real else dt) + (" s" if named is argument and real else "")
    realtime.substeps_for(device.p, dt, shown)  # refused before the folder is touched
    refuse_if_locked(str(folder))
    step = realtime.c_step(device.p, device.form, float(dt), _generator())
    out = writable_folder(folder, lambda _name, value=None: named("folder", value))
    texts = {
        realtime.HEADER_NAME: step.header,
        realtime.SOURCE_NAME: step.source,
        realtime.HARNESS_NAME: step.harness,
    }
    with output_lock(out, COMMAND):
        paths = {name: write_atomic(out / name, text) for name, text in texts.items()}
    if log is not None:
        log(f"exported the device step ({step.substeps} substeps of {step.dt / step.substeps:g} s) to {out}")
    return CExport(
        folder=out,
        header=paths[realtime.HEADER_NAME],
        source=paths[realtime.SOURCE_NAME],
        harness=paths[realtime.HARNESS_NAME],
        dt=step.dt,
        substeps=step.substeps,
        form=step.form,
        parameters=step.parameters,
    )

"""The typed results of the Python API: each holds its numbers with their units, turns into a pandas frame
(``to_frame``) and draws itself (``plot``, returning the axes). No physics here: the numbers come from the rooms
below, and a result only labels and draws them."""

from __future__ import annotations

import textwrap
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

FLOOR_QUANTITIES = {  # name: (label, unit)
    "displacement_mm": ("floor displacement relative to the table", "mm"),
    "acceleration_g": ("absolute floor acceleration", "g"),
}


def _choice(name: str, value, allowed) -> None:
    if value not in allowed:
        from mrptmd.base.errors import InputError

        raise InputError(f"{name} = {value!r}: one of {', '.join(map(repr, allowed))}")


def _axes(ax):
    """The axes to draw into: the caller's, or a new figure's."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(7, 4))[1]


@dataclass(frozen=True)
class FrequencyResponse:
    """Steady-state transmissibility of the device on a sine base motion, one value per (current, frequency).

    Made by ``Device.frequency_response``; each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n,)
        The base motion's frequencies [Hz].
    current_a : ndarray, shape (m,)
        The damper currents [A].
    amplitude_mm : float
        The base displacement amplitude [mm].
    absolute, relative : ndarray, shape (m, n)
        Absolute and relative transmissibility: the pendulum mass's amplitude (absolute, or relative to the frame)
        over the base amplitude [-].

    Examples
    --------
    >>> import mrptmd
    >>> device = mrptmd.Device()
    >>> response = device.frequency_response([2.0, 3.0, 4.0], current_a=0.0)
    >>> response.absolute.shape  # (currents, frequencies)
    (1, 3)
    >>> response.relative.round(2)
    array([[0.65, 1.45, 1.25]])
    """

    frequency_hz: np.ndarray
    current_a: np.ndarray
    amplitude_mm: float
    absolute: np.ndarray
    relative: np.ndarray

    def peaks_hz(self, reading: str = "absolute") -> pd.Series:
        """The grid frequency of the largest transmissibility at each current [Hz].

        The peak is only as fine as the frequency grid; the device's ``resonances`` locates one finely.

        Parameters
        ----------
        reading : {"absolute", "relative"}, optional
            Which transmissibility.

        Returns
        -------
        pandas.Series
            Frequency [Hz] indexed by current [A].

        Examples
        --------
        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> frequencies_hz, currents_a = [2.0, 3.0, 4.0], (0.0, 3.0)
        >>> response = device.frequency_response(frequencies_hz, currents_a)
        >>> response.peaks_hz()
        current_a
        0.0    2.0
        3.0    4.0
        dtype: float64
        >>> response.peaks_hz("relative").tolist()
        [3.0, 4.0]
        """
        values = self._reading(reading)
        return pd.Series(self.frequency_hz[np.argmax(values, axis=1)], index=pd.Index(self.current_a, name="current_a"))

    def _reading(self, reading: str) -> np.ndarray:
        _choice("reading", reading, ("absolute", "relative"))
        return self.absolute if reading == "absolute" else self.relative

    def to_frame(self) -> pd.DataFrame:
        """The response as a table, one row per (current, frequency).

        Returns
        -------
        pandas.DataFrame
            Columns ``current_a`` [A], ``frequency_hz`` [Hz], ``amplitude_mm`` [mm], ``absolute`` and ``relative``
            [-].

        Examples
        --------
        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> response = device.frequency_response([2.0, 3.0, 4.0], current_a=0.0)
        >>> response.to_frame().round(3)
           current_a  frequency_hz  amplitude_mm  absolute  relative
        0        0.0           2.0          10.0     1.174     0.654
        1        0.0           3.0          10.0     0.820     1.455
        2        0.0           4.0          10.0     0.436     1.254
        """
        current, frequency = np.meshgrid(self.current_a, self.frequency_hz, indexing="ij")
        return pd.DataFrame(
            {
                "current_a": current.ravel(),
                "frequency_hz": frequency.ravel(),
                "amplitude_mm": self.amplitude_mm,
                "absolute": self.absolute.ravel(),
                "relative": self.relative.ravel(),
            }
        )

    def plot(self, reading: str = "absolute", ax=None):
        """Transmissibility against frequency, one line per current (as the paper's Figure 5).

        Parameters
        ----------
        reading : {"absolute", "relative"}, optional
            Which transmissibility.
        ax : matplotlib Axes, optional
            Where to draw; a new figure's axes unless given.

        Returns
        -------
        matplotlib Axes
            The axes drawn into.

        Examples
        --------
        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> frequencies_hz, currents_a = [2.0, 3.0, 4.0], (0.0, 3.0)
        >>> response = device.frequency_response(frequencies_hz, currents_a)
        >>> ax = response.plot("relative")
        >>> len(ax.lines), ax.get_ylabel()
        (2, 'relative transmissibility [-]')
        """
        ax = _axes(ax)
        for current, values in zip(self.current_a, self._reading(reading), strict=True):
            ax.plot(self.frequency_hz, values, label=f"{current:g} A")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"{reading} transmissibility [-]")
        ax.set_title(f"base amplitude {self.amplitude_mm:g} mm")
        ax.legend(title="current", fontsize="small")
        return ax


@dataclass(frozen=True)
class ResonanceMap:
    """Resonance frequency over current and base amplitude.

    Made by ``Device.resonance_map``; ``frame`` is kept as the attribute of that name.

    Parameters
    ----------
    frame : DataFrame
        One row per (current, amplitude, definition): ``current_A`` [A], ``amplitude_mm`` [mm], ``definition``
        (``absolute`` or ``relative`` transmissibility), ``resonance_hz`` [Hz], ``peak_transmissibility`` [-] and
        ``pendulum_angle_rad`` [rad] at the resonance (the columns of ``amplitude_map.csv``).

    Examples
    --------
    >>> import mrptmd
    >>> found = mrptmd.Device().resonance_map(0.0, 10.0, f_min=2.0, f_max=3.0)
    >>> found.frame["definition"].tolist()
    ['absolute', 'relative']
    """

    frame: pd.DataFrame

    def to_frame(self) -> pd.DataFrame:
        """The map as a table, one row per (current, amplitude, definition).

        Returns
        -------
        pandas.DataFrame
            A copy of ``frame``.

        Examples
        --------
        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> found = device.resonance_map(0.0, 10.0, f_min=2.0, f_max=3.0)
        >>> frame = found.to_frame()
        >>> frame[["definition", "resonance_hz", "pendulum_angle_rad"]].round(2)
          definition  resonance_hz  pendulum_angle_rad
        0   absolute          2.18                0.21
        1   relative          2.40                0.23
        """
        return self.frame.copy()

    def plot(self, definition: str = "absolute", ax=None):
        """Resonance against current, one line per amplitude.

        Parameters
        ----------
        definition : {"absolute", "relative"}, optional
            Which transmissibility's resonance.
        ax : matplotlib Axes, optional
            Where to draw; a new figure's axes unless given.

        Returns
        -------
        matplotlib Axes
            The axes drawn into.

        Examples
        --------
        >>> import mrptmd
        >>> device = mrptmd.Device()
        >>> found = device.resonance_map((0.0, 0.5), 10.0, f_min=2.0, f_max=3.0)
        >>> ax = found.plot()
        >>> len(ax.lines), ax.get_xlabel(), ax.get_ylabel()
        (1, 'current [A]', 'resonance (absolute) [Hz]')
        """
        _choice("definition", definition, ("absolute", "relative"))
        ax = _axes(ax)
        rows = self.frame[self.frame["definition"] == definition]
        for amplitude, group in rows.groupby("amplitude_mm"):
            ax.plot(group["current_A"], group["resonance_hz"], marker="o", label=f"{amplitude:g} mm")
        ax.set_xlabel("current [A]")
        ax.set_ylabel(f"resonance ({definition}) [Hz]")
        ax.legend(title="base amplitude", fontsize="small")
        return ax


@dataclass(frozen=True)
class SeismicResult:
    """One record through the scale building in one mode.

    Made by ``mrptmd.seismic``; each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    record, mode : str
        The record's name and the mode (``no_tmd``, ``passive_off``, ``passive_on``, ``semi_active`` or
        ``constant_current``).
    t : ndarray, shape (n,)
        Model time [s] (the record's time over the similitude's time scale).
    histories : dict of str to ndarray, shape (5, n)
        Floor x time: ``displacement_mm`` (relative to the table) and ``acceleration_g`` (absolute).
    current_a : ndarray, shape (n,)
        The damper's current [A].
    metrics : DataFrame
        Per floor (1-5): peak and RMS displacement [mm] and acceleration [g].
    sources : dict of str to str
        Each setting the run used and where it came from (the default, a parameter file, an argument).
    slip_fraction : float
        The share of the record's steps in which the damper slipped.
    controller : StftController or None
        The semi-active controller the run used (None in the other modes).
    law_map : DataFrame or None
        The resonance map a device's own current law was fitted from (``device_10mm``, ``amplitude_aware``).
    notices : tuple of str
        What about the run a reader should know: a semi-active run whose controller never changed the current.

    Examples
    --------
    >>> import numpy as np
    >>> import mrptmd
    >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
    >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
    >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
    >>> run = mrptmd.seismic(motion, "passive_off")
    >>> run.record, run.mode
    ('sine', 'passive_off')
    >>> run.histories["displacement_mm"].shape  # (floors, samples)
    (5, 501)
    >>> float(run.t[-1])  # the 5 s record in model time, at the 1:4 similitude
    1.25
    """

    record: str
    mode: str
    t: np.ndarray
    histories: dict
    current_a: np.ndarray
    metrics: pd.DataFrame
    sources: dict = field(default_factory=dict)
    slip_fraction: float = 0.0
    controller: object | None = None
    law_map: pd.DataFrame | None = None
    notices: tuple[str, ...] = ()

    def to_frame(self) -> pd.DataFrame:
        """The floor metrics, one row per floor.

        Returns
        -------
        pandas.DataFrame
            ``floor`` (1-5, 1 the lowest), peak and RMS displacement relative to the table [mm], peak and RMS
            absolute acceleration [g]; ``attrs["units"]`` names each column's unit.

        Examples
        --------
        >>> import numpy as np
        >>> import mrptmd
        >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
        >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
        >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
        >>> run = mrptmd.seismic(motion, "passive_off")
        >>> run.to_frame().round(2)
           floor  peak_disp_mm  rms_disp_mm  peak_acc_g  rms_acc_g
        0      1          0.63         0.27        0.08       0.03
        1      2          1.25         0.54        0.08       0.03
        2      3          1.81         0.80        0.14       0.05
        3      4          2.28         1.01        0.17       0.08
        4      5          2.60         1.16        0.22       0.10
        """
        return self.metrics.copy()

    def histories_frame(self) -> pd.DataFrame:
        """The time histories in long form, one row per (floor, sample).

        Returns
        -------
        pandas.DataFrame
            ``t_s`` (model time [s]), ``floor`` and one column per history (``displacement_mm``,
            ``acceleration_g``).

        Examples
        --------
        >>> import numpy as np
        >>> import mrptmd
        >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
        >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
        >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
        >>> run = mrptmd.seismic(motion, "passive_off")
        >>> frame = run.histories_frame()
        >>> frame.shape, list(frame.columns)
        ((2505, 4), ['t_s', 'floor', 'displacement_mm', 'acceleration_g'])
        """
        floors = np.arange(1, next(iter(self.histories.values())).shape[0] + 1)
        floor, t = np.meshgrid(floors, self.t, indexing="ij")
        columns = {"t_s": t.ravel(), "floor": floor.ravel()}
        columns.update({name: values.ravel() for name, values in self.histories.items()})
        return pd.DataFrame(columns)

    def plot(self, quantity: str = "displacement_mm", floors=(5,), ax=None):
        """A quantity's history at the given floors.

        Parameters
        ----------
        quantity : {"displacement_mm", "acceleration_g"}, optional
            Which history.
        floors : int or sequence of int, optional
            Floors 1-5 (1 the lowest); default the top floor.
        ax : matplotlib Axes, optional
            Where to draw; a new figure's axes unless given.

        Returns
        -------
        matplotlib Axes
            The axes drawn into.

        Examples
        --------
        >>> import numpy as np
        >>> import mrptmd
        >>> t = np.arange(501) * 0.01  # 5 s, sampled every 0.01 s
        >>> sine = 0.1 * np.sin(2 * np.pi * 1.5 * t)  # 1.5 Hz, 0.1 g
        >>> motion = mrptmd.record_from_array(sine, dt=0.01, name="sine")
        >>> run = mrptmd.seismic(motion, "passive_off")
        >>> ax = run.plot(floors=(1, 5))
        >>> [line.get_label() for line in ax.lines], ax.get_title()
        (['floor 1', 'floor 5'], 'sine, passive off')
        """
        _choice("quantity", quantity, tuple(FLOOR_QUANTITIES))
        count = self.histories[quantity].shape[0]
        floors = (floors,) if isinstance(floors, int | np.integer) else tuple(floors)
        if not floors or any(
            isinstance(f, bool) or not isinstance(f, int | np.integer) or not 1 <= f <= count for f in floors
        ):
            from mrptmd.base.errors import InputError

            raise InputError(f"floors = {floors!r}: floors 1-{count} (1 the lowest)")
        ax = _axes(ax)
        label, unit = FLOOR_QUANTITIES[quantity]
        for floor in floors:
            ax.plot(self.t, self.histories[quantity][floor - 1], lw=0.8, label=f"floor {floor}")
        ax.set_xlabel("model time [s]")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.set_title(f"{self.record}, {self.mode.replace('_', ' ')}")
        ax.legend(fontsize="small")
        return ax


@dataclass(frozen=True)
class DesignResult:
    """A design search's outcome, read from its folder.

    Made by ``mrptmd.design`` and ``DesignResult.read``; each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    out : Path
        The folder it wrote (``pareto.csv``, ``chosen.toml``, the report).
    evaluations_run, evaluations_stored, failed, front_size : int
        Evaluations made in this run, taken from the store, failed; designs on the front.
    chosen : dict or None
        The chosen design's variables, or None where none is feasible.
    front : DataFrame
        The Pareto front (``pareto.csv``): one row per design, its variables and, per objective, its value on the
        design motions (``design <objective>``) and on the held-out ones (``held_out <objective>``).
    objectives : dict of str to str
        Each objective's name and what it measures.

    Examples
    --------
    A result made by hand (a design search's is read from its folder):

    >>> import pandas as pd
    >>> import mrptmd
    >>> x, y = "design p50:rms_disp_top", "design p90:peak_drift"
    >>> front = pd.DataFrame({"m_p": [1.5, 3.3], "chosen": [False, True],
    ...                       x: [0.71, 0.66], y: [0.69, 0.73]})
    >>> objectives = {"p50:rms_disp_top": "median RMS top displacement",
    ...               "p90:peak_drift": "90th percentile peak drift"}
    >>> found = mrptmd.DesignResult(
    ...     out="build/design/small", evaluations_run=36,
    ...     evaluations_stored=7, failed=0, front_size=2,
    ...     chosen={"m_p": 3.3}, front=front, objectives=objectives)
    >>> found.chosen, found.front_size
    ({'m_p': 3.3}, 2)
    """

    out: object
    evaluations_run: int
    evaluations_stored: int
    failed: int
    front_size: int
    chosen: dict | None
    front: pd.DataFrame
    objectives: dict

    @classmethod
    def read(cls, out) -> DesignResult:
        """A finished design search's outcome, read from its folder.

        Parameters
        ----------
        out : path
            The folder a design search wrote: its ``design_facts.json`` (the counts, the objectives and the chosen
            design) and its front, ``pareto.csv``.

        Returns
        -------
        DesignResult
            The outcome; a folder without both files, or facts without the counts, is refused (``InputError``).

        Examples
        --------
        A folder holding the two files (a design search writes them, with more in them):

        >>> import json
        >>> import tempfile
        >>> from pathlib import Path
        >>> import mrptmd
        >>> folder = tempfile.TemporaryDirectory()
        >>> out = Path(folder.name)
        >>> facts = {"evaluations_run": 36, "evaluations_stored": 7,
        ...          "failed": 0, "front_size": 1, "chosen": {"m_p": 3.3},
        ...          "objectives": {"p50:rms_disp_top": "median top RMS"}}
        >>> _ = (out / "design_facts.json").write_text(json.dumps(facts))
        >>> front = "m_p,chosen,design p50:rms_disp_top\\n3.3,True,0.66\\n"
        >>> _ = (out / "pareto.csv").write_text(front)
        >>> found = mrptmd.DesignResult.read(out)
        >>> found.evaluations_run, found.chosen, len(found.front)
        (36, {'m_p': 3.3}, 1)
        >>> folder.cleanup()
        """
        import json
        from pathlib import Path

        from mrptmd.base.errors import InputError

        out = Path(out)
        files = [out / "design_facts.json", out / "pareto.csv"]
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise InputError(f"{', '.join(missing)}: not found; {out} holds no finished design search")
        try:
            facts = json.loads(files[0].read_text())
            counts = {k: int(facts[k]) for k in ("evaluations_run", "evaluations_stored", "failed", "front_size")}
            objectives = dict(facts["objectives"])
        except (ValueError, KeyError, TypeError, RecursionError) as err:
            raise InputError(f"{files[0]}: not a design search's facts ({type(err).__name__}: {err})") from None
        try:
            front = pd.read_csv(files[1])
        except pd.errors.EmptyDataError:  # a search without a feasible design writes an empty front
            front = pd.DataFrame()
        except (OSError, ValueError) as err:  # pandas' parser errors and undecodable bytes are ValueErrors
            raise InputError(f"{files[1]}: not the design search's front ({type(err).__name__}: {err})") from None
        return cls(out=out, **counts, chosen=facts.get("chosen"), front=front, objectives=objectives)

    def to_frame(self) -> pd.DataFrame:
        """The Pareto front, one row per design.

        Returns
        -------
        pandas.DataFrame
            A copy of ``front``.

        Examples
        --------
        >>> import pandas as pd
        >>> import mrptmd
        >>> x, y = "design p50:rms_disp_top", "design p90:peak_drift"
        >>> front = pd.DataFrame({"m_p": [1.5, 3.3], "chosen": [False, True],
        ...                       x: [0.71, 0.66], y: [0.69, 0.73]})
        >>> objectives = {"p50:rms_disp_top": "median RMS top displacement",
        ...               "p90:peak_drift": "90th percentile peak drift"}
        >>> found = mrptmd.DesignResult(
        ...     out="build/design/small", evaluations_run=36,
        ...     evaluations_stored=7, failed=0, front_size=2,
        ...     chosen={"m_p": 3.3}, front=front, objectives=objectives)
        >>> found.to_frame()[["m_p", "chosen"]]
           m_p  chosen
        0  1.5   False
        1  3.3    True
        """
        return self.front.copy()

    def plot(self, motions: str = "design", ax=None):
        """The front in its first two objectives; the chosen design ringed.

        Parameters
        ----------
        motions : {"design", "held_out"}, optional
            The objectives' values on the design motions or on the held-out ones.
        ax : matplotlib Axes, optional
            Where to draw; a new figure's axes unless given.

        Returns
        -------
        matplotlib Axes
            The axes drawn into.

        Examples
        --------
        >>> import pandas as pd
        >>> import mrptmd
        >>> x, y = "design p50:rms_disp_top", "design p90:peak_drift"
        >>> front = pd.DataFrame({"m_p": [1.5, 3.3], "chosen": [False, True],
        ...                       x: [0.71, 0.66], y: [0.69, 0.73]})
        >>> objectives = {"p50:rms_disp_top": "median RMS top displacement",
        ...               "p90:peak_drift": "90th percentile peak drift"}
        >>> found = mrptmd.DesignResult(
        ...     out="build/design/small", evaluations_run=36,
        ...     evaluations_stored=7, failed=0, front_size=2,
        ...     chosen={"m_p": 3.3}, front=front, objectives=objectives)
        >>> ax = found.plot()
        >>> ax.get_title()
        'design front (2 designs, design motions)'
        """
        _choice("motions", motions, ("design", "held_out"))
        names = list(self.objectives)[:2]
        x, y = (f"{motions} {name}" for name in names)
        ax = _axes(ax)
        ax.scatter(self.front[x], self.front[y], s=18, label="front")
        chosen = self.front[self.front["chosen"].astype(str) == "True"] if "chosen" in self.front else self.front[:0]
        if len(chosen):
            ax.scatter(chosen[x], chosen[y], s=90, facecolors="none", edgecolors="k", label="chosen")
        ax.set_xlabel(textwrap.fill(self.objectives[names[0]], 45))
        ax.set_ylabel(textwrap.fill(self.objectives[names[1]], 45))
        ax.set_title(f"design front ({len(self.front)} designs, {motions.replace('_', '-')} motions)")
        ax.legend(fontsize="small")
        return ax


@dataclass(frozen=True)
class PosteriorResult:
    """A posterior run's outcome, read from its folder.

    Made by ``mrptmd.calibrate`` and ``PosteriorResult.read``; each parameter is kept as the attribute of the same
    name.

    Parameters
    ----------
    out : Path
        The folder (``posterior_facts.json``, ``posterior_diagnostics.csv`` and the bands).
    model, sampler : str
        The candidate and the sampler that ran.
    converged : bool
        Whether every constant met the convergence criterion (R-hat and effective sample); a run that did not is
        no result, and says so.
    diagnostics : DataFrame
        Per constant: mean, sd, quantiles, R-hat, ESS.
    bands : DataFrame
        Per judged cell: the published value and the predictive quantiles (``q05``, ``q50``, ``q95``).
    facts : dict
        Everything else the run wrote (coverage, evidence, likelihood calls per second, its settings).

    Examples
    --------
    A result made by hand (a posterior run's is read from its folder):

    >>> import pandas as pd
    >>> import mrptmd
    >>> diagnostics = pd.DataFrame({"constant": ["kappa"], "mean": [0.9],
    ...                             "sd": [0.05], "r_hat": [1.002]})
    >>> bands = pd.DataFrame({"published": [1.2, 2.5], "q05": [1.0, 2.6],
    ...                       "q50": [1.1, 2.9], "q95": [1.3, 3.1],
    ...                       "inside_90": [True, False]})
    >>> found = mrptmd.PosteriorResult(
    ...     out="build/posterior", model="table_highpass", sampler="nested",
    ...     converged=True, diagnostics=diagnostics, bands=bands, facts={})
    >>> found.model, found.converged
    ('table_highpass', True)
    """

    out: object
    model: str
    sampler: str
    converged: bool
    diagnostics: pd.DataFrame
    bands: pd.DataFrame
    facts: dict

    @classmethod
    def read(cls, out) -> PosteriorResult:
        """A finished posterior run's outcome, read from its folder.

        Parameters
        ----------
        out : path
            The folder a posterior run wrote: ``posterior_facts.json`` (with the model; the sampler is ``emcee``
            and the run not converged unless it says otherwise), ``posterior_diagnostics.csv`` and the bands
            (``posterior_predictive.csv``, else ``posterior_bands.csv``).

        Returns
        -------
        PosteriorResult
            The outcome; a folder without these files, or facts without the model, is refused (``InputError``).

        Examples
        --------
        A folder holding the three files (a posterior run writes them, with more in them):

        >>> import json
        >>> import tempfile
        >>> from pathlib import Path
        >>> import mrptmd
        >>> folder = tempfile.TemporaryDirectory()
        >>> out = Path(folder.name)
        >>> facts = {"model": "table_highpass", "converged": True}
        >>> _ = (out / "posterior_facts.json").write_text(json.dumps(facts))
        >>> diagnostics = "constant,mean,sd,r_hat\\nkappa,0.9,0.05,1.002\\n"
        >>> _ = (out / "posterior_diagnostics.csv").write_text(diagnostics)
        >>> bands = "published,q05,q50,q95,inside_90\\n1.2,1.0,1.1,1.3,True\\n"
        >>> _ = (out / "posterior_predictive.csv").write_text(bands)
        >>> found = mrptmd.PosteriorResult.read(out)
        >>> found.model, found.sampler, found.converged
        ('table_highpass', 'emcee', True)
        >>> folder.cleanup()
        """
        from pathlib import Path

        from mrptmd.base.errors import InputError, read_json

        out = Path(out)
        facts_path = out / "posterior_facts.json"
        bands_path = next(
            (out / n for n in ("posterior_predictive.csv", "posterior_bands.csv") if (out / n).is_file()), None
        )
        if not facts_path.is_file() or bands_path is None or not (out / "posterior_diagnostics.csv").is_file():
            raise InputError(
                f"{out}: holds no finished posterior run (posterior_facts.json, its diagnostics and bands)"
            )
        remedy = f"run `mrptmd calibrate --out {out} --fresh` to write it afresh"
        facts = read_json(facts_path, "posterior facts", remedy, {"model": "a string"})
        tables = {}
        for path in (out / "posterior_diagnostics.csv", bands_path):
            try:
                tables[path.name] = pd.read_csv(path)
            except (OSError, ValueError) as err:  # pandas' parser errors and undecodable bytes are ValueErrors
                raise InputError(
                    f"{path}: not a table calibrate writes ({type(err).__name__}: {err}); {remedy}"
                ) from None
        return cls(
            out=out,
            model=str(facts["model"]),
            sampler=str(facts.get("sampler", "emcee")),
            converged=bool(facts.get("converged", False)),
            diagnostics=tables["posterior_diagnostics.csv"],
            bands=tables[bands_path.name],
            facts=facts,
        )

    def to_frame(self) -> pd.DataFrame:
        """The per-constant diagnostics, one row per constant.

        Returns
        -------
        pandas.DataFrame
            A copy of ``diagnostics``.

        Examples
        --------
        >>> import pandas as pd
        >>> import mrptmd
        >>> diagnostics = pd.DataFrame({"constant": ["kappa"], "mean": [0.9],
        ...                             "sd": [0.05], "r_hat": [1.002]})
        >>> bands = pd.DataFrame({"published": [1.2, 2.5], "q05": [1.0, 2.6],
        ...                       "q50": [1.1, 2.9], "q95": [1.3, 3.1],
        ...                       "inside_90": [True, False]})
        >>> found = mrptmd.PosteriorResult(
        ...     out="build/posterior", model="table_highpass", sampler="nested",
        ...     converged=True, diagnostics=diagnostics, bands=bands, facts={})
        >>> found.to_frame()
          constant  mean    sd  r_hat
        0    kappa   0.9  0.05  1.002
        """
        return self.diagnostics.copy()

    def plot(self, ax=None):
        """Each judged cell's predictive median and 90 % band against the published value.

        Both axes are logarithmic; a perfect prediction lies on the dotted diagonal. A band that holds the
        published value is blue, one that misses it red.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw; a new figure's axes unless given.

        Returns
        -------
        matplotlib Axes
            The axes drawn into.

        Examples
        --------
        >>> import pandas as pd
        >>> import mrptmd
        >>> diagnostics = pd.DataFrame({"constant": ["kappa"], "mean": [0.9],
        ...                             "sd": [0.05], "r_hat": [1.002]})
        >>> bands = pd.DataFrame({"published": [1.2, 2.5], "q05": [1.0, 2.6],
        ...                       "q50": [1.1, 2.9], "q95": [1.3, 3.1],
        ...                       "inside_90": [True, False]})
        >>> found = mrptmd.PosteriorResult(
        ...     out="build/posterior", model="table_highpass", sampler="nested",
        ...     converged=True, diagnostics=diagnostics, bands=bands, facts={})
        >>> ax = found.plot()
        >>> ax.get_title(), ax.get_xscale()
        ('table_highpass, nested: converged', 'log')
        """
        ax = _axes(ax)
        bands = self.bands
        inside = bands["inside_90"] if "inside_90" in bands else bands["inside"]
        for flag, colour, label in ((True, "tab:blue", "band holds the paper's value"), (False, "tab:red", "misses")):
            rows = bands[inside.astype(bool) == flag]
            errors = np.vstack([rows["q50"] - rows["q05"], rows["q95"] - rows["q50"]])
            ax.errorbar(rows["published"], rows["q50"], yerr=errors, fmt="o", ms=3, color=colour, label=label)
        low, high = float(bands[["published", "q05"]].min().min()), float(bands[["published", "q95"]].max().max())
        ax.plot([low, high], [low, high], "k:", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("published value")
        ax.set_ylabel("predicted (median, 90 % band)")
        word = "converged" if self.converged else "NOT converged"
        ax.set_title(f"{self.model}, {self.sampler}: {word}")
        ax.legend(fontsize="small")
        return ax

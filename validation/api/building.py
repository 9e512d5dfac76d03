"""The scale building of the Python API: five storeys, identified from the device (the paper's way), given storey
by storey, or the one the validation run calibrated."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mrptmd.base.errors import KINDS, NUMBER, InputError, kind_problems, read_json
from mrptmd.validation.api.device import Device
from mrptmd.validation.building import identification


@dataclass(frozen=True)
class Building:
    """A five-storey shear building (storey 1 at the ground) with the device on its roof.

    Each storey value is checked as given, then kept as five (one value given is every storey's).

    Parameters
    ----------
    stiffness_n_per_m, damping_ns_per_m : float or sequence of 5 floats
        Storey stiffness [N/m], > 0, and damping [N s/m], >= 0: one value for every storey or five.
    floor_mass_kg, storey_height_m : float, optional
        The floor mass [kg] and storey height [m]; the paper's unless given.
    amplitude_factor : float, optional
        The shaker's gain on the record (1: the record as scaled by the 1:4 similitude), in (0, 100].
    device : Device, optional
        The device on the roof, whose mass and inertia the storeys carry (the paper's unless given); a seismic run
        of this building runs this device unless told another.
    source : str, optional
        Where the building came from, in words.

    Examples
    --------
    Identified, its first mode [Hz] is Eq. 24's frequency at 1.8 A, the design current; one value given is every
    storey's:

    >>> import mrptmd
    >>> building = mrptmd.Building.identified()
    >>> round(float(building.modal_frequencies_hz()[0]), 3)
    4.218
    >>> mrptmd.Building(6.0e4, 40.0).stiffness_n_per_m
    (60000.0, 60000.0, 60000.0, 60000.0, 60000.0)
    """

    stiffness_n_per_m: tuple
    damping_ns_per_m: tuple
    floor_mass_kg: float | None = None
    storey_height_m: float | None = None
    amplitude_factor: float = 1.0
    device: Device = field(default_factory=Device)
    source: str = "given storey by storey"

    def __post_init__(self):
        if not isinstance(self.device, Device):
            raise InputError(f"device = {self.device!r}: a mrptmd.Device")
        # Every storey value checked as given (so that a message shows what was typed), then stored as five.
        identification.building_vector(
            self.stiffness_n_per_m,
            self.damping_ns_per_m,
            dict(self.device.overrides),
            self.floor_mass_kg,
            self.storey_height_m,
        )
        for name in ("stiffness_n_per_m", "damping_ns_per_m"):
            values = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if values.size == 1:
                values = np.repeat(values, identification.FLOORS)
            object.__setattr__(self, name, tuple(float(v) for v in values))
        factor = self.amplitude_factor
        if (
            isinstance(factor, bool)
            or not isinstance(factor, int | float)
            or not (np.isfinite(factor) and 0 < factor <= 100)
        ):
            raise InputError(f"amplitude_factor = {self.amplitude_factor!r}: allowed (0, 100] (the shaker's gain)")

    @classmethod
    def identified(cls, target_hz: float | None = None, zeta_1: float = identification.ASSUMED_ZETA_1, device=None):
        """Uniform storeys with the first mode at ``target_hz`` with the device held rigid (the paper's way).

        Parameters
        ----------
        target_hz : float, optional
            The first mode [Hz], > 0; default Eq. 24 at 1.8 A (the paper's design current).
        zeta_1 : float, optional
            Its damping ratio, in (0, 1) (0.02 is 2 %); default 0.02, the value assumed for Tables 1-4.
        device : Device, optional
            The device on the roof; the paper's unless given.

        Returns
        -------
        Building
            The building, carrying ``device``; its ``source`` states the first mode and damping ratio.

        Examples
        --------
        >>> import mrptmd
        >>> building = mrptmd.Building.identified(target_hz=4.0)
        >>> building.modal_frequencies_hz().round(2)
        array([ 4.  , 12.3 , 20.37, 27.02, 31.35])
        >>> building.source
        'identified: uniform storeys, first mode 4 Hz, zeta_1 2.00%'
        """
        device = device or Device()
        if isinstance(zeta_1, bool) or not isinstance(zeta_1, int | float) or not 0 < zeta_1 < 1:
            raise InputError(f"zeta_1 = {zeta_1!r}: a damping ratio in (0, 1) (0.02 is 2 %)")
        if target_hz is not None and (isinstance(target_hz, bool) or not isinstance(target_hz, int | float)):
            raise InputError(f"target_hz = {target_hz!r}: a frequency [Hz] > 0")
        found = identification.identify(target_hz, zeta_1, dict(device.overrides))
        return cls(
            tuple(found["stiffness"]),
            tuple(found["damping"]),
            device=device,
            source=f"identified: uniform storeys, first mode {found['f_1_hz']:.4g} Hz, zeta_1 {found['zeta_1']:.2%}",
        )

    @classmethod
    def calibrated(cls, results=None):
        """The building the validation run calibrated to El Centro passive-off, with its shaker gain.

        The storeys and the gain are read from the run's ``seismic_facts.json``; the paper's device is on the roof.

        Parameters
        ----------
        results : path, optional
            A validation run's results folder (``seismic_facts.json`` in it); default the project's
            ``build/results`` (the checkout found from the working folder or ``MRPTMD_PROJECT``).

        Returns
        -------
        Building
            The calibrated building; a folder without the facts is refused (``InputError``), naming the command
            that writes them.

        Examples
        --------
        A results folder whose facts hold a calibrated building (``make validate`` writes one, with more in it):

        >>> import json
        >>> import tempfile
        >>> from pathlib import Path
        >>> import mrptmd
        >>> folder = tempfile.TemporaryDirectory()
        >>> found = {"stiffness": [6.0e4] * 5, "damping": [40.0] * 5,
        ...          "amplitude_factor": 1.3, "f_1_hz": 4.245}
        >>> facts = json.dumps({"calibrated_building": found})
        >>> _ = (Path(folder.name) / "seismic_facts.json").write_text(facts)
        >>> building = mrptmd.Building.calibrated(folder.name)
        >>> building.amplitude_factor, building.damping_ns_per_m[0]
        (1.3, 40.0)
        >>> folder.cleanup()
        """
        if results is None:
            from mrptmd.base.paths import project_folder

            project = project_folder()
            results = (project or Path.cwd()) / "build" / "results"
        path = Path(results) / "seismic_facts.json"
        if not path.is_file():
            raise InputError(f"{path}: not found; run `make validate` (or mrptmd validate --out {results}) first")
        remedy = f"run `make validate` (or mrptmd validate --out {Path(results).parent}) again to write it"
        found = read_json(path, "seismic facts", remedy, {"calibrated_building": "an object"})["calibrated_building"]
        keys = {"stiffness": "a list", "damping": "a list", "amplitude_factor": NUMBER, "f_1_hz": NUMBER}
        problems = kind_problems(found, keys, "calibrated_building ")
        for key in ("stiffness", "damping"):
            if not problems and not all(KINDS[NUMBER](v) for v in found[key]):
                problems.append(f"calibrated_building {key!r} is not a list of numbers")
        if problems:
            raise InputError(f"seismic facts {path}: {'; '.join(problems)}; {remedy}")
        return cls(
            tuple(found["stiffness"]),
            tuple(found["damping"]),
            amplitude_factor=float(found["amplitude_factor"]),
            source=f"calibrated to El Centro passive-off ({path}), first mode {found['f_1_hz']:.4g} Hz",
        )

    def vector(self, device: Device | None = None) -> np.ndarray:
        """The building vector the compiled cores take: the device's entries, then the building's.

        Parameters
        ----------
        device : Device, optional
            The device whose entries lead the vector; the building's own unless given.

        Returns
        -------
        ndarray, shape (36,)
            The device's 24 parameters (``Device.p``), then the floor mass [kg], the storey height [m], the five
            storey stiffnesses [N/m] and the five storey dampings [N s/m].

        Examples
        --------
        >>> import mrptmd
        >>> vector = mrptmd.Building(6.0e4, 40.0).vector()
        >>> vector.shape
        (36,)

        After the device's 24 entries, the paper's floor mass [kg] and storey height [m]:

        >>> vector[24:26].tolist()
        [5.0, 0.18]
        """
        device = device or self.device
        return identification.building_vector(
            self.stiffness_n_per_m,
            self.damping_ns_per_m,
            dict(device.overrides),
            self.floor_mass_kg,
            self.storey_height_m,
        )

    def modal_frequencies_hz(self, device: Device | None = None) -> np.ndarray:
        """The five modal frequencies [Hz] with the device held rigid, lowest first.

        Parameters
        ----------
        device : Device, optional
            The device held rigid on the roof (its mass and inertia count); the building's own unless given.

        Returns
        -------
        ndarray, shape (5,)
            The modal frequencies [Hz], in increasing order.

        Examples
        --------
        >>> import mrptmd
        >>> building = mrptmd.Building.identified()
        >>> building.modal_frequencies_hz().round(1)
        array([ 4.2, 13. , 21.5, 28.5, 33.1])
        >>> heavier = mrptmd.Device({"m_p": 3.0})  # pendulum mass [kg]
        >>> building.modal_frequencies_hz(heavier).round(1)
        array([ 4.1, 12.8, 21.3, 28.4, 33. ])
        """
        return identification.modal_frequencies_hz(self.vector(device))

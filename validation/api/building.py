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
    """A five-storey shear building (storey 1 at the ground).

    Parameters
    ----------
    stiffness_n_per_m, damping_ns_per_m : tuple of 5 floats
        Storey stiffness [N/m] and damping [N s/m].
    floor_mass_kg, storey_height_m : float, optional
        The floor mass [kg] and storey height [m]; the paper's unless given.
    amplitude_factor : float, optional
        The shaker's gain on the record (1: the record as scaled by the 1:4 similitude), in (0, 100].
    device : Device, optional
        The device on the roof, whose mass and inertia the storeys carry (the paper's unless given); a seismic run
        of this building runs this device unless told another.
    source : str
        Where the building came from, in words.

    Examples
    --------
    >>> import mrptmd
    >>> building = mrptmd.Building.identified()
    >>> round(float(building.modal_frequencies_hz()[0]), 3)  # Eq. 24 at 1.8 A, the design current
    4.218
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
        """Uniform storeys with the first mode at ``target_hz`` with the device held rigid.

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
        """The building the validation run calibrated to El Centro passive-off, with its shaker gain (the paper's
        device on the roof).

        Parameters
        ----------
        results : path, optional
            A validation run's results folder (``seismic_facts.json`` in it); default the project's
            ``build/results`` (the checkout found from the working folder or ``MRPTMD_PROJECT``).

        Returns
        -------
        Building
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
        """The building vector the compiled cores take: the device's entries (``device``, else the building's
        own), then the building's."""
        device = device or self.device
        return identification.building_vector(
            self.stiffness_n_per_m,
            self.damping_ns_per_m,
            dict(device.overrides),
            self.floor_mass_kg,
            self.storey_height_m,
        )

    def modal_frequencies_hz(self, device: Device | None = None) -> np.ndarray:
        """The five modal frequencies [Hz] with the device (``device``, else the building's own) held rigid."""
        return identification.modal_frequencies_hz(self.vector(device))

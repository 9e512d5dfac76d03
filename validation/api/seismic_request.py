"""A seismic run as the command line asks for it: each setting from an option, else the parameter file's key, else
its default, resolved and checked here before any work (each refusal naming the option or the file's key as given),
then run by :func:`mrptmd.seismic`. ``mrptmd seismic`` only turns argv into a :class:`SeismicRequest` and prints.

The no-TMD reference. Every ratio of a design (``validation.design.evaluate``) and of Tables 1-4 is taken against
one building: the storeys and floors of the run with the paper's device held rigid. A parameter file with another
device (a design's chosen.toml) would otherwise make ``--mode no_tmd`` hold that device rigid, a heavier or lighter
top floor and so another reference; so ``--mode no_tmd`` holds the paper's device unless ``--no-tmd-device own``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from mrptmd.base.errors import InputError, check_in_range, number
from mrptmd.generated import parameters as table
from mrptmd.validation.api.building import Building
from mrptmd.validation.api.device import Device
from mrptmd.validation.api.results import SeismicResult
from mrptmd.validation.api.seismic import MODES, never_acts, seismic
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import HELD_AMPLITUDE_MM, StftController
from mrptmd.validation.building.records import RECORDS, Record, find_records, load_file, load_record, needs_records
from mrptmd.validation.device.forms import FORM_CONSTANTS, PUBLISHED
from mrptmd.validation.parameters import given_once, parameter_values
from mrptmd.validation.studies.parameter_files import LAW_DEFAULTS, LAW_KEYS, load_settings

NO_TMD_DEVICES = ("paper", "own")
CURRENT_RANGE_A = (0.0, 3.0)
ACCELERATION_SCALE_RANGE = (0.0, 10.0)
AMPLITUDE_RANGE = (0.0, 100.0)


@dataclass(frozen=True)
class SeismicRequest:
    """One record through the building in one mode, as asked on the command line.

    Parameters
    ----------
    record : str
        A published record's name (``elcentro``, ``mexico``, ``northridge``) or a record file's path.
    mode : str
        One of :data:`mrptmd.MODES`.
    params : str, optional
        A parameter file (TOML: [device], [building], [controller], [similitude]).
    set : tuple of (str, float)
        Device parameters on top of the file's, in the order given.
    records : str, optional
        The records folder for a published record (default: ``$MRPTMD_RECORDS``, then ``../shared/records``).
    window, delay : float, optional
        The STFT controller's window and extra delay [s, model time] (``semi_active`` only).
    current : float, optional
        The constant current [A] of ``constant_current``.
    k_s, c_s : float, optional
        Every storey's stiffness [N/m] and damping [N s/m] instead of the identified ones.
    acceleration_scale, amplitude : float, optional
        The record's acceleration scale and the shaker's gain.
    no_tmd_device : str, optional
        The device ``no_tmd`` holds rigid: ``paper`` (default) or ``own``.
    """

    record: str
    mode: str = "semi_active"
    params: str | None = None
    set: tuple[tuple[str, float], ...] = ()
    records: str | None = None
    window: float | None = None
    delay: float | None = None
    current: float | None = None
    k_s: float | None = None
    c_s: float | None = None
    acceleration_scale: float | None = None
    amplitude: float | None = None
    no_tmd_device: str | None = None

    def resolve(self, say: Callable[[str], None] = lambda _line: None) -> ResolvedSeismic:
        """Every setting chosen and checked, the record read and the building identified; ``say`` hears where the
        records were found as soon as they are."""
        if self.mode not in MODES:
            raise InputError(f"--mode {self.mode}: allowed {', '.join(MODES)}")
        self._check_mode_options()
        self._check_storey_options()
        settings = load_settings(self.params) if self.params else _NO_FILE
        typed = given_once(self.set)
        device = {**settings["device"], **typed}  # the command line wins over the file
        parameter_values(device)
        reference_line = _no_tmd_reference(self.no_tmd_device, self.mode, device, typed, self.params)
        similitude_file = settings["similitude"]
        # The law and its ceiling choose the controller's class; the rest are the STFT's settings, whichever class.
        controller_file = {k: v for k, v in settings["controller"].items() if k not in LAW_KEYS}
        law_file = {k: v for k, v in settings["controller"].items() if k in LAW_KEYS}
        defaults = simulation.Similitude()
        acceleration_scale, scale_from = self._chosen(
            "--acceleration-scale",
            self.acceleration_scale,
            similitude_file,
            "similitude",
            "acceleration_scale",
            defaults.acceleration_scale,
        )
        amplitude, amplitude_from = self._chosen(
            "--amplitude", self.amplitude, similitude_file, "similitude", "amplitude_factor", defaults.amplitude_factor
        )
        check_in_range(scale_from, acceleration_scale, *ACCELERATION_SCALE_RANGE)
        check_in_range(amplitude_from, amplitude, *AMPLITUDE_RANGE, " (the shaker's gain)")
        motion = self._record(say)
        base = StftController(**controller_file)
        window, window_from = self._chosen(
            "--window", self.window, controller_file, "controller", "window_s", base.window_s
        )
        delay, delay_from = self._chosen("--delay", self.delay, controller_file, "controller", "delay_s", base.delay_s)
        time_scale = similitude_file.get("time_scale", defaults.time_scale)
        controlled = self.mode == "semi_active"
        # The controller's settings matter only there (its options are refused in the other modes); a file's
        # [controller] table, checked on its own when read, is for the semi_active runs and waits unused elsewhere.
        law, ceiling_a = (law_file.get(key, LAW_DEFAULTS[key]) for key in LAW_KEYS)
        if controlled:
            self._check_controller(
                motion, time_scale, base.hop_s, (window, window_from), (delay, delay_from), controller_file
            )
        identified = identification.identify(device_overrides=device)
        building = self._building(
            settings["building"], identified, amplitude, Device(device, form=settings["form"] or PUBLISHED)
        )
        run = {
            "current_a": self.current,
            "no_tmd_device": self.no_tmd_device,
            "time_scale": time_scale,
            "acceleration_scale": acceleration_scale,
        }
        if controlled:
            run |= {
                "law": law,
                "ceiling_a": ceiling_a,
                "window_s": window,
                "delay_s": delay,
                "controller_settings": controller_file,
            }
        law_given = f" (from {self.params})" if "law" in law_file else ""
        return ResolvedSeismic(self, motion, building, run, reference_line, law, ceiling_a, law_given)

    def _check_mode_options(self) -> None:
        # Only semi_active runs the controller: a passive mode would take the options and silently not use them.
        given_controller = [
            f"{option} {number(value)}"
            for option, value in (("--window", self.window), ("--delay", self.delay))
            if value is not None
        ]
        if given_controller and self.mode != "semi_active":
            raise InputError(
                f"{', '.join(given_controller)}: controller options apply to --mode semi_active only "
                f"(--mode {self.mode} runs no controller)"
            )
        low, high = CURRENT_RANGE_A
        if self.mode == "constant_current" and self.current is None:
            raise InputError(
                f"--mode constant_current needs --current A (the damper's constant current, {low:g}-{high:g} A)"
            )
        if self.current is not None:
            if self.mode != "constant_current":
                raise InputError(
                    f"--current {number(self.current)}: only with --mode constant_current (not {self.mode})"
                )
            check_in_range("--current", self.current, low, high, " A (the damper's current)", closed_low=True)

    def _check_storey_options(self) -> None:
        """--k-s and --c-s against the building table's storey rows, named as typed (before any record is read)."""
        rows = {row["name"]: row for row in table.BUILDING_PARAMETER_TABLE}
        for option, value, row in (("--k-s", self.k_s, rows["k_1"]), ("--c-s", self.c_s, rows["c_1"])):
            if value is not None:
                what = f" {row['unit']} (every storey's {'stiffness' if option == '--k-s' else 'damping'})"
                check_in_range(option, value, row["lower"], row["upper"], what, closed_low=not row["lower_open"])

    def _chosen(self, option, cli_value, file_values, section, key, default):
        """A setting and who gave it (a template for ``check_in_range``): the option as typed, else the file's key,
        else the default."""
        if cli_value is not None:
            return cli_value, option + " {}"
        if key in file_values:
            return file_values[key], f"{self.params}: [{section}] {key} = {{}}"
        return default, f"{option} {{}} (the default)"

    def _record(self, say) -> Record:
        if self.record in RECORDS:  # a published name first: a file of that name in the working folder is ./NAME
            folder, source = find_records(self.records)
            if folder is None:
                raise InputError(needs_records(f"seismic --record {self.record}", source))
            say(f"records: {folder} (from {source})")
            return load_record(self.record, folder, published_only=False)
        path = Path(self.record)
        if not path.exists():
            raise InputError(
                f"--record {self.record}: unknown record {self.record!r} and no such file; give one of "
                f"{', '.join(RECORDS)} (read from the records folder) or the path of a record file"
            )
        if self.records is not None:  # a folder that would be looked for and never read
            raise InputError(
                f"--records {self.records}: only with a published record ({', '.join(RECORDS)}); --record "
                f"{self.record} is a file and is read where it is"
            )
        return load_file(path)

    def _check_controller(self, motion, time_scale, hop, window_given, delay_given, controller_file):
        (window, window_from), (delay, delay_from) = window_given, delay_given
        model_duration = motion.duration * time_scale
        of_record = f"{motion.name}'s {number(model_duration)} s of model time"
        check_in_range(window_from, window, hop, model_duration, f" s (from one controller hop to {of_record})")
        check_in_range(delay_from, delay, 0.0, model_duration, f" s (up to {of_record})", closed_low=True)
        if 0 < delay < hop:
            named = delay_from.format(number(delay))
            raise InputError(f"{named}: shorter than one controller hop ({number(hop)} s), it would round to 0")
        if window + delay >= model_duration:
            named = f"{window_from.format(number(window))} with {delay_from.format(number(delay))}"
            raise InputError(f"{named}: {never_acts(window + delay, model_duration)}")
        controller = StftController(**{**controller_file, "window_s": window, "delay_s": delay})
        try:  # the band against the record's sampling, before the building is identified
            controller.check_record(motion.dt * time_scale, motion.acceleration_g.size, f"record {motion.name}")
        except InputError as err:
            lines = [
                f"{self.params}: [controller] {line}" if line.split(" ")[0] in controller_file else line
                for line in str(err).splitlines()
            ]
            raise InputError("\n".join(lines)) from None

    def _building(self, storeys: dict, identified: dict, amplitude: float, device: Device) -> Building:
        floors = range(1, identification.FLOORS + 1)
        stiffness = [storeys.get(f"k_{k}", identified["stiffness"][k - 1]) for k in floors]
        damping = [storeys.get(f"c_{k}", identified["damping"][k - 1]) for k in floors]
        stiffness = self.k_s if self.k_s is not None else stiffness
        damping = self.c_s if self.c_s is not None else damping
        # Which building: seismic never calibrates (validate's seismic study does, on El Centro passive-off, into
        # its seismic_calibration.csv, which is not read here), so say so, and name whatever replaced the
        # identified values.
        took = {"k": self.k_s is None, "c": self.c_s is None, "m": True, "h": True}  # an option wins over the file
        replaced = [f"--{name.replace('_', '-')}" for name in ("k_s", "c_s") if getattr(self, name) is not None]
        from_file = [key for key in storeys if took[key[0]]]
        replaced += [f"{self.params}: [building] {', '.join(from_file)}"] if from_file else []
        source = (
            f"building: nominal, identified (uniform storeys, k {identified['stiffness'][0]:.6g} N/m, c "
            f"{identified['damping'][0]:.4g} N s/m: first mode {identified['f_1_hz']:.3g} Hz = Eq. 24 at 1.8 A, "
            f"zeta_1 {identified['zeta_1']:.0%}); not the calibrated building of validate's seismic study"
        )
        if replaced:
            source += f"; with {', '.join(replaced)} instead"
        return Building(
            stiffness,
            damping,
            floor_mass_kg=storeys.get("m_f"),
            storey_height_m=storeys.get("h_f"),
            amplitude_factor=amplitude,
            device=device,
            source=source,
        )


_NO_FILE = {"device": {}, "building": {}, "controller": {}, "similitude": {}, "form": None}


@dataclass(frozen=True)
class ResolvedSeismic:
    """A :class:`SeismicRequest` with every setting chosen: the record, the building (its ``source`` says which),
    the keyword arguments of :func:`mrptmd.seismic`, and the lines that say what the run is."""

    request: SeismicRequest
    record: Record
    building: Building
    run_settings: dict = field(repr=False)
    reference_line: str
    law: str
    ceiling_a: float
    law_given: str

    def run(self) -> SeismicResult:
        """The run itself, the Python API's."""
        return seismic(self.record, self.request.mode, self.building, **self.run_settings)

    def describe(self, result: SeismicResult) -> list[str]:
        """What the run was: the building, the no-TMD reference, the controller's law, the record and mode."""
        lines = [self.building.source]
        form = self.building.device.form
        if form != PUBLISHED and self.request.mode != "no_tmd":
            constants = ", ".join(f"{name} {getattr(form, name):g}" for name in FORM_CONSTANTS[form.name])
            lines.append(f"device form: {form.name} ({constants}), from {self.request.params}")
        if self.reference_line:
            lines.append(self.reference_line)
        if self.request.mode == "semi_active":
            lines.append(law_line(self.law, self.ceiling_a, result.law_map, result.controller, self.law_given))
        return lines


def _no_tmd_reference(choice: str | None, mode: str, device: dict, typed: dict, params: str | None) -> str:
    """The line naming the reference of ``--mode no_tmd`` (none in the other modes), refusing a device given that
    the reference would not use. ``device`` is the file's [device] with ``typed`` (--set) on top."""
    if choice is not None and choice not in NO_TMD_DEVICES:
        raise InputError(f"--no-tmd-device {choice}: allowed {', '.join(NO_TMD_DEVICES)}")
    if mode != "no_tmd":
        if choice is not None:
            raise InputError(f"--no-tmd-device {choice}: only with --mode no_tmd (--mode {mode} runs the device)")
        return ""
    paper, own = parameter_values(), parameter_values(device)
    same = "the design's and Tables 1-4's no-TMD building"
    if (choice or "paper") == "paper":
        if typed:  # taken and never used: say so rather than run the paper's device under the user's values
            given = ", ".join(f"--set {name}={value:g}" for name, value in typed.items())
            raise InputError(
                f"{given}: --mode no_tmd holds the paper's device rigid ({same}); add --no-tmd-device own to hold "
                "this device rigid instead"
            )
        line = f"reference: no TMD, the paper's device held rigid (m_p {paper['m_p']:g} kg), {same}"
        if own != paper:
            line += f"; the device of {params} is not used (--no-tmd-device own holds it rigid instead)"
        return line
    if own == paper:
        return f"reference: no TMD, this run's device held rigid: the paper's (m_p {paper['m_p']:g} kg), {same}"
    return (
        f"reference: no TMD, this run's device held rigid (m_p {own['m_p']:g} kg), not {same}, which holds the "
        f"paper's device (m_p {paper['m_p']:g} kg; --no-tmd-device paper, the default)"
    )


def law_line(law: str, ceiling_a: float, law_map, controller, given: str) -> str:
    """Which current law a semi_active run used and, for a device's own, the resonances it was mapped from."""
    ceiling = f"; capped at {ceiling_a:g} A (ceiling_a)" if ceiling_a < 3 else ""
    if law_map is None:
        low, high = controller.saturation_hz
        return (
            f'controller: law "{law}"{given}, the paper\'s Eq. 24 with its saturation (0 A below {low:g} Hz, 3 A above '
            f"{high:g} Hz), fitted to the paper's device{ceiling}"
        )
    at_10mm = law_map[(law_map["definition"] == "absolute") & (law_map["amplitude_mm"] == HELD_AMPLITUDE_MM)]
    resonance = dict(zip(at_10mm["current_A"], at_10mm["resonance_hz"], strict=True))
    kind = (
        "I(f) at a held 10 mm (Eq. 24's procedure)"
        if law == "device_10mm"
        else f"I(f, A) at the amplitude read off the window ({controller.amplitude_estimate})"
    )
    return (
        f'controller: law "{law}"{given}, the device\'s own {kind}, mapped for this device: its 10 mm resonance '
        f"{resonance[0.0]:.3g} Hz at 0 A, {resonance[3.0]:.3g} Hz at 3 A{ceiling}"
    )

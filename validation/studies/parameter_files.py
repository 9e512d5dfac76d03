"""Parameter files: model and run settings in TOML, checked against the parameter table as a whole.

Tables: ``[device]`` (or the top level) with the device parameters, names and units as in
``generated/parameters.py``; ``[building]`` with m_f, h_f and the storeys' k_1..k_5, c_1..c_5; ``[controller]``
with the fields of ``StftController`` (window_s, hop_s, band_hz, delay_s, initial_current_a, saturation_hz,
source, amplitude_estimate) and the current law: ``law`` (one of ``controllers.LAWS``) and ``ceiling_a``, the
driver's largest current; ``[similitude]`` with time_scale, acceleration_scale, amplitude_factor; ``[form]``, the
damper-spring element's law when it is not the published Jenkin element: ``name`` (one of ``device.forms.FORMS``)
and that form's constants (an identified play, creep or carrier compliance). ``mrptmd params --dump`` writes the
nominal file. ``validate`` takes ``[device]`` only and names the values of the other tables
it leaves to ``seismic``. Every problem in a file is collected (unknown key with the nearest known names, a
value that is not a number, out of range, impossible tooth counts, a controller window shorter than its
hop) and reported together, each naming the file, the key, the value, the unit and the allowed range.
"""

from __future__ import annotations

import math
from pathlib import Path

from mrptmd.base.errors import InputError
from mrptmd.generated import parameters as table
from mrptmd.validation import fields
from mrptmd.validation.building.similitude import SIMILITUDE_FIELDS
from mrptmd.validation.device.form_names import FORM_CONSTANTS, FORMS
from mrptmd.validation.fields import UNKNOWN_KEYS_SHOWN, allowed_range, check_table, is_number, shown, unknown_keys
from mrptmd.validation.parameters import ParameterError, parameter_values, read_toml

SECTIONS = ("device", "building", "controller", "similitude", "form")
# The tables that hold run settings, each {key: value}; [form] becomes one DeviceForm (or None: the published element).
SETTING_TABLES = ("building", "controller", "similitude")
# What each controller setting is, for the dump and for a value of the wrong kind: (description, kind, unit,
# allowed, source); kind "number", "pair" (a [low, high] list) or the tuple of the allowed words.
CONTROLLER_ROWS = {
    "window_s": ("STFT window (model time)", "number", "s", "(0, inf), at least hop_s", "Section 3.3, Eq. 20-23"),
    "hop_s": ("time between two estimates", "number", "s", "(0, window_s]", "Section 3.3 (not published; ours)"),
    "band_hz": ("band of Eq. 23's integrals", "pair", "Hz", "0 <= low < high", "Section 3.3, Eq. 23"),
    "delay_s": ("extra control delay, rounded to whole hops", "number", "s", "[0, inf)", "ours (0: none)"),
    "initial_current_a": ("current before the first full window", "number", "A", "[0, 3]", "Section 4.2 (1.8 A)"),
    "saturation_hz": ("Eq. 24's saturation: 0 A below, 3 A above", "pair", "Hz", "0 <= low < high", "Eq. 24"),
    "source": ("signal the controller listens to", ("top_floor", "ground"), "", "", "Section 3.3 (top floor)"),
    "amplitude_estimate": (
        "amplitude read off the window (the amplitude-aware controller's)",
        ("dominant_bin", "band_energy"),
        "",
        "",
        "ours",
    ),
    "law": (
        "current law: Eq. 24, the device's own at a held 10 mm, or its own I(f, A)",
        ("eq24", "device_10mm", "amplitude_aware"),
        "",
        "",
        "Eq. 24; the device's own fitted for [device]",
    ),
    "ceiling_a": ("the driver's largest current", "number", "A", "[0, 3], at least initial_current_a", "ours (3 A)"),
}
# The [controller] keys that choose the law rather than set the STFT (they are not StftController fields).
LAW_KEYS = ("law", "ceiling_a")
_MECHANISMS = "the mechanism study's device laws (device.forms); identify writes the ones it fits"
# [form]: the damper-spring element's law and that law's constants (``device.forms.DeviceForm``; each form takes only
# its own, ``FORM_CONSTANTS``). A value meaning "none of it" (an infinite stiffness or dashpot) is no form's value:
# such a form is the published element, and a file says so by having no [form].
FORM_FIELDS = (
    fields.choice("name", FORMS, "the damper-spring element's law", _MECHANISMS, default="published"),
    fields.field("kappa", 0.0, math.inf, "", "MR torque scale on Eq. 5", _MECHANISMS, default=1.0),
    fields.field(
        "torque_offset_nm",
        0.0,
        math.inf,
        "N*m",
        "current-independent yield torque at the pendulum",
        _MECHANISMS,
        default=0.0,
        lower_open=False,
    ),
    fields.field("carrier_stiffness_nm_per_rad", 0.0, math.inf, "N*m/rad", "pre-yield carrier stiffness", _MECHANISMS),
    fields.field("exponent", 0.0, math.inf, "", "Bouc-Wen exponent", _MECHANISMS),
    fields.field(
        "gap_rad",
        0.0,
        math.inf,
        "rad",
        "half-width of the gear play at the pendulum",
        _MECHANISMS,
        default=0.0,
        lower_open=False,
    ),
    fields.field("creep_damping_nms", 0.0, math.inf, "N*m*s/rad", "pre-yield creep dashpot at 0 A", _MECHANISMS),
    fields.field(
        "creep_damping_nms_per_a",
        0.0,
        math.inf,
        "N*m*s/(rad*A)",
        "the creep dashpot's growth with current",
        _MECHANISMS,
        default=0.0,
        lower_open=False,
    ),
)
LAW_DEFAULTS = {"law": "eq24", "ceiling_a": 3.0}


def _nominal_tables() -> dict[str, dict]:
    """The values ``params --dump`` writes in the tables that only ``seismic`` uses (the storeys' k and c are left
    out: unset, seismic identifies them from the device)."""
    from dataclasses import asdict

    from mrptmd.validation.building.controllers import StftController
    from mrptmd.validation.building.similitude import Similitude

    return {
        "building": {
            row["name"]: row["value"] for row in table.BUILDING_PARAMETER_TABLE if row["name"] in ("m_f", "h_f")
        },
        "controller": {**asdict(StftController()), **LAW_DEFAULTS},
        "similitude": asdict(Similitude()),
    }


def load_parameter_file(path: str | Path, log=print) -> dict[str, float]:
    """The device overrides of a file for ``validate``, which identifies and calibrates its own building.

    The other tables are checked like every table and accepted (a file written for ``seismic``, a design search's
    say, serves validate too); a value there away from the nominal is not used, and ``log`` gets one line naming
    each such key (a nominal one is what validate runs anyway)."""
    settings = load_settings(path)
    if unused := unused_by_validate(settings):
        log(
            f"{path}: validate uses [device] only; not used: {', '.join(unused)} (they apply to `mrptmd seismic`; "
            "validate identifies and calibrates its own building and runs its own controllers)"
        )
    return settings["device"]


def unused_by_validate(settings: dict[str, dict]) -> list[str]:
    """The keys of a file's [building], [controller] and [similitude] that would change a run, as "[table] key =
    value": every one away from the nominal (the storeys have none: given, they replace the identified ones)."""
    nominal = _nominal_tables()
    return [
        f"[{name}] {key} = {shown(value)}"
        for name in SETTING_TABLES
        for key, value in settings[name].items()
        if key not in nominal[name] or value != nominal[name][key]
    ] + ([f"[form] name = {shown(settings['form'].name)}"] if settings.get("form") is not None else [])


def _controller(path, values, problems) -> dict:
    from mrptmd.validation.building.controllers import SETTINGS, StftController, ceiling_problems

    known = SETTINGS + LAW_KEYS  # a file names its law; the law itself is fitted for the device, not given
    problems += unknown_keys(f"{path}: [controller]", values, known)
    given = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items() if k in known}
    # A value of the wrong kind answered in words, with what is allowed (the controller's own check would say
    # less); it is left out of the checks below, which would only repeat it.
    for key, value in list(given.items()):
        description, kind, unit, allowed_text, _ = CONTROLLER_ROWS.get(key, ("", None, "", "", ""))
        if kind == "number" and not (is_number(value) and math.isfinite(value)):
            problems.append(f"{path}: [controller] {key} = {shown(value)}: a number in {unit}, allowed {allowed_text}")
        elif kind == "pair" and not (isinstance(value, tuple) and len(value) == 2 and all(map(is_number, value))):
            problems.append(
                f"{path}: [controller] {key} = {shown(value)}: a pair [low, high] of numbers in {unit}, "
                f"allowed {allowed_text}"
            )
        elif isinstance(kind, tuple) and value not in kind:
            problems.append(f"{path}: [controller] {key} = {shown(value)}: one of {', '.join(map(repr, kind))}")
        else:
            continue
        del given[key]
    stft = {key: value for key, value in given.items() if key not in LAW_KEYS}
    try:
        StftController(**stft)  # its own checks: types, ranges, a window no shorter than the hop, the source
    except ValueError as err:
        problems += [f"{path}: [controller] {line}" for line in str(err).splitlines()]
    if "ceiling_a" in given:  # checked whatever the law: "eq24" takes a ceiling too
        # An initial current refused above is not compared again; an unset one is the default the run would start at.
        unset = StftController.initial_current_a if "initial_current_a" not in values else None
        initial = stft.get("initial_current_a", unset)
        initial_from = "" if "initial_current_a" in values else " (the default)"
        problems += [
            f"{path}: [controller] {line}" for line in ceiling_problems(given["ceiling_a"], initial, initial_from)
        ]
    return given


def _form(path, values: dict, problems: list[str]):
    """A file's [form] as a ``DeviceForm`` (None when the file has none: the published element); its problems join
    ``problems``."""
    from mrptmd.validation.device.forms import DeviceForm

    if not values:
        return None
    where = f"{path}: [form]"
    checked = check_table(where, values, FORM_FIELDS, problems)
    if "name" not in values:
        problems.append(f"{where}: no name; give name = one of {', '.join(FORMS)}")
    if "name" not in checked:
        return None
    name = checked.pop("name")
    foreign = [key for key in checked if key not in FORM_CONSTANTS[name]]
    if foreign:
        has = ", ".join(FORM_CONSTANTS[name]) or "none"
        what = "a constant" if len(foreign) == 1 else "constants"
        problems.append(f"{where} {', '.join(foreign)}: not {what} of the {name} form (its constants: {has})")
        return None
    if len(checked) + 1 < len(values):
        return None  # a constant refused above: the form would run with its default in its place
    try:
        return DeviceForm(name, **checked)
    except InputError as err:
        problems.append(f"{where} {err}")
        return None


def load_settings(path: str | Path) -> dict[str, dict]:
    """Every table of a parameter file, checked: {"device", "building", "controller", "similitude"} -> values, and
    "form" -> its ``DeviceForm`` or None.

    Raises ParameterError listing every problem in the file.
    """
    path = Path(path)
    document = read_toml(path, "parameter file")
    problems = []
    for name in SECTIONS:  # a table's name given a value: `device = 5` is not a device parameter called "device"
        if name in document and not isinstance(document[name], dict):
            problems.append(f"{path}: {name} = {shown(document[name])}: [{name}] must be a table")
    values = {k: v for k, v in document.items() if not isinstance(v, dict) and k not in SECTIONS}
    tables = {name: {} for name in SECTIONS[1:]}
    strangers = []
    for section, content in document.items():
        if not isinstance(content, dict):
            continue
        if section == "device":
            problems += [
                f"{path}: {key} = {shown(values[key])} and [device] {key} = {shown(value)}: given twice; give it once"
                for key, value in content.items()
                if key in values
            ]
            values.update(content)
        elif section in tables:
            tables[section] = content
        else:
            strangers.append(section)
    problems += [
        f"{path}: [{section}]: unknown table; known tables: {', '.join(SECTIONS)}"
        for section in strangers[:UNKNOWN_KEYS_SHOWN]
    ]
    if (rest := len(strangers) - UNKNOWN_KEYS_SHOWN) > 0:
        problems.append(
            f"{path}: ... and {rest:,} more unknown tables (the first {UNKNOWN_KEYS_SHOWN} are named above)"
        )
    overrides = check_table(f"{path}: [device]", values, table.PARAMETER_TABLE, problems)
    # The tooth counts' combination is checked whatever else is wrong in the file (it used to wait for a file
    # without other problems, so a bad N_S vanished beside a bad m_p), but only when both counts given passed
    # their own check: a combination with the nominal stand-in of a refused count would be a false second problem.
    if not any(name in values and name not in overrides for name in ("N_S", "N_R")):
        try:
            parameter_values(overrides)  # the combinations: tooth counts
        except ParameterError as err:
            problems += [f"{path}: [device] {problem}" for problem in err.problems]
    settings = {
        "device": overrides,
        "building": check_table(f"{path}: [building]", tables["building"], table.BUILDING_PARAMETER_TABLE, problems),
        "controller": _controller(path, tables["controller"], problems),
        "similitude": check_table(f"{path}: [similitude]", tables["similitude"], SIMILITUDE_FIELDS, problems),
        "form": _form(path, tables["form"], problems),
    }
    if problems:
        raise ParameterError(problems)
    return settings


def _toml(value) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else repr(value)


def nominal_file() -> str:
    """The nominal parameter file: every table ``seismic`` takes, each key with its unit, range and source as
    comments. Read back, it changes nothing: validate accepts it, seismic runs as without it."""
    from mrptmd.validation.building import identification

    nominal = _nominal_tables()
    lines = [
        "# MR-PTMD parameters (mrptmd params --dump). Edit values; remove lines to keep the nominal.",
        "# validate --params FILE takes [device] (and names the other tables' changed values, which it does not use);",
        "# seismic --params FILE takes every table. Options on the command line (--set, --k-s, --window, ...) override",
        "# the file.",
        "[device]",
    ]
    for row in table.PARAMETER_TABLE:
        lines.append(f"# {row['description']} [{row['unit']}], allowed {allowed_range(row)}; {row['source']}")
        lines.append(f"{row['name']} = {row['value']!r}")
    # The storeys stay commented out: given, they would pin the building, which otherwise follows the device
    # (identified so that its first mode sits at Eq. 24's frequency for 1.8 A); the values shown are that.
    identified = identification.identify()
    storeys = {f"k_{k + 1}": v for k, v in enumerate(identified["stiffness"])}
    storeys.update({f"c_{k + 1}": v for k, v in enumerate(identified["damping"])})
    lines += ["", "# The scale building (seismic only). Unset storeys are identified from the device.", "[building]"]
    for row in table.BUILDING_PARAMETER_TABLE:
        name = row["name"]
        lines.append(f"# {row['description']} [{row['unit']}], allowed {allowed_range(row)}; {row['source']}")
        if name in nominal["building"]:
            lines.append(f"{name} = {row['value']!r}")
        else:
            lines.append(f"# {name} = {storeys[name]:.6g}   (identified for the nominal device; uncomment to fix it)")
    lines += ["", "# The STFT semi-active controller (seismic --mode semi_active only).", "[controller]"]
    for key, value in nominal["controller"].items():
        description, kind, unit, allowed_text, source = CONTROLLER_ROWS[key]
        allowed_text = allowed_text if kind in ("number", "pair") else "one of " + ", ".join(kind)
        lines.append(f"# {description}{f' [{unit}]' if unit else ''}, allowed {allowed_text}; {source}")
        lines.append(f"{key} = {_toml(value)}")
    lines += ["", "# The similitude between the record and the scale model (seismic only).", "[similitude]"]
    for row in SIMILITUDE_FIELDS:
        lines.append(f"# {row['description']} [-], allowed {allowed_range(row)}; {row['source']}")
        lines.append(f"{row['name']} = {_toml(nominal['similitude'][row['name']])}")
    lines += [
        "",
        "# The damper-spring law when it is not the published Jenkin element (seismic, design; identify writes it):",
        "# its name and that form's own constants only; uncomment to use. The forms:",
        *(f"#   {name}: {', '.join(FORM_CONSTANTS[name]) or 'no constants'}" for name in FORMS),
        "# [form]",
        '# name = "backlash"',
        "# gap_rad = 0.01",
    ]
    return "\n".join(lines) + "\n"

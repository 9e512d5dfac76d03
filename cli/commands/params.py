"""``mrptmd params``: the nominal parameter file, or every problem of one."""

from __future__ import annotations

import sys

from mrptmd.commands.options import add_command

NAME = "params"
HELP = """\
Parameter files hold the device parameters in TOML (top level or a [device] table), names and units as in
generated/parameters.py. `mrptmd params --dump > mine.toml` writes the nominal file with every unit, range
and source; `--check FILE` reports every problem of a file at once; `validate` and `seismic` take
--params FILE, and --set NAME=VALUE on top of it. validate uses [device] only and names the other tables' values
it leaves to seismic; [controller] law (eq24, device_10mm, amplitude_aware) and ceiling_a pick seismic's
semi_active controller, the device's laws mapped for the run's device. A [form] table (name, and that form's
constants: gap_rad, creep_damping_nms, carrier_stiffness_nm_per_rad, ...) runs another damper-spring law in seismic,
as `mrptmd identify` writes for a play, creep or carrier compliance; validate runs the published element.
"""


def add(sub, debug) -> None:
    parser = add_command(sub, NAME, debug, "write the nominal parameter file, or check one", HELP)
    parser.add_argument("--dump", action="store_true", help="write the nominal file to standard output (default)")
    parser.add_argument("--check", metavar="FILE", help="check a parameter file and report every problem")
    parser.set_defaults(func=run)


def run(args) -> int:
    from mrptmd.validation.studies.parameter_files import load_settings, nominal_file

    if args.check:
        settings = load_settings(args.check)
        form = settings.pop("form")
        counts = ", ".join(f"{len(values)} {name}" for name, values in settings.items())
        law = f"; the {form.name} form" if form is not None else ""
        print(f"{args.check}: {counts} settings{law}, all within their ranges")
        return 0
    sys.stdout.write(nominal_file())
    return 0

"""``mrptmd export --c DIR``: the device's step as standalone C for real-time hybrid simulation (the API's
``export_c``); this turns the options into its arguments and prints what was written."""

from __future__ import annotations

from mrptmd.base.errors import InputError, check_path_text, number
from mrptmd.commands.options import add_command, assignment, device_overrides, given

NAME = "export"
HELP = """\
Write the device's step as plain C for real-time hybrid simulation: one fixed interval --dt of the pendulum, the
gearbox and the damper's element on the frame's mount (RK4 substeps, the element's update after each), its inputs
the base acceleration [m/s^2] and the current [A], its state x_a, theta_p, xd_a, thetad_p, theta_s. DIR gets
mrptmd_device.h (the interface: mrptmd_step(state, xg_ddot, current, next)), mrptmd_device.c (the step, the
parameters baked in, no allocation) and harness.c (a program calling it):

  cc -O2 -o harness DIR/harness.c DIR/mrptmd_device.c -lm

Every device form is supported (--form, its constants with --form-set NAME=VALUE).
"""
OPTION_NAMES = {"folder": "--c", "dt": "--dt", "device": "--params/--set"}


def add(sub, debug) -> None:
    parser = add_command(
        sub, NAME, debug, "write the device's step as standalone C (real-time hybrid simulation)", HELP
    )
    parser.add_argument("--c", metavar="DIR", required=True, help="the folder for the C files (created)")
    parser.add_argument("--params", metavar="FILE", help="device parameters from a TOML file (see mrptmd params)")
    parser.add_argument(
        "--set", metavar="NAME=VALUE", type=assignment, action="append", help="override a device parameter"
    )
    parser.add_argument("--form", default="published", help="the device form (default: published, the Jenkin element)")
    parser.add_argument(
        "--form-set",
        metavar="NAME=VALUE",
        type=assignment,
        action="append",
        help="a constant of the form (kappa, gap_rad, creep_damping_nms, ... as mrptmd.DeviceForm names them)",
    )
    parser.add_argument("--dt", type=float, help="the interval of one step [s] (default 1/4096 s, a 4096 Hz loop)")
    parser.set_defaults(func=run)


def _named(name: str, value=None) -> str:
    option = OPTION_NAMES.get(name, f"--{name}")
    shown = number(value) if isinstance(value, float) else value
    return option if value is None else f"{option} {shown}"


def form_of(name: str, constants: list[tuple[str, float]]):
    """The --form and its --form-set constants as a ``DeviceForm``, or refused naming the options."""
    from mrptmd.validation.device import realtime
    from mrptmd.validation.device.forms import FORM_CONSTANTS, DeviceForm

    if name not in realtime.SUPPORTED_FORMS:
        raise InputError(f"--form {name}: the exported step supports {', '.join(realtime.SUPPORTED_FORMS)}")
    values = dict(constants)
    unknown = [key for key in values if key not in FORM_CONSTANTS[name]]
    if unknown:
        has = ", ".join(FORM_CONSTANTS[name]) or "none"
        raise InputError(f"--form-set {unknown[0]}: form {name!r} has no such constant (its constants: {has})")
    try:
        return DeviceForm(name, **values)
    except InputError as err:
        raise InputError(f"--form {name} --form-set: {err}") from None


def run(args) -> int:
    from mrptmd.validation.api import Device, export_c
    from mrptmd.validation.api.export import DEFAULT_DT

    check_path_text(args.c, f"--c {args.c}")
    form = form_of(args.form, args.form_set or [])
    overrides = device_overrides(args)
    if overrides:
        print(f"device: {given(args, overrides)}")
    dt = DEFAULT_DT if args.dt is None else args.dt
    found = export_c(args.c, Device(overrides, form), dt, named=_named)
    print(
        f"device step: form {found.form.name}, dt {found.dt:g} s ({1 / found.dt:g} Hz), {found.substeps} RK4 "
        f"substeps a step"
    )
    for path in found.files:
        print(f"  {path}")
    return 0

"""``mrptmd identify``: a device identified from a rig's own tests, written as a parameter file every command takes."""

from __future__ import annotations

from mrptmd.commands.options import add_command, assignment

NAME = "identify"
HELP = """\
Fit the constants a rig's tests inform and say which they do not identify and why. Each --rig file is a CSV (or,
for a time history, HDF5) told by its columns:
  frequency_response  frequency_hz, current_a, amplitude_mm, transmissibility, reading (absolute or relative);
                      optional phase_deg, repeat
  resonance           current_a, amplitude_mm, resonance_hz, reading (Figure 6's form)
  damper              rotation_rad, rate_rad_s, current_a, torque_nm (the damper alone on a torque rig)
  time_history        time_s, current_a, base_displacement_m or base_acceleration_m_s2, pendulum_angle_rad or
                      mass_displacement_m (read and checked; not yet fitted)
A sweep informs the spring k_t, the gearbox damping c_GB and the --form's constants (torque_scale: kappa and the
offset); a resonance table the spring and the yield law; a damper test the yield law only. --set NAME=VALUE gives
what the rig's device has of its own (m_p, l_p, the gears), held in the fit.

--profiles adds each fitted constant's profile likelihood (the others refitted over its band widened three times)
and its 90 % interval beside the Laplace band; --posterior STEPS runs emcee's chain (written to
OUT/identify_chain.h5; a rerun continues it) and gives its 5-95 % quantiles, R-hat and effective sample; a chain
short of R-hat 1.01 or 400 effective draws says it has not converged.

Writes OUT/identified_constants.csv (value, 90 % band, verdict, source of every constant), identified_residuals.csv
(each row beside the model), identified.toml (the device as a parameter file: params --check, seismic and validate
--params take it), identify_facts.json and report/index.html, swapped in whole.
"""


def add(sub, debug) -> None:
    parser = add_command(sub, NAME, debug, "identify a device from its rig tests (a parameter file)", HELP)
    parser.add_argument("--rig", metavar="FILE", nargs="+", required=True, help="rig data files (CSV or HDF5)")
    parser.add_argument("--form", default="torque_scale", help="the damper law fitted (default torque_scale)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default build/identify)")
    parser.add_argument(
        "--profiles", action="store_true", help="also each constant's profile likelihood and its 90 %% interval"
    )
    parser.add_argument(
        "--posterior",
        metavar="STEPS",
        type=int,
        default=0,
        help="also emcee's chain of STEPS steps (a rerun continues it)",
    )
    parser.add_argument("--params", metavar="FILE", help="the rig's device from a parameter file (see mrptmd params)")
    parser.add_argument(
        "--set", metavar="NAME=VALUE", type=assignment, action="append", help="a device parameter the rig's device has"
    )
    parser.set_defaults(func=run)


def run(args) -> int:
    from mrptmd.commands.options import device_overrides, output_folder, progress
    from mrptmd.reports.identify_report import build_identify_report
    from mrptmd.validation.api.identify import check_form, identify

    check_form(args.form)
    out = output_folder(args.out or "build/identify")
    device = device_overrides(args)
    result = identify(
        args.rig,
        args.form,
        device,
        out=out,
        profiles=args.profiles,
        posterior_steps=args.posterior,
        progress=progress,
        finish=lambda staging: build_identify_report(staging, staging / "report", shown=out, log=lambda _: None),
    )
    frame = result.to_frame()
    for row in frame.itertuples():
        band = f" [{row.low_90:.4g}, {row.high_90:.4g}]" if row.fitted else ""
        print(f"{row.name:>30} = {row.value:<12.6g}{band} {row.unit}: {row.verdict}")
    for note in result.identification.notes:
        print(f"note: {note}")
    if result.identification.posterior_converged is False:
        print(
            "the posterior's chain has not converged (R-hat or effective sample): run again with more --posterior steps"
        )
    if not result.converged and result.identification.calibration is not None:
        print("the fit did not converge: these values are no result", flush=True)
    print(f"identified device: {out / 'identified.toml'}; report: {out / 'report' / 'index.html'}")
    return 0 if result.converged or result.identification.calibration is None else 1

"""The ``mrptmd`` command line: ``derive``, ``validate``, ``seismic`` and ``bench``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DERIVE_HELP = """\
Derive the MR-PTMD model with SymPy and write generated/.

The derivation (package mrptmd.derivation):
  1. the MR torque chain I -> B -> H -> tau_y -> T_MR,y (Eq. 1-5);
  2. the planetary gearbox from rolling contact (Willis, Eq. 6) and virtual work (Eq. 7), which
     make the damper and spring one element on the pendulum: a spring k_p = k_t (N_R/N_S)^2 in series
     with a Coulomb slider T_y,p = T_MR,y N_R/(N_R+N_S) (Eq. 8-9, 16-17);
  3. Lagrange's equations on absolute kinematics for the stick and slip modes (Eq. 10-15),
     checked against sympy.physics.mechanics.LagrangesMethod;
  4. linearisation about rest and state-space matrices per mode (Eq. 18-19);
  5. the comparison with the paper's equations as published.

It writes NumPy and CasADi functions of the implicit form M(q,p) qdd = F(q,qd,u,p) per mode, the
linear matrices, the MR chain and the parameter table. The output is deterministic; --check
regenerates into a temporary folder and fails if generated/ differs.
"""


def _derive(args) -> int:
    from mrptmd.derivation.derive import default_output_dir, derive, stale_files

    out_dir = Path(args.out) if args.out else default_output_dir()
    if args.check:
        stale = stale_files(out_dir, log=lambda *_: None)
        if stale:
            print(f"generated code in {out_dir} is stale: {', '.join(stale)}; run `make derive`", file=sys.stderr)
            return 1
        print(f"generated code in {out_dir} is up to date")
        return 0
    derive(out_dir)
    return 0


VALIDATE_HELP = """\
Run the device validation and build the report.

Studies (Sections 2.2, 3.2-3.3 of the paper): CasADi fits of the flux, B-H, yield-stress and I(f)
curves (first on synthetic truth); the published point values; 10 mm frequency sweeps at 0-3 A on
the fast vectorised integrator with 0.01 Hz peak resolution (Figures 5-6) for both readings of
'transmissibility'; python-control analysis of the linear modes and a describing-function
prediction; the CasADi event integrator checked against the fast path, the energy balance, the
locked and free limits and step refinement.

Writes build/results/*.csv (checks.csv holds every published number beside ours with a computed
verdict) and build/report/index.html (self-contained) and report.md.
"""


def _validate(args) -> int:
    from dataclasses import replace

    from mrptmd.reports.build import build_report
    from mrptmd.validation.device_study import DeviceStudyConfig, run_device_study
    from mrptmd.validation.parameters import ParameterError, parameter_vector

    out = Path(args.out)
    overrides = dict(args.set or [])
    try:
        parameter_vector(overrides)  # refuse a bad override before any work starts
    except ParameterError as err:
        print(f"mrptmd: {err}", file=sys.stderr)
        return 2
    from mrptmd.validation.records import records_dir

    try:
        folder = records_dir(args.records)
    except FileNotFoundError as err:
        print(f"mrptmd: {err}", file=sys.stderr)
        return 2
    config = DeviceStudyConfig.quick() if args.quick else DeviceStudyConfig()
    run_device_study(out / "results", replace(config, overrides=overrides))
    seismic_facts = out / "results" / "seismic_facts.json"
    if folder is None:
        seismic_facts.unlink(missing_ok=True)
        print(NO_RECORDS)
    else:
        from mrptmd.validation.seismic_study import run_seismic_study

        run_seismic_study(out / "results", folder, calibration_evaluations=60 if args.quick else 400)
    build_report(out / "results", out / "report")
    return 0


NO_RECORDS = (
    "seismic study skipped: it needs the earthquake records. Point --records DIR (or the MRPTMD_RECORDS "
    "environment variable) at a folder holding elcentro_1940_ns.dat, mexico_sct_1985_ns_ew_v.txt and "
    "northridge_1994_newhall_360.AT2."
)


def _seismic(args) -> int:
    from mrptmd.validation import building, seismic
    from mrptmd.validation.records import load_record, records_dir
    from mrptmd.validation.stft_controller import StftController

    try:
        folder = records_dir(args.records)
        if folder is None:
            print(f"mrptmd: {NO_RECORDS}", file=sys.stderr)
            return 2
        record = load_record(args.record, folder)
        controller = StftController(window_s=args.window, delay_s=args.delay)
        identified = building.identify()
        stiffness = args.k_s if args.k_s is not None else identified["stiffness"]
        damping = args.c_s if args.c_s is not None else identified["damping"]
        p = building.building_vector(stiffness, damping)
        similitude = seismic.Similitude(acceleration_scale=args.acceleration_scale, amplitude_factor=args.amplitude)
        run = seismic.simulate(record, args.mode, p, similitude, controller)
    except (ValueError, FileNotFoundError) as err:
        print(f"mrptmd: {err}", file=sys.stderr)
        return 2
    metrics = seismic.floor_metrics(run)
    print(f"{record.description}, mode {args.mode}: floor, peak/RMS displacement [mm], peak/RMS acceleration [g]")
    for floor in range(5):
        print(
            f"  {floor + 1}  {metrics['peak_disp_mm'][floor]:8.4f} {metrics['rms_disp_mm'][floor]:8.4f}"
            f"  {metrics['peak_acc_g'][floor]:8.4f} {metrics['rms_acc_g'][floor]:8.4f}"
        )
    return 0


BENCH_HELP = """\
Time the simulation core against its baselines, each in the same run (the machine is noisy).

Cases: the standard Figure 5 sweep (8 currents x 361 frequencies) on the compiled shooting core (rigid
and finite coupling), in CasADi's virtual machine and on the NumPy fast path from rest; one steady-state
point against the NumPy path, solve_ivp with events and the CasADi event integrator; the building with
the STFT controller (El Centro, Mexico City) and the El Centro calibration, compiled against the virtual
machine; make derive and make validate as whole commands; the cost growth with frequency points and
record length. Each case is warmed up and run --repeat times; medians are reported.

Writes build/bench/bench.csv, scaling.csv and scaling.png.
"""


def _bench(args) -> int:
    from mrptmd.bench.cases import run
    from mrptmd.validation.records import records_dir

    try:
        folder = records_dir(args.records)
    except FileNotFoundError as err:
        print(f"mrptmd: {err}", file=sys.stderr)
        return 2
    if args.repeat < 1:
        print(f"mrptmd: --repeat {args.repeat}: need at least 1", file=sys.stderr)
        return 2
    run(Path(args.out), folder, repeat=args.repeat, quick=args.quick, commands=not args.no_commands)
    return 0


def _assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE with a numeric value, got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mrptmd", description="MR-PTMD derivation and validation pipeline")
    sub = parser.add_subparsers(dest="command", required=True)
    derive = sub.add_parser(
        "derive",
        help="derive the model with SymPy and write generated/",
        description=DERIVE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    derive.add_argument("--out", metavar="DIR", help="output folder (default: the project's generated/)")
    derive.add_argument("--check", action="store_true", help="do not write; exit 1 if generated/ is stale")
    derive.set_defaults(func=_derive)
    validate = sub.add_parser(
        "validate",
        help="run the validation studies and build the report",
        description=VALIDATE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    validate.add_argument("--out", metavar="DIR", default="build", help="output folder (default: build)")
    validate.add_argument("--quick", action="store_true", help="coarse grids, for a fast look (not the reference run)")
    validate.add_argument(
        "--set",
        metavar="NAME=VALUE",
        type=_assignment,
        action="append",
        help="override a model parameter (repeatable), e.g. --set m_p=2.0; see generated/parameters.py",
    )
    validate.add_argument("--records", metavar="DIR", help="earthquake records folder (default: $MRPTMD_RECORDS)")
    validate.set_defaults(func=_validate)
    seismic = sub.add_parser("seismic", help="run one record through the building in one mode")
    seismic.add_argument("--record", required=True, help="elcentro, mexico or northridge")
    seismic.add_argument("--mode", default="semi_active", help="no_tmd, passive_off, passive_on or semi_active")
    seismic.add_argument("--records", metavar="DIR", help="earthquake records folder (default: $MRPTMD_RECORDS)")
    seismic.add_argument("--window", type=float, default=1.0, help="STFT window [s, model time] (default 1.0)")
    seismic.add_argument("--delay", type=float, default=0.0, help="extra control delay [s] (default 0)")
    seismic.add_argument("--k-s", dest="k_s", type=float, help="every storey's stiffness [N/m] (default: identified)")
    seismic.add_argument("--c-s", dest="c_s", type=float, help="every storey's damping [N s/m] (default: identified)")
    seismic.add_argument("--acceleration-scale", type=float, default=0.8, help="record acceleration scale (0.8)")
    seismic.add_argument("--amplitude", type=float, default=1.0, help="shaker amplitude factor (1.0)")
    seismic.set_defaults(func=_seismic)
    bench = sub.add_parser(
        "bench",
        help="time the simulation core against its baselines",
        description=BENCH_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    bench.add_argument("--out", metavar="DIR", default="build/bench", help="output folder (default: build/bench)")
    bench.add_argument("--repeat", type=int, default=5, help="timed runs per case after a warm-up (default 5)")
    bench.add_argument("--quick", action="store_true", help="a coarse sweep, two repeats, no whole commands")
    bench.add_argument("--no-commands", action="store_true", help="skip timing make derive and make validate")
    bench.add_argument("--records", metavar="DIR", help="earthquake records folder (default: $MRPTMD_RECORDS)")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())

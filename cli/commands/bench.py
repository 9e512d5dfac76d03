"""``mrptmd bench``: the simulation core timed against its baselines in one run."""

from __future__ import annotations

from mrptmd.base.errors import InputError, check_path_text
from mrptmd.commands.options import add_command, output_folder, records_folder

NAME = "bench"
MAX_REPEAT = 50

HELP = """\
Time the simulation core against its baselines, each in the same run (the machine is noisy).

Cases: the standard Figure 5 sweep (8 currents x 361 frequencies) on the compiled shooting core (rigid
and finite coupling), in CasADi's virtual machine and on the NumPy fast path from rest; one steady-state
point against the NumPy path, solve_ivp with events and the CasADi event integrator; one step of the device
exported as C (`mrptmd export --c`, 4096 Hz) by its harness, beside the same step called from Python; the building with
the STFT controller (El Centro, Mexico City) and the El Centro calibration, compiled against the virtual
machine; one generation of the design search (examples/design.toml's first population, 10 candidates, 8
with --quick, on its 3 synthetic motions; no records needed): evaluations per second in a plain loop, on a
Dask LocalCluster of 1 and of 2 workers (start-up and warm-up reported apart, caches cleared before every
repeat; at most 3 repeats); make derive and make validate as whole commands; the cost growth with frequency
points and record length. Each case is warmed up and run --repeat times; medians are reported.

Writes build/bench/bench.csv, scaling.csv and scaling.png.
"""


def add(sub, debug) -> None:
    parser = add_command(sub, NAME, debug, "time the simulation core against its baselines", HELP)
    parser.add_argument("--out", metavar="DIR", default="build/bench", help="output folder (default: build/bench)")
    parser.add_argument("--repeat", type=int, default=5, help="timed runs per case after a warm-up (default 5)")
    parser.add_argument("--quick", action="store_true", help="a coarse sweep, two repeats, no whole commands")
    parser.add_argument("--no-commands", action="store_true", help="skip timing make derive and make validate")
    parser.add_argument("--records", metavar="DIR", help="earthquake records folder (default: $MRPTMD_RECORDS)")
    parser.set_defaults(func=run)


def run(args) -> int:
    if not 1 <= args.repeat <= MAX_REPEAT:
        raise InputError(
            f"--repeat {args.repeat}: allowed 1-{MAX_REPEAT} (at full size each repeat adds about 2 minutes)"
        )
    from mrptmd.base.locks import output_lock, refuse_if_locked

    check_path_text(args.out, f"--out {args.out}")
    refuse_if_locked(args.out)
    from mrptmd.bench.cases import run as run_cases

    folder = records_folder(args.records)
    out = output_folder(args.out)
    with output_lock(out, "bench"):
        run_cases(out, folder, repeat=args.repeat, quick=args.quick, commands=not args.no_commands)
    return 0

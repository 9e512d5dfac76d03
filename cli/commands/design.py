"""``mrptmd design``: the device and its controller searched for a building (NSGA-II on Dask), resumable."""

from __future__ import annotations

import sys
from pathlib import Path

from mrptmd.base.errors import InputError
from mrptmd.commands.options import (
    add_cluster_options,
    add_command,
    check_cluster_options,
    cluster_client,
    output_folder,
)

NAME = "design"

HELP = """\
Design a damper for a building: NSGA-II (pymoo) over the device (pendulum mass and length, torsional
spring, gear pair from the buildable set, damper drums within the coil's geometry, current) and its controller,
judged on a site's design motions; each generation's evaluations are Dask tasks (a LocalCluster unless
--scheduler). Every evaluation is stored in OUT/evaluations/ by a key of what produced it, so a search stopped by
Ctrl-C (one line, exit 130), run again, resumes (and --generations N takes it further). The front is then judged
on held-out motions the search never saw, beside the paper's device and a passive TMD of the chosen design's mass.
Writes OUT/pareto.csv, OUT/chosen.toml (a parameter file for validate and seismic: `seismic --params
OUT/chosen.toml --record OUT/motions/FILE` runs a held-out motion as the verification did), OUT/report/index.html.
See the manual, "Designing a damper"; examples/design.toml is a small search, examples/design_firm.toml and
design_soft.toml the paper's two sites.
"""


def add(sub, debug) -> None:
    parser = add_command(
        sub, NAME, debug, "search the device and its controller for a building (NSGA-II on Dask), resumable", HELP
    )
    parser.add_argument("--config", metavar="FILE", required=True, help="the design's TOML file")
    parser.add_argument("--out", metavar="DIR", help="output folder (default: build/design/<config name>)")
    parser.add_argument("--generations", type=int, help="generations in all (default: the config's; more continue)")
    add_cluster_options(parser)
    parser.add_argument("--report", action="store_true", help="draw the report of the results there (no run)")
    parser.add_argument("--fresh", action="store_true", help="empty the output folder of its design first")
    parser.set_defaults(func=run)


def run(args) -> int:
    from mrptmd.validation.design.config import MAX_GENERATIONS, load_design

    if args.generations is not None and not 1 <= args.generations <= MAX_GENERATIONS:
        raise InputError(f"--generations {args.generations}: allowed 1-{MAX_GENERATIONS}")
    config = load_design(args.config, generations=args.generations)  # the stopping rule checked against this cap
    check_cluster_options(args)
    from mrptmd.validation.design.run import default_out

    out = Path(args.out) if args.out else default_out(config)
    from mrptmd.reports.design_report import build_design_report

    if args.report:
        if args.fresh:
            raise InputError("--fresh with --report: --report draws the results there, --fresh would remove them")
        import shutil

        from mrptmd.base.locks import output_lock
        from mrptmd.base.outputs import clear_leftovers, staging_folder, swap_in

        with output_lock(out, "design --report"):
            for leftover in clear_leftovers(out):
                print(f"design: removed {leftover}, left by an earlier design that did not finish", file=sys.stderr)
            staging = staging_folder(out)  # drawn aside, then moved in: an interrupted drawing leaves the old one
            try:
                build_design_report(out, report=staging / "report")
                swap_in(staging, out, ["report"])
            finally:
                shutil.rmtree(staging, ignore_errors=True)
        print(f"design: report {out / 'report' / 'index.html'}")
        return 0
    client = cluster_client(args)  # before the output folder is touched
    out = output_folder(str(out))
    from mrptmd.base.locks import Terminated, terminate_as_interrupt
    from mrptmd.validation.api import design

    try:
        with terminate_as_interrupt():
            result = design(
                config,
                out,
                client=client,
                workers=args.workers,
                fresh=args.fresh,
                finish=lambda staging: build_design_report(staging, shown=out),
            )
    except KeyboardInterrupt as err:  # one line: the store keeps every evaluation that finished
        how, code = ("terminated (SIGTERM)", 143) if isinstance(err, Terminated) else ("interrupted", 130)
        print(
            f"design: {how}; the evaluations finished so far are stored in {out}, run again to resume", file=sys.stderr
        )
        return code
    finally:
        if client is not None:
            client.close()
    report = out / "report" / "index.html"
    chosen = "no feasible design" if result.chosen is None else f"chosen design in {out / 'chosen.toml'}"
    print(
        f"design: {result.evaluations_run} evaluations run ({result.failed} failed), {result.evaluations_stored} from "
        f"the store; front of {result.front_size}; {chosen}; report {report}"
    )
    return 0

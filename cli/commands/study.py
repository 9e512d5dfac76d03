"""``mrptmd study``: a record-ensemble study on Dask, resumable, or the summary of its results."""

from __future__ import annotations

from pathlib import Path

from mrptmd.base.errors import InputError
from mrptmd.commands.options import (
    add_cluster_options,
    add_command,
    check_cluster_options,
    cluster_client,
    output_folder,
)

NAME = "study"

HELP = """\
Run a study: every motion (the record files of a folder and synthetic families) x scale x controller x
parameter variant is one building simulation, executed on Dask (a LocalCluster on every core, or
--scheduler ADDRESS). Each task writes one row per metric and floor (peak and RMS displacement and absolute
acceleration, peak inter-storey drift ratio, base shear, Ohtori-style indices against the same motion's no-TMD
run) into OUT/results/part-*.parquet. A re-run skips finished tasks: an interrupted study resumes. A failed
task is recorded with its reason. --report draws the summary (OUT/report/index.html). See the manual, "Studies".

Task ids come from content (motion bytes, scale, controller, variant, building, similitude, code version) and
OUT/study_identity.json records what the results are of: a re-run with a changed config, record files or code
is refused, saying what changed (use another --out, or --fresh to empty OUT first). One run writes into OUT at
a time (OUT/.mrptmd.lock); SIGTERM stops a study as Ctrl-C does, keeping what finished.
"""


def add(sub, debug) -> None:
    parser = add_command(sub, NAME, debug, "run a record-ensemble study on Dask, or draw its summary", HELP)
    parser.add_argument("--config", metavar="FILE", required=True, help="the study's TOML file")
    parser.add_argument("--out", metavar="DIR", help="results folder (default: build/study/<config name>)")
    add_cluster_options(parser)
    parser.add_argument("--max-tasks", type=int, help="run at most this many of the unfinished tasks")
    parser.add_argument("--retry-failed", action="store_true", help="run the failed tasks again")
    parser.add_argument("--report", action="store_true", help="draw the summary of the results so far (no run)")
    parser.add_argument(
        "--fresh", action="store_true", help="empty the results folder of its study first (a changed config)"
    )
    parser.set_defaults(func=run)


def run(args) -> int:
    from mrptmd.validation.ensemble.config import load_study

    config = load_study(args.config)
    out = Path(args.out) if args.out else Path("build") / "study" / Path(args.config).stem
    check_cluster_options(args)
    if args.max_tasks is not None and args.max_tasks < 1:
        raise InputError(f"--max-tasks {args.max_tasks}: allowed >= 1")
    if args.report:
        if args.fresh:
            raise InputError("--fresh with --report: --report draws the results there, --fresh would remove them")
        from mrptmd.base.locks import output_lock
        from mrptmd.reports.study_report import build_study_report

        with output_lock(out, "study --report"):  # not while a study is writing the results it would draw
            build_study_report(out, config.drift_threshold)
        return 0
    client = cluster_client(args)  # before the output folder is touched or any motion is written
    out = output_folder(str(out))
    from mrptmd.base.locks import output_lock, terminate_as_interrupt

    # SIGTERM as Ctrl-C: the finished chunk written, the cluster and the lock let go. The lock is taken before
    # the heavy imports, so a second study into the folder is refused at once.
    try:
        with terminate_as_interrupt(), output_lock(out, f"study --config {args.config}"):
            from mrptmd.validation.ensemble.runner import run_study

            result = run_study(
                config,
                out,
                args.scheduler,
                args.workers,
                client=client,
                max_tasks=args.max_tasks,
                retry_failed=args.retry_failed,
                fresh=args.fresh,
            )
    finally:
        if client is not None:
            client.close()
    if result.tasks_run == 0:
        print(f"study: nothing to run, all {result.tasks_total} tasks are done; results in {out / 'results'}")
        return 0
    print(
        f"study: {result.tasks_run} tasks run ({result.tasks_failed} failed), {result.tasks_skipped} already done, "
        f"{result.tasks_per_second:.1f} tasks/s on {result.workers} workers; results in {out / 'results'}; "
        f"`mrptmd study --config {args.config} --report` draws them"
    )
    return 0

"""What several commands share: the output folder's probe, the device given by --params and --set, the records
folder as found, NAME=VALUE options, the --workers/--scheduler pair, and progress lines."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mrptmd.base.errors import InputError

WORKERS_RANGE = (1, 256)


def output_folder(text: str, option: str = "--out") -> Path:
    """The output folder, created and probed for writing before any work starts (the API's check, named as the
    option was typed)."""
    from mrptmd.validation.api.calibration import writable_folder

    return writable_folder(text, lambda _name, value=None: f"{option} {value}")


def device_overrides(args) -> dict[str, float]:
    """Device parameters from --params FILE, then --set NAME=VALUE on top (the command line wins)."""
    from mrptmd.validation.parameters import given_once, parameter_values
    from mrptmd.validation.studies.parameter_files import load_parameter_file

    typed = given_once(args.set or [])
    overrides = load_parameter_file(args.params) if args.params else {}
    overrides.update(typed)
    parameter_values(overrides)
    return overrides


def given(args, overrides: dict) -> str:
    """The device parameters given, each as the user gave it: '--set k_t=100' or 'FILE: [device] k_t = 100'."""
    typed = dict(args.set or [])
    return ", ".join(
        f"--set {name}={value:g}" if name in typed else f"{args.params}: [device] {name} = {value:g}"
        for name, value in overrides.items()
    )


def records_folder(explicit: str | None) -> Path | None:
    """The records folder as ``make`` finds it, said with where it came from: a run on records the user did not
    name (the environment, ../shared/records) should not be a surprise. On stdout, as part of what the run did:
    stderr stays the one line of a refusal."""
    from mrptmd.validation.building.records import find_records

    folder, source = find_records(explicit)
    if folder is not None:
        print(f"records: {folder} (from {source})")
    return folder


def assignment(text: str) -> tuple[str, float]:
    """One NAME=VALUE of --set, or argparse's refusal naming it."""
    name, sep, value = text.partition("=")
    if sep and not name.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: the parameter name before '=' is empty; expected NAME=VALUE")
    try:
        if not sep:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE with a numeric value, got {text!r}") from None


def add_cluster_options(parser: argparse.ArgumentParser, workers_default: str = "one per core") -> None:
    """--scheduler and --workers, as every command running on Dask takes them."""
    parser.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, help=f"local cluster workers (default: {workers_default})")


def check_cluster_options(args) -> None:
    """The --workers/--scheduler pair of study and design, checked in one place (calibrate's spec says the same)."""
    low, high = WORKERS_RANGE
    if args.workers is not None and not low <= args.workers <= high:
        raise InputError(f"--workers {args.workers}: allowed {low}-{high}")
    if args.workers is not None and args.scheduler:
        raise InputError(f"--workers {args.workers} with --scheduler: the scheduler's cluster has its own workers")


def cluster_client(args):
    """The client of the scheduler at --scheduler, reached or refused before any output is touched, else None (the
    run starts its own local cluster of --workers)."""
    check_cluster_options(args)
    if not args.scheduler:
        return None
    from mrptmd.validation.ensemble.runner import connect

    return connect(args.scheduler)


def progress(line: str) -> None:
    """A progress line of long work, on stderr (stdout is what the run found)."""
    print(f"mrptmd: {line}", file=sys.stderr, flush=True)


def add_command(sub, name: str, debug, help: str, description: str) -> argparse.ArgumentParser:
    """A subcommand with the --debug option and its description shown as written."""
    return sub.add_parser(
        name,
        parents=[debug],
        help=help,
        description=description,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )

"""``mrptmd seismic``: one record through the building in one mode, and its floor table. The settings are resolved
and checked by the API's :class:`~mrptmd.validation.api.seismic_request.SeismicRequest`; this prints."""

from __future__ import annotations

import csv
import os
import sys
import tempfile
from pathlib import Path

from mrptmd.base.errors import InputError
from mrptmd.commands.options import add_command, assignment

NAME = "seismic"
FLOOR_COLUMNS = ("floor", "peak_disp_mm", "rms_disp_mm", "peak_acc_g", "rms_acc_g")

HELP = """\
One record through the building in one mode: per floor, the peak and RMS displacement and acceleration.

--record is a published record (elcentro, mexico, northridge: read from the records folder) or the path of a record
file (a PEER .AT2, a '*** Begin data ***' header, or time and acceleration columns in g, such as a design's
OUT/motions/*.txt). --mode no_tmd holds the paper's device rigid, whatever device --params gives: the no-TMD building
of the design's ratios and of Tables 1-4 (--no-tmd-device own holds the given device rigid instead). A design's
ratio by hand: a floor value of the chosen design's run over that of --mode no_tmd, both with --params
OUT/chosen.toml on the same record (--out FILE.csv keeps each floor table at full precision).
"""


def add(sub, debug) -> None:
    parser = add_command(sub, NAME, debug, "run one record through the building in one mode", HELP)
    parser.add_argument(
        "--record", required=True, help="elcentro, mexico or northridge (from --records), or a record file's path"
    )
    parser.add_argument(
        "--mode", default="semi_active", help="no_tmd, passive_off, passive_on, semi_active or constant_current"
    )
    parser.add_argument("--current", type=float, help="the damper's current [A] for --mode constant_current (0-3)")
    parser.add_argument("--records", metavar="DIR", help="earthquake records folder (default: $MRPTMD_RECORDS)")
    parser.add_argument("--window", type=float, help="STFT window [s, model time] (default 1.0, or --params)")
    parser.add_argument("--delay", type=float, help="extra control delay [s] (default 0, or --params)")
    parser.add_argument("--k-s", dest="k_s", type=float, help="every storey's stiffness [N/m] (default: identified)")
    parser.add_argument("--c-s", dest="c_s", type=float, help="every storey's damping [N s/m] (default: identified)")
    parser.add_argument("--acceleration-scale", type=float, help="record acceleration scale (0.8, or --params)")
    parser.add_argument("--amplitude", type=float, help="shaker amplitude factor (1.0, or --params)")
    parser.add_argument("--params", metavar="FILE", help="device parameters from a TOML file (see mrptmd params)")
    parser.add_argument(
        "--set", metavar="NAME=VALUE", type=assignment, action="append", help="override a device parameter"
    )
    parser.add_argument(
        "--no-tmd-device",
        metavar="WHICH",
        help="the device --mode no_tmd holds rigid: paper (default; the design's and Tables 1-4's no-TMD building) "
        "or own (the --params/--set device)",
    )
    parser.add_argument("--out", metavar="FILE.csv", help="also write the floor table to FILE.csv (full precision)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from mrptmd.validation.api.seismic_request import SeismicRequest

    request = SeismicRequest(
        args.record,
        mode=args.mode,
        params=args.params,
        set=tuple(args.set or ()),
        records=args.records,
        window=args.window,
        delay=args.delay,
        current=args.current,
        k_s=args.k_s,
        c_s=args.c_s,
        acceleration_scale=args.acceleration_scale,
        amplitude=args.amplitude,
        no_tmd_device=args.no_tmd_device,
    )
    table_path = floor_table_path(args.out) if args.out else None  # checked before the run, as every input
    resolved = request.resolve(say=print)
    result = resolved.run()
    for line in resolved.describe(result):
        print(line)
    for notice in result.notices:
        print(f"mrptmd: notice: {notice}", file=sys.stderr)
    metrics = {name: result.metrics[name].to_numpy() for name in FLOOR_COLUMNS[1:]}
    print(
        f"{resolved.record.description}, mode {args.mode}: floor, peak/RMS displacement [mm], peak/RMS acceleration [g]"
    )
    for floor in range(len(metrics["peak_disp_mm"])):
        print(
            f"  {floor + 1}  {metrics['peak_disp_mm'][floor]:8.4f} {metrics['rms_disp_mm'][floor]:8.4f}"
            f"  {metrics['peak_acc_g'][floor]:8.4f} {metrics['rms_acc_g'][floor]:8.4f}"
        )
    if table_path is not None:
        write_floor_table(table_path, metrics)
        print(f"floor table: {table_path}")
    return 0


def floor_table_path(text: str) -> Path:
    """``--out FILE.csv``, checked before the run: a .csv file name in a folder that exists and takes files."""
    path = Path(text)
    if path.suffix.lower() != ".csv":
        raise InputError(f"--out {text}: a .csv file name is expected (the floor table)")
    if path.is_dir():
        raise InputError(f"--out {text}: is a folder; give a .csv file name for the floor table")
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"--out {text}: its folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"--out {text}: cannot write in {folder}")
    return path


def write_floor_table(path: Path, metrics: dict) -> None:
    """The floor table at full precision (the same numbers as printed), written under a temporary name and
    renamed: an earlier table is replaced whole or not at all."""
    handle, staging = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(FLOOR_COLUMNS)
            for floor in range(len(metrics["rms_disp_mm"])):
                writer.writerow([floor + 1, *(repr(float(metrics[name][floor])) for name in FLOOR_COLUMNS[1:])])
        os.replace(staging, path)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise

"""``mrptmd records fetch``: the three published records downloaded and checked against their SHA-256."""

from __future__ import annotations

from pathlib import Path

from mrptmd.commands.options import add_command

NAME = "records"
FETCH_HELP = (
    "Download elcentro, mexico and northridge from their public copies (or --base-url), each checked against its "
    "SHA-256; a file already there with the right hash is kept."
)


def add(sub, debug) -> None:
    records = sub.add_parser(NAME, help="the earthquake records: download them (fetch)")
    records_sub = records.add_subparsers(dest="records_command", required=True)
    fetch = add_command(
        records_sub, "fetch", debug, "download the three records, each checked against its SHA-256", FETCH_HELP
    )
    fetch.add_argument(
        "--to",
        metavar="DIR",
        help="records folder (default: ../shared/records when ../shared exists, else build/records)",
    )
    fetch.add_argument(
        "--base-url", metavar="URL", help="a mirror serving the files under their record filenames (URL/FILENAME)"
    )
    fetch.set_defaults(func=run)


def run(args) -> int:
    """Download the three records into --to (default ../shared/records beside the project when ../shared exists,
    else build/records), each checked against its SHA-256; say where each comes from and how to use the folder."""
    from mrptmd.base.locks import terminate_as_interrupt
    from mrptmd.base.paths import project_folder
    from mrptmd.validation.building.fetch import check_base_url, fetch_records, record_url
    from mrptmd.validation.building.records import RECORDS

    if args.base_url is not None:
        check_base_url(args.base_url)
    if args.to:
        folder = Path(args.to)
    else:
        root = project_folder() or Path.cwd()
        shared = root.parent / "shared"
        folder = shared / "records" if shared.is_dir() else root / "build" / "records"
    for spec in RECORDS.values():
        print(f"{spec.filename}: {record_url(spec, args.base_url)}\n  origin: {spec.origin}")
    with terminate_as_interrupt():  # SIGTERM unwinds as Ctrl-C does: the partial file is removed
        fetched = fetch_records(folder, args.base_url)
    new = sum(item.downloaded for item in fetched)
    print(
        f"records in {folder.resolve()} ({new} downloaded, {len(fetched) - new} already there); use them with "
        f"--records {folder} or MRPTMD_RECORDS={folder}"
    )
    return 0

"""What every example shares: its command line (--out, --small) and where it writes."""

from __future__ import annotations

import argparse
from pathlib import Path


def arguments(description: str, record: bool = False) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=description)
    if record:
        parser.add_argument(
            "record", nargs="?", help="a record file (.AT2, Peknold text, or time/acceleration columns)"
        )
    parser.add_argument("--out", default="build/examples", help="folder for the figure (default build/examples)")
    parser.add_argument("--small", action="store_true", help="a small, fast version (what the tests run)")
    args = parser.parse_args()
    args.out = Path(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    return args

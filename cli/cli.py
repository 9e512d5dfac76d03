"""The ``mrptmd`` command line: the parser of every command (``mrptmd.commands``, one module each) and how its
errors are answered."""

from __future__ import annotations

import argparse
import sys

from mrptmd.base.errors import InputError


def build_parser() -> argparse.ArgumentParser:
    from mrptmd.commands import COMMANDS

    parser = argparse.ArgumentParser(prog="mrptmd", description="MR-PTMD derivation and validation pipeline")
    debug = argparse.ArgumentParser(add_help=False)
    debug.add_argument("--debug", action="store_true", help="show the traceback of an error")
    parser.set_defaults(debug=False)
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add(sub, debug)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    # Bad input (a value out of range, a missing or malformed file, a run the inputs make diverge) is one line
    # naming the input, exit 2. Anything else is ours: exit 1, its traceback with --debug.
    except InputError as err:
        if args.debug:
            raise
        print(f"mrptmd: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        from mrptmd.base.locks import Terminated

        if isinstance(err, Terminated):
            print("mrptmd: terminated (SIGTERM); earlier complete output is left as it was", file=sys.stderr)
            return 143
        print("mrptmd: interrupted; earlier complete output is left as it was", file=sys.stderr)
        return 130
    except Exception as err:
        if args.debug:
            raise
        print(
            f"mrptmd: internal error ({type(err).__name__}: {err}); a bug: rerun with --debug for the traceback",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``mrptmd`` command line: ``mrptmd derive`` now; validation subcommands join as they are built."""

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
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())

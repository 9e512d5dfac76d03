"""``mrptmd derive``: the SymPy derivation into generated/, or a check that generated/ is what it would write."""

from __future__ import annotations

import sys

from mrptmd.commands.options import add_command, output_folder

NAME = "derive"
HELP = """\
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


def add(sub, debug) -> None:
    parser = add_command(sub, NAME, debug, "derive the model with SymPy and write generated/", HELP)
    parser.add_argument("--out", metavar="DIR", help="output folder (default: the project's generated/)")
    parser.add_argument("--check", action="store_true", help="do not write; exit 1 if generated/ is stale")
    parser.set_defaults(func=run)


def run(args) -> int:
    from mrptmd.derivation.derive import default_output_dir, derive, stale_files

    out_dir = output_folder(args.out) if args.out else default_output_dir()
    if args.check:
        stale = stale_files(out_dir, log=lambda *_: None)
        if stale:
            print(f"generated code in {out_dir} is stale: {', '.join(stale)}; run `make derive`", file=sys.stderr)
            return 1
        print(f"generated code in {out_dir} is up to date")
        return 0
    derive(out_dir)
    return 0

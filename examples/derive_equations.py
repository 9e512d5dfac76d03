"""Derive the pendulum's equation of motion from its Lagrangian (SymPy) and print it; draw it as a figure.

python examples/derive_equations.py [--out DIR]
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import sympy as sp
from _common import arguments

from mrptmd.derivation import lagrangian
from mrptmd.derivation.symbols import gearbox_torque


def main():
    args = arguments(__doc__.splitlines()[0])
    mass, force = lagrangian.rigid_equations()  # x_a = 0: the frame moves with the ground
    thetadd = sp.Symbol(r"\ddot{\theta}_p")
    equation = sp.Eq(mass[0, 0] * thetadd, sp.simplify(force[0]))
    print("Equation of motion of the pendulum, the gearbox torque T_GB as input:")
    sp.pprint(equation, use_unicode=False)
    print(f"\nThe gearbox torque enters as: {sp.diff(force[0], gearbox_torque)} * T_GB")
    fig = plt.figure(figsize=(9, 1.4))
    names = {s: s.name for s in equation.free_symbols}
    names |= {s: r"\dot{\theta}_p" for s in equation.free_symbols if s.name == "thetad_p"}
    names |= {s: r"\ddot{x}_g" for s in equation.free_symbols if s.name == "xg_ddot"}
    names = {s: n for s, n in names.items() if n != s.name}
    fig.text(0.02, 0.45, f"${sp.latex(equation, symbol_names=names)}$", fontsize=13)
    path = args.out / "equation_of_motion.png"
    fig.savefig(path, dpi=120)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()

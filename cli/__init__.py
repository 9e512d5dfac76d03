"""mrptmd: the variable-resonance magnetorheological pendulum tuned mass damper, from Lagrangian to report.

Subpackages (one-way layering):
    mrptmd.derivation  SymPy only: parameters, MR torque chain, gearbox, Lagrangian, linearisation, codegen.
    mrptmd.generated   machine-written by ``make derive``; NumPy and CasADi functions, no SymPy.
    mrptmd.validation  numbers: parameter checking, fits, integration, studies (imports generated only).
    mrptmd.reports     reads results and renders them; never computes physics.
"""

__version__ = "0.1.0"

"""The derived-versus-published equation table as a generated data module (read by the report)."""

from __future__ import annotations

from .codegen import Module
from .comparison import comparisons, latex


def equations_module() -> Module:
    rows = tuple(
        {
            "equation": c.equation,
            "title": c.title,
            "derived_latex": latex(c.derived),
            "published_latex": latex(c.published),
            "difference_latex": latex(c.difference),
            "agrees": c.agrees,
            "reason": c.reason,
        }
        for c in comparisons()
    )
    return Module(
        "equations",
        "Derived equations beside the paper's as published, with the simplified difference (LaTeX).\n\n"
        "Written by make derive from mrptmd.derivation.comparison; 'agrees' is computed by SymPy.",
        {"EQUATIONS": rows},
    )

"""SymPy derivation of the MR-PTMD model (Sections 2-3 of the paper). Imported only by ``make derive``
and the symbolic tests; the numeric layer uses ``mrptmd.generated``."""

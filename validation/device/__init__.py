"""The MR-PTMD on its own: device laws, the integrators behind one interface (compiled steady-state core, NumPy
march, event reference), resonance sweeps, linear analysis, the amplitude map and the current law I(f, A)."""

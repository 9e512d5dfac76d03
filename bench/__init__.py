"""Benchmarks of the simulation core (``make bench``, ``mrptmd bench``): timings, never assertions."""

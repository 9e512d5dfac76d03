"""Numerical machinery with no physics of its own: compiled CasADi Functions and their cache, least-squares fits,
the response of linear time-invariant systems to sampled inputs."""

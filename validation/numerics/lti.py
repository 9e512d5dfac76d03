"""Response of a linear time-invariant system to a sampled input, held first order between samples.

The same discretisation as ``scipy.signal.lsim`` with ``interp=True`` (the exact response to a piecewise
linear input), summed mode by mode: in the eigenvectors of the discrete transition matrix every mode is
a first-order recursion, which ``scipy.signal.lfilter`` runs in C instead of lsim's Python loop over
samples. A transition matrix too close to defective for its eigenvectors falls back to lsim itself.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.linalg
import scipy.signal

_MAX_CONDITION = 1e8


@lru_cache(maxsize=32)  # a study runs one building at one sample spacing many times: discretise it once
def _modal_discretisation(a_bytes: bytes, b_bytes: bytes, n: int, m: int, dt: float):
    a = np.frombuffer(a_bytes).reshape(n, n)
    b = np.frombuffer(b_bytes).reshape(n, m)
    block = np.zeros((n + 2 * m, n + 2 * m))
    block[:n, :n], block[:n, n : n + m], block[n : n + m, n + m :] = a * dt, b * dt, np.eye(m)
    transition = scipy.linalg.expm(block)
    a_d, b_next = transition[:n, :n], transition[:n, n + m :]
    b_now = transition[:n, n : n + m] - b_next
    eigenvalues, vectors = np.linalg.eig(a_d)
    if np.linalg.cond(vectors) > _MAX_CONDITION:
        return None
    inverse = np.linalg.inv(vectors)
    return eigenvalues, vectors, (inverse @ b_now)[:, 0], (inverse @ b_next)[:, 0]


def first_order_hold(a, b, c, d, u, dt: float) -> np.ndarray:
    """Outputs y (samples, outputs) of xd = A x + B u, y = C x + D u from rest, for u (samples,) at spacing dt."""
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (a, b, c, d))
    u = np.asarray(u, dtype=float)
    n, m = a.shape[0], b.shape[1]
    modes = _modal_discretisation(np.ascontiguousarray(a).tobytes(), np.ascontiguousarray(b).tobytes(), n, m, float(dt))
    if modes is None:
        t = np.arange(u.size) * dt
        return scipy.signal.lsim((a, b, c, d), u, t, interp=True)[1].reshape(u.size, -1)
    eigenvalues, vectors, g_now, g_next = modes
    modal = np.empty((n, u.size), dtype=complex)
    for k in range(n):
        # x_{j+1} = lambda x_j + g_now u_j + g_next u_{j+1}; the initial condition cancels lfilter's
        # g_next*u_0 at j = 0, where the system is at rest.
        b_k, a_k = [g_next[k], g_now[k]], [1.0, -eigenvalues[k]]
        modal[k] = scipy.signal.lfilter(b_k, a_k, u, zi=[-g_next[k] * u[0]])[0]
    states = (vectors @ modal).real
    return (c @ states + d @ u[None, :]).T

"""The linear outputs' direct term D u in one pass with the tail the solver leaves unwritten
(:func:`fullcar.solver.linear.simulate_lti` with ``tail_rows``): a new kernel module for the
sweep's work, beside :mod:`.linear`'s ``add_direct`` (which it equals where it adds)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def direct_terms(y, d, u, p_from, k_from):
    """y (N, P, T) += D u, D (N, P, 4), u (N, 4, T), zero terms skipped; except rows p ≥
    ``p_from`` at samples k ≥ ``k_from``, which are unwritten and get D u alone.

    Why: the solver leaves those samples (the guard rows' tail after the road's last change,
    filled later as far as they matter) at the direct term. Zeroing them first and then adding
    D u over every sample, as ``add_direct`` does, passes over that memory three times (~11 MB
    per sub-chunk of 31 scenarios of 10 s at 1 kHz); here once, each sample read and written
    one time. Each value is summed in the same order (wheel by wheel), from the same start
    (0.0 for the tail), so it equals zeroing then ``add_direct`` bit for bit."""
    n_t, m_in = y.shape[2], u.shape[1]
    k_tail = max(0, min(k_from, n_t))
    coef = np.empty(m_in)
    wheel = np.empty(m_in, np.int64)
    for s in range(y.shape[0]):
        for p in range(y.shape[1]):
            n_c = 0
            for w in range(m_in):
                if d[s, p, w] != 0.0:
                    coef[n_c], wheel[n_c] = d[s, p, w], w
                    n_c += 1
            k_end = k_tail if p >= p_from else n_t
            for j in range(k_end):
                acc = y[s, p, j]
                for c in range(n_c):
                    acc += coef[c] * u[s, wheel[c], j]
                y[s, p, j] = acc
            for j in range(k_end, n_t):
                acc = 0.0
                for c in range(n_c):
                    acc += coef[c] * u[s, wheel[c], j]
                y[s, p, j] = acc

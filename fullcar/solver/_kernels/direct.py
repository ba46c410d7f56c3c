"""The linear outputs' direct term D u in one pass with the tail the solver leaves unwritten
(:func:`fullcar.solver.linear.simulate_lti` with ``tail_rows``): a new kernel module for the
sweep's work, beside :mod:`fullcar.solver._kernels.linear`'s ``add_direct`` (which it
equals where it adds)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def direct_terms(y, d, u, p_from, k_from):
    """y (N, P, T) += D u, D (N, P, 4), u (N, 4, T), zero terms skipped; except rows p ≥
    ``p_from`` at samples k ≥ ``k_from``, which are unwritten and get D u alone.

    Why: the solver leaves those samples (the guard rows' tail after the road's last change,
    filled later as far as they matter) at the direct term. Zeroing them first and then adding
    D u over every sample, as ``add_direct`` does, passes over that memory three times (~11 MB
    per sub-chunk of 31 scenarios of 10 s at 1 kHz); here the first term writes the tail and
    no zeroing pass comes first (the loops stay contiguous, one term at a time, so they
    vectorise as ``add_direct``'s). Each value is summed in the same order (wheel by wheel),
    from the same start (0.0 for the tail), so it equals zeroing then ``add_direct`` bit for
    bit."""
    n_t, m_in = y.shape[2], u.shape[1]
    k_tail = max(0, min(k_from, n_t))
    for s in range(y.shape[0]):
        for p in range(y.shape[1]):
            k_end = k_tail if p >= p_from else n_t
            fresh = k_end < n_t      # the tail still to be written
            for w in range(m_in):
                coef = d[s, p, w]
                if coef == 0.0:
                    continue
                for j in range(k_end):
                    y[s, p, j] += coef * u[s, w, j]
                if fresh:            # the first term: from 0.0, as after zeroing
                    for j in range(k_end, n_t):
                        y[s, p, j] = 0.0 + coef * u[s, w, j]
                    fresh = False
                else:
                    for j in range(k_end, n_t):
                        y[s, p, j] += coef * u[s, w, j]
            if fresh:                # no term at all: zero
                for j in range(k_end, n_t):
                    y[s, p, j] = 0.0

"""The linear outputs' direct term D u in one pass with the tail the solver leaves unwritten
(:func:`fullcar.solver.linear.simulate_lti` with ``tail_rows``): a new kernel module for the
sweep's work, beside :mod:`fullcar.solver._kernels.linear`'s ``add_direct`` (which it
equals where it adds)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _add_term(y, s, p, coef, u, w, lo, hi, a_end, c_start):
    """y[s, p, lo:hi] += coef · u[s, w, lo:hi], u read as the scalar u[s, w, 0] below
    ``a_end`` and u[s, w, T − 1] from ``c_start`` on (where it is that constant)."""
    u0, un = u[s, w, 0], u[s, w, u.shape[2] - 1]
    e1, e2 = max(lo, min(a_end, hi)), max(lo, min(c_start, hi))
    for j in range(lo, e1):
        y[s, p, j] += coef * u0
    for j in range(e1, e2):
        y[s, p, j] += coef * u[s, w, j]
    for j in range(max(e1, e2), hi):
        y[s, p, j] += coef * un


@njit(cache=True, nogil=True, inline="always")
def _constant_term(d, u, s, p, k):
    """0.0 + Σ_w D[s, p, w] u[s, w, k], summed wheel by wheel, zero terms skipped: the
    value D u takes at sample k of an unwritten row (as after zeroing, then adding)."""
    v = 0.0
    for w in range(u.shape[1]):
        coef = d[s, p, w]
        if coef != 0.0:
            v += coef * u[s, w, k]
    return v


@njit(cache=True, nogil=True)
def direct_terms(y, d, u, p_from, k_from, k_first, k_last):
    """y (N, P, T) += D u, D (N, P, 4), u (N, 4, T), zero terms skipped; except rows p ≥
    ``p_from`` at samples k ≥ ``k_from``, which are unwritten and get D u alone.
    (k_first, k_last): the span where u changes, as ``change_span`` gives it (u[k] = u[0]
    for k ≤ k_first, u[k] = u[T − 1] for k > k_last; (−1, −1): level throughout).

    Why: the solver leaves those samples (the guard rows' tail after the road's last change,
    filled later as far as they matter) at the direct term. Zeroing them first and then adding
    D u over every sample, as ``add_direct`` does, passes over that memory three times (~11 MB
    per sub-chunk of 31 scenarios of 10 s at 1 kHz); here the first term writes the tail and
    no zeroing pass comes first (the loops stay contiguous, one term at a time, so they
    vectorise as ``add_direct``'s). Where the road is level u is that constant, read once,
    not streamed (a bump's run is level but for ~0.7 of its 10 s), and an unwritten stretch
    there is one value, filled. Each value is summed in the same order (wheel by wheel), from
    the same start (0.0 for the tail), so it equals zeroing then ``add_direct`` bit for
    bit."""
    n_t = y.shape[2]
    k_tail = max(0, min(k_from, n_t))
    a_end = max(0, min(k_first + 1, n_t))
    c_start = max(a_end, min(k_last + 1, n_t))
    for s in range(y.shape[0]):
        for p in range(y.shape[1]):
            k_end = k_tail if p >= p_from else n_t
            for w in range(u.shape[1]):
                coef = d[s, p, w]
                if coef != 0.0:
                    _add_term(y, s, p, coef, u, w, 0, k_end, a_end, c_start)
            if k_end == n_t:
                continue
            # The unwritten tail: one value where u is level, term by term where it changes.
            lo_b, hi_b = max(k_end, a_end), max(k_end, c_start)
            v = _constant_term(d, u, s, p, 0)
            for j in range(k_end, lo_b):
                y[s, p, j] = v
            fresh = True
            for w in range(u.shape[1]):
                coef = d[s, p, w]
                if coef == 0.0:
                    continue
                if fresh:            # the first term: from 0.0, as after zeroing
                    for j in range(lo_b, hi_b):
                        y[s, p, j] = 0.0 + coef * u[s, w, j]
                    fresh = False
                else:
                    for j in range(lo_b, hi_b):
                        y[s, p, j] += coef * u[s, w, j]
            if fresh:                # no term at all: zero
                for j in range(lo_b, hi_b):
                    y[s, p, j] = 0.0
            v = _constant_term(d, u, s, p, n_t - 1)
            for j in range(hi_b, n_t):
                y[s, p, j] = v

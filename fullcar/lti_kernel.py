"""Compiled loops of the linear solver (:mod:`fullcar.solver`), numba ``nogil`` so chunks run
on threads: each is one pass over memory where the numpy form needed several."""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def modal_recurrence(d, z):
    """z[:, m, k+1] = d[:, m] z[:, m, k] + w[:, m, k] in place, w[k] stored at z[..., k+1]:
    the decoupled modal recurrences of N systems (d (N, M) complex, z (N, M, 1 + steps))."""
    for s in range(z.shape[0]):
        for m in range(z.shape[1]):
            pole = d[s, m]
            acc = z[s, m, 0]
            for k in range(1, z.shape[2]):
                acc = pole * acc + z[s, m, k]
                z[s, m, k] = acc


@njit(cache=True, nogil=True)
def add_direct(y, d, u):
    """y += D u for N systems, y (N, P, T), D (N, P, 4), u (N, 4, T), skipping zero terms."""
    for s in range(y.shape[0]):
        for p in range(y.shape[1]):
            for w in range(u.shape[1]):
                coef = d[s, p, w]
                if coef != 0.0:
                    for j in range(y.shape[2]):
                        y[s, p, j] += coef * u[s, w, j]

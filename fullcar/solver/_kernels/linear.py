"""Compiled loops of the linear solver (:mod:`fullcar.solver.linear`), numba ``nogil`` so chunks run
on threads: each is one pass over memory where the numpy form needed several."""

from __future__ import annotations

import cmath
import math

import numpy as np
from numba import njit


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


@njit(cache=True, nogil=True)
def _expm1(z):
    """e^z − 1 for complex z without cancellation near 0: Re = expm1(x) cos y − 2 sin²(y/2),
    Im = e^x sin y (cos y − 1 = −2 sin²(y/2))."""
    x, y = z.real, z.imag
    s = math.sin(0.5 * y)
    return complex(math.expm1(x) * math.cos(y) - 2.0 * s * s, math.exp(x) * math.sin(y))


@njit(cache=True, nogil=True)
def modal_setup(lam, vec, vinv, b, b_rate, c, u0, h):
    """The modal form of N systems' exact first-order-hold step (:mod:`fullcar.solver.linear`).

    From A's eigenvalues ``lam`` (N, n), eigenvectors ``vec`` (N, n, n) and ``vinv`` = V⁻¹,
    with B, B_rate (N, n, m), C (N, p, n) and the first road sample ``u0`` (N, m), keep one of
    each complex-conjugate pair and every real mode (M of them; ordered by descending Im λ,
    stably) and return (weight (N, M): 2 for a pair, 1 for a real mode, 0 for a pad;
    V⁻¹'s kept rows (N, M, n); V's kept columns (N, n, M); P0, P1 (N, M, m) of
    z[k+1] = d z[k] + P0 u[k] + P1 u[k+1]; the poles d = e^{λh} (N, M), a real part floored
    at −700; C V · weight (N, p, M); the static state z0 = −Λ⁻¹ V⁻¹ B u0 (N, M), i.e.
    V⁻¹ x0 with A x0 + B u0 = 0)."""
    n_s, n = lam.shape
    m_in, p = b.shape[2], c.shape[1]
    n_keep = 0
    for s in range(n_s):
        count = 0
        for j in range(n):
            if lam[s, j].imag >= 0:
                count += 1
        n_keep = max(n_keep, count)
    weight = np.zeros((n_s, n_keep))
    vinv_k = np.empty((n_s, n_keep, n), np.complex128)
    vec_k = np.empty((n_s, n, n_keep), np.complex128)
    p0 = np.empty((n_s, n_keep, m_in), np.complex128)
    p1 = np.empty((n_s, n_keep, m_in), np.complex128)
    d = np.empty((n_s, n_keep), np.complex128)
    cv = np.empty((n_s, p, n_keep), np.complex128)
    z0 = np.empty((n_s, n_keep), np.complex128)
    for s in range(n_s):
        order = np.argsort(-lam[s].imag, kind="mergesort")
        for i in range(n_keep):
            j = order[i]
            lm = lam[s, j]
            weight[s, i] = 2.0 if lm.imag > 0 else (1.0 if lm.imag == 0 else 0.0)
            vinv_k[s, i] = vinv[s, j]
            vec_k[s, :, i] = vec[s, :, j]
            lh = lm * h
            em1 = _expm1(lh)
            g1 = em1 / lm
            g2 = (em1 - lh) / (lm * lh)
            acc0 = 0j
            for w in range(m_in):
                beta, beta_r = 0j, 0j
                for r in range(n):
                    beta += vinv[s, j, r] * b[s, r, w]
                    beta_r += vinv[s, j, r] * b_rate[s, r, w]
                p0[s, i, w] = (g1 - g2) * beta - g1 * beta_r / h
                p1[s, i, w] = g2 * beta + g1 * beta_r / h
                acc0 += beta * u0[s, w]
            z0[s, i] = -acc0 / lm
            d[s, i] = cmath.exp(complex(max(lh.real, -700.0), lh.imag))
            for q in range(p):
                acc = 0j
                for r in range(n):
                    acc += c[s, q, r] * vec[s, r, j]
                cv[s, q, i] = acc * weight[s, i]
    return weight, vinv_k, vec_k, p0, p1, d, cv, z0


@njit(cache=True, nogil=True)
def change_span(u):
    """(first, last) sample k where any road input changes between k and k+1, over every
    scenario and wheel of u (N, m, T); (−1, −1) where the road is level throughout. Each
    wheel's row is scanned from both ends (contiguous) only as far as the span known so far."""
    n_s, m_in, n_t = u.shape
    first, last = n_t, -1
    for s in range(n_s):
        for w in range(m_in):
            row = u[s, w]
            for k in range(min(first, n_t - 1)):
                if row[k + 1] != row[k]:
                    first = k
                    break
            for k in range(n_t - 2, max(last, first - 1), -1):
                if row[k + 1] != row[k]:
                    last = k
                    break
    if last < 0:
        return -1, -1
    return first, last


@njit(cache=True, nogil=True)
def modal_scan(d, p0, p1, cv, u, z0, k_first, k_last, y):
    """The modal recurrences over the samples k_first … k_last + 1 where the road changes, and
    the outputs up to there: y[:, :, k] = Re(C V z[k]) for k ≤ k_last + 1 (z = z0 at and
    before k_first). Returns z (N, M, 1 + steps), z[..., i] at sample k_first + i, and the
    fixed point of the final road height, z_fixed = (P0 + P1) u[T−1] / (1 − d) (N, M)."""
    n_s, n_keep = d.shape
    m_in, p = u.shape[1], cv.shape[1]
    steps = k_last - k_first + 1
    z = np.empty((n_s, n_keep, 1 + steps), np.complex128)
    z_fixed = np.empty((n_s, n_keep), np.complex128)
    n_t = u.shape[2]
    drive = np.empty(n_keep, np.complex128)
    for s in range(n_s):
        for i in range(n_keep):
            z[s, i, 0] = z0[s, i]
        for k in range(steps):
            kk = k_first + k
            drive[:] = 0j
            for j in range(m_in):
                a0, a1 = u[s, j, kk], u[s, j, kk + 1]
                if a0 != 0.0 or a1 != 0.0:   # a wheel off the feature adds nothing: skipped
                    for i in range(n_keep):
                        drive[i] += p0[s, i, j] * a0 + p1[s, i, j] * a1
            for i in range(n_keep):
                z[s, i, k + 1] = d[s, i] * z[s, i, k] + drive[i]
        for i in range(n_keep):
            pole = d[s, i]
            w = 0j
            for j in range(m_in):
                w += (p0[s, i, j] + p1[s, i, j]) * u[s, j, n_t - 1]
            z_fixed[s, i] = w / (1.0 - pole)
        for q in range(p):
            before = 0.0
            for i in range(n_keep):
                before += (cv[s, q, i] * z0[s, i]).real
            for k in range(k_first + 1):
                y[s, q, k] = before
            for k in range(1, steps + 1):
                acc_y = 0.0
                for i in range(n_keep):
                    acc_y += (cv[s, q, i] * z[s, i, k]).real
                y[s, q, k_first + k] = acc_y
    return z, z_fixed

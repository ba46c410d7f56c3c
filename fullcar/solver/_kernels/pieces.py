"""A contact state's matrices, built inside the compiled walk when a scenario first reaches it
(numba, ``nogil``): its system from the all-on-road system plus one difference per flipped
guard, and its exact one-step map at the sample rate.

* :func:`step_maps` — Φ = e^{A dt}, G1 = ∫₀^dt e^{Aσ} dσ, G2 = ∫₀^dt e^{Aσ} (dt − σ) dσ by the
  Taylor series with scaling and squaring (valid for a defective A, e.g. a body pivoting about
  the rear axle with both front wheels in the air).
* :func:`spectral_bound` — a bound on |λ| that sets the series' sub-steps, here and in
  :func:`fullcar.solver._kernels.instant.propagate`.
* :func:`add_piece` — build one (scenario, state) pair into the next free slot of the pool.

``parts`` holds, for every scenario of the chunk, the all-on-road system (index 0) and each
guard's difference from it (index 1 + j, zeros where guard j cannot switch), as eight arrays
(G + 1, N, …): A, B, B_rate, f, C, D, D_rate, e (:meth:`fullcar.solver.pieces.PieceTables.parts`).
Each guard's terms (a tyre's k_t, c_t and −F0; a stop's k_stop and preload) enter the equations
additively and apart from the others', so the sum is exactly the system of that state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..contact import ALL_ON_ROAD
from .instant import SERIES_RADIUS, SERIES_TERMS


@njit(cache=True, nogil=True)
def spectral_bound(a):
    """An upper bound (1/s) on |λ| for A = [[0, I], [−K̃, −C̃]] (n, n): ‖C̃‖∞ + √‖K̃‖∞, since an
    eigenvalue of the second-order system satisfies |λ|² ≤ ‖C̃‖ |λ| + ‖K̃‖."""
    n2 = a.shape[0] // 2
    k_norm, c_norm = 0.0, 0.0
    for r in range(n2, 2 * n2):
        k_row, c_row = 0.0, 0.0
        for c in range(n2):
            k_row += abs(a[r, c])
            c_row += abs(a[r, n2 + c])
        k_norm, c_norm = max(k_norm, k_row), max(c_norm, c_row)
    return c_norm + math.sqrt(k_norm)


@njit(cache=True, nogil=True)
def step_maps(a, dt):
    """Φ, G1, G2 (each (n, n)) of A (n, n) over dt (s).

    Horner on S2 = Σ A^k dt^{k+2}/(k+2)!, then G1 = dt I + A S2, Φ = I + A G1 (exact identities
    of the series), at dt/2^s with s chosen so the spectral bound times the sub-step is ≤ 0.5,
    and doubled back: Φ(2t) = Φ(t)², G1(2t) = G1(t) + Φ(t) G1(t), G2(2t) = G2(t) + t G1(t) +
    Φ(t) G2(t)."""
    n = a.shape[0]
    squarings = int(math.ceil(math.log2(max(spectral_bound(a) * dt / SERIES_RADIUS, 1.0))))
    t = dt / 2.0 ** squarings
    eye = np.eye(n)
    at = a * t
    fact = np.ones(SERIES_TERMS + 3)
    for k in range(1, SERIES_TERMS + 3):
        fact[k] = fact[k - 1] * k
    poly = eye / fact[SERIES_TERMS + 1]
    for k in range(SERIES_TERMS - 1, -1, -1):
        poly = eye / fact[k + 2] + at @ poly
    g2 = poly * (t * t)
    g1 = eye * t + a @ g2
    phi = eye + a @ g1
    for _ in range(squarings):
        g2 = g2 + t * g1 + phi @ g2
        g1 = g1 + phi @ g1
        phi = phi @ phi
        t *= 2.0
    return phi, g1, g2


@njit(cache=True, nogil=True)
def _system(parts, s, state):
    """A, B, B_rate, f, C, D, D_rate, e of contact ``state`` for chunk row s."""
    pa, pb, pbr, pf, pc, pd, pdr, pe = parts
    a, b, b_rate, f = pa[0, s].copy(), pb[0, s].copy(), pbr[0, s].copy(), pf[0, s].copy()
    c, d, d_rate, e = pc[0, s].copy(), pd[0, s].copy(), pdr[0, s].copy(), pe[0, s].copy()
    flipped = state ^ ALL_ON_ROAD
    for j in range(pa.shape[0] - 1):
        if (flipped >> j) & 1:
            a += pa[1 + j, s]
            b += pb[1 + j, s]
            b_rate += pbr[1 + j, s]
            f += pf[1 + j, s]
            c += pc[1 + j, s]
            d += pd[1 + j, s]
            d_rate += pdr[1 + j, s]
            e += pe[1 + j, s]
    return a, b, b_rate, f, c, d, d_rate, e


@njit(cache=True, nogil=True)
def add_piece(parts, pool, owner, pool_n, slots, count, s, state, h):
    """Build contact ``state`` of chunk row s into the pool's next slot and enter it in the
    row's slot table; returns the slot, or −1 where the pool or the table is full or the parts
    are not made yet (empty: a re-run may find every state it reaches built; the caller makes
    or grows them and resumes). ``owner[slot]`` = (s, state) tells the caller what was built."""
    slot = pool_n[0]
    if slot >= pool[0].shape[0] or count[s] >= slots.shape[1] or parts[0].shape[1] == 0:
        return -1
    a, b, b_rate, f, c, d, d_rate, e = _system(parts, s, state)
    phi, g1, g2 = step_maps(a, h)
    g1b = g1 @ b
    g2b = (g2 @ b) / h
    g1r = (g1 @ b_rate) / h
    pool[0][slot] = phi.T          # transposed: the walk's product runs column by column
    pool[1][slot] = g1b - g2b - g1r
    pool[2][slot] = g2b + g1r
    pool[3][slot] = g1 @ f
    pool[4][slot], pool[5][slot], pool[6][slot], pool[7][slot] = a, b, b_rate, f
    pool[8][slot], pool[9][slot], pool[10][slot], pool[11][slot] = c, d, d_rate, e
    pool[12][slot] = spectral_bound(a)
    owner[slot, 0], owner[slot, 1] = s, state
    slots[s, count[s], 0], slots[s, count[s], 1] = state, slot
    count[s] += 1
    pool_n[0] = slot + 1
    return slot


@njit(cache=True, nogil=True)
def system_of(parts, s, state):
    """The system of contact ``state`` for chunk row s as the builder sums it (A, B, B_rate,
    f, C, D, D_rate, e), for a check against :func:`fullcar.solver.contact.piece_system`."""
    return _system(parts, s, state)

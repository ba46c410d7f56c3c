"""A contact state's matrices, built inside the compiled walk when a scenario first reaches it
(numba, ``nogil``): its system from the all-on-road system plus one difference per flipped
guard, and its exact one-step map at the sample rate.

* :func:`step_maps` — Φ = e^{A dt}, G1 = ∫₀^dt e^{Aσ} dσ, G2 = ∫₀^dt e^{Aσ} (dt − σ) dσ by the
  Taylor series with scaling and squaring (valid for a defective A, e.g. a body pivoting about
  the rear axle with both front wheels in the air), as many terms as the sub-step needs
  (:func:`series_terms`), summed by Paterson–Stockmeyer (``_s2_series``).
* :func:`spectral_bound` — a bound on |λ| and on A's powers that sets the series' sub-steps
  and terms, here and in :func:`fullcar.solver._kernels.instant.propagate`.
* :func:`add_piece` — build one (scenario, state) pair into the next free slot of the pool.

``parts`` holds, for every scenario of the chunk, the all-on-road system (index 0) and each
guard row's difference from it (index 1 + j, zeros where its guard cannot switch), as eight
arrays (G + 1, N, …): A, B, B_rate, f, C, D, D_rate, e
(:meth:`fullcar.solver.pieces.PieceTables.parts`); ``bits`` (G,) the contact-state bit of each
row's guard (the rows are the guard kinds the chunk uses, not always all sixteen).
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
    """A bound ρ (1/s) on |λ| and on the powers of A (n, n) in the norm that sets the Taylor
    series' sub-steps and terms. For A = [[0, I], [−K̃, −C̃]] (the model's systems, blocks
    exactly so): ρ = ‖C̃‖∞ + √‖K̃‖∞, since an eigenvalue of the second-order system satisfies
    |λ|² ≤ ‖C̃‖ |λ| + ‖K̃‖, and with D = diag(√‖K̃‖∞ I, I), ‖D A D⁻¹‖∞ ≤ ρ, so
    ‖D Aᵏ D⁻¹‖∞ ≤ ρᵏ. For any other A (tests' systems): max(ρ, ‖D A D⁻¹‖∞), the second a
    bound on the powers whatever the blocks."""
    n2 = a.shape[0] // 2
    k_norm, c_norm = 0.0, 0.0
    for r in range(n2, 2 * n2):
        k_row, c_row = 0.0, 0.0
        for c in range(n2):
            k_row += abs(a[r, c])
            c_row += abs(a[r, n2 + c])
        k_norm, c_norm = max(k_norm, k_row), max(c_norm, c_row)
    omega = math.sqrt(k_norm)
    rho = c_norm + omega
    mechanical = a.shape[0] == 2 * n2
    for r in range(n2):
        for c in range(n2):
            mechanical = mechanical and a[r, c] == 0.0 and a[r, n2 + c] == (1.0 if r == c else 0.0)
    if mechanical:
        return rho
    d = omega if omega > 0.0 else 1.0     # D's position scale
    scaled = 0.0
    for r in range(a.shape[0]):
        row = 0.0
        for c in range(a.shape[1]):
            row += abs(a[r, c]) * (d if r < n2 else 1.0) / (d if c < n2 else 1.0)
        scaled = max(scaled, row)
    return max(rho, scaled)


@njit(cache=True, nogil=True)
def series_terms(theta):
    """The highest power K (2 ≤ K ≤ SERIES_TERMS) of A t in :func:`step_maps`' series of S2 at
    θ = ρ t ≤ 0.5 (ρ the :func:`spectral_bound`, t the sub-step): the smallest K with
    2.2 θ^{K+1} / (K+3)! ≤ 2⁻⁵⁶ — G2's first omitted term relative to t²/2, 2 θ^{K+1}/(K+3)!,
    times 1.1 for the rest of the tail (Φ's and G1's, θ^{K+3}/(K+3)! and θ^{K+2}/(K+2)!,
    are smaller). The norm is the one in which ρ bounds A: with D = diag(√‖K̃‖∞ I, I),
    ‖D A D⁻¹‖∞ ≤ ρ, so ‖D (A t)^k D⁻¹‖∞ ≤ θ^k. θ = 0.5 takes 13, θ = 0.31 (1 kHz) 12."""
    k = 2
    term = 2.2 * theta ** 3 / 120.0          # 2.2 θ^{K+1}/(K+3)! at K = 2
    while k < SERIES_TERMS and term > 2.0 ** -56:
        k += 1
        term *= theta / (k + 3)
    return k


PS_BLOCK = 4
"""Powers of A t per block of :func:`step_maps`' Paterson–Stockmeyer evaluation."""


@njit(cache=True, nogil=True, inline="always")
def _add_block(out, powers, coef, j0, top):
    """out += Σ_{l < PS_BLOCK, j0 + l ≤ top} coef[j0 + l] X^l, X^l = powers[l] (X⁰ = I)."""
    n = out.shape[0]
    for r in range(n):
        out[r, r] += coef[j0]
    for lv in range(1, PS_BLOCK):
        if j0 + lv > top:
            break
        cl = coef[j0 + lv]
        xl = powers[lv]
        for r in range(n):
            for c in range(n):
                out[r, c] += cl * xl[r, c]


@njit(cache=True, nogil=True)
def _s2_series(at, terms):
    """S2 / t² = Σ_{j ≤ K} X^j / (j + 2)! for X = A t (n, n), K = ``terms`` rounded up to a
    multiple of PS_BLOCK, by Paterson–Stockmeyer: the blocks B_i = Σ_{l<4} c_{4i+l} X^l from
    X², X³, X⁴, then Horner in X⁴ on the blocks — 3 + K/4 − 1 products (5 at K = 12) instead
    of Horner's K. The top block is c_K I alone, so its product with X⁴ is a scaling."""
    n = at.shape[0]
    blocks = -(-terms // PS_BLOCK)
    top = blocks * PS_BLOCK
    coef = np.empty(top + 1)
    fact = 2.0
    for j in range(top + 1):          # c_j = 1/(j + 2)!
        coef[j] = 1.0 / fact
        fact *= j + 3
    powers = np.empty((PS_BLOCK + 1, n, n))
    powers[1] = at
    powers[2] = at @ at
    powers[3] = powers[2] @ at
    powers[4] = powers[2] @ powers[2]
    x4 = powers[PS_BLOCK]
    poly = coef[top] * x4             # c_K X⁴ …
    _add_block(poly, powers, coef, top - PS_BLOCK, top)      # … + B_{r−1}
    for i in range(blocks - 2, -1, -1):
        poly = x4 @ poly
        _add_block(poly, powers, coef, i * PS_BLOCK, top)
    return poly


@njit(cache=True, nogil=True)
def step_maps(a, dt):
    """Φ, G1, G2 (each (n, n)) of A (n, n) over dt (s).

    S2 = Σ_{k≤K} A^k t^{k+2}/(k+2)! (``_s2_series``, K by :func:`series_terms` at
    θ = ρ t), then G1 = t I + A S2, Φ = I + A G1 (exact identities of the series), at the
    sub-step t = dt/2^s with s chosen so θ ≤ 0.5 (ρ the :func:`spectral_bound`), and doubled
    back: Φ(2t) = Φ(t)², G1(2t) = G1(t) + Φ(t) G1(t), G2(2t) = G2(t) + t G1(t) + Φ(t) G2(t)."""
    n = a.shape[0]
    rho = spectral_bound(a)
    squarings = int(math.ceil(math.log2(max(rho * dt / SERIES_RADIUS, 1.0))))
    t = dt / 2.0 ** squarings
    eye = np.eye(n)
    g2 = _s2_series(a * t, series_terms(rho * t)) * (t * t)
    g1 = eye * t + a @ g2
    phi = eye + a @ g1
    for _ in range(squarings):
        g2 = g2 + t * g1 + phi @ g2
        g1 = g1 + phi @ g1
        phi = phi @ phi
        t *= 2.0
    return phi, g1, g2


@njit(cache=True, nogil=True)
def _system(parts, bits, s, state):
    """A, B, B_rate, f, C, D, D_rate, e of contact ``state`` for chunk row s."""
    pa, pb, pbr, pf, pc, pd, pdr, pe = parts
    a, b, b_rate, f = pa[0, s].copy(), pb[0, s].copy(), pbr[0, s].copy(), pf[0, s].copy()
    c, d, d_rate, e = pc[0, s].copy(), pd[0, s].copy(), pdr[0, s].copy(), pe[0, s].copy()
    flipped = state ^ ALL_ON_ROAD
    for j in range(pa.shape[0] - 1):
        if flipped & bits[j]:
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
def add_piece(parts, bits, pool, owner, pool_n, slots, count, s, state, h):
    """Build contact ``state`` of chunk row s into the pool's next slot and enter it in the
    row's slot table; returns the slot, or −1 where the pool or the table is full or the parts
    are not made yet (empty: a re-run may find every state it reaches built; the caller makes
    or grows them and resumes). ``owner[slot]`` = (s, state) tells the caller what was built."""
    slot = pool_n[0]
    if slot >= pool[0].shape[0] or count[s] >= slots.shape[1] or parts[0].shape[1] == 0:
        return -1
    a, b, b_rate, f, c, d, d_rate, e = _system(parts, bits, s, state)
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
def system_of(parts, bits, s, state):
    """The system of contact ``state`` for chunk row s as the builder sums it (A, B, B_rate,
    f, C, D, D_rate, e), for a check against :func:`fullcar.solver.contact.piece_system`."""
    return _system(parts, bits, s, state)

"""Coasting: a contact state with every tyre down and no stop engaged, on the level road after
the road's last change, run in closed form on its own modes instead of sample by sample
(compiled, numba ``nogil``).

Why: with two-slope dampers the run rarely returns to the all-on-road state, whose closed form
(the walk's SCAN) and block bounds (:mod:`fullcar.solver._kernels.bounds`) end a symmetric run
early. A damper's guard is its velocity, which tends to zero: its margin to the switch vanishes,
so no bound on |deviation| can clear it, and the walk stepped each of the remaining samples
through the one-step map (measured: 9,400 of 10,000 samples per Table 3 scenario, in the state
with all four dampers on their rebound slope, ~75 % of the run's time).

On a level road the state's system is autonomous, x(t) = x_eq + Re Σ_m v_m z_m e^{λ_m t}, and
every guard and output row is g_eq + Re Σ_m a_m d_m^q (d_m = e^{λ_m h}, a_m = (row · v_m) z_m)
at q samples on. Over a block of L samples (q = 1 … L) a guard is bounded two ways, and the
tighter of the two is kept: each mode's term lies in an interval found from its ends alone
(d^q = ρ^q e^{iθq}, ρ^q between ρ^L and ρ, |Re(a e^{iθq}) − Re a| ≤ |a| min(|θ| q, 2)), which
keeps a decaying real mode's sign, so a velocity that tends to zero from one side is certified
to stay there — which a bound on |a| alone cannot do; and the chord between the block's ends
less its error, (L − 1)²/8 · Σ |a| |λh|² ρ, which keeps the cancellation between modes (two
slow real modes of opposite signs). Where every enabled guard stays on its side of the state,
no switch can happen inside the block (exactly, not to a sampled approximation), and its
output rows and tyre rows are written from the modes; where one might not, the walk steps
that block sample by sample as before, locating any switch in continuous time. Measured on
Table 3 with rebound 2.5× compression (bench_simulate (d)): the coast takes ~8,450 of the
10,000 samples of each scenario, and the walk's time per scenario fell from ~7 ms to ~1.8 ms.

``modal`` holds, per pool slot: flag (0 not built, 1 usable, −1 not usable: a (near-)defective
or singular system), d (M,), V (14, M), V⁻¹ (M, 14), x_eq (14,), the rows' [C; H] V (P, M) and
their values at x_eq, [C x_eq + D u + e; H x_eq + J u] (P,), with u the road's final height.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numba import njit

from .bounds import _load

COAST_BLOCK = 16     # samples in a coast's first block: ρ^16 ≥ 0.95 for the body's slow modes
MAX_BLOCK = 256      # the longest block: 0.26 s at 1 kHz
COND_LIMIT = 1e8     # eigenvector bases worse conditioned than this are stepped, not coasted
SLACK = 1e-12        # a bound's allowance for rounding, relative to the terms' sizes


@njit(cache=True, nogil=True)
def build_modes(pool, sl, gd, s, n_out, u_end, h, modal):
    """The modes of slot sl's system (sample step h) into ``modal`` (see the module doc);
    returns its flag."""
    flag, dpow, vec, vinv, xeq, rv, req = modal
    a, b, f = pool[4][sl], pool[5][sl], pool[7][sl]
    c, d, e = pool[8][sl], pool[9][sl], pool[11][sl]
    gh, gj = gd[0], gd[1]
    n = a.shape[0]
    n_g = rv.shape[1] - n_out
    lam, v = np.linalg.eig(a.astype(np.complex128))
    big = np.abs(lam).max()
    usable = np.abs(lam).min() > 1e-9 * big and lam.real.max() < 0
    # Distinct eigenvalues: independent eigenvectors, so V⁻¹ exists (a defective system, a
    # repeated eigenvalue, is stepped); then V's conditioning, ‖V‖∞ ‖V⁻¹‖∞.
    for m in range(n):
        for j in range(m):
            usable = usable and abs(lam[m] - lam[j]) > 1e-6 * big
    if not usable:
        flag[sl] = -1
        return -1
    vi = np.linalg.inv(v)
    if np.abs(v).sum(axis=1).max() * np.abs(vi).sum(axis=1).max() > COND_LIMIT:
        flag[sl] = -1
        return -1
    # x_eq: A x_eq + B u + f = 0, through the modes (x_eq = −V Λ⁻¹ V⁻¹ (B u + f)).
    rhs = f.copy()
    for r in range(n):
        for w in range(4):
            rhs[r] += b[r, w] * u_end[w]
    for r in range(n):
        acc = 0.0
        for m in range(n):
            proj = 0j
            for col in range(n):
                proj += vi[m, col] * rhs[col]
            acc += (v[r, m] * (-proj / lam[m])).real
        xeq[sl, r] = acc
    for m in range(n):
        dpow[sl, m] = cmath.exp(lam[m] * h)
        for r in range(n):
            vec[sl, r, m] = v[r, m]
            vinv[sl, m, r] = vi[m, r]
    for p in range(n_out + n_g):
        base = 0.0
        for col in range(n):
            coef = c[p, col] if p < n_out else gh[s, p - n_out, col]
            base += coef * xeq[sl, col]
        for w in range(4):
            base += (d[p, w] if p < n_out else gj[s, p - n_out, w]) * u_end[w]
        if p < n_out:
            base += e[p]
        req[sl, p] = base
        for m in range(n):
            acc = 0j
            for col in range(n):
                coef = c[p, col] if p < n_out else gh[s, p - n_out, col]
                acc += coef * v[col, m]
            rv[sl, p, m] = acc
    flag[sl] = 1
    return 1


@njit(cache=True, nogil=True)
def coast(y, n_out, u, fs, gd, modal, sl, s, state, x, k0):
    """Run slot sl's state from sample k0 (state x there) block by block while no enabled
    guard can leave the state's side (module doc), writing the output rows and the tyre
    rows; returns the sample reached (k0: none), with x overwritten by the state there, and
    the sample from which the tyre rows were left unwritten (the run's length: none).

    The tyre rows matter only to the tyre loads' minimum and their count below zero: where
    each tyre's load is bounded for good above both its smallest load so far and zero
    (``_tyres_settled``), they stop (as :func:`fullcar.solver._kernels.bounds.add_free_tail`
    does); where the coast then ends before the run does, they are written up to its end
    after all (``_rows_on``).

    A block starts at COAST_BLOCK samples and doubles after each certified one up to
    MAX_BLOCK (the far tail, where only the slow real modes are left, costs a few bounds per
    hundred samples); where a long block is not certified it is halved and tried again."""
    _, dpow, vec, vinv, xeq, rv, req = modal
    g0, enabled, tol, bit = gd[3], gd[4], gd[5], gd[6]
    n, n_t = x.size, u.shape[2]
    n_g = y.shape[1] - n_out
    z = _modes_of(vinv, xeq, sl, x)
    # d^q for q = 1 … MAX_BLOCK, mode-major (a row's samples run along contiguous powers)
    # (filled as far as the blocks reach: a coast that fails at once needs only COAST_BLOCK)
    pw_re, pw_im = np.empty((n, MAX_BLOCK)), np.empty((n, MAX_BLOCK))
    have = _powers(dpow, sl, pw_re, pw_im, 0, COAST_BLOCK)
    rho, theta, curv = np.empty(n), np.empty(n), np.empty(n)
    for m in range(n):
        rho[m] = abs(dpow[sl, m])
        theta[m] = abs(cmath.phase(dpow[sl, m]))
        curv[m] = (math.log(rho[m]) ** 2 + theta[m] ** 2) * rho[m]   # |λh|² max_q ρ^q
    rv_abs = np.empty((n_g, n))
    for g in range(n_g):
        for m in range(n):
            rv_abs[g, m] = abs(rv[sl, n_out + g, m])
    tyres = min(n_g, 4)
    rows = n_out + tyres            # outputs and tyre loads: what the run's results read
    acc = np.empty(MAX_BLOCK)
    z_abs, r_end = np.empty(n), np.empty(n)
    z_stop = np.empty(n, dtype=np.complex128)
    k_stop = -1                     # tyre rows left from k_stop + 1
    # each tyre's smallest load over samples 0 … k_low (scanned only as far as needed)
    low, k_low = np.full(4, np.inf), np.full(4, -1, dtype=np.int64)
    kb, block = k0, COAST_BLOCK
    while kb < n_t - 1:
        length = min(block, n_t - 1 - kb)
        have = _powers(dpow, sl, pw_re, pw_im, have, length)
        for m in range(n):
            z_abs[m] = math.sqrt(z[m].real * z[m].real + z[m].imag * z[m].imag)
            r_end[m] = rho[m] ** length
        if not _block_safe(n_out, g0, enabled, tol, bit, rv, rv_abs, req, sl, s, state, z,
                           z_abs, rho, r_end, theta, curv, pw_re, pw_im, length):
            if block > COAST_BLOCK:
                block //= 2
                continue
            break
        if k_stop < 0 and tyres > 0 and _tyres_settled(y, n_out, u, fs, gd, s, sl, rv_abs,
                                                       req, z_abs, rho, tyres, low, k_low,
                                                       kb):
            k_stop = kb
            z_stop[:] = z
        _write_rows(y, s, sl, rv, req, z, pw_re, pw_im, kb, length, 0,
                    n_out if k_stop >= 0 else rows, acc)
        for m in range(n):
            z[m] *= complex(pw_re[m, length - 1], pw_im[m, length - 1])
        kb += length
        block = min(2 * block, MAX_BLOCK)
    if k_stop >= 0 and kb < n_t - 1:     # the walk goes on from kb: the tyre rows up to kb
        _rows_on(y, s, sl, dpow, rv, req, z_stop, pw_re, pw_im, have, k_stop, kb, n_out,
                 rows, acc)
        k_stop = -1
    return _finish(vec, xeq, sl, z, x, kb, k0), (n_t if k_stop < 0 else k_stop + 1)


@njit(cache=True, nogil=True)
def _modes_of(vinv, xeq, sl, x):
    """The modal coordinates z = V⁻¹ (x − x_eq) (14,) complex of state x in slot sl."""
    n = x.size
    z = np.empty(n, dtype=np.complex128)
    for m in range(n):
        acc = 0j
        for r in range(n):
            acc += vinv[sl, m, r] * (x[r] - xeq[sl, r])
        z[m] = acc
    return z


@njit(cache=True, nogil=True)
def _tyres_settled(y, n_out, u, fs, gd, s, sl, rv_abs, req, z_abs, rho, tyres, low, k_low,
                   kb):
    """Whether every tyre's load from sample kb on, at least g0 + g_eq − Σ_m |a_m| ρ_m
    (|Re a d^q| ≤ |a| ρ), stays above zero and above its smallest load so far (samples
    0 … kb), with SLACK for rounding. That smallest load is scanned lazily: ``low[g]`` holds
    tyre g's minimum over samples 0 … ``k_low[g]``, and the scan stops at the first sample
    that already puts the minimum below the bound (a full scan could only lower it further,
    so the answer is the same), or at kb — so a tyre that left the road is settled after a
    scan to its first flight, not over the whole run, on every coast (measured: 27,000 load
    reads per Table 3 scenario with two-slope dampers before)."""
    gr, g0 = gd[2], gd[3]
    for g in range(tyres):
        bound = 0.0
        for m in range(z_abs.size):
            bound += rv_abs[g, m] * z_abs[m] * rho[m]
        future = g0[s, g] + req[sl, n_out + g] - bound
        if future <= 0:
            return False
        allow = SLACK * (bound + abs(future))
        j = k_low[g]
        while future <= low[g] + allow and j < kb:
            j += 1
            low[g] = min(low[g], _load(y, n_out, u, fs, gr, g0, s, g, j))
        k_low[g] = j
        if future <= low[g] + allow:
            return False
    return True


@njit(cache=True, nogil=True)
def _rows_on(y, s, sl, dpow, rv, req, z, pw_re, pw_im, have, k_from, k_to, p_from, p_to,
             acc):
    """Rows p_from … p_to − 1 at samples k_from + 1 … k_to from the modes z (at k_from,
    overwritten), in blocks of up to MAX_BLOCK samples."""
    kq = k_from
    while kq < k_to:
        length = min(MAX_BLOCK, k_to - kq)
        have = _powers(dpow, sl, pw_re, pw_im, have, length)
        _write_rows(y, s, sl, rv, req, z, pw_re, pw_im, kq, length, p_from, p_to, acc)
        for m in range(z.size):
            z[m] *= complex(pw_re[m, length - 1], pw_im[m, length - 1])
        kq += length


@njit(cache=True, nogil=True)
def _powers(dpow, sl, pw_re, pw_im, have, upto):
    """d^q for q = have + 1 … upto into columns have … upto − 1 of the tables (M, MAX_BLOCK);
    returns how far they are filled."""
    for m in range(dpow.shape[1]):
        for q in range(have, upto):
            power = dpow[sl, m] if q == 0 else \
                complex(pw_re[m, q - 1], pw_im[m, q - 1]) * dpow[sl, m]
            pw_re[m, q], pw_im[m, q] = power.real, power.imag
    return max(have, upto)


@njit(cache=True, nogil=True)
def _write_rows(y, s, sl, rv, req, z, pw_re, pw_im, kb, length, p_from, p_to, acc):
    """Rows p_from … p_to − 1 at samples kb + 1 … kb + length from the modes z (at kb):
    g_eq + Σ_m Re(a_m d_m^q), a_m = (row · v_m) z_m, summed mode by mode over the block's
    samples at once (``acc`` (≥ length,) scratch) — independent sums along contiguous powers,
    which the compiler vectorises, instead of one chain of M dependent additions per sample;
    each sample's sum is still taken in mode order (the same rounding)."""
    for p in range(p_from, p_to):
        base = req[sl, p]
        for q in range(length):
            acc[q] = base
        for m in range(z.size):
            cz = rv[sl, p, m] * z[m]
            a, b = cz.real, cz.imag
            for q in range(length):
                acc[q] += a * pw_re[m, q] - b * pw_im[m, q]
        for q in range(length):
            y[s, p, kb + 1 + q] = acc[q]


@njit(cache=True, nogil=True)
def _block_safe(n_out, g0, enabled, tol, bit, rv, rv_abs, req, sl, s, state, z, z_abs, rho,
                r_end, theta, curv, pw_re, pw_im, length):
    """Whether no enabled guard can leave the state's side at samples 1 … length on (z the
    modes now): each guard's value bounded below and above by the larger of two bounds —
    each mode's interval (module doc), and the chord between the block's ends less the
    chord's error, (length − 1)²/8 · max |g''| — the first keeps a mode's sign, the second
    the cancellation between modes (two slow real modes of opposite signs)."""
    n = z.size
    span = (length - 1) ** 2 / 8.0
    for g in range(rv_abs.shape[0]):
        if not enabled[s, g]:
            continue
        lo, hi, size, first, last, bend = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        for m in range(n):
            a = rv[sl, n_out + g, m] * z[m]
            mag = rv_abs[g, m] * z_abs[m]
            size += mag
            spread = mag * min(theta[m] * length, 2.0)
            c_lo, c_hi = max(a.real - spread, -mag), min(a.real + spread, mag)
            lo += c_lo * r_end[m] if c_lo >= 0 else c_lo * rho[m]
            hi += c_hi * rho[m] if c_hi >= 0 else c_hi * r_end[m]
            first += a.real * pw_re[m, 0] - a.imag * pw_im[m, 0]
            last += a.real * pw_re[m, length - 1] - a.imag * pw_im[m, length - 1]
            bend += mag * curv[m]
        lo = max(lo, min(first, last) - span * bend)
        hi = min(hi, max(first, last) + span * bend)
        base = g0[s, g] + req[sl, n_out + g]
        allow = SLACK * (size + abs(base))
        if state & bit[g]:
            if base + lo - allow < -tol[s, g]:
                return False
        elif base + hi + allow > tol[s, g]:
            return False
    return True


@njit(cache=True, nogil=True)
def _finish(vec, xeq, sl, z, x, kb, k0):
    """The state at sample kb from the modes (left as it is where the coast did not move)."""
    if kb > k0:
        for r in range(x.size):
            acc = xeq[sl, r]
            for m in range(z.size):
                acc += (vec[sl, r, m] * z[m]).real
            x[r] = acc
    return kb

"""Bounds that let the piecewise-linear solver skip work, compiled (numba, ``nogil``): where the
linear solution first leaves the all-on-road state and each guard's smallest margin from each
block of samples on; the free tail of a deviation that can no longer switch anything."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .instant import road_slope

SAFE_BLOCK = 64   # samples between checks that a deviation can no longer reach a guard
FIRST_DAMPER = 12   # guards 12–15 are the dampers' (fullcar.solver.contact.DAMPERS)
DAMPER_BITS = 1 << FIRST_DAMPER   # a guard row with a state bit (gd[6]) ≥ this: a damper's

@njit(cache=True, nogil=True)
def stays_safe(safe, cm_abs, i, s, block, n_out, n_g, zr, zi):
    """Whether the deviation z (at the sample before block ``block``) can no longer take any
    guard across: its free response on guard g is at most Σ_m |C_g v_m| |z_m| (every
    |e^{λh}| < 1), below the linear run's smallest margin to g from the block on."""
    for g in range(n_g):
        bound = 0.0
        for m in range(zr.size):
            bound += cm_abs[i, n_out + g, m] * math.sqrt(zr[m] * zr[m] + zi[m] * zi[m])
        if bound >= safe[s, g, block]:
            return False
    return True


@njit(cache=True, nogil=True)
def triggers(y, n_out, u, fs, gd, damped, safe, filled, tail_margin):
    """Each scenario's first sample whose linear solution leaves the all-on-road state (−1:
    never), and into ``safe`` (N, G, blocks) the smallest margin of each guard to its switch
    from each block of SAFE_BLOCK samples on (+inf for disabled guards). The margin of a tyre
    is its load plus tol (with the road-rate term of the worse side of each sample, damped
    tyres), of a stop its clearance plus tol. Rows are read below ``filled``; beyond, each
    guard's margin is at least ``tail_margin`` (N, G). A scenario with a damper's guard whose
    margin there is unknown (−inf, :func:`fill_guard_tail`) and no switch in the rows starts
    at the first unfilled sample: whether its linear solution switches there is not known."""
    gr, g0, enabled, tol, bit = gd[2], gd[3], gd[4], gd[5], gd[6]
    n, n_g = y.shape[0], y.shape[1] - n_out
    n_b = safe.shape[2]
    first = np.full(n, -1, dtype=np.int64)
    n_t = u.shape[2]
    for s in range(n):
        for g in range(n_g):
            running = np.inf
            for b in range(n_b - 1, -1, -1):
                low = np.inf
                if (b + 1) * SAFE_BLOCK > filled:
                    low = tail_margin[s, g]
                if enabled[s, g]:
                    for j in range(b * SAFE_BLOCK, min((b + 1) * SAFE_BLOCK, filled)):
                        val = y[s, n_out + g, j]
                        if g < 4:
                            if damped:
                                left, right = 0.0, 0.0
                                for w in range(4):
                                    left += gr[s, g, w] * road_slope(u, fs, s, w, j - 1)
                                    right += gr[s, g, w] * road_slope(u, fs, s, w, j)
                                val += min(left, right)
                            margin = val + g0[s, g] + tol[s, g]
                        else:
                            margin = tol[s, g] - g0[s, g] - val
                        if margin < low:
                            low = margin
                        if margin < 0 and (first[s] < 0 or j < first[s]):
                            first[s] = j
                running = min(running, low)
                safe[s, g, b] = running
        if first[s] < 0 and filled < n_t:   # a damper's guard unresolved past the rows
            for g in range(n_g):
                if bit[g] >= DAMPER_BITS and enabled[s, g] and tail_margin[s, g] < 0:
                    first[s] = filled
    return first


@njit(cache=True, nogil=True)
def pole_powers(d, length):
    """d_m^(q + 1) for q < length: real and imaginary parts, each (M, length)."""
    pr, pi = np.empty((d.size, length)), np.empty((d.size, length))
    for m in range(d.size):
        power = 1.0 + 0j
        for q in range(length):
            power *= d[m]
            pr[m, q], pi[m, q] = power.real, power.imag
    return pr, pi


@njit(cache=True, nogil=True, inline="always")
def rotate(re, im, pr, pi):
    """(re + i im) ← (re + i im)(pr + i pi), elementwise."""
    for m in range(re.size):
        re[m], im[m] = re[m] * pr[m] - im[m] * pi[m], re[m] * pi[m] + im[m] * pr[m]


@njit(cache=True, nogil=True, inline="always")
def free_block(cr, ci, zr, zi, lr, li, pw_r, pw_i, fixed, n_out, whole_out, whole_guards,
               rows, length, out):
    """A block of a deviation's free response on rows p < ``rows``: out[p, q] = Re Σ_m
    c_pm z_m d_m^(q + 1), q < length (z at the sample before the block, c = cr + i ci
    (P, M), the powers from :func:`pole_powers`); where a row holds no linear value
    (``whole_out`` for the output rows p < n_out, ``whole_guards`` for the guard rows), the
    row's whole value: fixed[p] + the same sum with the linear tail's l added to z. One
    product over the block per row, no chain from sample to sample: the block's samples
    are independent (vectorised)."""
    for p in range(rows):
        whole = whole_out if p < n_out else whole_guards
        base = fixed[p] if whole else 0.0
        for q in range(length):
            out[p, q] = base
        for m in range(zr.size):
            a = cr[p, m] * zr[m] - ci[p, m] * zi[m]
            b = cr[p, m] * zi[m] + ci[p, m] * zr[m]
            if whole:
                a += cr[p, m] * lr[m] - ci[p, m] * li[m]
                b += cr[p, m] * li[m] + ci[p, m] * lr[m]
            for q in range(length):
                out[p, q] += a * pw_r[m, q] - b * pw_i[m, q]


@njit(cache=True, nogil=True, inline="always")
def block_end(j, n_t, edges):
    """The end of the block that starts at sample j: the next multiple of SAFE_BLOCK, the
    run's end, or the first of ``edges`` (samples where a row's kind changes) after j."""
    end = min((j // SAFE_BLOCK + 1) * SAFE_BLOCK, n_t)
    for edge in edges:
        if j < edge < end:
            end = edge
    return end


@njit(cache=True, nogil=True)
def add_free_tail(y, n_out, u, fs, gd, scen, j_free, z, cm_re, cm_im, poles, safe, tail, valid):
    """Add the deviation's free response Re Σ_m (C v_m) z_m d_m^l, l = 1, 2, …, from sample
    j_free + 1 on, where no guard can be reached any more: to every output row to the end;
    to the guard rows only until it can no longer change a tyre's smallest load (the stored
    linear loads beyond are then each above that minimum too, so the statistics read from
    them stay exact; nothing else reads those rows). ``tail`` = (filled, fixed (N, P),
    start (N, M), k_last, out_from): guard rows at samples ≥ filled and output rows at
    samples ≥ out_from hold no linear values; there they are written whole, each row's
    fixed value + Re Σ_m c_m (start_m d_m^(j − k_last − 1) + the deviation) — for the output
    rows in the same pass as the deviation (one free response instead of two). Block by
    block (:func:`free_block`, :func:`block_end`), as the walk's closed form.
    ``valid`` (n,) gets the sample up to which each scenario's guard rows are final."""
    gr, g0, tol = gd[2], gd[3], gd[5]
    filled, fixed, start, k_last, out_from = tail
    n_t, n_p = u.shape[2], y.shape[1]
    n_g = n_p - n_out
    m_count = poles.shape[1]
    zr, zi = np.empty(m_count), np.empty(m_count)
    lr, li = np.empty(m_count), np.empty(m_count)
    free = np.empty((n_p, SAFE_BLOCK))
    edges = (k_last + 2, out_from, filled)
    for i in range(scen.size):
        s, j0 = scen[i], j_free[i]
        if j0 < 0 or j0 >= n_t - 1:
            continue
        low = np.full(4, np.inf)          # each tyre's smallest load up to the current sample
        for g in range(min(n_g, 4)):
            for j in range(j0 + 1):
                low[g] = min(low[g], _load(y, n_out, u, fs, gr, g0, s, g, j))
        for m in range(m_count):
            zr[m], zi[m] = z[i, m].real, z[i, m].imag
            lin = start[s, m] * poles[s, m] ** max(j0 - k_last - 1, 0)
            lr[m], li[m] = lin.real, lin.imag
        pw_r, pw_i = pole_powers(poles[s], SAFE_BLOCK)
        valid[i] = n_t
        j = j0 + 1
        while j < n_t:
            if j % SAFE_BLOCK == 0 and j >= k_last + 2 and _settled(
                    cm_re, cm_im, safe, tol, low, i, s, j // SAFE_BLOCK, n_out, n_g, zr, zi):
                valid[i] = max(j, filled)
                if j >= out_from:   # whole: the linear tail's modes join the deviation's
                    _add_outputs_blocked(y, n_out, s, j, cm_re[i], cm_im[i], poles[s],
                                         zr + lr, zi + li, fixed[s], True)
                else:
                    _add_outputs_blocked(y, n_out, s, j, cm_re[i], cm_im[i], poles[s],
                                         zr, zi, fixed[s], False)
                break
            end = block_end(j, n_t, edges)
            length = end - j
            free_block(cm_re[i], cm_im[i], zr, zi, lr, li, pw_r, pw_i, fixed[s], n_out,
                       j >= out_from, j >= filled, n_p, length, free)
            for q in range(length):
                for p in range(n_p):
                    if j + q >= (filled if p >= n_out else out_from):
                        y[s, p, j + q] = free[p, q]
                    else:
                        y[s, p, j + q] += free[p, q]
                for g in range(min(n_g, 4)):
                    low[g] = min(low[g], _load(y, n_out, u, fs, gr, g0, s, g, j + q))
            rotate(zr, zi, pw_r[:, length - 1], pw_i[:, length - 1])
            if j > k_last + 1:
                rotate(lr, li, pw_r[:, length - 1], pw_i[:, length - 1])
            j = end


@njit(cache=True, nogil=True, inline="always")
def _settled(cm_re, cm_im, safe, tol, low, i, s, block, n_out, n_g, zr, zi):
    """Whether the deviation z (at the sample before block ``block``) can no longer take any
    tyre's load below its smallest so far: the linear run's smallest margin from the block
    on, less tol and the free response's bound Σ_m |C_g v_m| |z_m|, is at least it."""
    for g in range(min(n_g, 4)):
        bound = 0.0
        for m in range(zr.size):
            bound += math.hypot(cm_re[i, n_out + g, m], cm_im[i, n_out + g, m]) \
                * math.hypot(zr[m], zi[m])
        if not safe[s, g, block] - tol[s, g] - bound >= low[g]:   # (NaN: not settled)
            return False
    return True


@njit(cache=True, nogil=True)
def _add_outputs_blocked(y, n_out, s, j0, cr, ci, poles, zr, zi, fixed, whole):
    """y[s, p, j] += Re Σ_m (cr + i ci)[p, m] z_m d_m^(j − j0 + 1) for the output rows, j ≥ j0
    (z at sample j0 − 1), or (``whole``) y[s, p, j] = fixed[p] + the same sum: blocks of
    SAFE_BLOCK samples, each the block's coefficients c z d^(bL) times the powers d^1 … d^L
    computed once (:func:`free_block`)."""
    n_t = y.shape[2]
    pr, pi = pole_powers(poles, SAFE_BLOCK)
    zr, zi = zr.copy(), zi.copy()
    no_tail = np.zeros(zr.size)     # (whole: z holds the tail's modes already)
    acc = np.empty((n_out, SAFE_BLOCK))
    start = j0
    while start < n_t:
        length = min(SAFE_BLOCK, n_t - start)
        free_block(cr, ci, zr, zi, no_tail, no_tail, pr, pi, fixed, n_out, whole, whole,
                   n_out, length, acc)
        for p in range(n_out):
            if whole:
                for q in range(length):
                    y[s, p, start + q] = acc[p, q]
            else:
                for q in range(length):
                    y[s, p, start + q] += acc[p, q]
        rotate(zr, zi, pr[:, SAFE_BLOCK - 1], pi[:, SAFE_BLOCK - 1])
        start += SAFE_BLOCK


@njit(cache=True, nogil=True, inline="always")
def _load(y, n_out, u, fs, gr, g0, s, g, j):
    """Tyre g's total load at sample j, as :func:`tyre_load_stats` reads it up to rounding (road
    rate by central differences, one-sided at the ends); ``gr``, ``g0`` the
    guards' R and g0. Inlined, on arrays taken out of ``gd`` once by the caller: it runs per
    sample and guard, and each call and each taking is an atomic reference count up and down
    per array (numba's NRT_incref/decref)."""
    n_t = u.shape[2]
    lo, hi = max(j - 1, 0), min(j + 1, n_t - 1)
    val = y[s, n_out + g, j] + g0[s, g]
    if hi > lo:
        for w in range(4):
            val += gr[s, g, w] * (u[s, w, hi] - u[s, w, lo]) * fs / (hi - lo)
    return val



@njit(cache=True, nogil=True)
def tyre_load_stats(y, n_out, u, h, gr, damped, g0, valid_until, low, pulled, rises):
    """Each tyre's smallest total load s = F0 + k_t (z_r − z_u) + c_t (ż_r − ż_u) (N) into
    ``low`` (N, 4), and for a linear tyre's statistics the samples where it is negative into
    ``pulled`` and the runs of them into ``rises`` (N, 4, int64), over samples
    j < ``valid_until`` (N,) of the tyre rows ``y[:, n_out:n_out + 4]`` ((N, P, T), without
    g0). Beyond valid_until no load is below the smallest before it, nor below zero unless
    one before it was (``PiecewiseRun._fill_guard_tail`` (fullcar.solver.piecewise),
    :func:`add_free_tail`), so these are the whole run's. ``damped``: add c_t ż_r, c_t =
    ``gr[:, g, g]`` (N·s/m), the road rate (u (N, 4, T) m, sample step ``h`` s) taken as
    np.gradient takes it, central inside and one-sided at the run's two ends, in the same
    operations, so the values are the outputs' to the last bit. A NaN load makes ``low``
    NaN, as a minimum taken by numpy would be."""
    n_t = u.shape[2]
    rated = damped and n_t > 1
    for s in range(y.shape[0]):
        for g in range(4):
            smallest, count, runs, before = np.inf, 0, 0, False
            ct = gr[s, g, g]
            for j in range(valid_until[s]):
                val = y[s, n_out + g, j] + g0[s, g]
                if rated:
                    if j == 0:
                        rate = (u[s, g, 1] - u[s, g, 0]) / h
                    elif j == n_t - 1:
                        rate = (u[s, g, j] - u[s, g, j - 1]) / h
                    else:
                        rate = (u[s, g, j + 1] - u[s, g, j - 1]) / (2.0 * h)
                    val += ct * rate
                if val < smallest or val != val:     # (once NaN, it stays: NaN < x is false)
                    smallest = val
                pulls = val < 0.0
                count += pulls
                runs += pulls and not before
                before = pulls
            low[s, g], pulled[s, g], rises[s, g] = smallest, count, runs


@njit(cache=True, nogil=True)
def fill_guard_tail(y, n_out, u, fs, gd, k_last, cg, start, poles, fixed, tail_margin):
    """Fill the guard rows after the road's last change (sample k_last) only as far as they
    can matter; returns how many tail samples were filled (the same for every scenario).

    There a guard is fixed + Re Σ_m c_m start_m d_m^l at sample k_last + 1 + l, within
    B(l) = Σ_m |c_m start_m| |d_m|^l of its final value, B falling with l. From the first l
    (on a grid of SAFE_BLOCK) where, for every tyre, B < fixed load − max(smallest load so
    far, 0), and for every engaged-able stop B < tol − fixed clearance, no guard of the
    linear solution switches and no tyre load falls below the minimum or below zero, so the
    rows stop there; ``tail_margin`` (N, G) gets each guard's margin beyond (from B there).
    A damper's guard, the velocity, tends to zero, where it switches: no l clears it, and
    waiting for it filled every tail sample of every guard (measured 0.9 ms per scenario of
    10 s). It is left out of the stopping rule, its margin beyond is −inf, and
    :func:`triggers` walks from the first unfilled sample a scenario whose filled rows never
    leave the all-on-road state (the walk computes its guards there whole).
    ``cg`` (N, G, M) complex: the guards' C v_m; ``fixed`` (N, G) their final values."""
    gr, g0, enabled, tol, bit = gd[2], gd[3], gd[4], gd[5], gd[6]
    n, n_g, m_count = y.shape[0], y.shape[1] - n_out, poles.shape[1]
    k_tail = k_last + 2
    n_tail = u.shape[2] - k_tail
    room = np.full((n, n_g), np.inf)
    size = np.empty((n, n_g, m_count))
    length = 0
    for s in range(n):
        for g in range(n_g):
            for m in range(m_count):
                size[s, g, m] = abs(cg[s, g, m] * start[s, m])
            if g < 4:
                low = np.inf
                for j in range(k_tail):
                    low = min(low, _load(y, n_out, u, fs, gr, g0, s, g, j))
                room[s, g] = fixed[s, g] + g0[s, g] - max(low, 0.0)
            elif enabled[s, g] and bit[g] < DAMPER_BITS:
                room[s, g] = tol[s, g] - fixed[s, g] - g0[s, g]
        first = n_tail                       # certified from l = first + 1 on
        for l0 in range(1, n_tail + 1, SAFE_BLOCK):
            if _tail_bound_below(size, poles, s, l0, room):
                first = l0 - 1
                break
        length = max(length, first)
    for s in range(n):                       # the rows, by rotation, up to the longest
        z = start[s].copy()
        for q in range(length):
            for m in range(m_count):
                z[m] *= poles[s, m]
            for g in range(n_g):
                acc = fixed[s, g]
                for m in range(m_count):
                    acc += (cg[s, g, m] * z[m]).real
                y[s, n_out + g, k_tail + q] = acc
        if length < n_tail:                  # margins past the filled stretch
            for g in range(n_g):
                bound = 0.0
                for m in range(m_count):
                    bound += size[s, g, m] * abs(poles[s, m]) ** (length + 1)
                if not enabled[s, g]:
                    tail_margin[s, g] = np.inf
                elif bit[g] >= DAMPER_BITS:
                    tail_margin[s, g] = -np.inf
                elif g < 4:
                    tail_margin[s, g] = fixed[s, g] + g0[s, g] + tol[s, g] - bound
                else:
                    tail_margin[s, g] = tol[s, g] - fixed[s, g] - g0[s, g] - bound
    return length


@njit(cache=True, nogil=True)
def _tail_bound_below(size, poles, s, l0, room):
    """Whether B(l0) = Σ_m size_m |d_m|^l0 is below ``room`` for every guard of s."""
    for g in range(size.shape[1]):
        bound = 0.0
        for m in range(size.shape[2]):
            bound += size[s, g, m] * abs(poles[s, m]) ** l0
        if bound >= room[s, g]:
            return False
    return True

"""The compiled core of the piecewise-linear solver (:mod:`fullcar.solver.piecewise`): one scenario
at a time, sample by sample, in the three kinds of stretch the module doc of
:mod:`fullcar.solver.piecewise` describes. Compiled with numba (``nogil``: chunks run on threads).

A contact state's matrices are built where a scenario first reaches it
(:func:`fullcar.solver._kernels.pieces.add_piece`), into the next free slot of a pool the
caller sized.
Each scenario's run is resumable: where the pool or its slot table is full it stops (status
``NEED``, the state in ``need``), the caller grows them and calls again. Run state per
scenario (index i of the triggered scenarios): sample ``k``, state vector ``x`` (14),
deviation's modal coordinates ``z`` (M), ``phase`` (SCAN, WINDOW, CROSS, FLIP, DONE),
contact ``state``, the switch time inside the step ``theta`` and the switches taken in it
``attempt``; ``need``, the sample ``j_free`` from which the free tail is added, a scratch
row, the sample from which a coast (:mod:`fullcar.solver._kernels.coast`) is tried next and
the sample from which a coast left the tyre rows unwritten (``valid``).

The chunk's data come as one tuple ``ctx``: y, n_out, u, fs, damped, the guards ``gd`` (their
rows the guard kinds the chunk uses, each row's state bit in ``gd[6]``), the
linear solution ``lin``, the projected modal coefficients C v_m (real and imaginary parts),
V⁻¹, the built states' matrices ``pool``, each scenario's slot table and its fill count, the
guards' block margins ``safe`` and |C v_m| (:mod:`fullcar.solver._kernels.bounds`), the linear
tail, then the systems' ``parts`` (:mod:`fullcar.solver._kernels.pieces`), each slot's ``owner``
(row, state), the pool's fill count ``pool_n`` (1,) and each slot's modes for coasting
``modal`` (:mod:`fullcar.solver._kernels.coast`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..contact import ALL_ON_ROAD
from .bounds import SAFE_BLOCK, block_end, free_block, pole_powers, rotate, stays_safe
from .coast import COAST_BLOCK, build_modes, coast
from .instant import (
    _add_product,
    guard_values,
    linear_state,
    locate,
    off_side,
    propagate,
    road_slope,
    set_state,
    slot_of,
    violated,
    write_output_rows,
    write_sample,
)
from .pieces import add_piece

SCAN, WINDOW, CROSS, FLIP, DONE = 0, 1, 2, 3, 4
OK, NEED, TOO_MANY_SWITCHES, CHATTER = 0, 1, 2, 3
MAX_SWITCHES_PER_STEP = 16
MAX_SWITCHES_PER_RUN = 10_000   # a guard against chattering, not a physical limit
COAST_DELAY = 64   # samples a state lasts before a coast is tried in it


@njit(cache=True, nogil=True, inline="always")
def _piece(ctx, s, state):
    """The slot of contact ``state`` for chunk row s, built now if it is not yet (−1: the
    pool or the row's slot table is full)."""
    slots, count = ctx[11], ctx[12]
    sl = slot_of(slots, count, s, state)
    if sl < 0:
        sl = add_piece(ctx[16], ctx[5][6], ctx[10], ctx[17], ctx[18], slots, count, s, state,
                       1.0 / ctx[3])
    return sl


@njit(cache=True, nogil=True)
def _enter_scan(run, lin, vinv, i, s):
    """On the road again: the deviation from the linear solution in modal coordinates."""
    k, x, z = run[0], run[1], run[2]
    xl = np.empty(x.shape[1])
    linear_state(lin, s, k[i], xl)
    for m in range(z.shape[1]):
        acc = 0j
        for r in range(x.shape[1]):
            acc += vinv[s, m, r] * (x[i, r] - xl[r])
        z[i, m] = acc
    run[3][i] = SCAN


@njit(cache=True, nogil=True)
def _scan(ctx, run, i, s):
    """All on the road: the linear rows plus the free response of the deviation, block by
    block (:func:`_scan_block`), until a guard leaves the all-on-road side (then the step
    into it is taken exactly), no guard can be reached again (certified at a block's start,
    :func:`fullcar.solver._kernels.bounds.stays_safe`), or the run ends.

    The deviation z and the linear tail's modal state l are carried at each block's base
    (the sample before it) and advanced by d^L over a block of L samples; inside a block,
    sample j's value of each row is Re Σ_m w_m d_m^(j − base), w = c z (+ c l + the row's
    fixed value where it holds no linear value), a product over the block's powers with no
    chain from sample to sample. Blocks end at the multiples of SAFE_BLOCK and where a
    row's kind changes (k_last + 2, out_from, filled), so that inside one the rows' kinds
    and the tail's rotation are the same at every sample."""
    y, n_out, u, gd, lin = ctx[0], ctx[1], ctx[2], ctx[5], ctx[6]
    safe, cm_abs = ctx[13], ctx[14]
    filled, start, k_last, out_from = ctx[15][0], ctx[15][2], ctx[15][3], ctx[15][4]
    k, x, z, phase = run[0], run[1], run[2], run[3]
    poles, vec = lin[2], lin[1]
    n_t, n_p, m_count = u.shape[2], y.shape[1], z.shape[1]
    n_g = n_p - n_out
    zr, zi = z[i].real.copy(), z[i].imag.copy()
    lr, li = np.empty(m_count), np.empty(m_count)
    for m in range(m_count):
        free_lin = start[s, m] * poles[s, m] ** max(k[i] - k_last - 1, 0)
        lr[m], li[m] = free_lin.real, free_lin.imag
    pw_r, pw_i = pole_powers(poles[s], SAFE_BLOCK)
    free = np.empty((n_p, SAFE_BLOCK))
    limits = _all_on_limits(gd, s, n_g)
    j = k[i] + 1
    while j < n_t:
        if j % SAFE_BLOCK == 0 and stays_safe(safe, cm_abs, i, s, j // SAFE_BLOCK, n_out,
                                               n_g, zr, zi):
            # No guard can be reached again: the rest of the deviation's free response is
            # added afterwards in one pass (fullcar.solver._kernels.bounds.add_free_tail).
            run[8][i] = j - 1
            break
        end = block_end(j, n_t, (k_last + 2, out_from, filled))
        taken = _scan_block(ctx, s, i, j, end, zr, zi, lr, li, pw_r, pw_i, free, limits)
        if taken > 0:      # the bases move to the block's last sample taken
            rotate(zr, zi, pw_r[:, taken - 1], pw_i[:, taken - 1])
            if j > k_last + 1:
                rotate(lr, li, pw_r[:, taken - 1], pw_i[:, taken - 1])
        j += taken
        if j < end:        # a guard left the all-on-road side at sample j
            break
    k[i] = j - 1
    for m in range(m_count):
        z[i, m] = complex(zr[m], zi[m])
    if j >= n_t or run[8][i] >= 0:
        phase[i] = DONE
        return
    linear_state(lin, s, k[i], x[i])      # the state there: linear plus the deviation
    for r in range(x.shape[1]):
        acc = 0.0
        for m in range(m_count):
            acc += (vec[s, r, m] * z[i, m]).real
        x[i, r] += acc
    phase[i] = WINDOW


@njit(cache=True, nogil=True, inline="always")
def _scan_block(ctx, s, i, j0, end, zr, zi, lr, li, pw_r, pw_i, free, limits):
    """Samples j0 … end − 1 of :func:`_scan` (z and l at sample j0 − 1): each row's value
    into ``free`` (rows, end − j0), then sample by sample the guards checked and the rows
    written, until a guard leaves the all-on-road side. Returns the samples taken (the hit
    sample's offset, or end − j0)."""
    y, n_out, u, fs, damped, gd, cm_re, cm_im = (ctx[0], ctx[1], ctx[2], ctx[3], ctx[4],
                                                  ctx[5], ctx[7], ctx[8])
    filled, fixed, out_from = ctx[15][0], ctx[15][1], ctx[15][4]
    n_p, length = free.shape[0], end - j0
    # (the rows' kinds are the same at every sample of the block: it ends where one changes)
    free_block(cm_re[i], cm_im[i], zr, zi, lr, li, pw_r, pw_i, fixed[s], n_out,
               j0 >= out_from, j0 >= filled, n_p, length, free)
    guards_whole, gr = j0 >= filled, gd[2]   # (taken out once: each taking is a refcount)
    for q in range(length):
        j = j0 + q
        if _guard_hit(y, n_out, u, fs, damped, gr, s, j, guards_whole, free, q, limits):
            return q
        for p in range(n_p):
            if j >= (filled if p >= n_out else out_from):
                y[s, p, j] = free[p, q]
            else:
                y[s, p, j] += free[p, q]
    return length


@njit(cache=True, nogil=True)
def _all_on_limits(gd, s, n_g):
    """Where each guard row (H x + J u, no g0) leaves the all-on-road side: a tyre below
    −tol − g0, a stop above tol − g0 (±inf for disabled guards)."""
    g0, enabled, tol = gd[3], gd[4], gd[5]
    low = np.full(n_g, -np.inf)
    high = np.full(n_g, np.inf)
    for g in range(n_g):
        if enabled[s, g]:
            if g < 4:
                low[g] = -tol[s, g] - g0[s, g]
            else:
                high[g] = tol[s, g] - g0[s, g]
    return low, high


@njit(cache=True, nogil=True, inline="always")
def _guard_hit(y, n_out, u, fs, damped, gr, s, j, whole, free, q, limits):
    """Whether sample j leaves the all-on-road state: each guard row's value is the stored
    linear one plus its increment ``free[row, q]`` (or, ``whole``, the increment alone),
    with a damped tyre's road-rate term on the worse side of the sample; ``limits`` =
    (low, high), :func:`_all_on_limits`."""
    low, high = limits
    for g in range(low.size):
        val = free[n_out + g, q] + (0.0 if whole else y[s, n_out + g, j])
        if damped and g < 4:
            left, right = val, val
            for w in range(4):
                left += gr[s, g, w] * road_slope(u, fs, s, w, j - 1)
                right += gr[s, g, w] * road_slope(u, fs, s, w, j)
            val = min(left, right)
        if val < low[g] or val > high[g]:
            return True
    return False


@njit(cache=True, nogil=True, inline="always")
def _after_step(ctx, run, i, s):
    """Back to the closed form where every tyre is down and no stop engaged."""
    if run[4][i] == 0b1111 and ctx[6][0][s]:
        _enter_scan(run, ctx[6], ctx[9], i, s)
    else:
        run[3][i] = WINDOW


@njit(cache=True, nogil=True, inline="always")
def _map_step(phs, qs, p0t, p1t, u, s, kk, xi, xn):
    """One step of the state's one-step map: xn = Φ x + P0 u[k] + P1 u[k+1] + q at k = kk
    (Φ kept as Φᵀ, P0 and P1 transposed, (4, 14): each product advances all rows)."""
    xn[:] = qs
    _add_product(phs, xi, xn)
    for w in range(4):
        u0, u1 = u[s, w, kk], u[s, w, kk + 1]
        for r in range(xn.size):
            xn[r] += p0t[w, r] * u0 + p1t[w, r] * u1


@njit(cache=True, nogil=True, inline="always")
def _guards_at_step_end(y, n_out, u, fs, damped, guard_arrays, ght, gjt, s, kk, st, xn, rows,
                        slope0, slope1):
    """The guard rows at the step's end (sample kk + 1), H x + J u, written into y now (a
    crossing's own pass rewrites them); returns whether a guard is off contact state st's
    side there with the road rate of the step just taken (left: a crossing inside it), and
    with the next step's (right: a damped tyre's load jumps at the sample, a flip). Each
    guard adds g0 and, for a damped tyre, the road rate on each side (only a tyre's guard
    has a road-rate term); ``guard_arrays`` = (R, g0, enabled, tol, bit), taken out of the
    guards' tuple once by the caller (each taking is an atomic reference count up and down);
    ``rows``, ``slope0``, ``slope1`` are scratch."""
    gr, g0, enabled, tol, bit = guard_arrays
    if damped:               # the hold's slopes either side of the step's end, once
        for w in range(4):
            slope0[w] = road_slope(u, fs, s, w, kk)
            slope1[w] = road_slope(u, fs, s, w, kk + 1)
    rows[:] = 0.0
    _add_product(ght, xn, rows)
    for w in range(4):
        u1 = u[s, w, kk + 1]
        for g in range(rows.size):
            rows[g] += gjt[w, g] * u1
    left_hit, right_hit = False, False
    for g in range(rows.size):
        # A disabled stop's or damper's row is read by nothing: skipped (a tyre's row gives
        # the tyre loads even where its guard is off, the linear tyre).
        if g >= 4 and not enabled[s, g]:
            continue
        row = rows[g]
        y[s, n_out + g, kk + 1] = row
        left = g0[s, g] + row
        right = left
        if damped and g < 4:
            for w in range(4):
                left += gr[s, g, w] * slope0[w]
                right += gr[s, g, w] * slope1[w]
        left_hit = left_hit or off_side(enabled, tol, bit, s, left, st, g)
        right_hit = right_hit or (damped and off_side(enabled, tol, bit, s, right, st, g))
    return left_hit, right_hit


@njit(cache=True, nogil=True)
def _window_steps(ctx, run, stats, i, s, sl):
    """Exact steps in the current contact state by its one-step map, while the state holds
    and the walk stays in it; a guard that changes sign inside a step hands over to
    :func:`_cross` (given the step's end state). The arrays are taken out of their tuples
    once for all the steps, not once per step: each taking is an atomic reference count up
    and down per array, measured ~9 % of a sweep's CPU (numba's NRT_incref/decref) when
    this ran one step per call. The guards' H and J and the map's P0 and P1 are copied
    transposed once per call, so that each step's products advance all rows together
    (``_add_product``) instead of one chain of dependent additions per row, each row's sum
    in the same order as before (the same rounding)."""
    y, n_out, u, fs, damped, gd = ctx[:6]
    pool = ctx[10]
    phi, p0, p1, q = pool[0], pool[1], pool[2], pool[3]
    oc, od, odr, oe = pool[8], pool[9], pool[10], pool[11]
    gh, gj = gd[0], gd[1]
    guard_arrays = (gd[2], gd[3], gd[4], gd[5], gd[6])
    k, x, state, phase = run[0], run[1], run[4], run[3]
    modal_lin = ctx[6][0]
    n_t = u.shape[2]
    xi, xn = x[i], run[9][i]     # the state; a scratch row (no allocation per step)
    phs, qs = phi[sl], q[sl]
    p0t, p1t = p0[sl].T.copy(), p1[sl].T.copy()          # (4, 14)
    ght, gjt = gh[s].T.copy(), gj[s].T.copy()            # (14, G), (4, G)
    rows = np.empty(gh.shape[1])
    # Every tyre down, no stop, a damper on its rebound slope: on the level road after the
    # road's last change, the state may coast (closed form, certified blocks) instead.
    st = state[i]
    coastable = (st & 0xFFF) == ALL_ON_ROAD and st != ALL_ON_ROAD
    out_from, next_try = ctx[15][4], run[10]
    # A state entered just now may well leave again soon (a damper's velocity overshooting
    # zero): its modes are built only once it has lasted COAST_DELAY samples.
    next_try[i] = max(next_try[i], k[i] + COAST_DELAY)
    slope0, slope1 = np.zeros(4), np.zeros(4)
    while True:
        if coastable and k[i] >= out_from and k[i] >= next_try[i]:
            if _coast(ctx, run, i, s, sl):
                return OK
        kk = k[i]
        _map_step(phs, qs, p0t, p1t, u, s, kk, xi, xn)
        left_hit, right_hit = _guards_at_step_end(y, n_out, u, fs, damped, guard_arrays, ght,
                                                  gjt, s, kk, st, xn, rows, slope0, slope1)
        if left_hit:
            phase[i] = CROSS
            run[5][i] = 0.0
            run[6][i] = 0
            return _cross(ctx, run, stats, i, s, sl, xn)
        xi[:] = xn
        k[i] = kk + 1
        write_output_rows(y, n_out, u, fs, oc, od, odr, oe, sl, s, k[i], xi)
        if right_hit:
            return _flip(ctx, run, stats, i, s)
        if st == 0b1111 and modal_lin[s]:      # _after_step, on the arrays taken out above
            _enter_scan(run, ctx[6], ctx[9], i, s)
            return OK
        if k[i] >= n_t - 1:
            return OK


@njit(cache=True, nogil=True)
def _coast(ctx, run, i, s, sl):
    """Coast scenario i in slot sl's state from its current sample as far as no guard can
    switch (:func:`fullcar.solver._kernels.coast.coast`; the slot's modes built the first
    time). True where that reached the run's end; else the walk steps on, and tries again a
    block later."""
    u, modal = ctx[2], ctx[19]
    n_t = u.shape[2]
    k, x = run[0], run[1]
    flag = modal[0][sl]
    if flag == 0:
        u_end = u[s, :, n_t - 1].copy()
        flag = build_modes(ctx[10], sl, ctx[5], s, ctx[1], u_end, 1.0 / ctx[3], modal)
    if flag > 0:
        k[i], valid = coast(ctx[0], ctx[1], u, ctx[3], ctx[5], modal, sl, s, run[4][i], x[i],
                            k[i])
        if k[i] >= n_t - 1:
            run[11][i] = valid
            run[3][i] = DONE
            return True
    run[10][i] = k[i] + COAST_BLOCK
    return False


@njit(cache=True, nogil=True)
def _cross(ctx, run, stats, i, s, sl, xe_first):
    """Carry scenario i through the step from sample k to k + 1 in which a guard changes
    sign: each crossing located in continuous time, the state switched there. Resumable:
    the state reached, θ and the switches taken so far live in ``run``."""
    y, n_out, u, fs, damped, gd = ctx[:6]
    pool = ctx[10]
    k, x, state, theta, attempt, need = run[0], run[1], run[4], run[5], run[6], run[7]
    h = 1.0 / fs
    kk = k[i]
    n, n_g = x.shape[1], gd[0].shape[1]
    u0, u1, rho = np.empty(4), np.empty(4), np.empty(4)
    for w in range(4):
        u0[w], u1[w] = u[s, w, kk], u[s, w, kk + 1]
        rho[w] = road_slope(u, fs, s, w, kk)
    xe = np.empty(n)
    ge = np.empty(n_g)
    u_c = np.empty(4)
    done = False
    while attempt[i] < MAX_SWITCHES_PER_STEP:
        for w in range(4):
            u_c[w] = u0[w] + rho[w] * theta[i]
        if attempt[i] == 0 and xe_first.size == n:
            xe[:] = xe_first
        else:
            propagate(pool, sl, x[i], u_c, rho, h - theta[i], xe)
        guard_values(gd, s, xe, u1, rho, ge)
        hit = False
        for g in range(n_g):
            hit = hit or violated(gd, s, ge[g], state[i], g)
        if not hit:
            done = True
            break
        th, flips = locate(gd, pool, sl, s, state[i], h, x[i], u_c, rho, theta[i], xe, ge,
                            u1)
        set_state(i, state[i] ^ flips, kk * h + th, state, stats)
        x[i] = xe                     # x(θ*), from locate
        theta[i] = th
        attempt[i] += 1
        sl = _piece(ctx, s, state[i])
        if sl < 0:
            need[i] = state[i]
            return NEED
    if not done:
        return TOO_MANY_SWITCHES
    x[i] = xe
    k[i] = kk + 1
    write_sample(y, n_out, u, fs, gd, pool, sl, s, k[i], x[i])
    if damped and k[i] < u.shape[2] - 1:
        return _flip(ctx, run, stats, i, s)
    _after_step(ctx, run, i, s)
    return OK


@njit(cache=True, nogil=True)
def _flip(ctx, run, stats, i, s):
    """A damped tyre's load jumps at a sample (the hold's slope changes there): switch the
    guards now on the wrong side at the sample itself, and write it in the new state."""
    y, n_out, u, fs, _, gd = ctx[:6]
    pool = ctx[10]
    k, x, state, need = run[0], run[1], run[4], run[7]
    kk = k[i]
    n_g, bit = gd[0].shape[1], gd[6]
    u_now, rate = np.empty(4), np.empty(4)
    for w in range(4):
        u_now[w] = u[s, w, kk]
        rate[w] = road_slope(u, fs, s, w, kk)
    g = np.empty(n_g)
    guard_values(gd, s, x[i], u_now, rate, g)
    flips = 0
    for gi in range(n_g):
        if violated(gd, s, g[gi], state[i], gi):
            flips |= bit[gi]
    if flips == 0:
        _after_step(ctx, run, i, s)
        return OK
    set_state(i, state[i] ^ flips, kk / fs, state, stats)
    run[3][i] = FLIP
    sl = _piece(ctx, s, state[i])
    if sl < 0:
        need[i] = state[i]
        return NEED
    write_sample(y, n_out, u, fs, gd, pool, sl, s, kk, x[i])
    _after_step(ctx, run, i, s)
    return OK


@njit(cache=True, nogil=True)
def _run_one(ctx, run, stats, i, s):
    """Advance scenario i (chunk row s) until its run ends or the pool is full."""
    k, phase, state, need = run[0], run[3], run[4], run[7]
    n_t = ctx[2].shape[2]
    while True:
        if stats[4][i] > MAX_SWITCHES_PER_RUN:
            return CHATTER
        ph = phase[i]
        if ph == DONE or (k[i] >= n_t - 1 and ph != FLIP):
            phase[i] = DONE
            return OK
        if ph == SCAN:
            _scan(ctx, run, i, s)
            continue
        sl = _piece(ctx, s, state[i])
        if sl < 0:
            need[i] = state[i]
            return NEED
        if ph == WINDOW:
            status = _window_steps(ctx, run, stats, i, s, sl)
        elif ph == CROSS:
            status = _cross(ctx, run, stats, i, s, sl, np.empty(0))
        else:   # FLIP: the sample's new state is built now; write it and go on
            write_sample(ctx[0], ctx[1], ctx[2], ctx[3], ctx[5], ctx[10], sl, s, k[i], run[1][i])
            _after_step(ctx, run, i, s)
            status = OK
        if status != OK:
            return status


@njit(cache=True, nogil=True)
def advance(todo, scen, ctx, run, stats, status):
    """Run the scenarios ``todo`` (indices of the triggered scenarios; chunk rows ``scen``)
    until each ends (status OK) or finds the pool full (NEED, the state in ``run[7]``)."""
    for t in range(todo.size):
        i = todo[t]
        status[i] = _run_one(ctx, run, stats, i, scen[i])

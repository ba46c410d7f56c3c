"""One instant or one sample step of the piecewise-linear solver, compiled (numba, ``nogil``):
guard values, the exact solution inside a step, a crossing's location, writing a sample, a
contact-state change. Used by :mod:`fullcar.solver._kernels.walk`, which walks the stretches.

Arrays come grouped in tuples: ``gd`` the guards (H (N, G, 14), J and R (N, G, 4), g0, enabled,
tol (N, G), and ``bit`` (G,) int64, the contact-state bit of each row's guard: a chunk carries
only the guard kinds its cars use, :func:`fullcar.solver.contact.kinds_in_use`, so row g is
guard g only where it carries all sixteen); ``pool`` the built contact states' matrices, one
slot each (Φ, P0, P1, q, A, B, B_rate, f, C, D, D_rate, e, spectral bound); ``lin`` the linear
solution (:meth:`fullcar.solver.linear.LinearTrajectory.kernel_view`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SERIES_TERMS = 16   # Taylor terms at most, at ρ dt ≤ 0.5 (ρ a bound on |λ|): 0.5¹⁶/16! ≈ 7e-19
SERIES_RADIUS = 0.5


@njit(cache=True, nogil=True)
def state_terms(theta):
    """The Taylor terms K (2 ≤ K ≤ SERIES_TERMS) :func:`propagate` takes over a sub-step with
    θ = ρ τ ≤ 0.5 (ρ the spectral bound, τ the sub-step): the smallest K whose first omitted
    term, θ^{K+1}/(K+1)! of the state's scale, times 1.1 for the rest of the tail, is
    ≤ 2⁻⁵⁶ (in the norm where ρ bounds A, :func:`fullcar.solver._kernels.pieces.series_terms`).
    θ = 0.5 takes 15, a full 1 kHz step (θ ≈ 0.31) 13, half of it 11."""
    k = 2
    term = 1.1 * theta ** 3 / 6.0            # 1.1 θ^{K+1}/(K+1)! at K = 2
    while k < SERIES_TERMS and term > 2.0 ** -56:
        k += 1
        term *= theta / (k + 1)
    return k

@njit(cache=True, nogil=True, inline="always")
def slot_of(slots, count, s, state):
    for j in range(count[s]):
        if slots[s, j, 0] == state:
            return slots[s, j, 1]
    return -1


@njit(cache=True, nogil=True)
def linear_state(lin, s, k, out):
    """The linear solution's state at sample k: the scan buffer's modal state inside the
    stretch where the road changes, rest before, fixed point plus free decay after."""
    (modal, vec, poles, z0, zbuf, k_first, k_last, z_fixed, start, xhist, hidx) = lin
    if not modal[s]:
        for r in range(out.size):
            out[r] = xhist[hidx[s], r, k]
        return
    m_count = poles.shape[1]
    zk = np.empty(m_count, dtype=np.complex128)
    for m in range(m_count):
        if zbuf.shape[2] == 0 or k <= k_first:
            zk[m] = z0[s, m]
        elif k <= k_last + 1:
            zk[m] = zbuf[s, m, k - k_first]
        else:
            zk[m] = z_fixed[s, m] + poles[s, m] ** (k - k_last - 1) * start[s, m]
    for r in range(out.size):
        acc = 0.0
        for m in range(m_count):
            acc += (vec[s, r, m] * zk[m]).real
        out[r] = acc


@njit(cache=True, nogil=True, inline="always")
def road_slope(u, fs, s, w, seg):
    """Road slope of hold segment seg (clipped to the run), wheel w."""
    n_t = u.shape[2]
    if n_t < 2:
        return 0.0
    seg = min(max(seg, 0), n_t - 2)
    return (u[s, w, seg + 1] - u[s, w, seg]) * fs


@njit(cache=True, nogil=True, inline="always")
def guard_values(gd, s, x, u_now, rate, out):
    """g = H x + J u + R u̇ + g0 at one instant: x (14), u_now (4), rate (4) → out (G)."""
    gh, gj, gr, g0 = gd[0], gd[1], gd[2], gd[3]
    for g in range(out.size):
        acc = g0[s, g]
        for c in range(x.size):
            acc += gh[s, g, c] * x[c]
        for w in range(4):
            acc += gj[s, g, w] * u_now[w] + gr[s, g, w] * rate[w]
        out[g] = acc


@njit(cache=True, nogil=True, inline="always")
def violated(gd, s, g_val, state, gi):
    """Guard row gi has left its state's side: set and below −tol, or clear and above tol."""
    return off_side(gd[4], gd[5], gd[6], s, g_val, state, gi)


@njit(cache=True, nogil=True, inline="always")
def off_side(enabled, tol, bit, s, g_val, state, gi):
    """:func:`violated` on the guards' ``enabled``, ``tol`` (N, G) and ``bit`` (G,): for loops
    that run per sample, where taking them out of ``gd`` each time is an atomic reference
    count up and down per array (numba's NRT_incref/decref)."""
    if not enabled[s, gi]:
        return False
    if state & bit[gi]:
        return g_val < -tol[s, gi]
    return g_val > tol[s, gi]


@njit(cache=True, nogil=True)
def derivative(pool, sl, x, u_now, rho, out):
    """ẋ = A x + B u + B_rate ρ + f of piece sl."""
    a, b, br, f = pool[4], pool[5], pool[6], pool[7]
    for r in range(x.size):
        acc = f[sl, r]
        for c in range(x.size):
            acc += a[sl, r, c] * x[c]
        for w in range(4):
            acc += b[sl, r, w] * u_now[w] + br[sl, r, w] * rho[w]
        out[r] = acc


@njit(cache=True, nogil=True, inline="always")
def _add_product(at, v, out):
    """out[r] += Σ_c A[r, c] v[c], c in order, given at = Aᵀ (n, n) C-contiguous: each row's
    sum is formed in the order of a row-by-row dot product (the same rounding), but the rows'
    sums advance together — independent chains along a contiguous column, which the compiler
    vectorises — instead of one chain of n dependent additions per row."""
    for c in range(v.size):
        vc = v[c]
        for r in range(out.size):
            out[r] += at[c, r] * vc


@njit(cache=True, nogil=True)
def propagate(pool, sl, x, u0, rho, dt, out):
    """Exact solution of ẋ = A x + B (u0 + ρ t) + B_rate ρ + f at t = dt: its Taylor series
    over sub-steps with (spectral bound) × sub-step ≤ 0.5 (the bound of
    :func:`fullcar.solver._kernels.pieces.spectral_bound`), as many terms as that needs
    (:func:`state_terms`); valid for defective A. The
    products with A run on its transpose (:func:`_add_product`): measured 8.2 → 3.7 µs per call
    for a 14-state system at one sub-step, the walk's main cost at each switch."""
    a, b, br, f, bound = pool[4], pool[5], pool[6], pool[7], pool[12]
    n = x.size
    subs = int(math.ceil(max(bound[sl] * dt / SERIES_RADIUS, 1.0)))
    tau = dt / subs
    terms = state_terms(bound[sl] * tau)
    at = a[sl].T.copy()
    cur = x.copy()
    uu = u0.copy()
    term = np.empty(n)
    nxt = np.empty(n)
    total = np.empty(n)
    for _ in range(subs):
        # ẋ = f + A x + (B u + B_rate ρ), as derivative() sums it
        term[:] = f[sl]
        _add_product(at, cur, term)
        for w in range(4):
            for r in range(n):
                term[r] += b[sl, r, w] * uu[w] + br[sl, r, w] * rho[w]
        for r in range(n):
            term[r] *= tau
            total[r] = cur[r] + term[r]
        nxt[:] = 0.0                 # τ² x⁽²⁾/2 = (A τx⁽¹⁾ + B ρ τ) τ/2
        _add_product(at, term, nxt)
        for w in range(4):
            for r in range(n):
                nxt[r] += b[sl, r, w] * rho[w] * tau
        for r in range(n):
            term[r] = nxt[r] * (tau / 2)
            total[r] += term[r]
        for kk in range(3, terms + 1):
            nxt[:] = 0.0
            _add_product(at, term, nxt)
            for r in range(n):
                term[r] = nxt[r] * (tau / kk)
                total[r] += term[r]
        cur[:] = total
        for w in range(4):
            uu[w] += rho[w] * tau
    out[:] = cur


@njit(cache=True, nogil=True)
def hermite_root(g0, g1, s0, s1, dt):
    """A zero in (0, dt] of the cubic Hermite interpolant with ends g0, g1 (straddling zero)
    and slopes s0, s1: from the chord's root, Newton on the cubic kept inside the bracket."""
    c0, c1 = g0, dt * s0
    c2 = 3 * (g1 - g0) - dt * (2 * s0 + s1)
    c3 = 2 * (g0 - g1) + dt * (s0 + s1)
    tau = min(max(g0 / (1.0 if g0 == g1 else g0 - g1), 0.0), 1.0)
    for _ in range(5):
        p = ((c3 * tau + c2) * tau + c1) * tau + c0
        dp = (3 * c3 * tau + 2 * c2) * tau + c1
        step = p / dp if dp != 0 else 0.0
        tau = min(max(tau - step, 0.0), 1.0)
    return tau * dt


@njit(cache=True, nogil=True, inline="always")
def write_outputs(y, n_out, u, fs, pool, sl, s, k, x):
    """Outputs at sample k: the current piece's C x + D u + D_rate u̇ + e, u̇ by central
    differences as the linear path's outputs."""
    write_output_rows(y, n_out, u, fs, pool[8], pool[9], pool[10], pool[11], sl, s, k, x)


@njit(cache=True, nogil=True, inline="always")
def write_output_rows(y, n_out, u, fs, c, d, dr, e, sl, s, k, x):
    """:func:`write_outputs` on the pool's C, D, D_rate, e themselves (a per-sample loop's
    form: no arrays taken out of ``pool`` per sample, see :func:`off_side`)."""
    n_t = u.shape[2]
    lo, hi = max(k - 1, 0), min(k + 1, n_t - 1)
    for p in range(n_out):
        acc = e[sl, p]
        for col in range(x.size):
            acc += c[sl, p, col] * x[col]
        for w in range(4):
            acc += d[sl, p, w] * u[s, w, k]
            if hi > lo:
                acc += dr[sl, p, w] * (u[s, w, hi] - u[s, w, lo]) * fs / (hi - lo)
        y[s, p, k] = acc


@njit(cache=True, nogil=True, inline="always")
def write_sample(y, n_out, u, fs, gd, pool, sl, s, k, x):
    """Outputs (:func:`write_outputs`) and guard rows (H x + J u) at sample k."""
    write_outputs(y, n_out, u, fs, pool, sl, s, k, x)
    gh, gj = gd[0], gd[1]
    for g in range(y.shape[1] - n_out):
        acc = 0.0
        for col in range(x.size):
            acc += gh[s, g, col] * x[col]
        for w in range(4):
            acc += gj[s, g, w] * u[s, w, k]
        y[s, n_out + g, k] = acc


@njit(cache=True, nogil=True)
def set_state(i, new, t, state, stats):
    """Change scenario i's contact state at time t (s), recording lift-offs, landings and
    stop hits."""
    airborne, lift_offs, stop_hits, t_off, switches = stats
    old = state[i]
    for w in range(4):
        was, now = (old >> w) & 1, (new >> w) & 1
        if was and not now:
            lift_offs[i, w] += 1
            t_off[i, w] = t
        elif now and not was:
            airborne[i, w] += t - t_off[i, w]
        bump_hit = not ((old >> (4 + w)) & 1) and ((new >> (4 + w)) & 1)
        rebound_hit = not ((old >> (8 + w)) & 1) and ((new >> (8 + w)) & 1)
        if bump_hit or rebound_hit:
            stop_hits[i, w] += 1
    if new != old:
        switches[i] += 1
    state[i] = new


@njit(cache=True, nogil=True)
def locate(gd, pool, sl, s, state, h, x0, u0, rho, theta0, x1, g1, u1):
    """Earliest guard crossing in (θ0, h]: Hermite cubic on the guards' end values and
    slopes, then Newton on the exact solution until within 1e3 tol. Returns (θ*, flips),
    x(θ*) in x1 (overwritten); ``flips`` holds the state bits of the guards that switch."""
    gh, gj, tol, bit = gd[0], gd[1], gd[5], gd[6]
    n_g = g1.size
    dt = h - theta0
    g0 = np.empty(n_g)
    guard_values(gd, s, x0, u0, rho, g0)
    xd0 = np.empty(x0.size)
    xd1 = np.empty(x0.size)
    derivative(pool, sl, x0, u0, rho, xd0)
    derivative(pool, sl, x1, u1, rho, xd1)
    roots = np.full(n_g, np.inf)
    jr = np.empty(n_g)
    for g in range(n_g):
        acc = 0.0
        for w in range(4):
            acc += gj[s, g, w] * rho[w]
        jr[g] = acc
        if not violated(gd, s, g1[g], state, g):
            continue
        sl0, sl1 = jr[g], jr[g]
        for col in range(x0.size):
            sl0 += gh[s, g, col] * xd0[col]
            sl1 += gh[s, g, col] * xd1[col]
        roots[g] = theta0 + hermite_root(g0[g], g1[g], sl0, sl1, dt)
    jsw = int(np.argmin(roots))
    th = roots[jsw]
    flips = 0
    for g in range(n_g):
        if roots[g] <= th + 1e-9 * h:   # guards crossing together switch together
            flips |= bit[g]
    x_star = x1
    propagate(pool, sl, x0, u0, rho, th - theta0, x_star)
    u_star = np.empty(4)
    g_star = np.empty(n_g)
    xd = np.empty(x0.size)
    for _ in range(2):
        for w in range(4):
            u_star[w] = u0[w] + rho[w] * (th - theta0)
        guard_values(gd, s, x_star, u_star, rho, g_star)
        derivative(pool, sl, x_star, u_star, rho, xd)
        slope = jr[jsw]
        for col in range(x0.size):
            slope += gh[s, jsw, col] * xd[col]
        # Accept the crossing once the guard is within 1e-6 F0 (1e-9 m) of zero: about 1e-9 s
        # at the guards' slopes here, far inside any output's resolution.
        if abs(g_star[jsw]) <= 1e3 * tol[s, jsw] or slope == 0:
            break
        th = min(max(th - g_star[jsw] / slope, theta0), h)
        propagate(pool, sl, x0, u0, rho, th - theta0, x_star)
    return th, flips


@njit(cache=True, nogil=True)
def linear_states(lin, scen, k, out):
    """:func:`linear_state` for each pair (scen[i], k[i]) into out (n, 14)."""
    for i in range(scen.size):
        linear_state(lin, scen[i], k[i], out[i])

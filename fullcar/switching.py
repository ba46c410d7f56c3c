"""The piecewise-linear solver: a tyre that leaves the road, suspension stops, exact switches.

Between switches each contact state (:mod:`fullcar.contact`) is a linear system driven by the
road, held first-order between samples as in :mod:`fullcar.solver`. The run is built from the
linear solution in three kinds of stretch:

1. *All tyres down, no stop engaged* (the seed's system): the true state is the linear
   solution plus the free response of the deviation δ = x − x_lin left by the last excursion,
   x(t_k + ih) = x_lin[k + i] + Re Σ_m v_m e^{λ_m i h} (V⁻¹ δ)_m — exact, in closed form, and
   evaluated in long blocks for all scenarios at once. A scenario that never leaves this state
   is the linear solution itself.
2. *Any other contact state*: the exact one-step map of that state's system,
   x[k+1] = Φ x[k] + P0 u[k] + P1 u[k+1] + q (:func:`fullcar.stepping.step_matrices`: the
   exponential's Taylor series with scaling and squaring, so a defective system, e.g. a body
   pivoting about the rear axle with both front wheels in the air, is no special case),
   applied to blocks of samples by a prefix doubling: log2(L) batched products per block.
3. *A switch*: where a guard changes sign inside a sample step, its crossing time is found on
   the cubic Hermite interpolant of the guard (values and slopes at both ends, exact), refined
   by Newton steps on the exact solution until the guard is within 1e-6 of its scale; the
   state is carried to that instant and on to the step's end by the exact solution of
   ẋ = A x + B (u + ρθ) + B_rate ρ + f (:func:`fullcar.stepping.propagate`; the road inside a
   step is linear, slope ρ). Guards that cross at the same instant (a symmetric car's front
   tyres) switch together; a damped tyre's load can also jump at a sample, where the hold's
   slope changes, and switches there.

Switches are located in continuous time, not at sample boundaries, so the result converges to
the piecewise-linear model's solution, not to a sampled approximation of it.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from .contact import ALL_ON_ROAD, Guards
from .errors import InputError
from .solver import LinearTrajectory
from .stepping import WINDOW_BLOCK, PieceTables, hermite_root, propagate
from .vehicle import Vehicle

SCAN_BLOCK = 512    # samples per block of the closed-form free response
MAX_SWITCHES_PER_STEP = 16
MAX_EXCURSIONS = 10_000  # per scenario: a guard against chattering, not a physical limit


def _violations(g: np.ndarray, bits: np.ndarray, enabled: np.ndarray, tol: np.ndarray
                ) -> np.ndarray:
    """Where a guard has left its state's side: set and below −tol, or clear and above tol."""
    return enabled & np.where(bits, g < -tol, g > tol)



class PiecewiseRun:
    """One chunk's piecewise-linear run, built on the linear solution (see the module doc).

    ``y`` (N, P, T) holds the linear run's outputs: the first ``n_out`` rows are the requested
    signals (rows ``c_base`` of the all-on-road system), the last ``guards.count`` rows the
    guards' H x + J u (no g0, no road-rate term). ``y`` is corrected in place by :meth:`run`.
    """

    def __init__(self, y: np.ndarray, n_out: int, names: list[str], c_base: np.ndarray,
                 guards: Guards, trajectory: LinearTrajectory | None, u: np.ndarray, fs: float,
                 vehicles: list[Vehicle], kt: np.ndarray) -> None:
        self.y, self.n_out, self.u, self.fs, self.h = y, n_out, u, fs, 1.0 / fs
        self.n_t = u.shape[2]
        # None only where no guard is enabled: then run() finds nothing to correct and the
        # trajectory is never read.
        self.g, self.traj = guards, cast(LinearTrajectory, trajectory)
        self.n_g = guards.h.shape[1]
        self.c_all = np.concatenate([c_base, guards.h], axis=1)        # (N, P, 14)
        self.pieces = PieceTables(vehicles, kt, names, fs)
        self.rho = np.diff(u, axis=2) * fs if self.n_t > 1 else np.zeros((*u.shape[:2], 1))
        self.damped = bool(np.any(guards.r))
        static = np.stack([v.static_wheel_loads() for v in vehicles])
        self.tol = np.concatenate([1e-9 * static, np.full((len(vehicles), 8), 1e-12)],
                                  axis=1)[:, :self.n_g]
        n = len(vehicles)
        self.airborne = np.zeros((n, 4))
        self.lift_offs = np.zeros((n, 4), dtype=int)
        self.stop_hits = np.zeros((n, 4), dtype=int)
        self.t_off = np.zeros((n, 4))

    def tyre_loads(self) -> np.ndarray:
        """Total tyre loads s = F0 + k_t (z_r − z_u) + c_t (ż_r − ż_u), (N, 4, T) in N, at
        the samples (road rate by central differences, as the outputs)."""
        load = self.y[:, -self.n_g:][:, :4] + self.g.g0[:, :4, None]
        if self.damped and self.n_t > 1:
            ct = np.einsum("nii->ni", self.g.r[:, :4])
            load += ct[:, :, None] * np.gradient(self.u, self.h, axis=2)
        return load

    def _central_rate(self, s: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Road rate (n, 4, L) at samples k (n, L) by central differences (one-sided at the
        ends), as :func:`numpy.gradient` gives the linear path's outputs."""
        if self.n_t < 2:
            return np.zeros((s.size, 4, *k.shape[1:]))
        lo, hi = np.maximum(k - 1, 0), np.minimum(k + 1, self.n_t - 1)
        du = (self.u[s[:, None], :, hi] - self.u[s[:, None], :, lo]).swapaxes(1, 2)
        return du / ((hi - lo)[:, None, :] * self.h)

    # -- guards ----------------------------------------------------------------------
    def _rate(self, s: np.ndarray, k: np.ndarray, side: str) -> np.ndarray:
        """Road slope of the hold segment left or right of samples k: (n, 4) or (n, 4, L)."""
        j = np.clip(k - 1 if side == "left" else k, 0, self.rho.shape[2] - 1)
        if k.ndim == 1:
            return self.rho[s, :, j]
        return self.rho[s[:, None], :, j].swapaxes(1, 2)

    def _stored_guards(self, s: np.ndarray, lo: int, hi: int, extra=None) -> np.ndarray:
        """Guard values (n, G, hi − lo) at samples lo … hi − 1 from the stored rows of y (plus
        ``extra`` (n, G, L), a free response); the road-rate term once per side when the
        tyres are damped (the hold's slope changes at every sample, so both are checked)."""
        g = self.y[s, -self.n_g:, lo:hi] + self.g.g0[s][:, :, None]
        if extra is not None:
            g += extra
        if not self.damped:
            return g[None]
        left = self.rho[s, :, max(lo - 1, 0):hi - 1]
        if lo == 0:
            left = np.concatenate([self.rho[s, :, :1], left], axis=2)
        right = self.rho[s, :, lo:min(hi, self.rho.shape[2])]
        if right.shape[2] < hi - lo:
            right = np.concatenate([right, left[:, :, -1:]], axis=2)
        r = self.g.r[s]
        return np.stack([g + r @ left, g + r @ right])

    def _guards_at(self, s: np.ndarray, x: np.ndarray, u: np.ndarray, rate: np.ndarray
                   ) -> np.ndarray:
        """Guard values (n, G) at states x (n, 14), road u (n, 4), road slope (n, 4)."""
        return (np.einsum("ngk,nk->ng", self.g.h[s], x) + np.einsum("ngk,nk->ng", self.g.j[s], u)
                + np.einsum("ngk,nk->ng", self.g.r[s], rate) + self.g.g0[s])

    def _bits(self, state: np.ndarray) -> np.ndarray:
        return (np.asarray(state)[..., None] >> np.arange(self.n_g)) & 1 == 1

    def _base_violations(self, s: np.ndarray, g: np.ndarray) -> np.ndarray:
        """(n, L) where guards (sides, n, G, L) leave the all-on-road state: a tyre load below
        zero or an enabled stop reached, on either side of a sample."""
        tol = self.tol[s][:, :, None]
        en = self.g.enabled[s][:, :, None]
        v = (g[:, :, :4] < -tol[:, :4]) & en[:, :4]
        out = v.any(axis=2)
        if self.n_g > 4:
            out |= ((g[:, :, 4:] > tol[:, 4:]) & en[:, 4:]).any(axis=2)
        return out.any(axis=0)

    def initial_triggers(self) -> tuple[np.ndarray, np.ndarray]:
        """Scenarios whose linear solution leaves the all-on-road state, and the sample
        before the first step where it does."""
        n = self.y.shape[0]
        rows = self.y[:, self.y.shape[1] - self.n_g:]                   # a view
        # Tyre loads below zero: rows < −(g0 + tol), with the road-rate term's worst side.
        slack = np.zeros((n, 4, 1))
        if self.damped:   # the hold's slope left and right of each sample; the lower counts
            ct = np.einsum("nii->ni", self.g.r[:, :4])
            left = np.concatenate([self.rho[:, :, :1], self.rho], axis=2)
            right = np.concatenate([self.rho, self.rho[:, :, -1:]], axis=2)
            slack = ct[:, :, None] * np.minimum(left, right)
        limit = -(self.g.g0[:, :4] + self.tol[:, :4])[:, :, None]
        viol = ((rows[:, :4] + slack < limit) & self.g.enabled[:, :4, None]).any(axis=1)
        if self.n_g > 4:
            stop = rows[:, 4:] + self.g.g0[:, 4:, None] > self.tol[:, 4:, None]
            viol |= (stop & self.g.enabled[:, 4:, None]).any(axis=1)
        first = np.where(viol.any(axis=1), np.argmax(viol, axis=1), -1)
        hit = first >= 0
        return np.flatnonzero(hit), np.maximum(first[hit] - 1, 0)

    # -- the run ---------------------------------------------------------------------
    def run(self) -> None:
        """Correct ``y`` for every scenario that leaves the all-on-road state."""
        scen, k = self.initial_triggers()
        if scen.size == 0:
            return
        self.s = scen
        self.k = k.copy()
        self.x = self.traj.state(scen, k)
        self.state = np.full(scen.size, ALL_ON_ROAD)
        self.phase = np.ones(scen.size, dtype=int)          # 0 scan, 1 off the linear state
        self.z = np.zeros((scen.size, self.traj.poles.shape[1]), dtype=complex)
        self.cur = self.pieces.get(scen, self.state)
        modal = self.traj.modal[scen]
        # The free response's ingredients: projected modal coefficients and d^1 … d^L.
        self.c_modal = self.c_all[scen] @ self.traj.vectors[scen]          # (n, P, M)
        log_d = np.log(self.traj.poles[scen])
        self.inner = np.exp(log_d[:, :, None] * np.arange(1, SCAN_BLOCK + 1))
        iterations = 0
        for block_start in range(0, self.n_t - 1, SCAN_BLOCK):
            block_end = min(block_start + SCAN_BLOCK, self.n_t - 1)
            # Every scenario reaches block_end before the next block starts, so the closed
            # form reads contiguous slices of the stored rows.
            while True:
                behind = self.k < block_end
                scan = np.flatnonzero(behind & (self.phase == 0))
                window = np.flatnonzero(behind & (self.phase == 1))
                if scan.size == 0 and window.size == 0:
                    break
                iterations += 1
                if iterations > MAX_EXCURSIONS:
                    raise InputError(
                        f"simulate: more than {MAX_EXCURSIONS:,} contact changes in one run: "
                        "the wheels or stops chatter; raise fs or soften the stops")
                if scan.size:
                    self._scan_to(scan, block_end)
                if window.size:
                    self._window_block(window)
                    back = window[(self.state[window] == ALL_ON_ROAD) & modal[window]]
                    if back.size:   # on the road again after at least one step
                        self._enter_scan(back)
        t_end = (self.n_t - 1) * self.h
        off = ~self._bits(self.state)[:, :4]
        self.airborne[self.s] += np.where(off, t_end - self.t_off[self.s], 0.0)

    def _enter_scan(self, i: np.ndarray) -> None:
        s = self.s[i]
        delta = self.x[i] - self.traj.state(s, self.k[i])
        self.z[i] = np.einsum("nms,ns->nm", self.traj.inverse[s], delta)
        self.phase[i] = 0

    def _scan_to(self, i: np.ndarray, end: int) -> None:
        """All on the road: the linear solution plus the free response of the deviation, from
        each scenario's sample k to ``end``, stopping before the first sample that leaves
        the state (the step into it is then taken exactly).

        The free response in modal form, Re Σ_m (C v_m z_m) d_m^j for j = 1 … L: one real
        product of the projected coefficients with the powers d^j (computed once per run)."""
        s, k0 = self.s[i], self.k[i]
        span = end - k0                                                  # (n,) ≥ 1
        length = int(span.max())
        coef = self.c_modal[i] * self.z[i][:, None, :]                   # (n, P, M)
        inner = self.inner[i][:, :, :length]                             # (n, M, L)
        free = coef.real @ inner.real - coef.imag @ inner.imag           # (n, P, L)
        stored = np.zeros((i.size, self.n_g, length))
        for r in range(i.size):
            stored[r, :, :span[r]] = self.y[s[r], -self.n_g:, k0[r] + 1:end + 1]
        g = stored + free[:, -self.n_g:] + self.g.g0[s][:, :, None]
        if self.damped:
            sides = []
            for side in ("left", "right"):
                kk = np.minimum(k0[:, None] + 1 + np.arange(length), self.n_t - 1)
                sides.append(g + self.g.r[s] @ self._rate(s, kk, side))
            g = np.stack(sides)
        else:
            g = g[None]
        inside = np.arange(length)[None, :] < span[:, None]
        viol = self._base_violations(s, g) & inside
        hit = viol.any(axis=1)
        taken = np.where(hit, np.argmax(viol, axis=1), span)            # samples accepted
        for r in range(i.size):
            if taken[r]:
                self.y[s[r], :, k0[r] + 1:k0[r] + 1 + taken[r]] += free[r, :, :taken[r]]
        self.z[i] *= self.inner_at(i, taken)
        self.k[i] = k0 + taken
        if hit.any():
            trig = i[hit]
            self.x[trig] = self.traj.state(s[hit], self.k[trig]) + np.einsum(
                "nsm,nm->ns", self.traj.vectors[s[hit]], self.z[trig]).real
            self.phase[trig] = 1

    def inner_at(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """d^j (n, M) for scenarios i, j ≥ 0 steps."""
        out = np.ones(self.z[i].shape, dtype=complex)
        pos = j > 0
        out[pos] = self.inner[i[pos], :, j[pos] - 1]
        return out

    # -- off the linear state: exact one-step maps in blocks ----------------------------
    def _write(self, i: np.ndarray, k: np.ndarray, x: np.ndarray,
               mask: np.ndarray | None = None) -> None:
        """Outputs and guard rows of scenarios i at samples k (n, L) from states x (n, 14, L)
        in their current contact states; only where ``mask`` (n, L)."""
        if k.ndim == 1:
            k, x = k[:, None], x[:, :, None]
            mask = None if mask is None else mask[:, None]
        s = self.s[i]
        u = self.u[s[:, None], :, k].swapaxes(1, 2)                     # (n, 4, L)
        out = self.cur["c"][i] @ x + self.cur["d"][i] @ u + self.cur["e"][i][:, :, None]
        if self.damped:
            out += self.cur["d_rate"][i] @ self._central_rate(s, k)
        grows = self.g.h[s] @ x + self.g.j[s] @ u
        block = np.concatenate([out, grows], axis=1).swapaxes(1, 2)    # (n, L, P)
        if mask is None:
            mask = np.ones(k.shape, dtype=bool)
        rows = np.broadcast_to(s[:, None], k.shape)[mask]
        self.y[rows, :, k[mask]] = block[mask]

    def _window_block(self, i: np.ndarray) -> None:
        """Up to WINDOW_BLOCK exact steps in each scenario's current contact state, stopping
        at the first step whose end leaves the state; that step is then switched exactly."""
        s, k0 = self.s[i], self.k[i]
        length = WINDOW_BLOCK
        jj = np.arange(length)
        ks = np.minimum(k0[:, None] + jj, self.n_t - 1)
        ke = np.minimum(ks + 1, self.n_t - 1)
        u_s = self.u[s[:, None], :, ks].swapaxes(1, 2)
        u_e = self.u[s[:, None], :, ke].swapaxes(1, 2)
        cur = {key: self.cur[key][i] for key in ("phi", "p0", "p1", "q", "pow")}
        w = cur["p0"] @ u_s + cur["p1"] @ u_e + cur["q"][:, :, None]
        w[:, :, 0] += np.einsum("nij,nj->ni", cur["phi"], self.x[i])
        shift = 1
        for level in range(cur["pow"].shape[1]):    # prefix doubling: X_j = Φ X_{j−1} + w_j
            w[:, :, shift:] += cur["pow"][:, level] @ w[:, :, :-shift]
            shift *= 2
        states = w                                                     # at samples ke
        bits = self._bits(self.state[i])[:, :, None]
        en, tol = self.g.enabled[s][:, :, None], self.tol[s][:, :, None]
        base = self.g.h[s] @ states + self.g.j[s] @ u_e + self.g.g0[s][:, :, None]
        valid = k0[:, None] + jj + 1 <= self.n_t - 1
        first = {}
        for side in ("left", "right") if self.damped else ("left",):
            g = base + self.g.r[s] @ self._rate(s, ke, side) if self.damped else base
            v = _violations(g, bits, en, tol).any(axis=1) & valid
            first[side] = np.where(v.any(axis=1), np.argmax(v, axis=1), length)
        if not self.damped:   # undamped guards are continuous: no jumps at samples
            first["right"] = np.full(i.size, length)
        cross = (first["left"] <= first["right"]) & (first["left"] < length)
        jump = (first["right"] < first["left"])
        n_ok = np.where(cross, first["left"], np.where(jump, first["right"] + 1,
                                                       valid.sum(axis=1)))
        self._write(i, ke, states, jj[None, :] < n_ok[:, None])
        last = np.maximum(n_ok - 1, 0)
        moved = n_ok > 0
        self.x[i[moved]] = states[np.flatnonzero(moved), :, last[moved]]
        self.k[i] = k0 + n_ok
        if cross.any():
            c = np.flatnonzero(cross)
            self._cross(i[c], states[c, :, first["left"][c]])
        if jump.any():
            self._flip_at_sample(i[jump])

    def _set_state(self, i: np.ndarray, state: np.ndarray, t: np.ndarray) -> None:
        """Change contact states at times t (s); record lift-offs, landings and stop hits."""
        old = self._bits(self.state[i])
        new = self._bits(state)
        s = self.s[i]
        off = old[:, :4] & ~new[:, :4]
        on = ~old[:, :4] & new[:, :4]
        self.lift_offs[s] += off
        self.t_off[s] = np.where(off, t[:, None], self.t_off[s])
        self.airborne[s] += np.where(on, t[:, None] - self.t_off[s], 0.0)
        if self.n_g > 4:
            hit = ~old[:, 4:] & new[:, 4:]
            self.stop_hits[s] += hit[:, :4] | hit[:, 4:8]
        changed = state != self.state[i]
        self.state[i] = state
        if changed.any():
            ic = i[changed]
            fresh = self.pieces.get(self.s[ic], self.state[ic])
            for key, value in fresh.items():
                self.cur[key][ic] = value

    def _flip_at_sample(self, i: np.ndarray) -> None:
        """A guard that jumps at a sample (the road rate changes there, damped tyres): switch
        the states of the guards now on the wrong side, at the sample itself."""
        s, k = self.s[i], self.k[i]
        g = self._guards_at(s, self.x[i], self.u[s, :, k], self._rate(s, k, "right"))
        bits = self._bits(self.state[i])
        v = _violations(g, bits, self.g.enabled[s], self.tol[s])
        flip = (v.astype(np.int64) << np.arange(self.n_g)).sum(axis=1)
        self._set_state(i, self.state[i] ^ flip, k * self.h)
        self._write(i, k, self.x[i])

    def _cross(self, i: np.ndarray, x_end_first: np.ndarray | None = None) -> None:
        """Carry scenarios i through the step from sample k to k + 1 in which a guard changes
        sign: each crossing located in continuous time, the state switched there.
        ``x_end_first``: the step's end state without a switch, if already known."""
        s, k0 = self.s[i], self.k[i]
        u0, u1 = self.u[s, :, k0], self.u[s, :, k0 + 1]
        rho = self.rho[s, :, k0]
        theta = np.zeros(i.size)
        x_cur = self.x[i].copy()
        x_end = x_cur.copy()
        todo = np.ones(i.size, dtype=bool)
        for attempt in range(MAX_SWITCHES_PER_STEP):
            a = np.flatnonzero(todo)
            if a.size == 0:
                break
            cur = {key: self.cur[key][i[a]] for key in ("a", "b", "b_rate", "f")}
            u_c = u0[a] + rho[a] * theta[a, None]
            dt = self.h - theta[a]
            if attempt == 0 and x_end_first is not None:
                xe = x_end_first
            else:
                xe = propagate(cur["a"], cur["b"], cur["b_rate"], cur["f"], x_cur[a], u_c,
                               rho[a], dt)
            ge = self._guards_at(s[a], xe, u1[a], rho[a])
            viol = _violations(ge, self._bits(self.state[i[a]]), self.g.enabled[s[a]],
                               self.tol[s[a]])
            ok = ~viol.any(axis=1)
            x_end[a[ok]] = xe[ok]
            todo[a[ok]] = False
            b = np.flatnonzero(~ok)
            if b.size == 0:
                break
            ab = a[b]
            sub = {key: value[b] for key, value in cur.items()}
            th, x_star, flips = self._locate(i[ab], sub, x_cur[ab], u_c[b], rho[ab], theta[ab],
                                           xe[b], ge[b], viol[b], u1[ab])
            t_switch = k0[ab] * self.h + th
            self._set_state(i[ab], self.state[i[ab]] ^ flips, t_switch)
            x_cur[ab] = x_star
            theta[ab] = th
        else:
            raise InputError(
                f"simulate: the contact state changed more than {MAX_SWITCHES_PER_STEP} times "
                f"within one sample step (1/{self.fs:g} s) near t = {k0[0] * self.h:.3f} s: "
                "the wheels or stops chatter faster than the rate resolves; raise fs, soften "
                "the stops (k_stop_f, k_stop_r) or lower the bump")
        self.x[i] = x_end
        self.k[i] = k0 + 1
        self._write(i, self.k[i], x_end)
        inside = self.k[i] < self.n_t - 1
        if self.damped and inside.any():
            self._flip_at_sample(i[inside])

    def _locate(self, i, sys, x0, u0, rho, theta0, x1, g1, viol, u1):
        """Earliest guard crossing in (θ0, h] of each row: Hermite cubic on the guards' end
        values and slopes, then one Newton step on the exact solution. Returns (θ*, x(θ*))."""
        s = self.s[i]
        dt = self.h - theta0
        g0 = self._guards_at(s, x0, u0, rho)
        xd0 = (np.einsum("nij,nj->ni", sys["a"], x0) + np.einsum("nij,nj->ni", sys["b"], u0)
               + np.einsum("nij,nj->ni", sys["b_rate"], rho) + sys["f"])
        xd1 = (np.einsum("nij,nj->ni", sys["a"], x1) + np.einsum("nij,nj->ni", sys["b"], u1)
               + np.einsum("nij,nj->ni", sys["b_rate"], rho) + sys["f"])
        hj = self.g.h[s]
        jr = np.einsum("ngk,nk->ng", self.g.j[s], rho)
        sl0 = np.einsum("ngk,nk->ng", hj, xd0) + jr
        sl1 = np.einsum("ngk,nk->ng", hj, xd1) + jr
        roots = theta0[:, None] + hermite_root(g0, g1, sl0, sl1, dt[:, None])
        roots = np.where(viol, roots, np.inf)
        jsw = np.argmin(roots, axis=1)
        rows = np.arange(i.size)
        th = roots[rows, jsw]
        # Guards crossing together (a symmetric car's two front tyres) switch together.
        together = roots <= th[:, None] + 1e-9 * self.h
        flips = (together.astype(np.int64) << np.arange(self.n_g)).sum(axis=1)
        x_star = propagate(sys["a"], sys["b"], sys["b_rate"], sys["f"], x0, u0, rho,
                           th - theta0)
        for _ in range(2):   # Newton on the exact solution
            u_star = u0 + rho * (th - theta0)[:, None]
            g_star = self._guards_at(s, x_star, u_star, rho)[rows, jsw]
            xd = (np.einsum("nij,nj->ni", sys["a"], x_star)
                  + np.einsum("nij,nj->ni", sys["b"], u_star)
                  + np.einsum("nij,nj->ni", sys["b_rate"], rho) + sys["f"])
            slope = np.einsum("nk,nk->n", hj[rows, jsw], xd) + jr[rows, jsw]
            # Accept the crossing once the guard is within 1e-6 F0 (1e-9 m) of zero: about
            # 1e-9 s at the guards' slopes here, far inside any output's resolution.
            fix = (np.abs(g_star) > 1e3 * self.tol[s][rows, jsw]) & (np.abs(slope) > 0)
            if not fix.any():
                break
            step = np.where(fix, g_star / np.where(slope == 0, 1.0, slope), 0.0)
            th = np.clip(th - step, theta0, self.h)
            x_star = propagate(sys["a"], sys["b"], sys["b_rate"], sys["f"], x0, u0, rho,
                               th - theta0)
        return th, x_star, flips

"""The piecewise-linear solver: a tyre that leaves the road, suspension stops, exact switches.

Between switches each contact state (:mod:`fullcar.solver.contact`) is a linear system driven by the
road, held first-order between samples as in :mod:`fullcar.solver.linear`. The run is built from the
linear solution in three kinds of stretch:

1. *All tyres down, no stop engaged* (the seed's system): the true state is the linear
   solution plus the free response of the deviation δ = x − x_lin left by the last excursion,
   x(t_k + ih) = x_lin[k + i] + Re Σ_m v_m e^{λ_m i h} (V⁻¹ δ)_m — exact, in closed form. A
   scenario that never leaves this state is the linear solution itself.
2. *Any other contact state*: the exact one-step map of that state's system,
   x[k+1] = Φ x[k] + P0 u[k] + P1 u[k+1] + q (:func:`fullcar.solver._kernels.pieces.step_maps`: the
   exponential's Taylor series with scaling and squaring, so a defective system, e.g. a body
   pivoting about the rear axle with both front wheels in the air, is no special case).
3. *A switch*: where a guard changes sign inside a sample step, its crossing time is found on
   the cubic Hermite interpolant of the guard (values and slopes at both ends, exact), refined
   by Newton steps on the exact solution until the guard is within 1e-6 of its scale; the
   state is carried to that instant and on to the step's end by the exact solution of
   ẋ = A x + B (u + ρθ) + B_rate ρ + f (the road inside a step is linear, slope ρ). Guards
   that cross at the same instant (a symmetric car's front tyres) switch together; a damped
   tyre's load can also jump at a sample, where the hold's slope changes, and switches there.

Switches are located in continuous time, not at sample boundaries, so the result converges to
the piecewise-linear model's solution, not to a sampled approximation of it.

A fourth kind serves two-slope dampers, whose guards (the damper velocities) tend to zero and
so are never cleared by the bounds that end stretch 1: *a state with every tyre down and no
stop engaged, on the level road after the road's last change*, coasts in closed form on that
state's own modes, block by block while each guard is certified to stay on its side
(:mod:`fullcar.solver._kernels.coast`); a block that is not certified is stepped as in 2.

The stretches are walked scenario by scenario, sample by sample, in compiled code
(:mod:`fullcar.solver._kernels.walk`), which also builds each contact state's matrices where a
scenario first reaches it (:mod:`fullcar.solver._kernels.pieces`); this module prepares its arrays,
sizes the pool the pieces go to, keeps a small run's pieces for the next
(:class:`fullcar.solver.pieces.PieceTables`) and turns the kernel's status codes into messages.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from ..caching import LRUCache
from ..errors import InputError
from ..model.vehicle import Vehicle, vehicle_table
from ._kernels import bounds as bounds
from ._kernels import walk as kernel
from ._kernels.instant import linear_states
from .contact import ALL_ON_ROAD, Guards
from .linear import LinearTrajectory, linear_tail
from .pieces import PIECE_CACHE_BYTES, Bundle, PieceTables, _merged

MODE_CACHE: LRUCache[Bundle] = LRUCache(
    max_bytes=PIECE_CACHE_BYTES, nbytes=lambda v: sum(part.nbytes for part in v))
"""(scenario key, road's final height, guard rows) → its coasting states' modes
(``PiecewiseRun._store_modes``, ≈ 12 kB each): the states (n,), then each part of
``PiecewiseRun._modal_pool`` for them (n, …); one entry per scenario, as the pieces'."""
_SLOTS = 16    # contact states per scenario before its slot table grows
_POOL_PER_SCENARIO = 6   # contact states per scenario the pool has room for before it grows
# With two-slope dampers a scenario reaches ~22 states (measured: median 22, 90th percentile
# 24 over 300 random scenarios; 5 with symmetric dampers): room for 24 from the start saves
# the pool's two doublings (each a copy of every built state, 0.12 ms per scenario measured)
# and the walk's restarts after them; the pool ends as large either way.
_SLOTS_TWO_SLOPE, _POOL_TWO_SLOPE = 32, 24


class PiecewiseRun:
    """One chunk's piecewise-linear run, built on the linear solution (see the module doc).

    ``y`` (N, P, T) holds the linear run's outputs: the first ``n_out`` rows are the requested
    signals (rows ``c_base`` of the all-on-road system), the last ``guards.count`` rows the
    guards' H x + J u (no g0, no road-rate term). ``y`` is corrected in place by :meth:`run`.
    """

    def __init__(self, y: np.ndarray, n_out: int, names: list[str], c_base: np.ndarray,
                 guards: Guards, trajectory: LinearTrajectory | None, u: np.ndarray, fs: float,
                 vehicles: list[Vehicle], kt: np.ndarray, keep_pieces: bool = False) -> None:
        self.y, self.n_out, self.u, self.fs, self.h = y, n_out, u, fs, 1.0 / fs
        self.n_t = u.shape[2]
        # None only for a run never run (simulate_chunk always keeps the trajectory, also
        # where no guard is enabled: then run() fills the tails and finds nothing to correct).
        self.g, self.traj = guards, cast(LinearTrajectory, trajectory)
        # The guard rows are the kinds the chunk's cars use (contact.kinds_in_use): row g is
        # guard guards.index[g], the bit 1 << index[g] of a contact state (gd[6]).
        self.n_g = guards.h.shape[1]
        self.two_slope = bool((guards.index >= bounds.FIRST_DAMPER).any())  # dampers' rows
        self.c_all = np.concatenate([c_base, guards.h], axis=1)        # (N, P, 14)
        self.pieces = PieceTables(vehicles, kt, names, fs, guards.index)
        self.keep_pieces = keep_pieces   # take and keep contact states in the cross-run cache
        self.damped = bool(np.any(guards.r))
        static = vehicle_table(vehicles)["static_wheel_loads"]
        # Tyres to 1e-9 of their static load (N), stops to 1e-12 m, dampers to 1e-12 m/s.
        self.tol = np.concatenate([1e-9 * static, np.full((len(vehicles), 12), 1e-12)],
                                  axis=1)[:, guards.index]
        self._gd = tuple(np.ascontiguousarray(a) for a in
                         (guards.h, guards.j, guards.r, guards.g0, guards.enabled, self.tol,
                          self.pieces.bits))
        n = len(vehicles)
        # Guard rows hold their final values at samples < valid_until (beyond: certified not
        # to matter, see _fill_guard_tail); the linear tail is in them below `filled`.
        self.filled = self.n_t
        self.valid_until = np.full(n, self.n_t, dtype=np.int64)
        self.tail_margin = np.full((n, self.n_g), np.inf)
        self.tail_fixed = np.zeros((n, self.n_g))
        self.airborne = np.zeros((n, 4))
        self.lift_offs = np.zeros((n, 4), dtype=np.int64)
        self.stop_hits = np.zeros((n, 4), dtype=np.int64)

    def tyre_load_stats(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each tyre's smallest total load over the run, s = F0 + k_t (z_r − z_u) + c_t (ż_r −
        ż_u) at the samples (N, 4) N, with the road rate by central differences, as the
        outputs'; and the samples where it is negative and the runs of them (N, 4) int64, the
        linear tyre's pulls (:func:`fullcar.solver._kernels.bounds.tyre_load_stats`). Each
        scenario's rows are read up to its ``valid_until``: beyond, no load is below the
        smallest before it, nor below zero unless one before it was."""
        n = self.y.shape[0]
        low = np.empty((n, 4))
        pulled, rises = np.empty((n, 4), dtype=np.int64), np.empty((n, 4), dtype=np.int64)
        # One pass in compiled code: the (N, 4, T) loads, their rate and an inf mask past
        # valid_until, built to take a minimum, cost ~15 µs per scenario of numpy.
        bounds.tyre_load_stats(self.y, self.n_out, self.u, float(self.h), self.g.r,
                               self.damped, self.g.g0, self.valid_until, low, pulled, rises)
        return low, pulled, rises

    def _fill_guard_tail(self) -> None:
        """Fill the guard rows after the road's last change only as far as they can matter
        (:func:`fullcar.solver._kernels.bounds.fill_guard_tail` states the bound): ``filled``, and
        ``tail_margin`` bounding each guard's margin beyond."""
        tail = self.traj.tail if self.traj is not None else None
        if tail is None or self.n_t - (tail.k_last + 2) <= 0:
            return
        cg = np.ascontiguousarray(tail.cv[:, self.n_out:])
        fixed = (cg @ tail.z_fixed[:, :, None])[..., 0].real + \
            np.einsum("ngw,nw->ng", self.g.j, self.u[:, :, -1])
        length = bounds.fill_guard_tail(self.y, self.n_out, self.u, float(self.fs), self._gd,
                                        tail.k_last, cg, tail.start, tail.d, fixed,
                                        self.tail_margin)
        self.filled = tail.k_last + 2 + length
        self.valid_until[:] = self.filled
        self.tail_fixed = fixed

    def initial_triggers(self) -> tuple[np.ndarray, np.ndarray]:
        """Scenarios whose linear solution leaves the all-on-road state, and the sample
        before the first step where it does; sets ``safe``, each guard's smallest margin
        from each block of samples on (:func:`fullcar.solver._kernels.bounds.triggers`)."""
        self._fill_guard_tail()
        n_b = -(-self.n_t // bounds.SAFE_BLOCK)
        self.safe = np.empty((self.y.shape[0], self.n_g, n_b))
        first = bounds.triggers(self.y, self.n_out, self.u, float(self.fs), self._gd,
                                self.damped, self.safe, self.filled, self.tail_margin)
        hit = first >= 0
        return np.flatnonzero(hit), np.maximum(first[hit] - 1, 0)

    # -- the run ---------------------------------------------------------------------
    def run(self) -> None:
        """Correct ``y`` for every scenario that leaves the all-on-road state."""
        scen, k = self.initial_triggers()
        out_fixed = self._fill_output_tails(scen, k)
        if scen.size == 0:
            return
        n, m = scen.size, self.traj.poles.shape[1]
        lin = self.traj.kernel_view()
        x0 = np.empty((n, self.traj.n_state))
        linear_states(lin, scen, k.astype(np.int64), x0)
        run = (k.astype(np.int64), x0, np.zeros((n, m), complex),
               np.full(n, kernel.WINDOW, dtype=np.int64),
               np.full(n, ALL_ON_ROAD, dtype=np.int64), np.zeros(n),
               np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64),
               np.full(n, -1, dtype=np.int64), np.zeros((n, self.traj.n_state)),
               np.zeros(n, dtype=np.int64), np.full(n, self.n_t, dtype=np.int64))
        stats = (np.zeros((n, 4)), np.zeros((n, 4), dtype=np.int64),
                 np.zeros((n, 4), dtype=np.int64), np.zeros((n, 4)),
                 np.zeros(n, dtype=np.int64))
        c_modal = self.c_all[scen] @ self.traj.vectors[scen]           # (n, P, M)
        fixed = (self.y, self.n_out, self.u, float(self.fs), self.damped, self._gd,
                 lin, np.ascontiguousarray(c_modal.real),
                 np.ascontiguousarray(c_modal.imag), self.traj.inverse)
        # The systems' parts only once a state is reached that no earlier run built.
        parts = self.pieces.parts(empty=True)
        self._start_pool(scen, self.keep_pieces)
        n_cached = int(self._pool_n[0])
        out_from = self.n_t if self.traj.tail is None else self.traj.tail.k_last + 2
        tail = (int(self.filled),
                np.ascontiguousarray(np.concatenate([out_fixed, self.tail_fixed], axis=1)),
                lin[8], lin[6], out_from)
        status = np.zeros(n, dtype=np.int64)
        todo = np.arange(n)
        while todo.size:
            ctx = (*fixed, self._pool, self._slots, self._count, self.safe,
                   np.abs(c_modal), tail, parts, self._owner, self._pool_n, self._modal)
            kernel.advance(todo, scen, ctx, run, stats, status)
            self._check(status, run, stats)
            todo = np.flatnonzero(status == kernel.NEED)
            if todo.size:
                parts = self.pieces.parts()
                self._grow()
        if self.keep_pieces and self._pool_n[0] > n_cached:
            built = slice(n_cached, int(self._pool_n[0]))
            self.pieces.store(self._owner[built], tuple(part[built] for part in self._pool))
        if self.keep_pieces:
            self._store_modes()
        valid = np.full(n, self.n_t, dtype=np.int64)
        bounds.add_free_tail(self.y, self.n_out, self.u, float(self.fs), self._gd, scen, run[8],
                             run[2], fixed[7], fixed[8], self.traj.poles, self.safe, tail,
                             valid)
        # A coast to the run's end may leave the tyre rows early (fullcar.solver._kernels.coast)
        self.valid_until[scen] = np.minimum(valid, run[11])
        airborne, lift_offs, stop_hits, t_off, _ = stats
        off = ((run[4][:, None] >> np.arange(4)) & 1) == 0       # still in the air at the end
        airborne += np.where(off, (self.n_t - 1) * self.h - t_off, 0.0)
        self.airborne[scen], self.lift_offs[scen], self.stop_hits[scen] = \
            airborne, lift_offs, stop_hits

    def _fill_output_tails(self, scen: np.ndarray, k: np.ndarray) -> np.ndarray:
        """The output rows' linear tail (the solver left it,
        :func:`fullcar.solver.linear.simulate_lti` with ``tail_rows=0``) where nothing else writes
        it: to the end for a scenario the walk never enters, up to the walk's first sample k + 1 for
        one it does (past that the walk writes the rows whole, the linear tail's modes with the
        deviation's). Returns each row's final output value, Re(C V z_fixed) + D u(T) (N, n_out):
        the fixed part of those whole values."""
        tail, n_out = self.traj.tail if self.traj is not None else None, self.n_out
        if tail is None:
            return np.zeros((self.y.shape[0], n_out))
        k0 = tail.k_last + 2
        # There the rows hold D u(T) alone (the road is level, u̇ = 0). Without a tail
        # (k0 ≥ T) the last sample is the scan's, but then no row is written whole.
        out_fixed = (tail.cv[:, :n_out] @ tail.z_fixed[:, :, None])[..., 0].real + \
            self.y[:, :n_out, -1]
        until = np.full(self.y.shape[0], self.n_t, dtype=np.int64)
        until[scen] = k + 1
        rows = np.flatnonzero(until > k0)
        if rows.size == 0:
            return out_fixed
        length = int(until[rows].max()) - k0
        part = np.empty((rows.size, n_out, length))
        linear_tail(tail.cv[rows, :n_out], tail.start[rows], tail.z_fixed[rows], tail.d[rows],
                    self.n_t - k0, part)
        short = until[rows] < k0 + length
        if short.any():      # walked rows: the walk writes theirs from k + 1 on
            part[short] *= (np.arange(length) < (until[rows][short] - k0)[:, None])[:, None]
        if rows.size == self.y.shape[0]:   # every row (none walked): in place, as a view
            self.y[:, :n_out, k0:k0 + length] += part
        else:     # (a fancy index gathers the rows, adds, and scatters them back)
            self.y[rows, :n_out, k0:k0 + length] += part
        return out_fixed

    def _start_pool(self, scen: np.ndarray, cache: bool) -> None:
        """The pool the walk builds contact states into (:mod:`fullcar.solver._kernels.pieces`),
        sized for a few states per scenario, holding first the pieces earlier runs built for
        these scenarios (``cache``: runs small enough to keep theirs)."""
        rows, states, flat = self.pieces.cached(scen) if cache else (
            np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), None)
        two_slope = self.two_slope
        per = _POOL_TWO_SLOPE if two_slope else _POOL_PER_SCENARIO
        cap = rows.size + per * scen.size
        self._pool = tuple(np.empty((cap, *shape)) for _, shape in self.pieces.layout())
        self._owner = np.full((cap, 2), -1, dtype=np.int64)
        self._pool_n = np.array([rows.size], dtype=np.int64)
        self._slots = np.zeros((self.y.shape[0], _SLOTS_TWO_SLOPE if two_slope else _SLOTS, 2),
                               dtype=np.int64)
        self._count = np.zeros(self.y.shape[0], dtype=np.int64)
        self._modal = self._modal_pool(cap)
        self._modes_loaded = np.zeros(cap, dtype=bool)
        if flat is None:
            return
        for part, value in zip(self._pool, self.pieces.unpack(flat)):
            part[:rows.size] = value
        self._owner[:rows.size] = np.stack([rows, states], axis=1)
        # Each row's pieces come together (pieces.cached): its slots are their places in
        # the pool, its table's entries their order within the row's run of pieces.
        first = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        sizes = np.diff(np.r_[first, rows.size])
        while sizes.max() > self._slots.shape[1]:
            self._slots = np.concatenate([self._slots, np.zeros_like(self._slots)], axis=1)
        within = np.arange(rows.size) - np.repeat(first, sizes)
        self._slots[rows, within, 0] = states
        self._slots[rows, within, 1] = np.arange(rows.size)
        self._count[rows[first]] = sizes
        if self._modal[0].size:
            self._load_modes(rows[first], first, sizes, states)

    def _load_modes(self, rows: np.ndarray, first: np.ndarray, sizes: np.ndarray,
                    states: np.ndarray) -> None:
        """The modes kept for the cached pieces of chunk rows ``rows`` (their pieces at pool
        slots first[i] … first[i] + sizes[i] − 1, states ``states`` there)."""
        found = MODE_CACHE.get_many([self._mode_key(int(row)) for row in rows])
        for start, size, modes in zip(first.tolist(), sizes.tolist(), found):
            if modes is None:
                continue
            # (a dict, not np.isin: ~20 states a row, where isin's sorting took 50 µs)
            slot_of = {st: start + j for j, st in enumerate(states[start:start + size].tolist())}
            pairs = [(w, slot_of[st]) for w, st in enumerate(modes[0].tolist())
                     if st in slot_of]                              # its piece may be evicted
            if not pairs:
                continue
            where, slots = np.array(pairs, dtype=np.int64).T
            for part, value in zip(self._modal, modes[1:]):
                part[slots] = value[where]
            self._modes_loaded[slots] = True

    def _mode_key(self, row: int) -> tuple:
        """A cached scenario's key, with the road's final height (the modes' x_eq depends on
        it) and the guard rows (their rows are those guards')."""
        return (*self.pieces._key(row), self.u[row, :, -1].tobytes(),
                self.g.index.tobytes())

    def _store_modes(self) -> None:
        """Keep the coast's modes built in this run (fullcar.solver._kernels.coast) beside the
        pieces, so a re-run (the dashboard's Table 3 on every change) does not build them again:
        an eigendecomposition, ~0.15 ms each, 2–4 per two-slope scenario."""
        if not self._modal[0].size:
            return
        n_built = int(self._pool_n[0])
        new = np.flatnonzero((self._modal[0][:n_built] != 0)
                             & ~self._modes_loaded[:n_built])
        owner = self._owner[new]
        for row in np.unique(owner[:, 0]).tolist():
            slots = new[owner[:, 0] == row]
            MODE_CACHE.update(self._mode_key(row),
                              _merged(self._owner[slots, 1].copy(),
                                      *(part[slots].copy() for part in self._modal)))

    def _modal_pool(self, cap: int) -> tuple[np.ndarray, ...]:
        """Room for ``cap`` slots' modes (:mod:`fullcar.solver._kernels.coast`): flag (0: not
        built), d, V, V⁻¹, x_eq, [C; H] V, the rows at x_eq. Only cars with two-slope dampers
        coast (the only states it serves are a damper's); others get no slots."""
        cap = cap if self.two_slope else 0
        n, p = self.traj.n_state, self.y.shape[1]
        return (np.zeros(cap, dtype=np.int64), np.empty((cap, n), complex),
                np.empty((cap, n, n), complex), np.empty((cap, n, n), complex),
                np.empty((cap, n)), np.empty((cap, p, n), complex), np.empty((cap, p)))

    def _grow(self) -> None:
        """Double the pool where it is full, and the slot tables where a row's is."""
        if self._pool_n[0] >= self._pool[0].shape[0]:
            self._pool = tuple(np.concatenate([part, np.empty_like(part)]) for part in self._pool)
            self._owner = np.concatenate([self._owner, np.full_like(self._owner, -1)])
            self._modal = tuple(np.concatenate([part, self._modal_pool(part.shape[0])[j]])
                                for j, part in enumerate(self._modal))
            self._modes_loaded = np.concatenate([self._modes_loaded,
                                                 np.zeros_like(self._modes_loaded)])
        if self._count.max() >= self._slots.shape[1]:
            self._slots = np.concatenate([self._slots, np.zeros_like(self._slots)], axis=1)

    def _check(self, status: np.ndarray, run: tuple, stats: tuple) -> None:
        if np.any(status == kernel.CHATTER):
            raise InputError(
                f"simulate: more than {kernel.MAX_SWITCHES_PER_RUN:,} contact changes in one "
                "run: the wheels or stops chatter; raise fs or soften the stops")
        bad = np.flatnonzero(status == kernel.TOO_MANY_SWITCHES)
        if bad.size:
            raise InputError(
                f"simulate: the contact state changed more than "
                f"{kernel.MAX_SWITCHES_PER_STEP} times within one sample step (1/{self.fs:g} s) "
                f"near t = {run[0][bad[0]] * self.h:.3f} s: the wheels or stops chatter "
                "faster than the rate resolves; raise fs, soften the stops (k_stop_f, k_stop_r) "
                "or lower the bump")

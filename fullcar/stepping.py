"""The pieces of the piecewise-linear solver: each contact state's system and exact one-step
map (the exact solution inside a step and a crossing's location are compiled, in
:mod:`fullcar.contact_instant`).

* :func:`step_matrices` — Φ = e^{A h}, G1 = ∫₀ʰ e^{Aσ} dσ, G2 = ∫₀ʰ e^{Aσ}(h − σ) dσ by the Taylor
  series with scaling and squaring (valid for a defective A).
* :class:`PieceTables` — for each contact state reached, its system (the all-on-road system plus
  one difference per flipped guard) and one-step map, per scenario, cached across runs.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from .contact import ALL_ON_ROAD, N_GUARDS, PieceSystem, piece_system
from .contact_instant import SERIES_RADIUS, SERIES_TERMS
from .vehicle import Vehicle

_PIECE_CACHE: OrderedDict[tuple, np.ndarray] = OrderedDict()   # one flat vector per piece
_PIECE_CACHE_SIZE = 2048   # (scenario, contact state) pieces kept across runs, ≈ 12 kB each
_PIECE_LOCK = threading.Lock()
PIECE_KEYS = ("phi", "p0", "p1", "q", "a", "b", "b_rate", "f", "c", "d", "d_rate", "e")
"""A contact state's matrices, in the order the compiled kernels index them (then its
spectral bound): Φ, P0, P1, q of the one-step map; A, B, B_rate, f of the system; C, D,
D_rate, e of the outputs."""
_SEEN: OrderedDict[tuple, set[int]] = OrderedDict()   # scenario key → contact states cached


@dataclass
class PieceTables:
    """Lazily built systems and one-step maps of contact states, per (scenario, state) pair:
    those asked for together are built in one batch, whatever their states."""

    vehicles: list[Vehicle]
    kt: np.ndarray
    names: list[str]
    fs: float
    parts: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    def get(self, scen: np.ndarray, state: np.ndarray) -> dict[str, np.ndarray]:
        """Matrices for pairs (scen[i], state[i]), stacked (i along the first axis): from
        the cache of earlier runs (the dashboard re-runs Table 3's cases on every change),
        the missing ones built in one batch and cached."""
        keys = [self._key(int(i), int(st)) for i, st in zip(scen, state)]
        with _PIECE_LOCK:
            found = [_PIECE_CACHE.get(k) for k in keys]
        missing = [r for r, f in enumerate(found) if f is None]
        if missing:
            fresh = self._build(scen[missing], state[missing])
            flat = np.concatenate([v.reshape(len(missing), -1) for v in fresh.values()], axis=1)
            assert [(k, v.shape[1:]) for k, v in fresh.items()] == self._piece_layout()
            with _PIECE_LOCK:
                for r_fresh, r in enumerate(missing):
                    piece = flat[r_fresh].copy()     # one vector per piece: one stack below
                    found[r] = piece
                    _PIECE_CACHE[keys[r]] = piece
                    _SEEN.setdefault(keys[r][:-1], set()).add(int(state[r]))
                    _SEEN.move_to_end(keys[r][:-1])
                while len(_SEEN) > _PIECE_CACHE_SIZE:
                    _SEEN.popitem(last=False)
                while len(_PIECE_CACHE) > _PIECE_CACHE_SIZE:
                    _PIECE_CACHE.popitem(last=False)
        stacked = np.stack(cast(list[np.ndarray], found))
        out, start = {}, 0
        for key, shape in self._piece_layout():
            size = int(np.prod(shape))
            out[key] = stacked[:, start:start + size].reshape(len(found), *shape)
            start += size
        return out

    def _piece_layout(self) -> list[tuple[str, tuple[int, ...]]]:
        """Each key's shape within a piece's vector: (14, 14) for Φ and A, (14, 4) for P0,
        P1, B, B_rate, (14,) for q and f, (p, 14), (p, 4), (p, 4), (p,) for C, D, D_rate, e."""
        p = len(self.names)
        shapes = [(14, 14), (14, 4), (14, 4), (14,), (14, 14), (14, 4), (14, 4), (14,),
                  (p, 14), (p, 4), (p, 4), (p,)]
        return list(zip(PIECE_KEYS, shapes))

    def seen(self, scen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pairs (row, state) of the contact states earlier runs built for these scenarios
        (rows ``scen``): a re-run (the dashboard's) can have them all at hand at once."""
        rows, states = [], []
        with _PIECE_LOCK:
            for i in scen:
                for st in sorted(_SEEN.get(self._key(int(i), 0)[:-1], ())):
                    rows.append(int(i))
                    states.append(st)
        return np.array(rows, dtype=np.int64), np.array(states, dtype=np.int64)

    def _key(self, i: int, state: int) -> tuple:
        return (self.vehicles[i], self.kt[i].tobytes(), self.fs, tuple(self.names), state)

    def system(self, rows: np.ndarray, states: np.ndarray) -> PieceSystem:
        """The systems of contact states ``states[i]`` for chunk rows ``rows[i]``: the
        all-on-road system plus one difference per guard that is flipped. Each guard's terms
        (a tyre's k_t, c_t and −F0; a stop's k_stop and preload) enter the equations additively
        and apart from the others', so the sum is exactly :func:`fullcar.contact.piece_system`
        of that state."""
        base = self._part(ALL_ON_ROAD)
        total = {key: value[rows].copy() for key, value in base.items()}
        flipped = np.asarray(states) ^ ALL_ON_ROAD
        for j in range(N_GUARDS):
            on = np.flatnonzero((flipped >> j) & 1)
            if on.size:
                delta = self._part(ALL_ON_ROAD ^ (1 << j))
                for key in total:
                    total[key][on] += delta[key][rows[on]]
        return PieceSystem(**total)

    def _part(self, state: int) -> dict[str, np.ndarray]:
        """The all-on-road system (state ALL_ON_ROAD) or one guard's difference from it, for
        every scenario of the chunk; built once per run."""
        if state not in self.parts:
            # The base and the four tyres' differences come from one batched call (a flight
            # flips tyres first); a stop's difference from a call of its own, when reached.
            tyres = [ALL_ON_ROAD, *(ALL_ON_ROAD ^ (1 << j) for j in range(4))]
            wanted = tyres if state in tyres else [state]
            n = len(self.vehicles)
            sys = piece_system(self.vehicles * len(wanted), np.tile(self.kt, (len(wanted), 1)),
                               np.repeat(np.array(wanted), n), self.names)
            blocks = {st: {k: getattr(sys, k)[r * n:(r + 1) * n]
                           for k in ("a", "b", "b_rate", "f", "c", "d", "d_rate", "e")}
                      for r, st in enumerate(wanted)}
            base = blocks.get(ALL_ON_ROAD) or self.parts[ALL_ON_ROAD]
            for st, full in blocks.items():
                if st not in self.parts:
                    self.parts[st] = full if st == ALL_ON_ROAD else \
                        {k: v - base[k] for k, v in full.items()}
        return self.parts[state]

    def _build(self, rows: np.ndarray, states: np.ndarray) -> dict[str, np.ndarray]:
        """The systems of pairs (rows[i], states[i]) and their exact one-step maps at fs."""
        sys = self.system(rows, states)
        h = 1.0 / self.fs
        phi, g1, g2 = step_matrices(sys.a, h)
        g2b = g2 @ sys.b / h
        g1r = g1 @ sys.b_rate
        return {"phi": phi, "p0": g1 @ sys.b - g2b - g1r / h, "p1": g2b + g1r / h,
                "q": np.einsum("nij,nj->ni", g1, sys.f),
                "a": sys.a, "b": sys.b, "b_rate": sys.b_rate, "f": sys.f, "c": sys.c,
                "d": sys.d, "d_rate": sys.d_rate, "e": sys.e}




def spectral_bound(a: np.ndarray) -> np.ndarray:
    """An upper bound (1/s) on |λ| for A = [[0, I], [−K̃, −C̃]] (N,): ‖C̃‖∞ + √‖K̃‖∞, since an
    eigenvalue of the second-order system satisfies |λ|² ≤ ‖C̃‖ |λ| + ‖K̃‖."""
    n2 = a.shape[1] // 2
    k_norm = np.abs(a[:, n2:, :n2]).sum(axis=2).max(axis=1)
    c_norm = np.abs(a[:, n2:, n2:]).sum(axis=2).max(axis=1)
    return c_norm + np.sqrt(k_norm)


def step_matrices(a: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Φ = e^{A dt}, G1 = ∫₀^dt e^{Aσ} dσ, G2 = ∫₀^dt e^{Aσ} (dt − σ) dσ for N matrices.

    Horner on S2 = Σ A^k dt^{k+2}/(k+2)!, then G1 = dt I + A S2, Φ = I + A G1 (exact
    identities of the series), at dt/2^s with s chosen so the spectral bound times the
    sub-step is ≤ 0.5, and doubled back: Φ(2t) = Φ(t)², G1(2t) = G1(t) + Φ(t) G1(t),
    G2(2t) = G2(t) + t G1(t) + Φ(t) G2(t). Valid for defective A.
    """
    _n, m, _ = a.shape
    squarings = int(np.ceil(np.log2(max(float(spectral_bound(a).max(initial=0.0)) * dt
                                        / SERIES_RADIUS, 1.0))))
    t = dt / 2 ** squarings
    eye = np.broadcast_to(np.eye(m), a.shape)
    at = a * t
    fact = [1.0]
    for k in range(1, SERIES_TERMS + 3):
        fact.append(fact[-1] * k)
    poly = eye / fact[SERIES_TERMS + 1]
    for k in range(SERIES_TERMS - 1, -1, -1):
        poly = eye / fact[k + 2] + at @ poly
    g2 = poly * t * t
    g1 = eye * t + a @ g2
    phi = eye + a @ g1
    for _ in range(squarings):
        g2 = g2 + t * g1 + phi @ g2
        g1 = g1 + phi @ g1
        phi = phi @ phi
        t *= 2
    return phi, g1, g2

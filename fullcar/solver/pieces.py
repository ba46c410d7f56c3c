"""The pieces of the piecewise-linear solver: each contact state's system, one-step map and
cache. The matrices themselves are built in compiled code where a scenario first reaches a
state (:mod:`fullcar.solver._kernels.pieces`); this module supplies their parts and keeps what was
built across runs.

* :class:`PieceTables` — per chunk, the all-on-road system and each guard's difference from it
  (:meth:`PieceTables.parts`), and the cache of built pieces across runs (the dashboard re-runs
  Table 3's cases on every change).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..caching import LRUCache
from ..model.vehicle import Vehicle
from ._kernels.pieces import system_of
from .contact import ALL_ON_ROAD, PieceSystem, piece_system

PIECE_CACHE_SIZE = 2048
"""(scenario, contact state) pieces kept across runs, ≈ 12 kB each (one flat vector per
piece)."""
PIECE_CACHE: LRUCache[np.ndarray] = LRUCache(max_items=PIECE_CACHE_SIZE)
SEEN_STATES: LRUCache[frozenset[int]] = LRUCache(max_items=PIECE_CACHE_SIZE)
"""Scenario key → the contact states cached for it (so a run asks only for those)."""
CACHED_RUNS = 64
"""Runs of up to this many scenarios keep their pieces for the next run (a sweep's chunks would
only push the dashboard's out of the cache)."""
PIECE_KEYS = ("phi", "p0", "p1", "q", "a", "b", "b_rate", "f", "c", "d", "d_rate", "e",
              "bound")
"""A contact state's matrices, in the order the compiled kernels index them: Φ (kept
transposed, Φᵀ: :func:`fullcar.solver._kernels.instant._add_product`), P0, P1, q of the
one-step map; A, B, B_rate, f of the system; C, D, D_rate, e of the outputs; the spectral
bound of A."""
_SYSTEM_KEYS = PIECE_KEYS[4:12]   # A … e: the system, as the parts hold it


@dataclass
class PieceTables:
    """The contact states of one chunk: their parts for the compiled builder, and the cache of
    pieces built in earlier runs, per (scenario, state) pair."""

    vehicles: list[Vehicle]
    kt: np.ndarray
    names: list[str]
    fs: float
    n_guards: int = 4
    _parts: tuple[np.ndarray, ...] | None = field(default=None, repr=False)

    def layout(self) -> list[tuple[str, tuple[int, ...]]]:
        """Each key's shape within a piece: (14, 14) for Φ and A, (14, 4) for P0, P1, B,
        B_rate, (14,) for q and f, (p, 14), (p, 4), (p, 4), (p,) for C, D, D_rate, e, () for
        the bound."""
        p = len(self.names)
        shapes = [(14, 14), (14, 4), (14, 4), (14,), (14, 14), (14, 4), (14, 4), (14,),
                  (p, 14), (p, 4), (p, 4), (p,), ()]
        return list(zip(PIECE_KEYS, shapes))

    def parts(self, empty: bool = False) -> tuple[np.ndarray, ...]:
        """A, B, B_rate, f, C, D, D_rate, e, each (G + 1, N, …): index 0 the all-on-road system
        of every scenario of the chunk, 1 + j guard j's difference from it (G = ``n_guards``:
        the tyres, and the stops where a car has them). Built once per chunk, in one batched
        :func:`fullcar.solver.contact.piece_system` call. ``empty``: arrays of the same kinds with
        no scenarios (N = 0), unless they are built already."""
        if self._parts is None and empty:
            return tuple(np.zeros((self.n_guards + 1, 0, *shape))
                         for _, shape in self.layout()[4:12])     # A … e
        if self._parts is None:
            states = [ALL_ON_ROAD, *(ALL_ON_ROAD ^ (1 << j) for j in range(self.n_guards))]
            n = len(self.vehicles)
            sys = piece_system(self.vehicles * len(states), np.tile(self.kt, (len(states), 1)),
                               np.repeat(np.array(states), n), self.names)
            parts = []
            for key in _SYSTEM_KEYS:
                value = getattr(sys, key).reshape(len(states), n, *getattr(sys, key).shape[1:])
                value[1:] -= value[0]
                parts.append(np.ascontiguousarray(value))
            self._parts = tuple(parts)
        return self._parts

    def system(self, rows: np.ndarray, states: np.ndarray) -> PieceSystem:
        """The systems of contact states ``states[i]`` for chunk rows ``rows[i]``, as the
        compiled builder sums them (:func:`fullcar.solver._kernels.pieces.system_of`)."""
        parts = self.parts()
        built = [system_of(parts, int(r), int(st)) for r, st in zip(rows, states)]
        return PieceSystem(*(np.stack([b[k] for b in built]) for k in range(8)))

    def cached(self, scen: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """The pieces earlier runs built for chunk rows ``scen``: (rows, states, flat pieces
        (n, size) or None where there are none)."""
        rows, states, found = [], [], []
        for i in scen:
            key = self._key(int(i), 0)[:-1]
            for st in sorted(SEEN_STATES.get(key) or ()):
                piece = PIECE_CACHE.get((*key, st))
                if piece is not None:   # (evicted since: built again)
                    rows.append(int(i))
                    states.append(st)
                    found.append(piece)
        return (np.array(rows, dtype=np.int64), np.array(states, dtype=np.int64),
                np.stack(found) if found else None)

    def store(self, owner: np.ndarray, pool: tuple[np.ndarray, ...]) -> None:
        """Keep the pieces ``pool[·][j]`` built for pairs ``owner[j]`` = (row, state)."""
        flat = np.concatenate([part.reshape(owner.shape[0], -1) for part in pool], axis=1)
        keys = [self._key(row, state) for row, state in owner.tolist()]
        PIECE_CACHE.put_many((key, flat[j].copy()) for j, key in enumerate(keys))
        for key in keys:
            SEEN_STATES.update(key[:-1], _with_state(key[-1]))

    def unpack(self, flat: np.ndarray) -> list[np.ndarray]:
        """Flat pieces (n, size) → the arrays of :data:`PIECE_KEYS`, each (n, …)."""
        out, start = [], 0
        for _key, shape in self.layout():
            size = math.prod(shape)
            out.append(flat[:, start:start + size].reshape(flat.shape[0], *shape))
            start += size
        return out

    def _key(self, i: int, state: int) -> tuple:
        return (self.vehicles[i], self.kt[i].tobytes(), self.fs, tuple(self.names), state)


def _with_state(state: int) -> Callable[[frozenset[int] | None], frozenset[int]]:
    def add(seen: frozenset[int] | None) -> frozenset[int]:
        return (seen or frozenset()) | {state}
    return add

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

PIECE_CACHE_BYTES = 24 * 2 ** 20
"""Bytes of contact-state pieces kept across runs (≈ 2,000 pieces of ≈ 12 kB: one flat vector
per piece)."""
PIECE_CACHE: LRUCache[tuple[np.ndarray, ...]] = LRUCache(
    max_bytes=PIECE_CACHE_BYTES, nbytes=lambda v: sum(part.nbytes for part in v))
"""Scenario key → (its contact states (n,), their pieces (n, size) flat): one entry per
scenario, so a run takes each scenario's ~5 (two-slope dampers: ~22) pieces with one lookup —
one hash of the key, whose Vehicle alone takes ~1.3 µs, instead of one per piece."""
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
    guard_index: np.ndarray = field(default_factory=lambda: np.arange(4))
    _parts: tuple[np.ndarray, ...] | None = field(default=None, repr=False)

    @property
    def bits(self) -> np.ndarray:
        """(G,) int64: the contact-state bit of each guard row, 1 << ``guard_index``."""
        return np.left_shift(1, np.asarray(self.guard_index, dtype=np.int64))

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
        of every scenario of the chunk, 1 + j guard row j's difference from it (the guard
        ``guard_index[j]``: the tyres, then the stops and the dampers where a car of the chunk
        has them, :func:`fullcar.solver.contact.kinds_in_use`). Built once per chunk, in one batched
        :func:`fullcar.solver.contact.piece_system` call. ``empty``: arrays of the same kinds with
        no scenarios (N = 0), unless they are built already."""
        if self._parts is None and empty:
            return tuple(np.zeros((len(self.guard_index) + 1, 0, *shape))
                         for _, shape in self.layout()[4:12])     # A … e
        if self._parts is None:
            states = [ALL_ON_ROAD, *(ALL_ON_ROAD ^ int(bit) for bit in self.bits)]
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
        bits = self.bits
        built = [system_of(parts, bits, int(r), int(st)) for r, st in zip(rows, states)]
        return PieceSystem(*(np.stack([b[k] for b in built]) for k in range(8)))

    def cached(self, scen: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """The pieces earlier runs built for chunk rows ``scen``: (rows, states, flat pieces
        (n, size) or None where there are none), each row's pieces together."""
        found = PIECE_CACHE.get_many([self._key(int(i)) for i in scen])
        hits = [(int(i), entry) for i, entry in zip(scen, found) if entry is not None]
        if not hits:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), None
        rows = np.concatenate([np.full(entry[0].size, i, dtype=np.int64) for i, entry in hits])
        states = np.concatenate([entry[0] for _, entry in hits])
        return rows, states, np.concatenate([entry[1] for _, entry in hits])

    def store(self, owner: np.ndarray, pool: tuple[np.ndarray, ...]) -> None:
        """Keep the pieces ``pool[·][j]`` built for pairs ``owner[j]`` = (row, state), each
        row's beside those kept for it before."""
        flat = np.concatenate([part.reshape(owner.shape[0], -1) for part in pool], axis=1)
        for row in np.unique(owner[:, 0]).tolist():
            mine = owner[:, 0] == row
            PIECE_CACHE.update(self._key(row), _merged(owner[mine, 1].copy(), flat[mine]))

    def unpack(self, flat: np.ndarray) -> list[np.ndarray]:
        """Flat pieces (n, size) → the arrays of :data:`PIECE_KEYS`, each (n, …)."""
        out, start = [], 0
        for _key, shape in self.layout():
            size = math.prod(shape)
            out.append(flat[:, start:start + size].reshape(flat.shape[0], *shape))
            start += size
        return out

    def _key(self, i: int) -> tuple:
        """Chunk row i's scenario key: what its pieces depend on."""
        return (self.vehicles[i], self.kt[i].tobytes(), self.fs, tuple(self.names))


Bundle = tuple[np.ndarray, ...]
"""A scenario's cached entries: its states (n,), then arrays (n, …) of theirs."""


def _merged(states: np.ndarray, *values: np.ndarray) -> Callable[[Bundle | None], Bundle]:
    """The change that adds ``states`` with their ``values`` to a scenario's bundle (states
    it has already, e.g. built by another thread meanwhile, stay as they are)."""
    def merge(old: Bundle | None) -> Bundle:
        if old is None:
            return (states, *values)
        new = ~np.isin(states, old[0])
        return (np.concatenate([old[0], states[new]]),
                *(np.concatenate([o, v[new]]) for o, v in zip(old[1:], values)))
    return merge

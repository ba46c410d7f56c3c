"""The road under each wheel, kept for the next run of the same few scenarios.

A dashboard re-runs its handful of cases on every slider change, and a pressure slider
changes neither the road, the speed nor the car's geometry: the wheels' road inputs
(:func:`fullcar.model.road.wheel_inputs`, about 0.2 ms per call of many small array operations)
are then the same as last time. Calls of up to :data:`CACHED_SCENARIOS` scenarios keep
theirs, at most :data:`CACHE_BYTES` in all, least recently used out first; larger calls
(sweeps) neither take from nor fill the cache. The arrays handed out are shared: callers
only read them (the solver and the contact walk do). They are not flagged read-only: numba
compiles a second version of every kernel for read-only arrays (measured: ~20 MB more
memory per process, and a first compile in the server after each install).
"""

from __future__ import annotations

import numpy as np

from ..caching import LRUCache
from ..model.road import RoadFeature, wheel_inputs

CACHED_SCENARIOS = 8
"""Largest call whose road inputs are kept (a dashboard's cases; a sweep's chunks are not)."""
CACHE_BYTES = 16 * 2**20
"""Road inputs kept in all (16 MiB: e.g. six calls of five 10 s scenarios at 1 kHz)."""

ROAD_CACHE: LRUCache[np.ndarray] = LRUCache(max_bytes=CACHE_BYTES, nbytes=lambda u: u.nbytes)


def road_inputs(roads: list[RoadFeature], lateral: np.ndarray, speed: np.ndarray,
                t_start: np.ndarray, wheelbase: np.ndarray, t: np.ndarray,
                contact_length: np.ndarray | None = None) -> np.ndarray:
    """:func:`fullcar.model.road.wheel_inputs` (same arguments, (N, 4, T) m), from the cache where
    the same call ran before. ``t`` is uniform (its first and last value and length say
    which)."""
    if len(roads) > CACHED_SCENARIOS:
        return wheel_inputs(roads, lateral, speed, t_start, wheelbase, t, contact_length)
    key = (tuple(roads), *(np.ascontiguousarray(a, dtype=float).tobytes()
                           for a in (lateral, speed, t_start, wheelbase)),
           t.size, float(t[0]), float(t[-1]),
           None if contact_length is None else np.asarray(contact_length, float).tobytes())
    u = ROAD_CACHE.get(key)
    if u is None:
        u = wheel_inputs(roads, lateral, speed, t_start, wheelbase, t, contact_length)
        ROAD_CACHE.put(key, u)
    return u

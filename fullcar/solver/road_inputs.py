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

A sweep's chunk varies pressures far more often than the road, the speed or the car's
geometry, so many of its scenarios have the same road input: larger calls evaluate each
distinct input once and copy it to the scenarios that share it
(:func:`road_inputs_and_span`), and say over which samples the road changes from those
distinct rows alone (the solver would otherwise scan all N × 4 × T values for it).
"""

from __future__ import annotations

import numpy as np

from ..caching import LRUCache
from ..model.road import RoadFeature, wheel_inputs
from ._kernels.linear import change_span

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


def _distinct(roads: list[RoadFeature], lateral: np.ndarray, speed: np.ndarray,
              t_start: np.ndarray, wheelbase: np.ndarray, contact_length: np.ndarray | None
              ) -> tuple[np.ndarray, np.ndarray, tuple]:
    """Scenarios whose road inputs are the same (same road, lateral wheel positions (N, 4) m,
    speed (N,) m/s, start (N,) s, wheelbase (N,) m and contact lengths (N, 4) m): (the first
    scenario of each distinct input (D,), each scenario's distinct input (N,), both int; the
    distinct inputs' keys (D,), hashable)."""
    lat = np.ascontiguousarray(lateral, dtype=float)
    contact = (None,) * len(roads) if contact_length is None else \
        [row.tobytes() for row in np.ascontiguousarray(contact_length, dtype=float)]
    seen: dict[tuple, int] = {}
    which = np.empty(len(roads), dtype=np.int64)
    first: list[int] = []
    for i, key in enumerate(zip(roads, [row.tobytes() for row in lat],
                                np.asarray(speed, float).tolist(),
                                np.asarray(t_start, float).tolist(),
                                np.asarray(wheelbase, float).tolist(), contact)):
        j = seen.setdefault(key, len(seen))
        if j == len(first):
            first.append(i)
        which[i] = j
    return np.asarray(first, dtype=np.int64), which, tuple(seen)


def road_inputs_and_span(roads: list[RoadFeature], lateral: np.ndarray, speed: np.ndarray,
                         t_start: np.ndarray, wheelbase: np.ndarray, t: np.ndarray,
                         contact_length: np.ndarray | None = None,
                         last: dict | None = None) -> tuple[np.ndarray, tuple[int, int]]:
    """:func:`road_inputs` (same arguments; (N, 4, T) m) and the span of samples where any of
    them changes, (first, last) as :func:`fullcar.solver._kernels.linear.change_span` gives
    it for the whole array ((−1, −1): level throughout).

    Calls larger than :data:`CACHED_SCENARIOS` evaluate each distinct road input once
    (``_distinct``; a pressure sweep's chunk has one) and copy it to every scenario that
    shares it, and take the span from the distinct rows alone: the same values (each row is
    evaluated elementwise, whatever else is in the batch) without the work per scenario.
    ``last``: a dict the caller keeps over one run's chunks, holding the previous call's
    result: a chunk whose scenarios have the same road inputs, in the same pattern, as the
    one before (a pressure sweep's next sub-chunk) gets that same array back, neither
    evaluated nor written again (callers only read it, as the module says); where every
    scenario has the same input, a chunk of as many scenarios or fewer gets its leading rows
    (:func:`fullcar.analysis.sweep.sweep` keeps one memo over all its chunks). Why: writing
    (N, 4, T) is ~10 MB per sub-chunk of 31 scenarios of 10 s at 1 kHz, memory traffic the
    two cores share.
    """
    if len(roads) <= CACHED_SCENARIOS:
        u = road_inputs(roads, lateral, speed, t_start, wheelbase, t, contact_length)
        return u, change_span(u)
    first, which, keys = _distinct(roads, lateral, speed, t_start, wheelbase, contact_length)
    if first.size * 2 > len(roads):       # mostly distinct: nothing to share
        u = wheel_inputs(roads, lateral, speed, t_start, wheelbase, t, contact_length)
        return u, change_span(u)
    # One distinct input (a pressure sweep's): the memo's array serves any call of as many
    # scenarios or fewer, as its leading rows (a chunk's shorter last sub-chunk, the next
    # chunk's first), so a run writes it once, not once per change of sub-chunk size.
    one = first.size == 1
    key = (keys, b"" if one else which.tobytes(), t.size, float(t[0]), float(t[-1]))
    # The memo is one (key, u, span) entry, read and replaced whole: simulate's threads share
    # it, and a key read before another thread's update must not meet that thread's array.
    entry = None if last is None else last.get("entry")
    if entry is not None and entry[0] == key and (not one or entry[1].shape[0] >= len(roads)):
        u = entry[1]
        return (u if u.shape[0] == len(roads) else u[:len(roads)]), entry[2]
    u_d = wheel_inputs([roads[i] for i in first], lateral[first], speed[first],
                       t_start[first], wheelbase[first], t,
                       None if contact_length is None else contact_length[first])
    span = change_span(u_d)
    if first.size == 1:
        u = np.empty((len(roads), *u_d.shape[1:]))
        u[:] = u_d
    else:
        u = u_d[which]
    if last is not None:
        last["entry"] = (key, u, span)
    return u, span

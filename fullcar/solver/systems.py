"""Each scenario's all-on-road system, ready for the solver: state space
(:mod:`fullcar.model.equations`), output rows, the contact guards (:mod:`fullcar.solver.contact`)
and A's eigen-decomposition — none of which depends on the road or the speed. Small runs keep theirs
per (car, tyre stiffnesses, outputs), so a re-run of the same cars (the dashboard's, on a speed or
bump change) builds nothing again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..caching import LRUCache
from ..errors import InputError
from ..model.equations import output_matrices, state_space_full
from ..model.vehicle import Vehicle
from .contact import Guards, guards
from .linear import modes_of

SYSTEM_CACHE_SIZE = 256
"""Scenarios' systems kept across runs (≈ 20 kB each)."""


@dataclass(frozen=True)
class CarSystems:
    """N scenarios' linear systems ẋ = A x + B u + B_rate u̇, y = C x + D u + D_rate u̇: A
    (N, 14, 14), B and B_rate (N, 14, 4), C (N, p, 14), D and D_rate (N, p, 4); the sixteen
    guards; A = V Λ V⁻¹: ``lam`` (N, 14), ``vec`` and ``vinv`` (N, 14, 14), complex."""

    a: np.ndarray
    b: np.ndarray
    b_rate: np.ndarray
    c: np.ndarray
    d: np.ndarray
    d_rate: np.ndarray
    guards: Guards
    lam: np.ndarray
    vec: np.ndarray
    vinv: np.ndarray

    def row(self, i: int) -> CarSystems:
        """Scenario i alone (a batch of one; views)."""
        return self.rows(slice(i, i + 1))

    def rows(self, sl: slice) -> CarSystems:
        """Scenarios ``sl`` (a slice of the leading axis; views, C-contiguous as the whole)."""
        g = self.guards
        return CarSystems(self.a[sl], self.b[sl], self.b_rate[sl], self.c[sl], self.d[sl],
                          self.d_rate[sl],
                          Guards(g.h[sl], g.j[sl], g.r[sl], g.g0[sl], g.enabled[sl], g.index),
                          self.lam[sl], self.vec[sl], self.vinv[sl])


def _take(systems: CarSystems, index: np.ndarray) -> CarSystems:
    """Rows ``index`` (M,) of ``systems``, in that order, repeats allowed (copies)."""
    g = systems.guards
    return CarSystems(systems.a[index], systems.b[index], systems.b_rate[index],
                      systems.c[index], systems.d[index], systems.d_rate[index],
                      Guards(g.h[index], g.j[index], g.r[index], g.g0[index], g.enabled[index],
                             g.index),
                      systems.lam[index], systems.vec[index], systems.vinv[index])


def _shared(vehicles: list[Vehicle], kt: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Where one car (the same object) and at most half as many distinct tyre-stiffness rows
    as scenarios make the N systems: (the first scenario of each distinct row (D,), each
    scenario's row among those (N,)); None otherwise. A speed or bump sweep's chunk has one
    row, a pressure sweep's as many as scenarios (then this costs one np.unique of (N, 4))."""
    if len(vehicles) < 2 or any(v is not vehicles[0] for v in vehicles):
        return None
    _, first, inverse = np.unique(kt, axis=0, return_index=True, return_inverse=True)
    if first.size * 2 > len(vehicles):
        return None
    return first, inverse.reshape(-1)


def _stack(parts: list[CarSystems]) -> CarSystems:
    """Scenarios' systems one after another (copies: the guards' ``enabled`` is set per run,
    and must not reach the cached rows)."""
    def cat(get) -> np.ndarray:
        return np.concatenate([get(p) for p in parts])
    g = Guards(cat(lambda p: p.guards.h), cat(lambda p: p.guards.j), cat(lambda p: p.guards.r),
               cat(lambda p: p.guards.g0), cat(lambda p: p.guards.enabled), parts[0].guards.index)
    return CarSystems(cat(lambda p: p.a), cat(lambda p: p.b), cat(lambda p: p.b_rate),
                      cat(lambda p: p.c), cat(lambda p: p.d), cat(lambda p: p.d_rate), g,
                      cat(lambda p: p.lam), cat(lambda p: p.vec), cat(lambda p: p.vinv))


def build(vehicles: Sequence[Vehicle], kt: np.ndarray, names: Sequence[str],
          labels: Sequence[str] | None = None) -> CarSystems:
    """The systems of N scenarios (cars ``vehicles``, tyre stiffnesses ``kt`` (N, 4) N/m,
    outputs ``names``), in batched calls. A state-space matrix that is not finite is refused
    (InputError naming the scenario, from ``labels``) before the eigen-solver sees it."""
    vehicles = list(vehicles)
    a, b, b_rate = state_space_full(vehicles, kt)
    finite = np.isfinite(a).all(axis=(1, 2)) & np.isfinite(b).all(axis=(1, 2))
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        label = (labels[bad] if labels is not None else None) or "unnamed"
        raise InputError(f"simulate: a scenario ({label}) has a state-space matrix that is not "
                         "finite: its masses, stiffnesses or lengths are outside what the "
                         "model can represent")
    c, d, d_rate = output_matrices(vehicles, kt, list(names), system=(a, b, b_rate))
    return CarSystems(a, b, b_rate, c, d, d_rate, guards(vehicles, kt), *modes_of(a))


def car_systems(vehicles: Sequence[Vehicle], kt: np.ndarray, names: Sequence[str],
                labels: Sequence[str] | None = None, keep: bool = False) -> CarSystems:
    """:func:`build`, taking the systems of scenarios seen before from the cache and, with
    ``keep``, keeping the new ones there (for small runs: a sweep's would only push the
    dashboard's out); without ``keep``, scenarios that share their car and tyre stiffnesses
    share one build (``_shared``)."""
    vehicles = list(vehicles)
    kt = np.asarray(kt, dtype=float)
    if not keep:
        # Scenarios with the same car and tyres have the same system: built once (its eig
        # ~50 µs), copied to each (the values are a batch row's, whatever else the batch holds).
        shared = _shared(vehicles, kt)
        if shared is None:
            return build(vehicles, kt, names, labels)
        first, which = shared
        fresh = build([vehicles[i] for i in first], kt[first], names,
                      None if labels is None else [labels[i] for i in first])
        return _take(fresh, which)
    keys = [(v, kt[i].tobytes(), tuple(names)) for i, v in enumerate(vehicles)]
    found = SYSTEM_CACHE.get_many(keys)
    missing = [i for i, f in enumerate(found) if f is None]
    if len(missing) == len(keys):
        fresh = build(vehicles, kt, names, labels)
        SYSTEM_CACHE.put_many(zip(keys, [fresh.row(i) for i in range(len(keys))]))
        g = fresh.guards   # `enabled` is set per run: not the cached rows' array
        return replace(fresh, guards=replace(g, enabled=g.enabled.copy()))
    if missing:
        fresh = build([vehicles[i] for i in missing], kt[missing], names,
                      None if labels is None else [labels[i] for i in missing])
        new_rows = [fresh.row(j) for j in range(len(missing))]
        for j, i in enumerate(missing):
            found[i] = new_rows[j]
        SYSTEM_CACHE.put_many(zip([keys[i] for i in missing], new_rows))
    return _stack([f for f in found if f is not None])   # every one is, by now



SYSTEM_CACHE: LRUCache[CarSystems] = LRUCache(max_items=SYSTEM_CACHE_SIZE)

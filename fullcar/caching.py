"""One bounded, thread-safe, least-recently-used cache for what the solver keeps across runs.

The dashboard re-runs its handful of cases on every slider change, from several sessions'
threads at once: the solver keeps each scenario's all-on-road system
(:mod:`fullcar.solver.systems`), each contact state's one-step map
(:mod:`fullcar.solver.pieces`) and the wheels' road inputs (:mod:`fullcar.solver.road_inputs`)
for the next run. Each is an :class:`LRUCache`, bounded by a count of entries, by their bytes,
or both; the least recently used entry leaves first.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Iterable
from typing import Generic, TypeVar

V = TypeVar("V")
Key = object
"""A hashable key (tuples of frozen dataclasses, bytes and numbers here)."""


class LRUCache(Generic[V]):
    """A mapping of hashable keys to values, bounded by ``max_items`` entries and, with
    ``nbytes`` (value → its size in bytes), by ``max_bytes`` in all; every method takes the
    cache's lock, so sessions' threads may share one. A value larger than ``max_bytes`` is not
    kept. Values are handed out shared, not copied: callers only read them."""

    def __init__(self, max_items: int | None = None, max_bytes: int | None = None,
                 nbytes: Callable[[V], int] | None = None) -> None:
        if max_bytes is not None and nbytes is None:
            raise ValueError("LRUCache: max_bytes needs nbytes, the size of a value")
        self.max_items, self.max_bytes, self._nbytes = max_items, max_bytes, nbytes
        self._entries: OrderedDict[Key, V] = OrderedDict()
        self._held = 0
        self._lock = threading.Lock()

    def get(self, key: Key) -> V | None:
        """The value kept for ``key`` (now the most recently used), or None."""
        with self._lock:
            return self._touch(key)

    def get_many(self, keys: Iterable[Key]) -> list[V | None]:
        """:meth:`get` for each key, under one taking of the lock."""
        with self._lock:
            return [self._touch(k) for k in keys]

    def put(self, key: Key, value: V) -> None:
        """Keep ``value`` for ``key``, then drop the least recently used beyond the bounds."""
        self.put_many([(key, value)])

    def put_many(self, items: Iterable[tuple[Key, V]]) -> None:
        """:meth:`put` for each (key, value), under one taking of the lock."""
        with self._lock:
            for key, value in items:
                size = self._size(value)
                if self.max_bytes is not None and size > self.max_bytes:
                    continue
                old = self._entries.pop(key, None)
                if old is not None:
                    self._held -= self._size(old)
                self._entries[key] = value
                self._held += size
            self._evict()

    def update(self, key: Key, change: Callable[[V | None], V]) -> V:
        """Replace the value for ``key`` by ``change(old)`` (old None where there is none)
        atomically, and return it."""
        with self._lock:
            old = self._entries.pop(key, None)
            if old is not None:
                self._held -= self._size(old)
            value = change(old)
            self._entries[key] = value
            self._held += self._size(value)
            self._evict()
            return value

    def clear(self) -> None:
        """Forget every entry."""
        with self._lock:
            self._entries.clear()
            self._held = 0

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key: Key) -> bool:
        with self._lock:
            return key in self._entries

    @property
    def held_bytes(self) -> int:
        """Bytes held in all (0 without ``nbytes``)."""
        return self._held

    def _touch(self, key: Key) -> V | None:
        value = self._entries.get(key)
        if value is not None:
            self._entries.move_to_end(key)
        return value

    def _size(self, value: V) -> int:
        return self._nbytes(value) if self._nbytes is not None else 0

    def _evict(self) -> None:
        while self._entries and (
                (self.max_items is not None and len(self._entries) > self.max_items)
                or (self.max_bytes is not None and self._held > self.max_bytes)):
            _, old = self._entries.popitem(last=False)
            self._held -= self._size(old)

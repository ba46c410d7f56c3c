"""Settings a lab's server takes from its environment, checked once with a clear message.

The upload limit is the dashboard's, not the library's (:func:`fullcar.read_recording` has
its own ``max_bytes``, 1 GiB by default); ``fullcar serve`` checks it before starting."""

from __future__ import annotations

import math
import os
import threading

from fullcar.errors import InputError

UPLOAD_LIMIT_BYTES = 200 * 1024 * 1024
"""Default upload limit of the dashboard (200 MiB)."""

UPLOAD_LIMIT_ENV = "FULLCAR_UPLOAD_LIMIT_MB"
MAX_UPLOAD_LIMIT_MB = 2048.0


def mib_setting(env: str, default_bytes: int, low_mib: float, high_mib: float) -> int:
    """A size in bytes from the environment variable ``env`` (MiB, ``low_mib`` … ``high_mib``),
    or ``default_bytes`` where it is unset or blank.

    Raises InputError naming the variable for anything else (``inf``, ``0``, ``abc``): a
    limit that silently fell back, or that blanked every page, would hide the mistake."""
    raw = os.environ.get(env)
    if raw is None or raw.strip() == "":
        return default_bytes
    try:
        mib = float(raw)
    except ValueError:
        mib = math.nan
    if not (math.isfinite(mib) and low_mib <= mib <= high_mib):
        raise InputError(f"{env} must be a number of MiB from {low_mib:g} to {high_mib:g}, "
                         f"got {raw!r}")
    return int(mib * 1024 * 1024)


def upload_limit_bytes() -> int:
    """The upload limit in bytes: ``$FULLCAR_UPLOAD_LIMIT_MB`` (MiB, 1 … 2048) or 200 MiB
    (:func:`mib_setting`)."""
    return mib_setting(UPLOAD_LIMIT_ENV, UPLOAD_LIMIT_BYTES, 1.0, MAX_UPLOAD_LIMIT_MB)


UPLOAD_BUDGET_ENV = "FULLCAR_UPLOAD_BUDGET_MB"
UPLOAD_BUDGET_BYTES = 1024 * 1024 * 1024
"""Default memory the whole server gives uploads (1 GiB): files arriving, imports running,
recordings kept by sessions."""


def upload_budget_bytes() -> int:
    """The server-wide upload memory budget in bytes: ``$FULLCAR_UPLOAD_BUDGET_MB`` (MiB,
    16 … 65536) or 1 GiB (:func:`mib_setting`)."""
    return mib_setting(UPLOAD_BUDGET_ENV, UPLOAD_BUDGET_BYTES, 16.0, 65536.0)


class MemoryBudget:
    """Bytes the server's sessions may hold at once for one purpose, shared by every session
    (thread-safe: imports run in worker threads). :meth:`reserve` says no rather than
    overdraw."""

    def __init__(self, limit_bytes: int) -> None:
        self.limit_bytes = limit_bytes
        self.held_bytes = 0
        self._lock = threading.Lock()

    def reserve(self, n: int) -> bool:
        """Take ``n`` bytes if they fit (True), else take nothing (False)."""
        with self._lock:
            if self.held_bytes + n > self.limit_bytes:
                return False
            self.held_bytes += n
            return True

    def release(self, n: int) -> None:
        with self._lock:
            self.held_bytes = max(0, self.held_bytes - n)


_UPLOAD_MEMORY: MemoryBudget | None = None


def upload_memory() -> MemoryBudget:
    """The server's one upload budget (:func:`upload_budget_bytes`; 1 GiB when that setting
    is bad: uploads say so through :func:`upload_limit_bytes`' check)."""
    global _UPLOAD_MEMORY
    if _UPLOAD_MEMORY is None:
        try:
            limit = upload_budget_bytes()
        except InputError:
            limit = UPLOAD_BUDGET_BYTES
        _UPLOAD_MEMORY = MemoryBudget(limit)
    return _UPLOAD_MEMORY

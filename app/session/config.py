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


def upload_limit_bytes() -> int:
    """The upload limit in bytes: ``$FULLCAR_UPLOAD_LIMIT_MB`` (MiB, 1 … 2048) or 200 MiB.

    Raises ValueError naming the variable for anything else (``inf``, ``0``, ``abc``): a
    limit that silently fell back, or that blanked every page, would hide the mistake."""
    raw = os.environ.get(UPLOAD_LIMIT_ENV)
    if raw is None or raw.strip() == "":
        return UPLOAD_LIMIT_BYTES
    try:
        mib = float(raw)
    except ValueError:
        mib = math.nan
    if not (math.isfinite(mib) and 1.0 <= mib <= MAX_UPLOAD_LIMIT_MB):
        raise InputError(f"{UPLOAD_LIMIT_ENV} must be a number of MiB from 1 to "
                         f"{MAX_UPLOAD_LIMIT_MB:g}, got {raw!r}")
    return int(mib * 1024 * 1024)


UPLOAD_BUDGET_ENV = "FULLCAR_UPLOAD_BUDGET_MB"
UPLOAD_BUDGET_BYTES = 1024 * 1024 * 1024
"""Default memory the whole server gives uploads (1 GiB): files arriving, imports running,
recordings kept by sessions."""


def upload_budget_bytes() -> int:
    """The server-wide upload memory budget in bytes: ``$FULLCAR_UPLOAD_BUDGET_MB`` (MiB,
    16 … 65536) or 1 GiB. Raises InputError naming the variable for anything else."""
    raw = os.environ.get(UPLOAD_BUDGET_ENV)
    if raw is None or raw.strip() == "":
        return UPLOAD_BUDGET_BYTES
    try:
        mib = float(raw)
    except ValueError:
        mib = math.nan
    if not (math.isfinite(mib) and 16.0 <= mib <= 65536.0):
        raise InputError(f"{UPLOAD_BUDGET_ENV} must be a number of MiB from 16 to 65536, got "
                         f"{raw!r}")
    return int(mib * 1024 * 1024)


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

"""Settings a lab's server takes from its environment, checked once with a clear message.

The upload limit is the dashboard's, not the library's (:func:`fullcar.read_recording` has
its own ``max_bytes``, 1 GiB by default); ``fullcar serve`` checks it before starting."""

from __future__ import annotations

import math
import os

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

"""Stage 5, repairs: a logger's sentinels and empty fields in the value columns, filled so
the grid stays whole, every repair said."""

from __future__ import annotations

import numpy as np

SENTINELS = (-9999.0, -999.0, -99999.0)
"""Values loggers write for "no reading" (SensorLog's −9999)."""


def drop_sentinels(values: list[np.ndarray], names: list[str], warnings: list[str]) -> None:
    """A sentinel in a column whose other values all lie far inside it is a missing value,
    not a reading: set to NaN (then filled like an empty field), and said. In place."""
    for j, col in enumerate(values):
        for s in SENTINELS:
            hit = col == s
            if not hit.any():
                continue
            rest = col[~hit & np.isfinite(col)]
            if rest.size and float(np.max(np.abs(rest))) < 0.5 * abs(s):
                col = col.copy()
                col[hit] = np.nan
                values[j] = col
                warnings.append(f"Column '{names[j]}': {int(hit.sum())} values {s:g} taken "
                                "as missing (a logger's sentinel).")


def fill_missing(values: list[np.ndarray], names: list[str], warnings: list[str]) -> None:
    """Empty or invalid fields filled by linear interpolation between their neighbours (by
    row), said per column. In place; a column with no value at all is left as it is."""
    for j in range(len(values)):
        miss = ~np.isfinite(values[j])
        if miss.any() and not miss.all():
            col = values[j].copy()  # the parser's arrays may be read-only
            idx = np.flatnonzero(~miss)
            col[miss] = np.interp(np.flatnonzero(miss), idx, col[idx])
            values[j] = col
            warnings.append(f"Column '{names[j]}': {int(miss.sum())} empty or invalid "
                            "fields were filled by linear interpolation.")

"""What an upload's import may take, bounded before it starts (docs/deployment.md):
the estimate the server reserves from its upload budget (app/session/config.py), the import
held to it, and the files refused before any row is read. No widgets."""

from __future__ import annotations

from fullcar.recordings.recording import ReadOptions, Recording, read_with_options

MIN_BYTES_PER_ROW = 3
"""Fewest bytes a row of a large upload may take on average: each row becomes at least
16 bytes of samples (time and value), and the import's own peak is ~45 bytes a row, so a file
of 2-byte rows would need more than 20 times its size."""
ROW_CHECK_FROM = 1_000_000
"""Rows from which :data:`MIN_BYTES_PER_ROW` applies (a small file is cheap however dense)."""
IMPORT_BYTES_PER_ROW = 48
"""Import memory per row (bytes), measured: a 40 MB file of 20 M one-number rows peaked at
+850 MB (2026-12-22)."""


FINE_GRID_MAX_BYTES = 64 * 2**20
"""The most an upload's import gives an irregular clock's fine grid (bytes)."""


def fine_grid_bytes(data: bytes) -> int:
    """What an import of ``data`` may give an irregular clock's fine grid (bytes): the file's
    size, at most :data:`FINE_GRID_MAX_BYTES`. A phone's 100 Hz clock with 12 % jitter needs a
    2× grid, 20 bytes a row, within it; a clock with bursts 8× faster is cut, and the import's
    warning says which band may alias. Without this bound the importer's own (K × the bytes)
    let such a file peak at 1.33× what :func:`import_estimate` reserved (measured: 1 M rows,
    12.9 MB, 98 MB against 74 MB; now 55.5 MB of 86.6 MB)."""
    return min(len(data), FINE_GRID_MAX_BYTES)


def import_estimate(data: bytes) -> int:
    """Memory (bytes) an import of ``data`` may take at its peak: the bytes twice (decoded
    text), :data:`IMPORT_BYTES_PER_ROW` per row and an irregular clock's fine grid
    (:func:`fine_grid_bytes`, to which :func:`read_upload` holds the importer)."""
    return 2 * len(data) + IMPORT_BYTES_PER_ROW * data.count(b"\n") + fine_grid_bytes(data)


def read_upload(data: bytes, options: ReadOptions, name: str) -> Recording:
    """An upload's import, within what :func:`import_estimate` reserved for it."""
    return read_with_options(data, options, name=name, fine_grid_bytes=fine_grid_bytes(data))


def too_dense(data: bytes) -> str | None:
    """Why ``data`` is refused before an import (rows too short for their number), or None."""
    rows = data.count(b"\n")
    if rows >= ROW_CHECK_FROM and rows * MIN_BYTES_PER_ROW > len(data):
        return (f"{rows:,} rows in {len(data) / 1e6:.1f} MB, under {MIN_BYTES_PER_ROW} bytes a "
                f"row: each row becomes 16 bytes of samples or more, so such a file is "
                f"refused from {ROW_CHECK_FROM:,} rows")
    return None

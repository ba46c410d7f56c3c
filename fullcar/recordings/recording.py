"""Measured drive recordings: read CSV/TXT exports of accelerometers and DAQs, Excel .xlsx
workbooks (phyphox's default export) and zip archives of CSVs (Sensor Logger, phyphox).

:func:`read_recording` takes a path, bytes or a file object and returns a :class:`Recording`
on a uniform time base in SI units, or raises :class:`RecordingError` (a ``ValueError``)
naming the file, the line and column where it can, and what was expected. Every hint is
optional: what it has to guess (separator, decimal mark, header, time column and unit,
vertical channel, unit, sampling rate) it guesses and says so in ``Recording.warnings``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import IO, Any

import numpy as np

from ..analysis.metrics import SEED_SENSOR_HIGHPASS_HZ, highpass
from ..errors import RecordingError
from .importer.acceleration import to_si
from .importer.layout import find_layout
from .importer.lvm import apply_lvm, lvm_channels
from .importer.options import DELIMITERS, MAX_BYTES, ReadOptions, Vertical
from .importer.repair import SENTINELS, drop_sentinels, fill_missing
from .importer.source import open_source, source_label, table_size
from .importer.table import parse_table
from .importer.timebase import check_rate, uniform_time
from .importer.timecolumn import (
    DEFAULT_FS_HZ,
    MAX_ROWS,
    MEMORY_ALLOWANCE,
    MEMORY_MULTIPLE,
    Samples,
    check_samples,
    memory_limit,
    place_samples,
    samples_estimate,
)
from .importer.units import SEED_SENSITIVITY_MV_PER_MS2
from .importer.vertical import choose_vertical

__all__ = ["DEFAULT_FS_HZ", "MAX_BYTES", "MAX_ROWS", "MEMORY_ALLOWANCE", "MEMORY_MULTIPLE",
           "SEED_SENSITIVITY_MV_PER_MS2",
           "SENTINELS", "ReadOptions", "Recording", "RecordingError",
           "read_recording", "read_with_options"]

@dataclass
class Recording:
    """A measured recording on a uniform time base, SI units.

    Attributes:
        name: the file's name (or the name given).
        fs: sampling rate (Hz). t: (T,) time (s) from 0, uniform.
        acc: (T,) the vertical acceleration (m/s²), gravity included if the sensor had it.
        acc_column: the column ``acc`` came from.
        channels: every numeric column, name → (T,) array in SI units (time excluded).
        units: name → the SI unit of each channel.
        metadata: the preamble's key–value lines and how the file was read.
        warnings: plain sentences about guesses and repairs.
    """

    name: str
    fs: float
    t: np.ndarray
    acc: np.ndarray
    acc_column: str
    channels: dict[str, np.ndarray]
    units: dict[str, str]
    metadata: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Length in s."""
        return float(self.t[-1]) if self.t.size else 0.0

    def acc_dynamic(self, *, f_highpass: float = SEED_SENSOR_HIGHPASS_HZ) -> np.ndarray:
        """``acc`` with gravity and DC removed: mean removed, then a 2nd-order Butterworth
        high-pass at ``f_highpass`` Hz run forward and backward (zero phase), like the seed's
        sensor, whose response starts at 0.5 Hz."""
        return highpass(self.acc, self.fs, f_c=f_highpass)


# -- reading: the pipeline of fullcar.importer's stages ---------------------------------

def read_recording(source: str | os.PathLike[str] | bytes | IO[bytes] | IO[str], *,
                   time_column: str | int | None = None, time_unit: str | None = None,
                   column: str | int | None = None, unit: str | None = None,
                   sensitivity: float | None = None, count_scale: float | None = None,
                   fs: float | None = None, delimiter: str | None = None,
                   decimal: str | None = None, name: str | None = None,
                   max_bytes: int = MAX_BYTES, vertical: Vertical = "auto") -> Recording:
    """Read a measured recording (CSV or TXT; an .xlsx workbook's accelerometer sheet; a zip
    archive's accelerometer file, chosen by its name and said) into a :class:`Recording`.

    Args:
        source: a path, the file's bytes, or a binary/text file object.
        time_column: the time column's name or 0-based index; ``-1`` or "none" for a file
            without one (then ``fs`` gives the rate). Default: guessed by name, else the
            first steadily increasing column, else none.
        time_unit: "s", "ms", "µs" (or "us") or "ns"; default from the header or guessed.
        column: the vertical acceleration column's name or index; default: the one carrying
            gravity (mean ≈ 1 g), else a vertical name (z, acc_z, vertical), else the first.
        unit: "m/s²", "g", "mg", "mV" or "V" for ``column``; default from the header, else
            guessed from the gravity level, else m/s².
        sensitivity: mV per m/s² for a voltage channel (default the seed's 4.986).
        count_scale: ``unit`` per raw count for a logger writing counts (an MPU-6050 at
            ±2 g: 1/16384 with unit="g"), applied to every acceleration column.
        fs: sampling rate (Hz) of a file with no time column, or to resample onto.
        delimiter: ",", ";", "\\t" or " " (any whitespace); default sniffed.
        decimal: "." or ","; default sniffed.
        name: a label (default the file's name).
        max_bytes: refuse larger inputs (default :data:`MAX_BYTES`).
        vertical: "auto" (default): when the file has one sensor's x, y, z axes (2 or 3
            named so, or a headerless file's varying columns) that carry gravity together,
            the vertical is their projection on gravity's direction found from the
            low-passed signal (:mod:`fullcar.recordings.importer.orientation`), the mount's tilt
            reported —
            a tilted phone loses nothing; else, or when ``column`` is given, one column as
            the guesses above say. "axis": always one column. "gravity": always the
            projection (refused when the axes carry no steady gravity).

    The keywords are validated first, as one :class:`ReadOptions`
    (:func:`read_with_options` takes that object).

    Memory follows the file: an import takes at most :data:`MEMORY_MULTIPLE` (8) times the
    table's bytes plus :data:`MEMORY_ALLOWANCE` (32 MiB). A table whose rows are too short for
    that (a file of one-number rows, "1\\n": 2 bytes a row, 16 or more of samples) is refused
    before any row is parsed, its line count against
    :func:`~fullcar.recordings.importer.timecolumn.check_samples`' estimate; a phone's CSV
    (time + 3 axes, ~40 bytes a row) takes 2–3× its size. A clock so irregular that the
    samples are interpolated onto a grid up to 8× finer gets what the bound leaves beside
    that estimate for the grid: a finer grid than that is cut to fit, and the warnings say
    so.

    Raises:
        RecordingError: the input cannot be read or an option is invalid; the message names
            the file and, where it can, the line and column (or the option) and what was
            expected.
    """
    label = source_label(source, name)
    try:
        options = ReadOptions(time_column=time_column, time_unit=time_unit, column=column,
                              unit=unit, sensitivity=sensitivity, count_scale=count_scale,
                              fs=fs, delimiter=delimiter, decimal=decimal,
                              vertical=vertical, max_bytes=max_bytes)
    except RecordingError as exc:
        raise RecordingError(f"{label}: {exc}") from None
    return read_with_options(source, options, name=name)


def read_with_options(source: str | os.PathLike[str] | bytes | IO[bytes] | IO[str],
                      options: ReadOptions, *, name: str | None = None,
                      fine_grid_bytes: int | None = None) -> Recording:
    """:func:`read_recording` with the options as one validated :class:`ReadOptions` (what
    the recordings store and the dashboard's upload form keep).

    Args:
        source: a path, the file's bytes, or a binary/text file object (CSV or TXT, .xlsx,
            or a zip of CSVs).
        options: how to read it (time column, units, rate, delimiter, …; see
            :func:`read_recording`'s keywords).
        name: a label for the recording and its messages (default the file's name).
        fine_grid_bytes: the most an irregular clock's fine grid may take (bytes; what a
            server reserved for it beside the rest of the import). Its factor is cut to fit,
            and the warning says which band may then alias. None: what the importer's bound
            (K × the bytes + the allowance) leaves beside the samples' estimate.

    Returns:
        The :class:`Recording` on a uniform time base, in SI units (m/s², s, Hz).

    Raises:
        RecordingError: the input cannot be read; the message names the file and, where it
            can, the line and column and what was expected.
    """
    label = source_label(source, name)
    try:
        return _run_stages(source, options, name, fine_grid_bytes)
    except RecordingError as exc:
        msg = str(exc)
        raise RecordingError(msg if msg.startswith(label) or ":" in msg.split(" ")[0]
                             else f"{label}: {msg}") from None
    except MemoryError:
        raise RecordingError(f"{label}: too large to read in the memory free") from None
    # Any other exception is a bug in the importer, not a problem of the file: it propagates
    # with its type and traceback (the dashboard reports it as an internal error).


def _run_stages(source: Any, options: ReadOptions, name: str | None,
                fine_grid_bytes: int | None = None) -> Recording:
    """source → layout → table (an LVM file's channels by their Delta_X) → time base →
    repairs → uniform grid → vertical → SI."""
    warnings: list[str] = []
    src = open_source(source, name, options.max_bytes, warnings)
    label = src.label
    layout = find_layout(src.head_lines, options.delimiter, options.decimal, label, warnings)
    # The sample cap follows the bytes: at most MEMORY_MULTIPLE × the table + an allowance.
    rows, n_bytes = table_size(src.table)
    check_samples(rows, layout.n_cols, n_bytes, label)
    table = parse_table(src.table, src.encoding, layout, label, warnings)
    encoding, src_head = src.encoding, src.head_lines
    del src   # (the bytes of a file read whole)
    lvm = lvm_channels(src_head, layout.names, layout.delimiter)
    if lvm is not None:
        table, options = apply_lvm(table, lvm, options, label, warnings)
    raw = place_samples(table, options, layout.metadata, label, warnings)
    drop_sentinels(raw.values, raw.names, warnings)
    fill_missing(raw.values, raw.names, warnings)
    # The rate given, or one the clock stage measured (rows per tick of a coarse clock).
    hint = (options.fs or raw.rate) if raw.time_column is not None else None
    # An irregular clock's fine grid gets what the bound leaves beside the samples' estimate.
    budget = memory_limit(n_bytes) - samples_estimate(rows, layout.n_cols)
    if fine_grid_bytes is not None:   # (the caller's, where smaller)
        budget = min(budget, fine_grid_bytes)
    t_grid, values, rate = uniform_time(raw.t, raw.values, hint, warnings, budget)
    check_rate(float(raw.rate or rate), warnings)
    samples = Samples(t_grid, values, raw.names, raw.units, raw.time_column, raw.time_unit,
                      raw.rate or rate)
    del raw   # its clock (a column of its own) is not held beside the grid
    choice = choose_vertical(samples, table.names, options, label, warnings)
    si = to_si(samples, choice, options, layout.metadata, warnings)
    meta = dict(layout.metadata)
    meta.update({"delimiter": DELIMITERS[layout.delimiter], "decimal": layout.decimal,
                 "encoding": encoding,
                 "header": layout.has_header and not layout.names[0].startswith("column "),
                 "columns": table.names, "time_column": samples.time_column,
                 "time_unit": samples.time_unit, "acc_unit": si.acc_unit,
                 "first_data_line": layout.first + 1, "rows": table.n_rows})
    return Recording(name=label, fs=float(samples.rate or rate), t=t_grid, acc=si.acc,
                     acc_column=si.acc_column, channels=si.channels, units=si.units,
                     metadata=meta, warnings=warnings)

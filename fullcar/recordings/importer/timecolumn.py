"""Stage 4, the time base: which column is the clock, in which unit, and the samples
placed on it.

A time column is found by its name or unit ("t (s)", "timestamp", "millis"), of several the
one that ticks with the samples; without one, the first column that increases steadily (an
Android export without a header). Its unit comes from the header, else its magnitude (Unix
epoch in s or ms) and its steps. A file without a clock uses ``fs``, or a rate stated in the
preamble, or :data:`DEFAULT_FS_HZ` (said).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ...errors import RecordingError
from .layout import fs_from_metadata
from .options import ReadOptions
from .table import Table
from .units import TIME_SCALE, parse_unit, split_header

DEFAULT_FS_HZ = 100.0
"""Rate assumed, with a warning, for a file with no time column when no ``fs`` is given."""
MAX_ROWS = 100_000_000
"""Most samples a recording may have (100 M: 10 kHz for 2.7 hours)."""

_INTERVAL_NAMES = re.compile(r"^(dt|delta_?t|Δt|d_?t|interval|time_?diff|time_?delta|"
                             r"time_?since_?(last|prev\w*)|elapsed_?since_?(last|prev\w*))$",
                             re.I)
_TIME_NAMES = re.compile(r"^(t|time|timestamp|zeit|temps|tiempo|elapsed|seconds|secs?|"
                         r"time_?s|time_?ms|time_?us|millis|micros|epoch|unix)\b", re.I)
# Magnitudes of the acceleration vector, never one axis (Physics Toolbox's "TgF" is the total
# g-force beside gFx, gFy, gFz).
MAGNITUDE_NAMES = re.compile(r"abs|magnitude|norm|total|resultant|^tg[f]?$|^t_?g", re.I)


@dataclass
class Samples:
    """The value columns on the raw clock: ``t`` (rows,) in s (not yet uniform), ``values``,
    ``names`` and ``units`` of every column but the time; ``time_column`` its name (None
    without one), ``time_unit`` how it was read, ``rate`` the rate given or stated for a file
    without a clock (else None)."""

    t: np.ndarray
    values: list[np.ndarray]
    names: list[str]
    units: list[str | None]
    time_column: str | None
    time_unit: str
    rate: float | None


def place_samples(table: Table, options: ReadOptions, metadata: dict[str, object], label: str,
                  warnings: list[str]) -> Samples:
    """The :class:`Samples` of ``table``: its time column found and read in seconds, rows
    without a time dropped (said), or a clock made from the rate."""
    t_idx = find_time_column(table, options, label, warnings)
    if t_idx is not None and len(table.columns) < 2:
        raise RecordingError(f"{label}: only a time column; expected at least one "
                             "acceleration column")
    if table.n_rows < 2:
        raise RecordingError(f"{label}: only {table.n_rows} row of data; expected at least "
                             "two samples")
    if table.n_rows > MAX_ROWS:
        raise RecordingError(f"{label}: {table.n_rows:,} rows is more than the limit of "
                             f"{MAX_ROWS:,} samples; split the recording")
    value_idx = [i for i in range(len(table.names)) if i != t_idx]
    names = [table.names[i] for i in value_idx]
    units = [table.units[i] for i in value_idx]
    if t_idx is None:
        rate = options.fs or fs_from_metadata(metadata)
        if rate is None:
            rate = DEFAULT_FS_HZ
            warnings.append(f"No time column and no sampling rate: assumed {rate:g} Hz. Give "
                            "fs= (the recording's rate) for true times and frequencies.")
        elif options.fs is None:
            warnings.append(f"No time column: used the rate {rate:g} Hz stated in the file.")
        return Samples(np.arange(table.n_rows) / rate, list(table.columns), names, units,
                       None, "none (rate given)", float(rate))
    columns = table.columns
    # Rows whose time is missing cannot be placed; drop them.
    bad_t = ~np.isfinite(columns[t_idx])
    if bad_t.any():
        warnings.append(f"{int(bad_t.sum())} rows without a time value were dropped.")
        columns = [c[~bad_t] for c in columns]
    clock = columns[t_idx]
    interval = is_interval_column(table.names[t_idx], clock)
    if interval:
        # Time since the previous sample (Accelerometer Analyzer's 4th column): summed into
        # a clock; the first sample's interval (0, or the time since the start) is its time.
        clock = np.cumsum(np.where(np.isfinite(clock), clock, 0.0))
    scale, t_desc = _time_scale(clock, table.units[t_idx], table.names[t_idx],
                                options.time_unit, label, warnings)
    t_raw = clock * scale if scale != 1.0 else clock
    if interval:
        t_desc += ", summed from the intervals"
        warnings.append(f"Column '{table.names[t_idx]}' is the time since the previous sample "
                        f"(median {np.median(columns[t_idx]) * scale * 1e3:.4g} ms): summed "
                        "into the time base.")
    return Samples(t_raw, [columns[i] for i in value_idx], names, units, table.names[t_idx],
                   t_desc, None)


def find_time_column(table: Table, options: ReadOptions, label: str,
                     warnings: list[str]) -> int | None:
    """Index of the time column in ``table``, None when there is none."""
    names = table.names
    if options.no_time_column:
        return None
    if options.time_column is not None:
        return find_column(options.time_column, names, "time", label)
    parsed = [split_header(n) for n in names]
    named = [i for i, (base, u) in enumerate(parsed)
             if _TIME_NAMES.match(base.strip()) or (u in TIME_SCALE and
                                                    not MAGNITUDE_NAMES.search(base))]
    # Of several time columns (SensorLog has a GPS clock ticking once a second beside the
    # sensors' own), the one that ticks with the samples: the most distinct values.
    ticks = [np.unique(table.columns[i][np.isfinite(table.columns[i])]).size for i in named]
    if named:
        t_idx = named[int(np.argmax(ticks))]   # the first of equals
        if len(named) > 1:
            warnings.append(f"Of the time columns {', '.join(repr(names[i]) for i in named)}, "
                            f"'{names[t_idx]}' ticks with the samples: taken as the time.")
        return t_idx
    if len(table.columns) < 2:
        return None
    # No column is named as time: the first that increases steadily is the clock (an
    # Android export without a header puts a sensor id before it).
    found = next((i for i, c in enumerate(table.columns) if _looks_like_time(c)), None)
    if found is not None:
        warnings.append(f"Column '{names[found]}' increases steadily: taken as the time.")
        return found
    # Else a column of sample intervals (named so, or, without a header, whole numbers of
    # milliseconds that stay near one value while the other columns carry the signal).
    return next((i for i, c in enumerate(table.columns)
                 if is_interval_column(names[i], c)), None)


def is_interval_column(name: str, col: np.ndarray) -> bool:
    """True for a column of times since the previous sample: named so (dt, Δt, interval,
    time since last …), or unnamed ("column 4") holding whole numbers ≥ 0 — milliseconds
    of a logger's clock — whose median is between 1 and 1000 (1 kHz … 1 Hz), most within
    half and twice the median, and not at gravity's level in mg."""
    base = split_header(name)[0].strip()
    finite = col[np.isfinite(col)]
    if finite.size < 3 or np.any(finite < 0):
        return False
    if _INTERVAL_NAMES.match(base):
        return True
    if not re.fullmatch(r"column \d+", name) or np.any(np.mod(finite, 1) != 0):
        return False
    median = float(np.median(finite))
    near = np.mean((finite >= 0.5 * median) & (finite <= 2.0 * median))
    gravity = any(abs(median - level) < 0.15 * level for level in (1000.0,))   # (mg)
    return 1.0 < median <= 1000.0 and near >= 0.9 and not gravity and \
        not _looks_like_time(col)


def find_column(spec: str | int, names: list[str], what: str, label: str) -> int:
    """Index of the column ``spec`` (a name, its name without the unit, case-insensitive,
    or a 0-based index, negative from the end) in ``names``."""
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        if not -len(names) <= spec < len(names):
            raise RecordingError(f"{label}: {what} index {spec} is out of range; the table has "
                                 f"{len(names)} columns ({', '.join(names)})")
        return int(spec) % len(names)
    for i, n in enumerate(names):
        if n == spec or split_header(n)[0] == spec:
            return i
    low = [n.lower() for n in names]
    if str(spec).lower() in low:
        return low.index(str(spec).lower())
    raise RecordingError(f"{label}: no {what} column named {spec!r}; columns are "
                         f"{', '.join(names)}")


def _looks_like_time(col: np.ndarray) -> bool:
    """Mostly increasing with regular steps, as a clock is and a signal is not."""
    steps = np.diff(col[np.isfinite(col)])
    if steps.size < 2:
        return False
    pos = steps[steps > 0]
    return pos.size >= 0.95 * steps.size and float(np.std(pos)) < 0.5 * float(np.median(pos))


def _time_scale(values: np.ndarray, header_unit: str | None, name: str, time_unit: str | None,
                label: str, warnings: list[str]) -> tuple[float, str]:
    """(seconds per unit, how the unit was found) of the time column."""
    if time_unit is not None:
        unit = parse_unit(time_unit)
        if unit not in TIME_SCALE:   # (ReadOptions checked it; a guard for direct calls)
            raise RecordingError(f"{label}: time_unit must be s, ms, µs or ns, got "
                                 f"{time_unit!r}")
        return TIME_SCALE[unit], unit
    return _time_unit_guess(values, header_unit, name, warnings)


def _time_unit_guess(values: np.ndarray, header_unit: str | None, name: str,
                     warnings: list[str]) -> tuple[float, str]:
    """Scale to seconds and a description; epoch times are detected by magnitude."""
    finite = values[np.isfinite(values)]
    start = float(np.median(finite[:10])) if finite.size else 0.0
    if header_unit in TIME_SCALE:
        return TIME_SCALE[header_unit], header_unit
    low = name.lower()
    for unit, pattern in (("ms", r"(^|[^a-z])(ms|millis?)"), ("µs", r"(^|[^a-z])(us|µs|micros?)"),
                          ("ns", r"(^|[^a-z])ns($|[^a-z])")):
        if re.search(pattern, low):
            return TIME_SCALE[unit], unit
    if start > 1e11:  # Unix epoch in ms (after 1973)
        warnings.append(f"Time column '{name}' looks like Unix epoch milliseconds; read as ms.")
        return 1e-3, "ms (epoch)"
    if start > 1e8:   # Unix epoch in s (after 1973)
        warnings.append(f"Time column '{name}' looks like Unix epoch seconds.")
        return 1.0, "s (epoch)"
    steps = np.diff(finite)
    steps = steps[steps > 0]
    step = float(np.median(steps)) if steps.size else 1.0
    if step >= 0.5 and np.all(np.mod(finite[:100], 1) == 0):
        warnings.append(f"Time column '{name}' has no unit and whole-number steps of "
                        f"{step:g}: read as milliseconds (a rate of {1000 / step:g} Hz).")
        return 1e-3, "ms (guessed)"
    warnings.append(f"Time column '{name}' has no unit: read as seconds.")
    return 1.0, "s (guessed)"

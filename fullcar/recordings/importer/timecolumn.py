"""Stage 4, the time base: which column is the clock, in which unit, and the samples
placed on it.

A time column is found by its name or unit ("t (s)", "timestamp", "millis", "Device Time"),
of several the one that ticks with the samples, an elapsed one first (Sensor Logger's
``seconds_elapsed`` beside its ns epoch ``time``); without one, the first column that
increases steadily and is not a sample counter (an Android export without a header). Its
unit comes from the header, else its magnitude (Unix epoch in s, ms, µs or ns, checked by the
rate its step gives) and its steps; a GPS time of day hhmmss.ss is decoded, and a clock of
coarse resolution written on several rows per tick gives the rate from the rows per tick. A
sample counter (1, 2, 3, …) is a counter: the time is the count over ``fs`` or the preamble's
rate. A file without a clock uses ``fs``, or a rate stated in the preamble, or
:data:`DEFAULT_FS_HZ` (said); a stated rate the time column contradicts is said.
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
"""Most samples a recording may have (100 M: 10 kHz for 2.7 hours), whatever the file's size;
:func:`check_samples` bounds them by the file's bytes first."""
MEMORY_MULTIPLE = 8
"""K: an import may take at most K times the table's bytes, plus :data:`MEMORY_ALLOWANCE`."""
MEMORY_ALLOWANCE = 32 * 1024 * 1024
"""The fixed part of the import's memory bound (32 MiB): a small file is cheap however
dense."""
BYTES_PER_SAMPLE = 24
"""Peak import memory per sample (bytes): three float64 copies. Measured (2026-12-22,
tracemalloc, samples counted as :func:`samples_estimate` does) 16.6 for a file of one-number
rows, 19 for a phone's time + 3 axes, 24 for the same with a jittery clock (resampled onto a
2× finer grid). A clock so irregular that its samples are interpolated onto a grid up to 8×
finer gets the rest of the bound for that grid
(``timebase.oversample_factor``: its factor is cut to fit, and said)."""


def samples_estimate(rows: int, n_cols: int) -> int:
    """Peak memory (bytes) an import of ``rows`` rows of ``n_cols`` columns may take: each
    row's columns and one more (the clock made for a file without one, or the vertical's
    own array) at :data:`BYTES_PER_SAMPLE`."""
    return rows * (n_cols + 1) * BYTES_PER_SAMPLE


def memory_limit(n_bytes: int) -> int:
    """The most memory (bytes) an import of a table of ``n_bytes`` may take: K × the bytes +
    the allowance (:data:`MEMORY_MULTIPLE`, :data:`MEMORY_ALLOWANCE`)."""
    return MEMORY_MULTIPLE * n_bytes + MEMORY_ALLOWANCE


def check_samples(rows: int, n_cols: int, n_bytes: int, label: str) -> None:
    """Refuse, before any row is parsed, a table whose rows (its line count, cheap to take)
    would hold more samples than its bytes pay for: a 2-byte row ("1\\n") becomes 16 bytes
    of samples or more (its value and a clock), so a file of such rows would take 20× its size
    or more. The bound: :func:`samples_estimate` ≤ :func:`memory_limit`, i.e. at most
    K = :data:`MEMORY_MULTIPLE` times the file plus :data:`MEMORY_ALLOWANCE` in memory (a
    phone's CSV, time + 3 axes at ~40 bytes a row, is estimated at 3× and measured at 2–3×;
    one column needs 6 bytes a row, "0.123\\n", beyond the allowance). Also refuses more
    than :data:`MAX_ROWS` rows.

    Raises RecordingError naming the file, its rows and the limit."""
    need, limit = samples_estimate(rows, n_cols), memory_limit(n_bytes)
    if need > limit:
        cols = f"{n_cols} column{'s' if n_cols != 1 else ''}"
        raise RecordingError(
            f"{label}: {rows:,} rows of {cols} in {n_bytes / 1e6:.1f} MB would take up to "
            f"{need / 1e6:,.0f} MB to import, more than the limit of {MEMORY_MULTIPLE}× the "
            f"file plus {MEMORY_ALLOWANCE / 2**20:.0f} MiB ({limit / 1e6:,.0f} MB): rows this "
            f"short hold more samples than their bytes (each value takes "
            f"{BYTES_PER_SAMPLE} bytes while imported). Split the recording, or export it "
            "at a lower rate")
    if rows > MAX_ROWS:
        raise RecordingError(f"{label}: {rows:,} rows is more than the limit of "
                             f"{MAX_ROWS:,} samples; split the recording")

_INTERVAL_NAMES = re.compile(r"^(dt|delta_?t|Δt|d_?t|interval|time_?diff|time_?delta|"
                             r"time_?since_?(last|prev\w*)|elapsed_?since_?(last|prev\w*))$",
                             re.I)
_TIME_NAMES = re.compile(r"^(t|time|timestamp|zeit|temps|tiempo|elapsed|seconds|secs?|"
                         r"time_?s|time_?ms|time_?us|millis|micros|epoch|unix|utc)(?![a-z])|"
                         r"^(gps|device|utc|gmt|local|system|sensor|record|"
                         r"sample|elapsed)[\s_]?(time|timestamp)(?![a-z])", re.I)
_ELAPSED_NAMES = re.compile(r"elapsed|since[\s_]?(the[\s_]?)?(start|begin)|relative", re.I)
# Sensor Logger writes "time" (ns since 1970) beside "seconds_elapsed"; RaceChrono
# "timestamp" (Unix s) beside "elapsed_time": the elapsed clock is the one meant to be read.
_COUNTER_NAMES = re.compile(r"^(#|n|no|nr|num|number|idx|index|samples?|sample[\s_]?"
                            r"(no|nr|num|number|index|count)|count|counter|record|seq|"
                            r"sequence|frame|line)\.?$", re.I)
_TIME_OF_DAY_NAMES = re.compile(r"gps|utc|nmea|hhmmss|time[\s_]?of[\s_]?day|gmt", re.I)
PLAUSIBLE_RATE_HZ = (0.05, 100_000.0)
"""Sampling rates a car recording may have (Hz): a time unit implying another is wrong."""
# Magnitudes of the acceleration vector, never one axis (Physics Toolbox's "TgF" is the total
# g-force beside gFx, gFy, gFz).
MAGNITUDE_NAMES = re.compile(r"abs|magnitude|norm|total|resultant|^tg[f]?$|^t_?g", re.I)


@dataclass
class Samples:
    """The value columns on the raw clock: ``t`` (rows,) in s (not yet uniform), ``values``,
    ``names`` and ``units`` of every column but the time; ``time_column`` its name (None
    without one), ``time_unit`` how it was read, ``rate`` (Hz) the rate given or stated for
    a file without a clock or with a sample counter, or measured as rows per tick of a
    coarse clock (else None)."""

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
    stated = fs_from_metadata(metadata)
    counter = _counter_clock(table, t_idx, options, stated)
    if counter is not None:
        t_idx = counter
    value_idx = [i for i in range(len(table.names)) if i != t_idx]
    names = [table.names[i] for i in value_idx]
    units = [table.units[i] for i in value_idx]
    if t_idx is None:
        rate = options.fs or stated
        if rate is None:
            rate = DEFAULT_FS_HZ
            warnings.append(f"No time column and no sampling rate: assumed {rate:g} Hz. Give "
                            "fs= (the recording's rate) for true times and frequencies.")
        elif options.fs is None:
            warnings.append(f"No time column: used the rate {rate:g} Hz stated in the file.")
        clock = np.arange(table.n_rows, dtype=float)   # in place: no int64 copy beside it
        clock /= rate
        return Samples(clock, list(table.columns), names, units, None, "none (rate given)",
                       float(rate))
    columns = table.columns
    # Rows whose time is missing cannot be placed; drop them.
    bad_t = ~np.isfinite(columns[t_idx])
    if bad_t.any():
        warnings.append(f"{int(bad_t.sum())} rows without a time value were dropped.")
        columns = [c[~bad_t] for c in columns]
    if counter is not None:
        rate = float(options.fs or stated or DEFAULT_FS_HZ)
        _say_counter(table.names[t_idx], rate, options.fs is not None, stated is not None,
                     warnings)
        t_raw = (columns[t_idx] - columns[t_idx][0]) / rate
        return Samples(t_raw, [columns[i] for i in value_idx], names, units,
                       table.names[t_idx], f"sample counter at {rate:g} Hz", rate)
    t_raw, t_desc = _read_clock(columns[t_idx], table.names[t_idx], table.units[t_idx],
                                options, label, warnings)
    t_raw, rate = spread_repeats(t_raw, table.names[t_idx], warnings)
    if stated is not None and options.fs is None:
        _check_stated_rate(t_raw, stated, table.names[t_idx], warnings)
    return Samples(t_raw, [columns[i] for i in value_idx], names, units, table.names[t_idx],
                   t_desc, rate)


def _counter_clock(table: Table, t_idx: int | None, options: ReadOptions,
                   stated: float | None) -> int | None:
    """Index of a sample counter that sets the clock (by a rate given or stated), else None:
    the time column found when it only counts (1, 2, 3, … without a unit while a rate is
    known), or, without a time column, a column named or shaped as a counter."""
    if options.time_column is not None or options.no_time_column:
        return None
    if t_idx is not None:
        known_rate = options.fs is not None or stated is not None
        unitless = table.units[t_idx] is None and options.time_unit is None
        shaped = is_counter("", table.columns[t_idx])
        named = bool(_COUNTER_NAMES.match(split_header(table.names[t_idx])[0].strip())) \
            and is_counter(table.names[t_idx], table.columns[t_idx])
        return t_idx if (named or (shaped and known_rate and unitless)) else None
    return next((i for i, (n, c) in enumerate(zip(table.names, table.columns))
                 if is_counter(n, c) and (_COUNTER_NAMES.match(split_header(n)[0].strip())
                                          or options.fs is not None or stated is not None)),
                None)


def _say_counter(name: str, rate: float, given: bool, stated: bool,
                 warnings: list[str]) -> None:
    where = ("given (fs=)" if given else "stated in the file" if stated else
             "assumed: give fs= (the recording's rate) for true times and frequencies")
    warnings.append(f"Column '{name}' counts the samples (1, 2, 3, …): a counter, not a "
                    f"clock; the time is the count over the rate {rate:g} Hz {where}.")


def _read_clock(clock: np.ndarray, name: str, unit: str | None, options: ReadOptions,
                label: str, warnings: list[str]) -> tuple[np.ndarray, str]:
    """The time column in seconds and how it was read: intervals summed, a GPS time of day
    hhmmss.ss decoded, else scaled by its unit."""
    interval = is_interval_column(name, clock)
    if interval:
        # Time since the previous sample (Accelerometer Analyzer's 4th column): summed into
        # a clock; the first sample's interval (0, or the time since the start) is its time.
        summed = np.cumsum(np.where(np.isfinite(clock), clock, 0.0))
        scale, t_desc = _time_scale(summed, unit, name, options.time_unit, label, warnings)
        warnings.append(f"Column '{name}' is the time since the previous sample "
                        f"(median {np.median(clock) * scale * 1e3:.4g} ms): summed "
                        "into the time base.")
        return summed * scale, t_desc + ", summed from the intervals"
    if options.time_unit is None and unit is None and is_time_of_day(clock, name):
        warnings.append(f"Column '{name}' is a time of day written hhmmss(.ss) (a GPS or "
                        f"NMEA clock, {clock[0]:.2f} = {_hms(clock[0])}): read as such.")
        return hhmmss_seconds(clock), "hhmmss time of day"
    scale, t_desc = _time_scale(clock, unit, name, options.time_unit, label, warnings)
    return (clock * scale if scale != 1.0 else clock), t_desc


def is_time_of_day(col: np.ndarray, name: str) -> bool:
    """True for a GPS/NMEA time of day written as the number hhmmss(.ss): every value a valid
    time (minutes and seconds below 60), and the name says so (GPS, UTC, NMEA) or a minute's
    roll-over (…59 → …100, a step of 41) shows it."""
    finite = col[np.isfinite(col)]
    if finite.size < 3 or np.any(finite < 0) or np.any(finite >= 240000) or \
            float(np.max(finite)) < 100:
        return False
    whole = np.floor(finite)
    if np.any(np.mod(whole, 100) >= 60) or np.any(np.mod(whole // 100, 100) >= 60):
        return False
    steps = np.diff(whole)
    rollover = bool(np.any(np.isclose(np.mod(steps, 100), 41) & (steps > 0)))
    return rollover or bool(_TIME_OF_DAY_NAMES.search(name))


def hhmmss_seconds(col: np.ndarray) -> np.ndarray:
    """hhmmss.ss → seconds since midnight."""
    whole = np.floor(col)
    return (whole // 10000) * 3600 + np.mod(whole // 100, 100) * 60 + np.mod(whole, 100) + \
        (col - whole)


def _hms(v: float) -> str:
    w = int(v)
    return f"{w // 10000:02d}:{w // 100 % 100:02d}:{w % 100:02d}"


def spread_repeats(t: np.ndarray, name: str, warnings: list[str]
                   ) -> tuple[np.ndarray, float | None]:
    """A clock of coarse resolution (a GPS time of day to 1 s) written on several rows per
    value: the rate from the rows per tick (interior ticks, whole), and each tick's rows spread
    evenly over it, said. (t, rate); else (t, None) unchanged."""
    if t.size < 8:
        return t, None
    steps = np.diff(t)
    pos = steps[steps > 0]
    if pos.size < 2 or np.count_nonzero(steps == 0) < 0.5 * steps.size:
        return t, None
    tick = float(np.median(pos))
    if np.count_nonzero(np.abs(pos - tick) > 0.01 * tick) > 0.1 * pos.size:
        return t, None   # no single resolution: duplicates of an irregular clock
    starts = np.concatenate([[0], np.flatnonzero(steps > 0) + 1, [t.size]])
    runs = np.diff(starts)
    inner = runs[1:-1]
    if inner.size < 1:
        return t, None
    rate = float(inner.sum()) / (inner.size * tick)
    run = np.repeat(np.arange(runs.size), runs)     # each row's tick
    pos = np.arange(t.size) - starts[run]             # its place among the tick's rows
    out = t + pos * tick / runs[run]
    if runs.size > 2:   # the first tick's tail ends at the next tick; the last's head starts
        first, last = run == 0, run == runs.size - 1
        out[first] = t[first] + tick - (runs[0] - pos[first]) / rate
        out[last] = t[last] + pos[last] / rate
    warnings.append(f"Column '{name}' ticks every {tick:g} s with {inner.mean():.3g} rows per "
                    f"tick: the rate {rate:.4g} Hz is the rows per second, and each tick's "
                    "rows were spread evenly over it (the clock cannot place them closer).")
    return out, rate


def _check_stated_rate(t: np.ndarray, stated: float, name: str, warnings: list[str]) -> None:
    """Say when the time column and the rate stated in the preamble disagree (by > 2 %)."""
    steps = np.diff(t)
    steps = steps[steps > 0]
    if steps.size == 0:
        return
    measured = 1.0 / float(np.median(steps))
    if abs(measured - stated) > 0.02 * stated:
        warnings.append(f"The file states a rate of {stated:g} Hz, but its time column "
                        f"'{name}' steps at {measured:.4g} Hz: the time column was used. "
                        f"Give fs={stated:g} to resample at the stated rate, or time_unit= if "
                        "the column's unit was misread.")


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
        why = "ticks with the samples"
        elapsed = [i for i, n in zip(named, ticks) if _ELAPSED_NAMES.search(names[i])
                   and n >= 0.9 * max(ticks)]
        if elapsed and elapsed[0] != t_idx:
            t_idx, why = elapsed[0], "counts the time elapsed and ticks with the samples"
        if len(named) > 1:
            warnings.append(f"Of the time columns {', '.join(repr(names[i]) for i in named)}, "
                            f"'{names[t_idx]}' {why}: taken as the time.")
        return t_idx
    if len(table.columns) < 2:
        return None
    # No column is named as time: the first that increases steadily is the clock (an
    # Android export without a header puts a sensor id before it).
    found = next((i for i, c in enumerate(table.columns)
                  if _looks_like_time(c) and not is_counter(names[i], c)), None)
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


def _plausible_unit(step: float, unit: str) -> str:
    """``unit``, or, when its step gives an implausible rate, the unit whose rate is plausible
    and nearest 100 Hz (a clock since boot in ns has the magnitude of an epoch in ms)."""
    lo, hi = PLAUSIBLE_RATE_HZ
    if not step > 0 or lo <= 1 / (step * TIME_SCALE[unit]) <= hi:
        return unit
    fits = [u for u, sc in TIME_SCALE.items() if lo <= 1 / (step * sc) <= hi]
    return min(fits, key=lambda u: abs(np.log10(1 / (step * TIME_SCALE[u]) / 100.0)),
               default=unit)


def is_counter(name: str, col: np.ndarray) -> bool:
    """True for a sample counter: named so (sample, index, n, #, counter …) or whole
    numbers stepping by exactly 1 (1, 2, 3, …), never a clock."""
    base = split_header(name)[0].strip()
    finite = col[np.isfinite(col)]
    if finite.size < 3:
        return False
    steps = np.diff(finite[:10_000])
    whole = bool(np.all(np.mod(finite[:10_000], 1) == 0))
    # Named so, a counter still counts: whole numbers, increasing (a few samples may be lost).
    return whole and (bool(np.all(steps == 1)) or
                      (bool(_COUNTER_NAMES.match(base)) and bool(np.all(steps > 0))))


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
    steps = np.diff(finite)
    steps = steps[steps > 0]
    step = float(np.median(steps)) if steps.size else 1.0
    # Unix epoch (after 1973) by magnitude — s, ms, µs or ns since 1970 — if the step then
    # gives a plausible rate; else the unit whose rate is (a clock since boot in ns).
    for floor, unit, words in ((1e17, "ns", "nanoseconds"), (1e14, "µs", "microseconds"),
                               (1e11, "ms", "milliseconds"), (1e8, "s", "seconds")):
        if start > floor:
            unit = _plausible_unit(step, unit)
            scale = TIME_SCALE[unit]
            warnings.append(f"Time column '{name}' looks like Unix epoch {words} by its "
                            f"magnitude ({start:.6g}); read in {unit}: steps of "
                            f"{step * scale * 1e3:.4g} ms, {1 / (step * scale):.4g} Hz.")
            return scale, f"{unit} (epoch)"
    if step >= 0.5 and np.all(np.mod(finite[:100], 1) == 0):
        warnings.append(f"Time column '{name}' has no unit and whole-number steps of "
                        f"{step:g}: read as milliseconds (a rate of {1000 / step:g} Hz).")
        return 1e-3, "ms (guessed)"
    warnings.append(f"Time column '{name}' has no unit: read as seconds.")
    return 1.0, "s (guessed)"

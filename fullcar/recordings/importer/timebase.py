"""The importer's time base: drop duplicated and backward timestamps, refuse gaps, put every
column on a uniform grid bounded by the rows read."""

from __future__ import annotations

import re

import numpy as np

from ...errors import RecordingError

GAP_MIN_S = 1.0
GAP_MIN_STEPS = 100
"""A pause in the time column longer than both (s; sample steps) is a gap: never interpolated
across (the data there are unknown) and never allowed to inflate the grid."""
GRID_ROWS_MULTIPLE, GRID_MARGIN = 4, 10_000
"""The uniform grid holds at most 4× the rows read plus 10,000 samples: memory stays bounded by
the bytes read, whatever the time column says."""


def _refuse_gaps(t: np.ndarray, steps: np.ndarray, step: float) -> None:
    """RecordingError naming the first gap (its data row and times) when the time column
    pauses for longer than GAP_MIN_S and GAP_MIN_STEPS steps, or when the grid it implies
    would outgrow the rows read."""
    if steps.size == 0:
        return
    gap = np.flatnonzero(steps > max(GAP_MIN_S, GAP_MIN_STEPS * step))
    span_samples = (t[-1] - t[0]) / step if step > 0 else np.inf
    if gap.size == 0 and span_samples <= GRID_ROWS_MULTIPLE * t.size + GRID_MARGIN:
        return
    k = int(gap[0]) if gap.size else int(np.argmax(steps))
    raise RecordingError(
        f"the time column jumps from {t[k]:.6g} s to {t[k + 1]:.6g} s after data row {k + 1} "
        f"(a gap of {steps[k]:.6g} s, {steps[k] / step:,.0f} sample steps of "
        f"{step * 1e3:.4g} ms); a gap is not interpolated across. Split the file at the gap "
        "(or drop the rows after it) and import each part")


ANALYSIS_BANDS_HZ = (("the body modes", 1.0, 2.5), ("wheel hop", 7.0, 10.0))
"""What the analysis looks for in a car's vertical acceleration (Hz): the body's heave and
pitch modes, the wheels' hop (fullcar.analysis.metrics.DEFAULT_LOW_BAND_HZ, 5 Hz, parts
them)."""


def check_rate(fs: float, warnings: list[str]) -> None:
    """Say which analysis band a rate cannot show: a band above the Nyquist frequency fs/2
    is not in the recording at all (a 1 Hz GPS log shows nothing of a car's ride)."""
    missing = [f"{what} ({lo:g}–{hi:g} Hz)" for what, lo, hi in ANALYSIS_BANDS_HZ
               if hi > fs / 2]
    if missing:
        warnings.append(f"At {fs:.4g} Hz the recording holds frequencies up to {fs / 2:.4g} Hz "
                        f"only: it cannot show {' or '.join(missing)}; read anyway. A car's "
                        "ride needs 25 Hz or more.")


MAX_OVERSAMPLE = 8
"""The most an irregular clock's fine grid is finer than the output (:data:`OVERSAMPLED_MAX`)."""
OVERSAMPLED_MAX = 16_000_000
"""Irregular samples are interpolated onto a grid up to 8× finer than the output (at most
16 M points per column: 128 MB), then low-passed and decimated, so content above the output's
Nyquist frequency, present where the samples came faster, is filtered instead of aliased."""
OVERSAMPLE_BYTES_PER_POINT = 10
"""Peak memory of the fine grid per point (bytes): its interpolated column (8; the grid's
times are made a block at a time, :data:`INTERP_BLOCK`) and resample_poly's working copy
(measured 1.0 per point, tracemalloc, 8 M points; 2026-12-22)."""
INTERP_BLOCK = 1 << 16
"""Fine-grid points interpolated at a time: the block's times (two 512 kB arrays) are all the
interpolation holds beside its output."""


def oversample_factor(n: int, fs: float, steps: np.ndarray, budget: int | None) -> int:
    """The fine grid's factor k for an output of ``n`` samples at ``fs`` Hz from sampling
    intervals ``steps`` (s): k covers the fastest tenth of the intervals, k ≤
    :data:`MAX_OVERSAMPLE`, n·k ≤ :data:`OVERSAMPLED_MAX`, and n·k ·
    :data:`OVERSAMPLE_BYTES_PER_POINT` ≤ ``budget`` (bytes; None: no budget). At least 1."""
    fast = 1.0 / float(np.percentile(steps, 10))
    k = min(MAX_OVERSAMPLE, int(np.ceil(fast / fs - 1e-9)), OVERSAMPLED_MAX // max(n, 1))
    if budget is not None:
        k = min(k, int(budget // (OVERSAMPLE_BYTES_PER_POINT * max(n, 1))))
    return max(1, k)


def _interp_fine(n_fine: int, fs_fine: float, t0: np.ndarray, c: np.ndarray) -> np.ndarray:
    """np.interp(np.arange(n_fine) / fs_fine, t0, c) without the fine grid's times held whole:
    made and interpolated :data:`INTERP_BLOCK` points at a time (the same values: each time
    is the same product)."""
    out = np.empty(n_fine)
    for lo in range(0, n_fine, INTERP_BLOCK):
        hi = min(lo + INTERP_BLOCK, n_fine)
        out[lo:hi] = np.interp(np.arange(lo, hi) / fs_fine, t0, c)
    return out


def _resample_irregular(grid: np.ndarray, fs: float, t0: np.ndarray, data: list[np.ndarray],
                        steps: np.ndarray, warnings: list[str],
                        budget: int | None = None) -> list[np.ndarray]:
    """Every column of samples at times ``t0`` (s from the first) on the uniform ``grid``
    at ``fs``: linear interpolation onto a grid k× finer, where k covers the fastest tenth of
    the sampling intervals (:func:`oversample_factor`, within ``budget`` bytes), then
    scipy.signal.resample_poly (a Kaiser-windowed FIR anti-alias low-pass at fs/2, edges
    extended along a line) down to ``fs``. k = 1: linear interpolation alone, said; a k
    the budget cut below what the fast stretches need, said."""
    from scipy.signal import resample_poly

    n = grid.size
    k = oversample_factor(n, fs, steps, budget)
    wanted = oversample_factor(n, fs, steps, None)
    lo, hi = (float(v) * 1e3 for v in np.percentile(steps, [1, 99]))
    jitter = float(np.std(steps) / np.median(steps) * 100)
    where = (f"intervals {lo:.3g}–{hi:.3g} ms (1st–99th percentile), median "
             f"{float(np.median(steps)) * 1e3:.4g} ms, jitter {jitter:.0f} % rms")
    cut = (f" The faster stretches needed a {wanted * fs:g} Hz grid; the import's memory "
           f"bound (the file's size) allowed {k * fs:g} Hz, so content of those stretches "
           f"between {k * fs / 2:g} and {wanted * fs / 2:g} Hz may alias."
           if k < wanted else "")
    if k <= 1:
        warnings.append(f"Irregular sampling ({where}): interpolated linearly onto a uniform "
                        f"{fs:g} Hz grid.{cut}")
        return [np.interp(grid, t0, c) for c in data]
    warnings.append(f"Irregular sampling ({where}): interpolated onto a {k * fs:g} Hz grid, "
                    f"then low-passed at {fs / 2:g} Hz and decimated to a uniform {fs:g} Hz "
                    + (cut.lstrip() if cut else "(no aliasing from the faster stretches)."))
    return [resample_poly(_interp_fine(n * k, k * fs, t0, c), 1, k,
                          padtype="line")[:n] for c in data]


def uniform_time(t: np.ndarray, data: list[np.ndarray], fs_hint: float | None,
                 warnings: list[str], memory_budget: int | None = None
                 ) -> tuple[np.ndarray, list[np.ndarray], float]:
    """Drop duplicated and backward timestamps, then put every column on a uniform grid;
    an irregular clock's fine grid takes at most ``memory_budget`` bytes (None: no budget
    beyond :data:`OVERSAMPLED_MAX`)."""
    steps = np.diff(t)
    if not np.all(steps > 0):
        running = np.maximum.accumulate(t)
        back = np.concatenate([[False], t[1:] < running[:-1]])
        dup = np.concatenate([[False], t[1:] == running[:-1]])
        if back.any():
            warnings.append(f"{int(back.sum())} sample{'s' if back.sum() > 1 else ''} stepped "
                            "backward in time and were dropped.")
        if dup.any():
            warnings.append(f"{int(dup.sum())} duplicated timestamp"
                            f"{'s' if dup.sum() > 1 else ''} were dropped (the first sample of "
                            "each kept).")
        keep = ~back & ~dup
        t = t[keep]
        data = [c[keep] for c in data]
        steps = np.diff(t)
    if t.size < 2:
        raise RecordingError("fewer than two samples with increasing time")
    step = float(np.median(steps))
    deviation = steps - step   # (one temporary, made absolute in place)
    np.abs(deviation, out=deviation)
    irregular = int(np.count_nonzero(deviation > 0.05 * step))
    del deviation
    _refuse_gaps(t, steps, step)
    span = float(t[-1] - t[0])
    # Regular sampling: the rate from the whole span, which a median step would miss by the
    # clock's rounding; irregular: the median step's rate.
    # (a jittery clock's median step gives the rate to no more than 6 digits)
    fs = float(fs_hint) if fs_hint else ((t.size - 1) / span if not irregular else
                                         float(f"{1 / step:.6g}"))
    n = int(np.floor(span * fs + 1e-9)) + 1
    if n > GRID_ROWS_MULTIPLE * t.size + GRID_MARGIN:   # a rate given or measured, too fine
        k = int(np.argmax(steps))                        # for the span: memory stays bounded
        raise RecordingError(
            f"{t.size} samples over {span:.6g} s at {fs:g} Hz would make a grid of {n:,} "
            f"points, more than {GRID_ROWS_MULTIPLE}× the rows read; the time column jumps "
            f"from {t[k]:.6g} s to {t[k + 1]:.6g} s after data row {k + 1}. Split the file "
            "at the gap, or check fs= and the time unit")
    grid = np.arange(n, dtype=float)   # in place: no int64 copy beside it
    grid /= fs
    # Drift builds up slowly, so every 97th sample shows it (without three full-size temps).
    probe = np.arange(0, min(n, t.size), 97)
    drift = n != t.size or float(np.max(np.abs((t[probe] - t[0]) - grid[probe]))) > 0.25 / fs
    if irregular or (fs_hint and fs_hint < 0.99 * (t.size - 1) / span):
        if irregular:
            warnings.append(f"{irregular} of {t.size - 1} sample intervals differ from the "
                            f"median {step * 1e3:.4g} ms by more than 5 %.")
        return grid, _resample_irregular(grid, fs, t - t[0], data, steps, warnings,
                                          memory_budget), fs
    if fs_hint or drift:
        t0 = t - t[0]
        return grid, [np.interp(grid, t0, c) for c in data], fs
    return grid, [c[:n] for c in data], fs


_CLOCK = re.compile(r"^(\d{1,2}):(\d{1,2}):(\d{1,2})(?:([.:,_])(\d{1,9}))?$")
_DASHED = re.compile(r"^(\d{4})-(\d{1,2})-(\d{1,2})[ T_](\d{1,2})-(\d{1,2})-(\d{1,2})"
                     r"(?:[_.,](\d{1,9}))?$")
# AndroSensor's "YYYY-MO-DD HH-MI-SS_SSS".
_JAVA_DATE = re.compile(r"^[A-Z][a-z]{2} ([A-Z][a-z]{2}) (\d{1,2}) (\d{1,2}):(\d{2}):(\d{2})"
                        r"(?:\.(\d{1,9}))? ([A-Za-z]{1,5}(?:[+-]\d{1,2}:?\d{2})?|[+-]\d{4}) "
                        r"(\d{4})$")
# Java's Date.toString(), as Torque writes its GPS time: "Wed Feb 23 06:37:13 GMT+08:00 2022".
_MONTHS = {m: i + 1 for i, m in enumerate(("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul",
                                          "Aug", "Sep", "Oct", "Nov", "Dec"))}
_DATE_TIME_FORMATS = ("%d-%b-%Y %H:%M:%S.%f", "%d-%b-%Y %H:%M:%S", "%Y-%m-%d %H:%M:%S.%f %z",
                      "%Y/%m/%d %H:%M:%S.%f", "%Y/%m/%d %H:%M:%S", "%d.%m.%Y %H:%M:%S.%f",
                      "%d.%m.%Y %H:%M:%S", "%m/%d/%Y %H:%M:%S.%f", "%m/%d/%Y %H:%M:%S")


def _clock_fraction(sep: str | None, digits: str | None) -> float:
    """The part of a second after the seconds field: after "." or "," a decimal fraction;
    after ":" or "_" whole milliseconds when at most 3 digits (Physics Toolbox's
    "13:28:0:5" is 5 ms, not 0.5 s), else a fraction (its older "19:00:25:0160": 0.016 s)."""
    if not digits:
        return 0.0
    if sep in (":", "_") and len(digits) <= 3:
        return int(digits) / 1000.0
    return float("0." + digits)


def text_time_seconds(text: str) -> tuple[float, str] | None:
    """A time stamp written as text, in seconds, and what kind it was; None if it is not one.

    - Clock time ``h:m:s``, fields padded or not, with an optional part of a second: after
      ``.`` or ``,`` a fraction; after ``:`` or ``_`` milliseconds (``13:28:0:169``; four
      digits or more, Physics Toolbox's ``19:00:25:0160``, a fraction): seconds since
      midnight, kind "clock".
    - Date and time — ISO 8601 (``2018-04-08 10:31:37.097``, ``…T…+01:00``, ``… -0500``),
      ``16-Mar-2023 13:54:33.309`` (MATLAB, Torque), ``Wed Feb 23 06:37:13 GMT+08:00 2022``
      (Java), ``2021-05-03 10-22-05_123`` (AndroSensor) and a few others: seconds since
      1970-01-01 UTC (a time without a zone is taken as UTC: only differences matter
      here), kind "date".
    """
    s = text.strip()
    m = _CLOCK.match(s)
    if m:
        h, mi, sec, sep, frac = m.groups()
        if int(h) > 23 or int(mi) > 59 or int(sec) > 60:
            return None
        return int(h) * 3600 + int(mi) * 60 + int(sec) + _clock_fraction(sep, frac), "clock"
    if len(s) < 10:
        return None
    stamp = _date_time(s)
    return (stamp, "date") if stamp is not None else None


def _date_time(s: str) -> float | None:
    """Seconds since 1970 (UTC where no zone is given) of a date-time text, else None."""
    import datetime as _dt

    utc = _dt.UTC
    m = _JAVA_DATE.match(s)
    if m:
        mon, day, h, mi, sec, frac, zone, year = m.groups()
        if mon not in _MONTHS:
            return None
        try:
            stamp = _dt.datetime(int(year), _MONTHS[mon], int(day), int(h), int(mi), int(sec),
                                 tzinfo=utc)
        except ValueError:
            return None
        z = re.search(r"([+-])(\d{1,2}):?(\d{2})$", zone)
        offset = (1 if z.group(1) == "+" else -1) * (int(z.group(2)) * 3600 +
                                                     int(z.group(3)) * 60) if z else 0
        return stamp.timestamp() - offset + (float("0." + frac) if frac else 0.0)
    if not s[:1].isdigit():
        return None
    m = _DASHED.match(s)
    if m:
        y, mo, d, h, mi, sec, frac = m.groups()
        try:
            stamp = _dt.datetime(int(y), int(mo), int(d), int(h), int(mi), int(sec), tzinfo=utc)
        except ValueError:
            return None
        return stamp.timestamp() + _clock_fraction("_", frac)
    parsed = None
    try:
        parsed = _dt.datetime.fromisoformat(s)
    except ValueError:
        for fmt in _DATE_TIME_FORMATS:
            try:
                parsed = _dt.datetime.strptime(s, fmt)
                break
            except ValueError:
                continue
    if parsed is None:
        return None
    if parsed.tzinfo is None:
        parsed = parsed.replace(tzinfo=utc)
    return parsed.timestamp()

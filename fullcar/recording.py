"""Measured drive recordings: read CSV/TXT exports of accelerometers and DAQs.

:func:`read_recording` takes a path, bytes or a file object and returns a :class:`Recording`
on a uniform time base in SI units, or raises :class:`RecordingError` (a ``ValueError``)
naming the file, the line and column where it can, and what was expected. Every hint is
optional: what it has to guess (separator, decimal mark, header, time column and unit,
vertical channel, unit, sampling rate) it guesses and says so in ``Recording.warnings``.
"""

from __future__ import annotations

import codecs
import io
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

import numpy as np

from .errors import RecordingError
from .metrics import SEED_SENSOR_HIGHPASS_HZ, highpass
from .orientation import project_on_gravity
from .timebase import text_time_seconds, uniform_time
from .vehicle import GRAVITY

SEED_SENSITIVITY_MV_PER_MS2 = 4.986
"""The seed's IEPE accelerometer (CA-YD-185TNC, Table 2): 4.986 mV per m/s²."""
"""The seed's sensor's lower frequency limit (Table 2): the high-pass used to remove gravity
and DC before comparing a recording with a simulation."""
DEFAULT_FS_HZ = 100.0
"""Rate assumed, with a warning, for a file with no time column when no ``fs`` is given."""
MAX_BYTES = 1024 * 1024 * 1024
"""Largest file :func:`read_recording` reads by default (1 GiB; its ``max_bytes`` setting).
The dashboard's upload limit is separate and lower (200 MB, see ``app/uploads.py``)."""
MAX_ROWS = 100_000_000
"""Most samples a recording may have (100 M: 10 kHz for 2.7 hours)."""
UPLOAD_LIMIT_BYTES = 200 * 1024 * 1024
"""Default upload limit of the dashboard (200 MiB)."""

_SNIFF_BYTES = 256 * 1024
_LARGE_FILE = 8 * 1024 * 1024  # above this, a file on disk is parsed from its path
_DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab", " ": "whitespace"}
_UNIT_ALIASES = {
    "m/s^2": "m/s²", "m/s2": "m/s²", "m/s²": "m/s²", "ms-2": "m/s²", "ms^-2": "m/s²",
    "m s-2": "m/s²", "m*s^-2": "m/s²", "mps2": "m/s²",
    "g": "g", "gn": "g", "g0": "g", "mg": "mg", "milli-g": "mg", "millig": "mg",
    "mv": "mV", "v": "V",
    "s": "s", "sec": "s", "seconds": "s", "ms": "ms", "msec": "ms", "us": "µs", "µs": "µs",
    "μs": "µs", "usec": "µs", "ns": "ns",
}
_TIME_NAMES = re.compile(r"^(t|time|timestamp|zeit|temps|tiempo|elapsed|seconds|secs?|"
                         r"time_?s|time_?ms|time_?us|millis|micros|epoch|unix)\b", re.I)
_VERTICAL_NAMES = re.compile(r"(^|[^a-z])(z|az|acc_?z|accel_?z|z_?acc|vertical|vert)"
                             r"([^a-z]|$)", re.I)
# Magnitudes of the acceleration vector, never one axis (Physics Toolbox's "TgF" is the total
# g-force beside gFx, gFy, gFz).
_MAGNITUDE_NAMES = re.compile(r"abs|magnitude|norm|total|resultant|^tg[f]?$|^t_?g", re.I)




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

    def acc_dynamic(self, f_highpass: float = SEED_SENSOR_HIGHPASS_HZ) -> np.ndarray:
        """``acc`` with gravity and DC removed: mean removed, then a 2nd-order Butterworth
        high-pass at ``f_highpass`` Hz run forward and backward (zero phase), like the seed's
        sensor, whose response starts at 0.5 Hz."""
        return highpass(self.acc, self.fs, f_highpass)


# -- reading ----------------------------------------------------------------------------

def _source_bytes(source: Any, name: str | None, max_bytes: int) -> tuple[bytes, str]:
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        label = name or path.name
        try:
            size = path.stat().st_size
        except OSError as exc:
            raise RecordingError(f"{label}: cannot open the file ({exc.strerror})") from None
        if size > max_bytes:
            raise RecordingError(f"{label}: the file is {size / 1e6:.1f} MB, larger than the "
                                 f"limit of {max_bytes / 1e6:.0f} MB")
        try:
            return path.read_bytes(), label
        except OSError as exc:
            raise RecordingError(f"{label}: cannot read the file ({exc.strerror})") from None
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        label = name or "uploaded data"
    elif hasattr(source, "read"):
        label = name or str(getattr(source, "name", "uploaded file"))
        data = source.read(max_bytes + 1)
        if isinstance(data, str):
            data = data.encode("utf-8")
        if not isinstance(data, (bytes, bytearray)):
            raise RecordingError(f"{label}: the file object gave {type(data).__name__}, "
                                 "expected bytes or text")
        data = bytes(data)
    else:
        raise RecordingError(f"expected a path, bytes or a file object, got "
                             f"{type(source).__name__}")
    if len(data) > max_bytes:
        raise RecordingError(f"{label}: the data is larger than the limit of "
                             f"{max_bytes / 1e6:.0f} MB")
    return data, label


def _decode_head(data: bytes, label: str, warnings: list[str]) -> tuple[bytes, str, str]:
    """(data, encoding for the parser, the decoded head used for sniffing).

    Only the head is decoded: the table itself goes to the parser as bytes, so a 200 MB file
    is never held as a Python string too. UTF-16 files (rare) are re-encoded as UTF-8 first.
    """
    for bom, enc in ((codecs.BOM_UTF16_LE, "utf-16-le"), (codecs.BOM_UTF16_BE, "utf-16-be")):
        if data.startswith(bom):
            try:
                data = data[len(bom):].decode(enc).encode("utf-8")
            except UnicodeDecodeError as exc:
                raise RecordingError(f"{label}: starts with a {enc} byte-order mark but is not "
                                     f"valid {enc} (byte {exc.start})") from None
            break
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    head = data[:_SNIFF_BYTES]
    if b"\x00" in head:
        raise RecordingError(f"{label}: this is not a text file (it contains NUL bytes); "
                             "expected CSV or TXT exported from a logger")
    try:
        # Incremental, so a character cut at the head's end is not an error.
        return data, "utf-8", codecs.getincrementaldecoder("utf-8")().decode(head, final=False)
    except UnicodeDecodeError as exc:
        line = head[:exc.start].count(b"\n") + 1
        warnings.append(f"The file is not UTF-8 (first odd byte on line {line}); it was read "
                        "as Latin-1.")
        return data, "latin-1", head.decode("latin-1")


_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")


def _is_number(field_text: str) -> bool:
    return bool(_NUMBER.match(field_text.strip().strip('"').strip()))


def _split(line: str, delim: str) -> list[str]:
    if delim == " ":
        return line.split()
    parts = line.split(delim)
    return [p.strip().strip('"').strip("'").strip() for p in parts]


def _numeric_fields(fields: list[str]) -> int:
    return sum(1 for f in fields if _is_number(f))


def _sniff(lines: list[str], delimiter: str | None, decimal: str | None, label: str
           ) -> tuple[str, str, int, int]:
    """(delimiter, decimal, index of the first data line, number of columns)."""
    candidates = [delimiter] if delimiter else [",", ";", "\t", " "]
    best = None
    for delim in candidates:
        # Count, from the bottom of the head, the lines that split into the same number of
        # numeric fields: the table is the longest such run.
        widths, has_number, all_numbers = [], [], []
        for line in lines:
            if not line.strip():
                widths.append(-1)
                has_number.append(False)
                all_numbers.append(False)
                continue
            parts = _split(line, delim)
            if delim != " " and parts and parts[-1] == "":
                parts = parts[:-1]  # a trailing separator
            n_num = _numeric_fields(parts)
            # A data line is numbers, or mostly numbers beside text and empty fields (a
            # clock time, an activity label, LabVIEW's leading empty field).
            is_data = n_num > 0 and (n_num == len(parts) or
                                     (n_num >= 2 and 2 * n_num >= len(parts)))
            widths.append(len(parts) if is_data else 0)
            has_number.append(n_num > 0)
            all_numbers.append(n_num == len(parts) and n_num > 0)
        data_idx = [i for i, w in enumerate(widths) if w > 0]
        if not data_idx:
            continue
        # The modal width among numeric lines is the table's width.
        values, counts = np.unique([widths[i] for i in data_idx], return_counts=True)
        width = int(values[np.argmax(counts)])
        rows = [i for i in data_idx if widths[i] == width]
        # The table starts where the longest unbroken run of such lines starts: only a line
        # without any number breaks it (a header block's "***End_of_Header***"), not a
        # blank line or a row with an empty or odd field.
        start, run_start, run, longest = rows[0], rows[0], 0, 0
        for i, w in enumerate(widths[rows[0]:], start=rows[0]):
            if w == width:
                if run == 0:
                    run_start = i
                run += 1
                if run > longest:
                    longest, start = run, run_start
            elif w != -1 and not has_number[i]:
                run = 0
        # Rows entirely of numbers weigh first: a decimal comma must not make "," look like
        # the separator of a ";" table by splitting each number in two.
        full = sum(1 for i in rows if all_numbers[i])
        score = (full * width, len(rows) * width, width)
        if best is None or score > best[0]:
            best = (score, delim, start, width)
    if best is None:
        raise RecordingError(f"{label}: found no table of numbers; expected rows of numbers "
                             "separated by commas, semicolons, tabs or spaces")
    _, delim, first, width = best
    if decimal is None:
        decimal = "."
        if delim != ",":
            sample = [f for line in lines[first:first + 200] for f in _split(line, delim)]
            commas = sum(1 for f in sample if re.fullmatch(r"[+-]?\d*,\d+([eE][+-]?\d+)?", f))
            dots = sum(1 for f in sample if re.fullmatch(r"[+-]?\d*\.\d+([eE][+-]?\d+)?", f))
            if commas > dots:
                decimal = ","
    if delim == "," and decimal == ",":
        raise RecordingError(f"{label}: comma is both the separator and the decimal mark; "
                             "give delimiter= or decimal=")
    return delim, decimal, first, width


def _parse_unit(text: str) -> str | None:
    key = text.strip().lower().replace(" ", "")
    for k, v in _UNIT_ALIASES.items():
        if key == k.lower().replace(" ", ""):
            return v
    return None


def _split_header(name: str) -> tuple[str, str | None]:
    """'X (m/s^2)' → ('X', 'm/s²'); 'acc_z [g]' → ('acc_z', 'g'); 't_ms' → ('t_ms', 'ms').

    A bracketed unit that is not one of ours (rad/s, °, m) comes back as '?' + its text.
    """
    m = re.match(r"^(.*?)[\s_]*[\(\[\{]\s*([^\)\]\}]*)\s*[\)\]\}]\s*$", name)
    if m:
        unit = _parse_unit(m.group(2))
        return m.group(1).strip() or name, unit if unit else "?" + m.group(2).strip()
    m = re.match(r"^(.*?)[\s_/]+(m/s\^?2|m/s²|mg|g|mv|v|ms|us|µs|s)$", name, re.I)
    if m and m.group(1):
        return name, _parse_unit(m.group(2))
    return name, None


def _metadata(preamble: list[str]) -> dict[str, str]:
    meta: dict[str, str] = {}
    for line in preamble:
        m = re.match(r"^\s*[#;%]?\s*([^:=,;\t]{1,60}?)\s*[:=,;\t]\s*(.+?)\s*$", line)
        if m:
            meta[m.group(1).strip().strip('"')] = m.group(2).strip().strip('"')
    return meta


def _fs_from_metadata(meta: dict[str, str]) -> float | None:
    for key, value in meta.items():
        if re.search(r"sampl|rate|fs\b|frequency", key, re.I):
            m = re.search(r"(\d+(?:[.,]\d+)?)\s*(k?)hz", value, re.I) or \
                re.search(r"^(\d+(?:[.,]\d+)?)(\s*)$", value)
            if m:
                v = float(m.group(1).replace(",", "."))
                return v * (1000 if m.group(2).lower() == "k" else 1)
    return None


def _sensitivity_from_metadata(meta: dict[str, str]) -> float | None:
    """'Sensitivity: 4,986 mV/(m/s²)' in a DAQ preamble → 4.986 (mV per m/s²)."""
    for key, value in meta.items():
        if re.search(r"sensitiv", key, re.I):
            m = re.search(r"(\d+(?:[.,]\d+)?)\s*mV\s*/\s*\(?\s*m\s*/?\s*s", value, re.I)
            if m:
                return float(m.group(1).replace(",", "."))
    return None


def _read_table(data: bytes | Path, encoding: str, start_line: int, delim: str, decimal: str,
                n_cols: int, label: str, warnings: list[str]) -> list[np.ndarray]:
    """Parse rows from line ``start_line`` (0-based) on into ``n_cols`` float columns.

    Fast path: pandas' C parser on the bytes. If a row does not parse, a slower pass finds the
    bad rows, drops them with a warning naming their lines, and keeps the rest.
    """
    import pandas as pd

    sep = r"\s+" if delim == " " else delim
    try:
        frame = pd.read_csv(data if isinstance(data, Path) else io.BytesIO(data),
                            encoding=encoding, skiprows=start_line,
                            sep=sep, header=None, decimal=decimal, engine="c", dtype=float,
                            skip_blank_lines=True, usecols=range(n_cols), quotechar='"',
                            skipinitialspace=delim != " ")
        if frame.shape[1] == n_cols:
            # Column by column: no interleaved copy of the whole table.
            return [frame.iloc[:, j].to_numpy(dtype=float) for j in range(n_cols)]
    except UnicodeDecodeError:
        if encoding in ("utf-8", "utf-8-sig"):
            warnings.append("The file is not UTF-8 throughout; it was read as Latin-1.")
            return _read_table(data, "latin-1", start_line, delim, decimal, n_cols, label,
                               warnings)
    except (ValueError, pd.errors.ParserError, IndexError):
        pass
    if isinstance(data, Path):
        data = data.read_bytes()
    text = data.decode(encoding, errors="replace").replace("\r\n", "\n").replace("\r", "\n")
    body = text.split("\n", start_line)[-1] if start_line else text
    arr = _read_table_slow(body, start_line, delim, decimal, n_cols, label, warnings)
    return [np.ascontiguousarray(arr[:, j]) for j in range(n_cols)]


def _read_table_slow(body: str, start_line: int, delim: str, decimal: str, n_cols: int,
                     label: str, warnings: list[str]) -> np.ndarray:
    rows: list[list[float]] = []
    bad: list[tuple[int, int, str]] = []
    text_cells = [0] * n_cols
    first_text: dict[int, tuple[int, str]] = {}
    time_kinds: list[set[str]] = [set() for _ in range(n_cols)]
    first_time: dict[int, tuple[int, str]] = {}
    for offset, line in enumerate(body.splitlines()):
        if not line.strip():
            continue
        parts = _split(line, delim)
        if delim != " " and len(parts) > n_cols and all(p == "" for p in parts[n_cols:]):
            parts = parts[:n_cols]
        lineno = start_line + offset + 1
        if len(parts) != n_cols:
            bad.append((lineno, min(len(parts), n_cols) + 1,
                        f"{len(parts)} fields where the table has {n_cols}"))
            continue
        values = []
        for col, p in enumerate(parts, start=1):
            if p == "":
                values.append(math.nan)
                continue
            try:
                values.append(float(p.replace(decimal, ".") if decimal != "." else p))
            except ValueError:   # text in a number's place: a time stamp, or missing
                stamp = text_time_seconds(p)
                if stamp is not None:
                    values.append(stamp[0])
                    time_kinds[col - 1].add(stamp[1])
                    first_time.setdefault(col - 1, (lineno, p[:40]))
                    continue
                values.append(math.nan)
                text_cells[col - 1] += 1
                first_text.setdefault(col - 1, (lineno, p[:40]))
        rows.append(values)
    if not rows:
        lineno, col, why = bad[0] if bad else (start_line + 1, 1, "no rows")
        raise RecordingError(f"{label}: line {lineno}, column {col}: {why}")
    if bad:
        where = ", ".join(f"line {ln} column {c}" for ln, c, _ in bad[:5])
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        warnings.append(f"Dropped {len(bad)} row{'s' if len(bad) > 1 else ''} that could not "
                        f"be read ({where}{more}; first: {bad[0][2]}).")
    _say_text_cells(text_cells, first_text, len(rows), warnings)
    for j, kinds in enumerate(time_kinds):
        if kinds:
            lineno, text = first_time[j]
            what = ("clock times, read as seconds since midnight" if kinds == {"clock"} else
                    "dates and times, read as seconds since 1970 (UTC where no zone is given)")
            warnings.append(f"Column {j + 1} holds {what} (line {lineno}: {text!r}).")
    return np.asarray(rows, dtype=float)


def _say_text_cells(text_cells: list[int], first_text: dict[int, tuple[int, str]],
                    n_rows: int, warnings: list[str]) -> None:
    """One warning per column that held text where numbers were expected: a text column
    (mostly text: skipped) or a few stray cells (read as missing), with the first's line."""
    for j, count in enumerate(text_cells):
        if not count:
            continue
        lineno, text = first_text[j]
        if 2 * count >= n_rows:
            warnings.append(f"Column {j + 1} holds text (line {lineno}: {text!r}): skipped.")
        else:
            warnings.append(f"Column {j + 1}: {count} field{'s' if count > 1 else ''} not a "
                            f"number, read as missing (first at line {lineno}: {text!r}).")


_TIME_SCALE = {"s": 1.0, "ms": 1e-3, "µs": 1e-6, "ns": 1e-9}


def _time_unit_guess(values: np.ndarray, header_unit: str | None, name: str,
                     warnings: list[str]) -> tuple[float, str]:
    """Scale to seconds and a description; epoch times are detected by magnitude."""
    finite = values[np.isfinite(values)]
    start = float(np.median(finite[:10])) if finite.size else 0.0
    if header_unit in _TIME_SCALE:
        return _TIME_SCALE[header_unit], header_unit
    low = name.lower()
    for unit, pattern in (("ms", r"(^|[^a-z])(ms|millis?)"), ("µs", r"(^|[^a-z])(us|µs|micros?)"),
                          ("ns", r"(^|[^a-z])ns($|[^a-z])")):
        if re.search(pattern, low):
            return _TIME_SCALE[unit], unit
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


def _si_scale(unit: str | None, sensitivity: float | None, column: str,
              warnings: list[str]) -> tuple[float, str]:
    """Factor to m/s² for an acceleration unit."""
    if unit in (None, "m/s²"):
        return 1.0, "m/s²"
    if unit == "g":
        return GRAVITY, "m/s²"
    if unit == "mg":
        return GRAVITY / 1000, "m/s²"
    if unit in ("mV", "V"):
        sens = sensitivity
        if sens is None:
            sens = SEED_SENSITIVITY_MV_PER_MS2
            warnings.append(f"Column '{column}' is in {unit} and no sensitivity was given: used "
                            f"the seed's IEPE sensor, {sens} mV per m/s².")
        if not (np.isfinite(sens) and sens > 0):
            raise RecordingError(f"sensitivity must be > 0 mV per m/s², got {sens!r}")
        return (1.0 if unit == "mV" else 1000.0) / sens, "m/s²"
    raise RecordingError(f"unit {unit.lstrip('?')!r} of column '{column}' is not an "
                         "acceleration unit; "
                         "expected m/s², g, mg, mV or V")


def read_recording(source: str | os.PathLike[str] | bytes | IO[bytes] | IO[str], *,
                   time_column: str | int | None = None, time_unit: str | None = None,
                   column: str | int | None = None, unit: str | None = None,
                   sensitivity: float | None = None, fs: float | None = None,
                   delimiter: str | None = None, decimal: str | None = None,
                   name: str | None = None, max_bytes: int = MAX_BYTES,
                   vertical: Literal["axis", "gravity"] = "axis") -> Recording:
    """Read a measured recording (CSV or TXT) into a :class:`Recording`.

    Args:
        source: a path, the file's bytes, or a binary/text file object.
        time_column: the time column's name or 0-based index; ``-1`` or "none" for a file
            without one (then ``fs`` gives the rate). Default: guessed by name, else none.
        time_unit: "s", "ms", "µs" (or "us") or "ns"; default from the header or guessed.
        column: the vertical acceleration column's name or index; default: the one carrying
            gravity (mean ≈ 1 g), else a vertical name (z, acc_z, vertical), else the first.
        unit: "m/s²", "g", "mg", "mV" or "V" for ``column``; default from the header, else
            guessed from the gravity level, else m/s².
        sensitivity: mV per m/s² for a voltage channel (default the seed's 4.986).
        fs: sampling rate (Hz) of a file with no time column, or to resample onto.
        delimiter: ",", ";", "\\t" or " " (any whitespace); default sniffed.
        decimal: "." or ","; default sniffed.
        name: a label (default the file's name).
        max_bytes: refuse larger inputs (default :data:`MAX_BYTES`).
        vertical: "axis" (default) takes one column as the vertical, as ``column`` or the
            guesses above say; "gravity" projects the acceleration axes on gravity's
            direction found from the low-passed signal (:mod:`fullcar.orientation`), for a
            tilted mount, and reports the tilt.

    Raises:
        RecordingError: the input cannot be read; the message names the file and, where it
            can, the line and column and what was expected.
    """
    label = name or (Path(source).name if isinstance(source, (str, os.PathLike)) else
                     str(getattr(source, "name", "uploaded data")))
    if vertical not in ("axis", "gravity"):
        raise RecordingError(f"{label}: vertical must be 'axis' or 'gravity', got {vertical!r}")
    try:
        return _read(source, time_column, time_unit, column, unit, sensitivity, fs, delimiter,
                     decimal, name, max_bytes, vertical)
    except RecordingError as exc:
        msg = str(exc)
        raise RecordingError(msg if msg.startswith(label) or ":" in msg.split(" ")[0]
                             else f"{label}: {msg}") from None
    except MemoryError:
        raise RecordingError(f"{label}: too large to read in the memory free") from None
    # Any other exception is a bug in the importer, not a problem of the file: it propagates
    # with its type and traceback (the dashboard reports it as an internal error).


SENTINELS = (-9999.0, -999.0, -99999.0)
"""Values loggers write for "no reading" (SensorLog's −9999)."""


def _drop_sentinels(values: list[np.ndarray], v_names: list[str], warnings: list[str]) -> None:
    """A sentinel in a column whose other values all lie far inside it is a missing value,
    not a reading: set to NaN (then filled like an empty field), and said."""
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
                warnings.append(f"Column '{v_names[j]}': {int(hit.sum())} values {s:g} taken "
                                "as missing (a logger's sentinel).")


def _axis_set(candidates: list[int], v_names: list[str]) -> list[int]:
    """The columns that are one sensor's x, y, z: names equal but for their last x/y/z
    letter ("gFx", "gFy", "gFz"; "accelerometerAccelerationX(G)" …), the first such set in
    column order (SensorLog's raw accelerometer before its gravity and user-acceleration
    estimates). Without such names, the candidates as they are."""
    groups: dict[str, list[int]] = {}
    for j in candidates:
        base, unit = _split_header(v_names[j])
        m = re.search(r"[xyzXYZ](?=[^xyzXYZ]*$)", base)
        if m:
            key = base[:m.start()] + "?" + base[m.end():] + "|" + str(unit)
            groups.setdefault(key, []).append(j)
    for members in groups.values():
        letters = {_split_header(v_names[j])[0].lower() for j in members}
        if 2 <= len(members) <= 3 and len(letters) == len(members):
            return members
    return candidates


def _project_axes(values: list[np.ndarray], v_names: list[str], v_units: list[str | None],
                  axes: list[int], column: str | int | None, rate: float, label: str,
                  warnings: list[str]) -> int:
    """Append the projection of the acceleration ``axes`` on gravity as one more column
    (:func:`fullcar.orientation.project_on_gravity`) and return its index."""
    if column is not None:
        raise RecordingError(f"{label}: column= picks one axis and vertical='gravity' "
                             "projects the axes: give one of them")
    units = {v_units[j] for j in axes}
    if len(axes) < 2 or len(units) > 1:
        found = ", ".join(f"'{v_names[j]}'" for j in axes) or "none"
        raise RecordingError(f"{label}: vertical='gravity' needs two or three acceleration "
                             f"axes in one unit; found {found}")
    try:
        proj = project_on_gravity([values[j] for j in axes], rate)
    except ValueError as exc:
        raise RecordingError(f"{label}: {exc} in "
                             f"{', '.join(repr(v_names[j]) for j in axes)} (gravity removed?);"
                             " use vertical='axis'") from None
    listed = ", ".join(v_names[j] for j in axes)
    values.append(proj.vertical)
    v_names.append(f"vertical (projection of {listed} on gravity)")
    v_units.append(v_units[axes[0]])
    warnings[:] = [w for w in warnings if not w.startswith("Vertical acceleration taken")]
    warnings.append(f"Vertical acceleration: the projection of {listed} on gravity; the mount "
                    f"is tilted {proj.tilt_deg:.1f}° from '{v_names[axes[proj.nearest_axis]]}'"
                    f" and turned by up to {proj.drift_deg:.1f}° during the record.")
    return len(values) - 1


def _looks_like_time(col: np.ndarray) -> bool:
    """Mostly increasing with regular steps, as a clock is and a signal is not."""
    steps = np.diff(col[np.isfinite(col)])
    if steps.size < 2:
        return False
    pos = steps[steps > 0]
    return pos.size >= 0.95 * steps.size and float(np.std(pos)) < 0.5 * float(np.median(pos))


def _find_column(spec: str | int, names: list[str], what: str, label: str) -> int:
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        if not -len(names) <= spec < len(names):
            raise RecordingError(f"{label}: {what} index {spec} is out of range; the table has "
                                 f"{len(names)} columns ({', '.join(names)})")
        return int(spec) % len(names)
    for i, n in enumerate(names):
        if n == spec or _split_header(n)[0] == spec:
            return i
    low = [n.lower() for n in names]
    if str(spec).lower() in low:
        return low.index(str(spec).lower())
    raise RecordingError(f"{label}: no {what} column named {spec!r}; columns are "
                         f"{', '.join(names)}")


def _read(source, time_column, time_unit, column, unit, sensitivity, fs, delimiter, decimal,
          name, max_bytes, vertical) -> Recording:
    warnings: list[str] = []
    # A large file on disk goes to the parser by its path, so its bytes are never held in
    # memory whole; only its head is read here, for sniffing.
    big_path = None
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        try:
            big = path.is_file() and _LARGE_FILE < path.stat().st_size <= max_bytes
            if big:
                with open(path, "rb") as fh:
                    head_bytes = fh.read(2 * _SNIFF_BYTES)
                big = not head_bytes.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE))
        except OSError:
            big = False
        if big:
            big_path, label = path, name or path.name
            data = head_bytes
    if big_path is None:
        data, label = _source_bytes(source, name, max_bytes)
    if re.search(rb"\S", data) is None:  # (no copy of a large file, unlike data.strip())
        raise RecordingError(f"{label}: the file is empty; expected a table of numbers")
    bom = data.startswith(codecs.BOM_UTF8)
    data, encoding, head = _decode_head(data, label, warnings)
    if fs is not None and not (isinstance(fs, (int, float)) and math.isfinite(fs) and
                               0 < fs <= 1e6):
        raise RecordingError(f"{label}: fs must be a rate between 0 and 1 MHz, got {fs!r}")
    if delimiter is not None and delimiter not in _DELIMITERS:
        raise RecordingError(f"{label}: delimiter must be one of ',', ';', '\\t' or ' ', "
                             f"got {delimiter!r}")
    if decimal is not None and decimal not in (".", ","):
        raise RecordingError(f"{label}: decimal must be '.' or ',', got {decimal!r}")
    # Normalise line endings only in the head used for sniffing; pandas copes with the rest.
    head = head.replace("\r\n", "\n").replace("\r", "\n")
    head_lines = head.split("\n")
    if len(data) > _SNIFF_BYTES:
        head_lines = head_lines[:-1]  # the last line may be cut
    delim, dec, first, n_cols = _sniff(head_lines, delimiter, decimal, label)
    header_idx = first - 1
    while header_idx >= 0 and not head_lines[header_idx].strip():
        header_idx -= 1
    header: list[str] | None = None
    if header_idx >= 0:
        parts = _split(head_lines[header_idx], delim)
        if delim != " " and len(parts) > n_cols and all(p == "" for p in parts[n_cols:]):
            parts = parts[:n_cols]
        if len(parts) == n_cols and _numeric_fields(parts) == 0:
            header = parts
    preamble = head_lines[:header_idx if header is not None else first]
    meta: dict[str, Any] = dict(_metadata([p for p in preamble if p.strip()]))
    if header is None:
        header = [f"column {i + 1}" for i in range(n_cols)]
        warnings.append("No header line: columns are named by position.")
    header = [h if h else f"column {i + 1}" for i, h in enumerate(header)]
    source_for_table: bytes | Path = data
    if big_path is not None:
        source_for_table = big_path
        encoding = "utf-8-sig" if bom and encoding == "utf-8" else encoding
    table = _read_table(source_for_table, encoding, first, delim, dec, n_cols, label, warnings)
    del data, source_for_table
    # Columns that are entirely empty (e.g. after a trailing separator) carry nothing.
    cols = [i for i in range(n_cols) if not np.all(np.isnan(table[i]))]
    if not cols:
        raise RecordingError(f"{label}: every column is empty")
    names = [header[i] for i in cols]
    table = [table[i] for i in cols]
    parsed = [_split_header(n) for n in names]
    header_units = [u for _, u in parsed]

    # Time column.
    t_idx: int | None
    if (isinstance(time_column, str) and time_column.lower() == "none") or time_column == -1:
        t_idx = None
    elif time_column is not None:
        t_idx = _find_column(time_column, names, "time", label)
    else:
        named = [i for i, (base, u) in enumerate(parsed)
                 if _TIME_NAMES.match(base.strip()) or (u in _TIME_SCALE and
                                                        not _MAGNITUDE_NAMES.search(base))]
        # Of several time columns (SensorLog has a GPS clock ticking once a second beside
        # the sensors' own), the one that ticks with the samples: the most distinct values.
        ticks = [np.unique(table[i][np.isfinite(table[i])]).size for i in named]
        t_idx = named[int(np.argmax(ticks))] if named else None   # the first of equals
        if len(named) > 1 and t_idx is not None:
            warnings.append(f"Of the time columns {', '.join(repr(names[i]) for i in named)}, "
                            f"'{names[t_idx]}' ticks with the samples: taken as the time.")
        if t_idx is None and len(table) >= 2:
            # No column is named as time: the first that increases steadily is the clock
            # (an Android export without a header puts a sensor id before it).
            t_idx = next((i for i, c in enumerate(table) if _looks_like_time(c)), None)
            if t_idx is not None:
                warnings.append(f"Column '{names[t_idx]}' increases steadily: taken as the "
                                "time.")
    if t_idx is not None and len(table) < 2:
        raise RecordingError(f"{label}: only a time column; expected at least one "
                             "acceleration column")
    if table[0].size < 2:
        raise RecordingError(f"{label}: only {table[0].size} row of data; expected at least "
                             "two samples")
    n_rows = int(table[0].size)
    if n_rows > MAX_ROWS:
        raise RecordingError(f"{label}: {n_rows:,} rows is more than the limit of "
                             f"{MAX_ROWS:,} samples; split the recording")

    value_idx = [i for i in range(len(names)) if i != t_idx]
    # Rows whose time is missing cannot be placed; drop them.
    if t_idx is not None:
        bad_t = ~np.isfinite(table[t_idx])
        if bad_t.any():
            warnings.append(f"{int(bad_t.sum())} rows without a time value were dropped.")
            table = [c[~bad_t] for c in table]
        if time_unit is not None:
            tu = _parse_unit(time_unit)
            if tu not in _TIME_SCALE:
                raise RecordingError(f"{label}: time_unit must be s, ms, µs or ns, got "
                                     f"{time_unit!r}")
            scale, t_desc = _TIME_SCALE[tu], tu
        else:
            scale, t_desc = _time_unit_guess(table[t_idx], header_units[t_idx], names[t_idx],
                                             warnings)
        t_raw = table[t_idx] * scale if scale != 1.0 else table[t_idx]
        values = [table[i] for i in value_idx]
    else:
        values = table
        rate = fs or _fs_from_metadata(meta)
        if rate is None:
            rate = DEFAULT_FS_HZ
            warnings.append(f"No time column and no sampling rate: assumed {rate:g} Hz. Give "
                            "fs= (the recording's rate) for true times and frequencies.")
        elif fs is None:
            warnings.append(f"No time column: used the rate {rate:g} Hz stated in the file.")
        t_raw = np.arange(values[0].size) / rate
        t_desc = "none (rate given)"
    del table
    v_names = [names[i] for i in value_idx]
    v_units = [header_units[i] for i in value_idx]
    _drop_sentinels(values, v_names, warnings)
    # Empty fields in value columns: fill from neighbours so the grid stays whole.
    for j in range(len(values)):
        miss = ~np.isfinite(values[j])
        if miss.any() and not miss.all():
            col = values[j].copy()  # the parser's arrays may be read-only
            idx = np.flatnonzero(~miss)
            col[miss] = np.interp(np.flatnonzero(miss), idx, col[idx])
            values[j] = col
            warnings.append(f"Column '{v_names[j]}': {int(miss.sum())} empty or invalid "
                            "fields were filled by linear interpolation.")
    t_grid, values, rate = uniform_time(t_raw, values, fs if t_idx is not None else None,
                                         warnings)
    if t_idx is None:
        rate = float(fs or _fs_from_metadata(meta) or DEFAULT_FS_HZ)

    tilt_unit: str | None = None   # set where gravity is split between axes
    # The vertical acceleration column: not a magnitude, not in a non-acceleration unit.
    accel_like = [j for j, u in enumerate(v_units) if not (u and u.startswith("?")) and
                  u not in _TIME_SCALE]
    if column is None and not accel_like:
        found = ", ".join(f"'{n}'" for n in v_names)
        raise RecordingError(f"{label}: no acceleration column; the columns {found} are in "
                             "other units. Expected m/s², g, mg, mV or V (or name column=)")
    # A column that never changes (a sensor id, a status flag) is never the signal.
    varying = [j for j in accel_like if np.ptp(values[j]) > 0] or accel_like
    candidates = [j for j in varying if not _MAGNITUDE_NAMES.search(v_names[j])] or varying
    if column is not None:
        chosen = _find_column(column, names, "acceleration", label)
        if chosen not in value_idx:
            raise RecordingError(f"{label}: column {column!r} is the time column")
        a_j = value_idx.index(chosen)
    else:
        means = np.array([np.mean(values[j]) for j in candidates])
        g_levels = {"m/s²": GRAVITY, "g": 1.0, "mg": 1000.0}
        carrying = []
        for k, j in enumerate(candidates):
            u = v_units[j] or unit
            levels = [g_levels[u]] if u in g_levels else list(g_levels.values())
            if any(abs(abs(means[k]) - lv) < 0.15 * lv for lv in levels):
                carrying.append(j)
        named = [j for j in candidates if _VERTICAL_NAMES.search(_split_header(v_names[j])[0])]
        if len(carrying) == 1:
            a_j, why = carrying[0], "it carries gravity"
        elif named:
            a_j, why = named[0], "by its name"
        elif carrying:
            a_j, why = carrying[0], "it carries gravity"
        else:
            a_j, why = candidates[0], "the first acceleration column"
        warnings.append(f"Vertical acceleration taken from column '{v_names[a_j]}' ({why}).")
        norm = float(np.sqrt(np.sum(means ** 2))) if len(candidates) > 1 else 0.0
        tilted = [u for u, lv in g_levels.items() if abs(norm - lv) < 0.15 * lv]
        if not carrying and tilted:
            tilt_unit = tilted[0]   # gravity's level across the axes gives their unit
            # Gravity split between axes: a tilted mount. One axis is not the vertical.
            warnings.append(
                "No single column carries gravity, but together the columns "
                f"{', '.join(repr(v_names[j]) for j in candidates)} do (|mean| = {norm:.3g}): "
                "the sensor is tilted and the vertical lies between its axes. One axis "
                "underestimates the vertical; give column= and unit= to choose, or "
                "vertical='gravity' to project the axes on gravity.")
    if vertical == "gravity":
        a_j = _project_axes(values, v_names, v_units, _axis_set(candidates, v_names), column,
                            rate, label, warnings)

    # Units.
    acc_unit = _parse_unit(unit) if unit is not None else v_units[a_j]
    if unit is not None and acc_unit is None:
        raise RecordingError(f"{label}: unit must be m/s², g, mg, mV or V, got {unit!r}")
    raw = values[a_j]
    mean_abs = abs(float(np.mean(raw)))
    if acc_unit is None and tilt_unit is not None:
        acc_unit = tilt_unit
        warnings.append(f"Column '{v_names[a_j]}' has no unit: read as {acc_unit}, the unit in "
                        "which the axes together carry gravity.")
    elif acc_unit is None:
        if abs(mean_abs - 1.0) < 0.15:
            acc_unit = "g"
        elif abs(mean_abs - 1000.0) < 150:
            acc_unit = "mg"
        else:
            acc_unit = "m/s²"
        warnings.append(f"Column '{v_names[a_j]}' has no unit: read as {acc_unit} "
                        f"(mean {np.mean(raw):.4g}).")
    if sensitivity is None and acc_unit in ("mV", "V"):
        sensitivity = _sensitivity_from_metadata(meta)
        if sensitivity is not None:
            warnings.append(f"Sensitivity {sensitivity:g} mV per m/s² taken from the file's "
                            "preamble.")
    scale, _ = _si_scale(acc_unit, sensitivity, v_names[a_j], warnings)
    # Plausibility: a car body's acceleration stays within a few g.
    # (on a sample of at most ~100 000 points: a percentile sorts)
    p99 = float(np.percentile(np.abs(raw[::max(1, raw.size // 100_000)]), 99)) * scale
    if acc_unit == "g" and (abs(mean_abs - 1000) < 150 or p99 > 50 * GRAVITY):
        warnings.append(f"Column '{v_names[a_j]}' is labelled g but its values look like "
                        f"milli-g (mean {mean_abs:.4g}); check the unit (unit='mg').")
    elif acc_unit == "m/s²" and abs(mean_abs - 1.0) < 0.15 and np.std(raw) < 1.0:
        warnings.append(f"Column '{v_names[a_j]}' is read as m/s² but its mean is "
                        f"{mean_abs:.3g}, like gravity in g; check the unit (unit='g').")
    elif p99 > 100 * GRAVITY:
        warnings.append(f"Column '{v_names[a_j]}' reaches {p99 / GRAVITY:.0f} g, implausible "
                        "for a car body; check the unit and sensitivity.")
    acc = raw * scale
    # Clipping: runs of samples pinned at the extreme value.
    lo_v, hi_v = float(np.min(raw)), float(np.max(raw))
    # A smooth signal touches its extremes once or twice; a clipped one sits on them.
    pinned = [(v, int(np.sum(raw == v))) for v in {lo_v, hi_v}]
    pinned = [(v, c) for v, c in pinned if c >= 3]
    if pinned and hi_v > lo_v:
        n_clip = sum(c for _, c in pinned)
        at = " and ".join(f"{v:g}" for v, _ in sorted(pinned))
        warnings.append(f"{n_clip} samples sit at the extreme value{'s' if len(pinned) > 1 else ''}"
                        f" {at} {acc_unit}: the sensor was probably clipped there.")

    channels: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for j, n in enumerate(v_names):
        u = v_units[j] if j != a_j else acc_unit
        if u in ("m/s²", "g", "mg", "mV", "V"):
            s, si = _si_scale(u, sensitivity, n, warnings if j != a_j else [])
            channels[n], units[n] = (values[j] * s if s != 1.0 else values[j]), si
        else:
            channels[n] = values[j]
            units[n] = u[1:] if u and u.startswith("?") else (u or "unknown")
    meta.update({"delimiter": _DELIMITERS[delim], "decimal": dec, "encoding": encoding,
                 "header": header is not None and not header[0].startswith("column "),
                 "columns": names, "time_column": names[t_idx] if t_idx is not None else None,
                 "time_unit": t_desc, "acc_unit": acc_unit, "first_data_line": first + 1,
                 "rows": n_rows})
    return Recording(name=label, fs=float(rate), t=t_grid, acc=acc, acc_column=v_names[a_j],
                     channels=channels, units=units, metadata=meta, warnings=warnings)

"""Stage 2, layout: where the table is in the head of the file, how it is separated, and
what the preamble says.

The table is the longest unbroken run of lines that split into the same number of mostly
numeric fields (a LabVIEW header block, a DAQ's preamble and a header line come before it);
the separator is the one that gives the widest such table, numbers-only rows weighing first.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import RecordingError
from .units import split_header

_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")
MISSING_MARKERS = frozenset({"", "-", "--", "—", "nan", "-nan", "n/a", "na", "#n/a", "null",
                             "none", "nil", "inf", "-inf", "?"})
"""Fields loggers write for "no value" (Torque's "-", pandas' "NaN", Excel's "#N/A"), lower
case: neither a number nor text, so a row full of them is still a row of the table."""
_UNIT_WORDS = re.compile(
    r"^(s|sec|ms|us|µs|ns|min|h|hz|khz|g|mg|m/s\^?2|m/s²|m/s|km/h|kmh|kph|mph|m|mm|cm|km|"
    r"ft|deg|°|rad|rad/s|deg/s|°/s|dps|%|rpm|v|mv|a|ma|bar|mbar|kpa|pa|hpa|psi|°c|°f|c|f|"
    r"k|lux|db|nm|n|kg|l|l/h|sats|unix time|utc|gps time|1|-|\(.*\)|\[.*\])$", re.I)
"""What a units row under a header holds (RaceChrono's "unix time,,,s,m,m,deg,…")."""


@dataclass(frozen=True)
class Layout:
    """The table's shape: ``delimiter``, ``decimal``, ``first`` (0-based index of its first
    line), ``n_cols``, column ``names`` (by position when there is no header; ``has_header``)
    and the preamble's key–value ``metadata``."""

    delimiter: str
    decimal: str
    first: int
    n_cols: int
    names: list[str]
    has_header: bool
    metadata: dict[str, Any]


def find_layout(lines: list[str], delimiter: str | None, decimal: str | None, label: str,
                warnings: list[str]) -> Layout:
    """The :class:`Layout` of the file whose head is ``lines``."""
    delim, dec, first, n_cols = _sniff(lines, delimiter, decimal, label)
    header_idx = first - 1
    while header_idx >= 0 and not lines[header_idx].strip():
        header_idx -= 1
    # The header, and under it (RaceChrono, loggers) a units row and/or a source row: up to
    # three lines of the table's width without a number, the names the most varied.
    block: list[tuple[int, list[str]]] = []
    while header_idx >= 0 and len(block) < 3:
        parts = _header_fields(lines[header_idx], delim, n_cols)
        if parts is None:
            break
        block.insert(0, (header_idx, parts))
        header_idx -= 1
    header: list[str] | None = None
    header_line = first
    if block:
        # The names: of the rows that are not units, the most varied (a title row above
        # them, "Run 1,,,", and a source row below, "100: gps,…", repeat or leave empty).
        names_rows = [i for i, (_, row) in enumerate(block) if not _is_units_row(row)] or [0]
        k = max(names_rows, key=lambda i: (len({p for p in block[i][1] if p}), -i))
        header_line, header = block[k]
        # (rows above the names are the preamble's, e.g. LabVIEW's "***End_of_Header***")
        header = _with_units_row(header, [b for i, b in enumerate(block) if i > k], warnings)
    preamble = lines[:header_line]
    meta: dict[str, Any] = dict(_metadata([p for p in preamble if p.strip()]))
    if header is None:
        warnings.append("No header line: columns are named by position.")
    names = [h if h else f"column {i + 1}" for i, h in enumerate(header or [""] * n_cols)]
    return Layout(delim, dec, first, n_cols, dedupe_names(names, warnings), header is not None,
                  meta)


def _header_fields(line: str, delim: str, n_cols: int) -> list[str] | None:
    """The fields of a header-like line (the table's width, no number), else None."""
    if not line.strip():
        return None
    parts = split_fields(line, delim)
    if delim != " " and len(parts) > n_cols and all(p == "" for p in parts[n_cols:]):
        parts = parts[:n_cols]
    if len(parts) == n_cols + 1 and parts[-1].lower() == "comment":
        parts = parts[:n_cols]   # LabVIEW's trailing Comment column, empty in the rows
    if len(parts) == n_cols and _numeric_fields(parts) == 0:
        return parts
    return None


def _with_units_row(header: list[str], others: list[tuple[int, list[str]]],
                    warnings: list[str]) -> list[str]:
    """The names with the units of a units row among ``others`` (lines of the header block
    beside the names) appended as "name (unit)"; the rest of the block (a source row) is
    skipped. Each said with its line."""
    out = list(header)
    for idx, row in others:
        filled = [p for p in row if p]
        if _is_units_row(row):
            for i, unit in enumerate(row):
                if unit and unit != "-" and split_header(out[i])[1] is None:
                    out[i] = f"{out[i]} ({unit.strip('()[]')})"
            warnings.append(f"Line {idx + 1}, under the header, holds the columns' units "
                            f"({', '.join(dict.fromkeys(filled))[:80]}): read as their units.")
        else:
            warnings.append(f"Line {idx + 1}, under the header, is not data "
                            f"({', '.join(dict.fromkeys(filled))[:60]}…): skipped.")
    return out


def _is_units_row(row: list[str]) -> bool:
    """True when most filled fields of ``row`` are units (s, m/s, G, deg, unix time …)."""
    filled = [p for p in row if p]
    return bool(filled) and sum(1 for p in filled if _UNIT_WORDS.match(p)) >= 0.6 * len(filled)


def dedupe_names(names: list[str], warnings: list[str]) -> list[str]:
    """Repeated column names made unique ("speed", "speed #2"; the unit kept last, "x_acc #2
    (G)"), said: RaceChrono repeats "speed" and "device_update_rate" per source."""
    seen: dict[str, int] = {}
    out, repeated = [], []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        if seen[name] == 1:
            out.append(name)
            continue
        m = re.match(r"^(.*?)(\s*[\(\[].*[\)\]])$", name)
        new = (f"{m.group(1)} #{seen[name]}{m.group(2)}" if m and m.group(1)
               else f"{name} #{seen[name]}")
        out.append(new)
        repeated.append(new)
    if repeated:
        warnings.append(f"Repeated column names made unique: {', '.join(repeated[:6])}"
                        + (f" and {len(repeated) - 6} more." if len(repeated) > 6 else "."))
    return out


def split_fields(line: str, delim: str) -> list[str]:
    """The fields of one line, quotes and padding removed (" ": any run of whitespace)."""
    if delim == " ":
        return line.split()
    parts = line.split(delim)
    return [p.strip().strip('"').strip("'").strip() for p in parts]


def _is_number(field_text: str) -> bool:
    return bool(_NUMBER.match(field_text.strip().strip('"').strip()))


def _numeric_fields(fields: list[str]) -> int:
    return sum(1 for f in fields if _is_number(f))


def _line_widths(lines: list[str], delim: str
                 ) -> tuple[list[int], list[bool], list[bool], list[int]]:
    """Per line: its width if it is a data line (0 if not, -1 if blank), whether it holds a
    number, whether it holds only numbers (and missing markers), how many numbers."""
    widths, has_number, all_numbers, numbers = [], [], [], []
    for line in lines:
        if not line.strip():
            widths.append(-1)
            has_number.append(False)
            all_numbers.append(False)
            numbers.append(0)
            continue
        parts = split_fields(line, delim)
        if delim != " " and parts and parts[-1] == "":
            parts = parts[:-1]  # a trailing separator
        n_num = _numeric_fields(parts)
        n_text = len(parts) - n_num - sum(1 for p in parts
                                          if p.strip().strip('"').lower() in MISSING_MARKERS)
        # A data line is numbers and missing markers, or at least two numbers beside text (a
        # clock time, an activity label, LabVIEW's leading empty field; SensorLog and Torque
        # write more text columns than numbers).
        is_data = n_num > 0 and (n_text == 0 or n_num >= 2)
        widths.append(len(parts) if is_data else 0)
        has_number.append(n_num > 0)
        all_numbers.append(n_text == 0 and n_num > 0)
        numbers.append(n_num)
    return widths, has_number, all_numbers, numbers


def _longest_run_start(widths: list[int], has_number: list[bool], rows: list[int],
                       width: int) -> int:
    """Where the longest unbroken run of ``width``-wide lines starts: only a line without
    any number breaks it (a header block's "***End_of_Header***"), not a blank line or a row
    with an empty or odd field."""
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
    return start


SNIFF_LINES = 20_000
"""Lines of the head the separator and the table's start are sniffed from: a head of short
rows (2 bytes each: 131,072 lines in 256 kB) took 2.5 s of sniffing, four separators tried on
each line, before the import could even be refused."""


def _sniff(lines: list[str], delimiter: str | None, decimal: str | None, label: str
           ) -> tuple[str, str, int, int]:
    """(delimiter, decimal, index of the first data line, number of columns), from the
    first :data:`SNIFF_LINES` lines of the head."""
    lines = lines[:SNIFF_LINES]
    best = None
    for delim in [delimiter] if delimiter else [",", ";", "\t", " "]:
        widths, has_number, all_numbers, numbers = _line_widths(lines, delim)
        data_idx = [i for i, w in enumerate(widths) if w > 0]
        if not data_idx:
            continue
        # The modal width among numeric lines is the table's width.
        values, counts = np.unique([widths[i] for i in data_idx], return_counts=True)
        width = int(values[np.argmax(counts)])
        rows = [i for i in data_idx if widths[i] == width]
        start = _longest_run_start(widths, has_number, rows, width)
        # Rows entirely of numbers weigh first: a decimal comma must not make "," look like
        # the separator of a ";" table by splitting each number in two.
        # Then the most numbers read: whitespace splits a date-time in two (AndroSensor's
        # "2021-05-03 10-22-05_123" among ", " separated fields) without reading more.
        full = sum(1 for i in rows if all_numbers[i])
        score = (full * width, sum(numbers[i] for i in rows), width)
        if best is None or score > best[0]:
            best = (score, delim, start, width)
    if best is None:
        raise RecordingError(f"{label}: found no table of numbers; expected rows of numbers "
                             "separated by commas, semicolons, tabs or spaces")
    _, delim, first, width = best
    if decimal is None:
        decimal = _sniff_decimal(lines[first:first + 200], delim)
    if delim == "," and decimal == ",":
        raise RecordingError(f"{label}: comma is both the separator and the decimal mark; "
                             "give delimiter= or decimal=")
    return delim, decimal, first, width


def _sniff_decimal(lines: list[str], delim: str) -> str:
    """"," when more fields are written with a decimal comma than with a point."""
    if delim == ",":
        return "."
    sample = [f for line in lines for f in split_fields(line, delim)]
    commas = sum(1 for f in sample if re.fullmatch(r"[+-]?\d*,\d+([eE][+-]?\d+)?", f))
    dots = sum(1 for f in sample if re.fullmatch(r"[+-]?\d*\.\d+([eE][+-]?\d+)?", f))
    return "," if commas > dots else "."


def _metadata(preamble: list[str]) -> dict[str, str]:
    meta: dict[str, str] = {}
    for line in preamble:
        m = re.match(r"^\s*[#;%]?\s*([^:=,;\t]{1,60}?)\s*[:=,;\t]\s*(.+?)\s*$", line)
        if m:
            meta[m.group(1).strip().strip('"')] = m.group(2).strip().strip('"')
    return meta


_RATE_KEY = re.compile(r"sampl|rate|\bfs\b|^fs|fr[aeiou]{0,3}q|\bhz\b|\bsps\b|odr", re.I)
# "Sampling frequency", "Sample rate", "fs", "ODR", and misspelt ("Sampling freqeuncy").
_RATE_VALUE = re.compile(r"(\d+(?:[.,]\d+)?)\s*(k?)(?:hz|sps|s/s|samples?/s)\b", re.I)


def fs_from_metadata(meta: dict[str, Any]) -> float | None:
    """A sampling rate stated in the preamble, Hz: "Sample rate: 1 kHz", "fs=500",
    "Sampling freqeuncy: 500 Hz" (sic), "ODR: 400 sps", or inside a line
    ("Config: data_rate = 2000.0 Hz, filter = 488 Hz": the rate's, not the filter's)."""
    for key, value in meta.items():
        text = str(value)
        if _RATE_KEY.search(key):
            m = _RATE_VALUE.search(text) or re.search(r"^(\d+(?:[.,]\d+)?)(\s*)$", text)
            if m:
                return _rate(m)
        inner = re.search(r"(?:sampl\w*|\w*rate|fs|fr[aeiou]{0,3}q\w*)\s*[:=]?\s*"
                          r"(\d+(?:[.,]\d+)?)\s*(k?)(?:hz|sps|s/s)\b", text, re.I)
        if inner:
            return _rate(inner)
    return None


def _rate(m: re.Match[str]) -> float | None:
    v = float(m.group(1).replace(",", ".")) * (1000 if m.group(2).lower() == "k" else 1)
    return v if 0 < v <= 1e6 else None


def sensitivity_from_metadata(meta: dict[str, Any]) -> float | None:
    """'Sensitivity: 4,986 mV/(m/s²)' in a DAQ preamble → 4.986 (mV per m/s²)."""
    for key, value in meta.items():
        if re.search(r"sensitiv", key, re.I):
            m = re.search(r"(\d+(?:[.,]\d+)?)\s*mV\s*/\s*\(?\s*m\s*/?\s*s", str(value), re.I)
            if m:
                return float(m.group(1).replace(",", "."))
    return None

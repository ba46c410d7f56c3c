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

_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")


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
    header: list[str] | None = None
    if header_idx >= 0:
        parts = split_fields(lines[header_idx], delim)
        if delim != " " and len(parts) > n_cols and all(p == "" for p in parts[n_cols:]):
            parts = parts[:n_cols]
        if len(parts) == n_cols + 1 and parts[-1].lower() == "comment":
            parts = parts[:n_cols]   # LabVIEW's trailing Comment column, empty in the rows
        if len(parts) == n_cols and _numeric_fields(parts) == 0:
            header = parts
    preamble = lines[:header_idx if header is not None else first]
    meta: dict[str, Any] = dict(_metadata([p for p in preamble if p.strip()]))
    if header is None:
        warnings.append("No header line: columns are named by position.")
    names = [h if h else f"column {i + 1}" for i, h in enumerate(header or [""] * n_cols)]
    return Layout(delim, dec, first, n_cols, names, header is not None, meta)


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


def _line_widths(lines: list[str], delim: str) -> tuple[list[int], list[bool], list[bool]]:
    """Per line: its width if it is a data line (0 if not, -1 if blank), whether it holds a
    number, whether it holds only numbers."""
    widths, has_number, all_numbers = [], [], []
    for line in lines:
        if not line.strip():
            widths.append(-1)
            has_number.append(False)
            all_numbers.append(False)
            continue
        parts = split_fields(line, delim)
        if delim != " " and parts and parts[-1] == "":
            parts = parts[:-1]  # a trailing separator
        n_num = _numeric_fields(parts)
        # A data line is numbers, or mostly numbers beside text and empty fields (a clock
        # time, an activity label, LabVIEW's leading empty field).
        is_data = n_num > 0 and (n_num == len(parts) or (n_num >= 2 and 2 * n_num >= len(parts)))
        widths.append(len(parts) if is_data else 0)
        has_number.append(n_num > 0)
        all_numbers.append(n_num == len(parts) and n_num > 0)
    return widths, has_number, all_numbers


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


def _sniff(lines: list[str], delimiter: str | None, decimal: str | None, label: str
           ) -> tuple[str, str, int, int]:
    """(delimiter, decimal, index of the first data line, number of columns)."""
    best = None
    for delim in [delimiter] if delimiter else [",", ";", "\t", " "]:
        widths, has_number, all_numbers = _line_widths(lines, delim)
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
        full = sum(1 for i in rows if all_numbers[i])
        score = (full * width, len(rows) * width, width)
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


def fs_from_metadata(meta: dict[str, Any]) -> float | None:
    """A sampling rate stated in the preamble ("Sample rate: 1 kHz", "fs=500"), Hz."""
    for key, value in meta.items():
        if re.search(r"sampl|rate|fs\b|frequency", key, re.I):
            m = re.search(r"(\d+(?:[.,]\d+)?)\s*(k?)hz", str(value), re.I) or \
                re.search(r"^(\d+(?:[.,]\d+)?)(\s*)$", str(value))
            if m:
                v = float(m.group(1).replace(",", "."))
                return v * (1000 if m.group(2).lower() == "k" else 1)
    return None


def sensitivity_from_metadata(meta: dict[str, Any]) -> float | None:
    """'Sensitivity: 4,986 mV/(m/s²)' in a DAQ preamble → 4.986 (mV per m/s²)."""
    for key, value in meta.items():
        if re.search(r"sensitiv", key, re.I):
            m = re.search(r"(\d+(?:[.,]\d+)?)\s*mV\s*/\s*\(?\s*m\s*/?\s*s", str(value), re.I)
            if m:
                return float(m.group(1).replace(",", "."))
    return None

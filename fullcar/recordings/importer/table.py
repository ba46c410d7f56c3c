"""Stage 3, parsing: the table's rows into float columns.

Fast path: pandas' C parser on the bytes (or the path of a large file). If a row does not
parse, a slower pass reads line by line: a row of the wrong width is dropped and named, an
empty field or a stray text cell is missing, a column of text is skipped, a clock time or a
date-time is read as seconds (:func:`fullcar.recordings.importer.timebase.text_time_seconds`).
"""

from __future__ import annotations

import io
import math
from array import array
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from ...errors import RecordingError
from .layout import MISSING_MARKERS, Layout, split_fields
from .timebase import text_time_seconds
from .units import split_header


@dataclass(frozen=True)
class Table:
    """The columns that hold anything: ``names``, their header ``units`` (None when the
    header gives none, '?' + text for a unit not ours) and ``columns`` (each (rows,), NaN
    where a field was empty)."""

    names: list[str]
    units: list[str | None]
    columns: list[np.ndarray]

    @property
    def n_rows(self) -> int:
        return int(self.columns[0].size)


def parse_table(data: bytes | Path, encoding: str, layout: Layout, label: str,
                warnings: list[str]) -> Table:
    """The :class:`Table` of ``data`` laid out as ``layout``; entirely empty columns (after a
    trailing separator) are left out."""
    raw = _parse_columns(data, encoding, layout, label, warnings)
    keep = [i for i in range(layout.n_cols) if not np.all(np.isnan(raw[i]))]
    if not keep:
        raise RecordingError(f"{label}: every column is empty")
    names = [layout.names[i] for i in keep]
    return Table(names, [split_header(n)[1] for n in names], [raw[i] for i in keep])


def _parse_columns(data: bytes | Path, encoding: str, layout: Layout, label: str,
                   warnings: list[str]) -> list[np.ndarray]:
    import pandas as pd

    delim, n_cols = layout.delimiter, layout.n_cols
    try:
        frame = pd.read_csv(data if isinstance(data, Path) else io.BytesIO(data),
                            encoding=encoding, skiprows=layout.first,
                            sep=r"\s+" if delim == " " else delim, header=None,
                            decimal=layout.decimal, engine="c", dtype=float,
                            skip_blank_lines=True, usecols=range(n_cols), quotechar='"',
                            skipinitialspace=delim != " ", na_values=_NA_VALUES)
        if frame.shape[1] == n_cols:
            # Column by column: no interleaved copy of the whole table.
            return [frame.iloc[:, j].to_numpy(dtype=float) for j in range(n_cols)]
    except UnicodeDecodeError:
        if encoding in ("utf-8", "utf-8-sig"):
            warnings.append("The file is not UTF-8 throughout; it was read as Latin-1.")
            return _parse_columns(data, "latin-1", layout, label, warnings)
    except (ValueError, pd.errors.ParserError, IndexError):
        pass
    return _parse_lines(data, encoding, layout, label, warnings)


_NA_VALUES = sorted(MISSING_MARKERS | {m.upper() for m in MISSING_MARKERS} |
                   {m.capitalize() for m in MISSING_MARKERS} | {"NaN", "N/A", "#N/A"})
"""The missing markers as the C parser matches them (case by case)."""


class _Cells:
    """What the line-by-line pass met in each column besides numbers."""

    def __init__(self, n_cols: int) -> None:
        self.text = [0] * n_cols
        self.first_text: dict[int, tuple[int, str]] = {}
        self.time_kinds: list[set[str]] = [set() for _ in range(n_cols)]
        self.first_time: dict[int, tuple[int, str]] = {}

    def value(self, field_text: str, col: int, lineno: int, decimal: str) -> float:
        """The field as a number: empty → NaN; a time stamp → seconds; other text → NaN."""
        if field_text == "" or field_text.lower() in MISSING_MARKERS:
            return math.nan   # a logger's "no value" ("-", "NaN", "N/A"), not text
        try:
            return float(field_text.replace(decimal, ".") if decimal != "." else field_text)
        except ValueError:   # text in a number's place: a time stamp, or missing
            stamp = text_time_seconds(field_text)
            if stamp is not None:
                self.time_kinds[col].add(stamp[1])
                self.first_time.setdefault(col, (lineno, field_text[:40]))
                return stamp[0]
            self.text[col] += 1
            self.first_text.setdefault(col, (lineno, field_text[:40]))
            return math.nan

    def say(self, n_rows: int, warnings: list[str]) -> None:
        """One warning per column that held text where numbers were expected: a text column
        (mostly text: skipped) or a few stray cells (read as missing), with the first's
        line; one per column of time stamps."""
        for j, count in enumerate(self.text):
            if not count:
                continue
            lineno, text = self.first_text[j]
            if 2 * count >= n_rows:
                warnings.append(f"Column {j + 1} holds text (line {lineno}: {text!r}): skipped.")
            else:
                warnings.append(f"Column {j + 1}: {count} field{'s' if count > 1 else ''} not "
                                f"a number, read as missing (first at line {lineno}: {text!r}).")
        for j, kinds in enumerate(self.time_kinds):
            if kinds:
                lineno, text = self.first_time[j]
                what = ("clock times, read as seconds since midnight" if kinds == {"clock"} else
                        "dates and times, read as seconds since 1970 (UTC where no zone is "
                        "given)")
                warnings.append(f"Column {j + 1} holds {what} (line {lineno}: {text!r}).")


def _lines(data: bytes | Path, encoding: str) -> Iterator[str]:
    """The decoded lines of ``data`` one at a time (a path read as it goes): the text is never
    held whole beside the bytes. Old Mac line ends (CR alone) are split too."""
    fh: IO[bytes] = open(data, "rb") if isinstance(data, Path) else io.BytesIO(data)
    with fh:
        for raw in fh:
            text = raw.decode(encoding, errors="replace").rstrip("\n")
            text = text[:-1] if text.endswith("\r") else text
            if "\r" in text:   # old Mac line ends, CR alone
                yield from text.split("\r")
            else:
                yield text


def _parse_lines(data: bytes | Path, encoding: str, layout: Layout, label: str,
                 warnings: list[str]) -> list[np.ndarray]:
    """The line-by-line pass: each column gathered in an ``array('d')`` (8 bytes a value, not
    a Python float in a list), so memory stays near the file's size."""
    n_cols, delim = layout.n_cols, layout.delimiter
    columns = [array("d") for _ in range(n_cols)]
    bad: list[tuple[int, int, str]] = []
    cells = _Cells(n_cols)
    for index, line in enumerate(_lines(data, encoding)):
        if index < layout.first or not line.strip():
            continue
        parts = split_fields(line, delim)
        if delim != " " and len(parts) > n_cols and all(p == "" for p in parts[n_cols:]):
            parts = parts[:n_cols]
        lineno = index + 1
        if len(parts) != n_cols:
            bad.append((lineno, min(len(parts), n_cols) + 1,
                        f"{len(parts)} fields where the table has {n_cols}"))
            continue
        for j, p in enumerate(parts):
            columns[j].append(cells.value(p, j, lineno, layout.decimal))
    n_rows = len(columns[0])
    if not n_rows:
        lineno, col, why = bad[0] if bad else (layout.first + 1, 1, "no rows")
        raise RecordingError(f"{label}: line {lineno}, column {col}: {why}")
    if bad:
        where = ", ".join(f"line {ln} column {c}" for ln, c, _ in bad[:5])
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        warnings.append(f"Dropped {len(bad)} row{'s' if len(bad) > 1 else ''} that could not "
                        f"be read ({where}{more}; first: {bad[0][2]}).")
    cells.say(n_rows, warnings)
    return [np.frombuffer(c, dtype=float) for c in columns]   # (no copy: the array's buffer)

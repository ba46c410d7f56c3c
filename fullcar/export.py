"""Text that leaves FullCar: CSV cells a spreadsheet cannot run, terminal lines without
control sequences.

CSV injection (OWASP): a cell that a spreadsheet reads as starting with =, +, −, @, tab or CR
is a formula. :func:`csv_safe` puts an apostrophe before such a start, also after any comma or
semicolon inside the cell (a semicolon-locale spreadsheet may split a comma file's cell
there), and :func:`csv_writer` quotes every text cell, so neither reader splits it.
"""

from __future__ import annotations

import csv
import re
from typing import Any, TextIO

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
_AFTER_SEPARATOR = re.compile(r"([;,])\s*(?=[=+\-@\t\r])")
_CONTROL = re.compile(r"[\x00-\x08\x0a-\x1f\x7f-\x9f]")


def csv_safe(cell: object) -> object:
    """A text cell a spreadsheet will show as text; numbers pass unchanged."""
    if not isinstance(cell, str):
        return cell
    text = _AFTER_SEPARATOR.sub(lambda m: m.group(0) + "'", cell)
    if text[:1] in _FORMULA_START:
        text = "'" + text
    return text


def csv_writer(fh: TextIO) -> Any:
    """A csv.writer that quotes every text cell (numbers stay bare)."""
    return csv.writer(fh, quoting=csv.QUOTE_NONNUMERIC)


def terminal_safe(text: object) -> str:
    """``text`` for a terminal: control characters (escape sequences, bells, backspaces)
    shown as \\xNN instead of acting."""
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group(0)):02x}", str(text))

"""The importer's options, validated once, before any byte is read.

:class:`ReadOptions` is the one frozen object that the library (:func:`fullcar.read_recording`),
the recordings store (the options kept with each file) and the dashboard's upload form share:
each builds it from keywords or a stored mapping, and a bad value is refused with the field's
name and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

from ...errors import RecordingError
from .units import parse_unit

MAX_BYTES = 1024 * 1024 * 1024
"""Largest file :func:`fullcar.read_recording` reads by default (1 GiB; its ``max_bytes``
setting). The dashboard's upload limit is separate and lower (see ``app/uploads.py``)."""
DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab", " ": "whitespace"}
"""The separators a table may use, and how they are named in the metadata."""

Vertical = Literal["auto", "axis", "gravity"]


@dataclass(frozen=True)
class ReadOptions:
    """How to read a recording; every field optional (None: guessed, and said).

    Attributes:
        time_column: the time column's name or 0-based index; ``-1`` or "none" for a file
            without one (then ``fs`` gives the rate).
        time_unit: "s", "ms", "µs" (or "us") or "ns".
        column: the vertical acceleration column's name or index.
        unit: "m/s²", "g", "mg", "mV" or "V" for ``column`` (after ``count_scale``).
        sensitivity: mV per m/s² for a voltage channel (default the seed's 4.986).
        count_scale: for a logger writing raw counts (an ESP32 with an MPU-6050 or ADXL345):
            ``unit`` per count, applied to every acceleration column, e.g. 1/16384 with
            unit="g" for an MPU-6050 at ±2 g.
        fs: sampling rate (Hz) of a file with no time column, or to resample onto.
        delimiter: ",", ";", "\\t" or " " (any whitespace).
        decimal: "." or ",".
        vertical: "auto" (default) projects one sensor's x, y, z axes on gravity's
            direction when the file has such axes carrying gravity together, else takes
            one column; "axis" always takes one column; "gravity" always projects.
        max_bytes: refuse larger inputs (bytes).
    """

    time_column: str | int | None = None
    time_unit: str | None = None
    column: str | int | None = None
    unit: str | None = None
    sensitivity: float | None = None
    count_scale: float | None = None
    fs: float | None = None
    delimiter: str | None = None
    decimal: str | None = None
    vertical: Vertical = "auto"
    max_bytes: int = MAX_BYTES

    def __post_init__(self) -> None:
        _check_column("time_column", self.time_column)
        _check_column("column", self.column)
        _check_unit("time_unit", self.time_unit, ("s", "ms", "µs", "ns"))
        _check_unit("unit", self.unit, ("m/s²", "g", "mg", "mV", "V"))
        _check_positive("sensitivity", self.sensitivity, 1e6)
        _check_positive("count_scale", self.count_scale, 1e6)
        _check_positive("fs", self.fs, 1e6)
        _check_choice("delimiter", self.delimiter, tuple(DELIMITERS))
        _check_choice("decimal", self.decimal, (".", ","))
        if self.vertical not in ("auto", "axis", "gravity"):
            raise RecordingError(f"vertical must be 'auto', 'axis' or 'gravity', got "
                                 f"{self.vertical!r}")
        if isinstance(self.max_bytes, bool) or not isinstance(self.max_bytes, int) \
                or self.max_bytes < 1:
            raise RecordingError(f"max_bytes must be a whole number of bytes ≥ 1, got "
                                 f"{self.max_bytes!r}")
        if self.vertical == "gravity" and self.column is not None:
            raise RecordingError("column= picks one axis and vertical='gravity' projects the "
                                 "axes: give one of them")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None) -> ReadOptions:
        """Options from keywords or a stored mapping; None values mean "not given". An
        unknown key is refused with the known ones listed."""
        given = {k: v for k, v in (mapping or {}).items() if v is not None}
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(given) - set(known))
        if unknown:
            raise RecordingError(f"unknown import option(s) {', '.join(unknown)}; expected "
                                 f"some of {', '.join(known)}")
        return cls(**given)

    def given(self) -> dict[str, Any]:
        """The options that differ from the defaults, as keywords (what a store keeps)."""
        default = ReadOptions()
        return {k: v for k, v in asdict(self).items()
                if v != getattr(default, k) and k != "max_bytes"}

    @property
    def no_time_column(self) -> bool:
        """True when the user said the file has no time column."""
        return (isinstance(self.time_column, str) and self.time_column.lower() == "none") \
            or (self.time_column == -1 and not isinstance(self.time_column, bool))


def _check_column(field_name: str, value: object) -> None:
    if value is None or isinstance(value, str):
        return
    if isinstance(value, bool) or not isinstance(value, int):
        raise RecordingError(f"{field_name} must be a column's name or 0-based index, got "
                             f"{value!r}")


def _check_unit(field_name: str, value: object, units: tuple[str, ...]) -> None:
    if value is not None and (not isinstance(value, str) or parse_unit(value) not in units):
        raise RecordingError(f"{field_name} must be one of {', '.join(units)}, got {value!r}")


def _check_choice(field_name: str, value: object, choices: tuple[str, ...]) -> None:
    if value is not None and value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise RecordingError(f"{field_name} must be one of {listed}, got {value!r}")


def _check_positive(field_name: str, value: object, upper: float) -> None:
    if value is None:
        return
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value) and 0 < value <= upper
    if not ok:
        raise RecordingError(f"{field_name} must be a number > 0 and ≤ {upper:g}, got "
                             f"{value!r}")

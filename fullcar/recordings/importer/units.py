"""Units as loggers write them: header units ("X (m/s^2)", "acc_z [g]", "t_ms"), their
aliases, and the factors to SI (s; m/s², with g_n = 9.80665 m/s², ISO 80000-3)."""

from __future__ import annotations

import re

from ...errors import RecordingError
from ...model.vehicle import GRAVITY

SEED_SENSITIVITY_MV_PER_MS2 = 4.986
"""The seed's IEPE accelerometer (CA-YD-185TNC, Table 2): 4.986 mV per m/s²."""
UNIT_ALIASES = {
    "m/s^2": "m/s²", "m/s2": "m/s²", "m/s²": "m/s²", "ms-2": "m/s²", "ms^-2": "m/s²",
    "m s-2": "m/s²", "m*s^-2": "m/s²", "mps2": "m/s²",
    "g": "g", "gn": "g", "g0": "g", "mg": "mg", "milli-g": "mg", "millig": "mg",
    "mv": "mV", "v": "V",
    "s": "s", "sec": "s", "seconds": "s", "ms": "ms", "msec": "ms", "us": "µs", "µs": "µs",
    "μs": "µs", "usec": "µs", "ns": "ns",
}
TIME_SCALE = {"s": 1.0, "ms": 1e-3, "µs": 1e-6, "ns": 1e-9}
"""Seconds per unit of a time column."""
ACCELERATION_UNITS = ("m/s²", "g", "mg", "mV", "V")


_MANGLED_SQUARE = re.compile(r"^m/s(\ufffd|Â²|Ã‚Â²|\?|\*\*2)$", re.I)
# "²" as exports mangle it: AndroSensor's Latin-1 byte read as UTF-8 (U+FFFD), UTF-8 read as
# Latin-1 ("Â²"), or a question mark from a code page without it.
_G_RANGE = re.compile(r"^\d+(\.\d+)?\s*g$", re.I)
# enDAQ's "X (100g)": the sensor's range in the header, the values in g.
_AXIS_IN_BRACKETS = re.compile(r"^\s*[xyz](\s*[-_ ]?\s*axis)?\s*$", re.I)
_FOREIGN_SUFFIX = re.compile(r"^(.*?)[\s_]+(mm|cm|km|deg|rad|kmh|kph|mph|rpm|hz|pct|percent)$",
                             re.I)
# A unit written after an underscore that is not an acceleration's or a time's.


def parse_unit(text: str) -> str | None:
    """A unit's canonical spelling ("m/s^2" → "m/s²", "msec" → "ms", a mangled "m/sÂ²" →
    "m/s²"), None if unknown."""
    key = text.strip().lower().replace(" ", "")
    if _MANGLED_SQUARE.match(key):
        return "m/s²"
    for k, v in UNIT_ALIASES.items():
        if key == k.lower().replace(" ", ""):
            return v
    return None


def split_header(name: str) -> tuple[str, str | None]:
    """'X (m/s^2)' → ('X', 'm/s²'); 'acc_z [g]' → ('acc_z', 'g'); 't_ms' → ('t_ms', 'ms').

    A sensor's range in g ("X (100g)", enDAQ) is read as the unit g. A bracketed unit that
    is not one of ours (rad/s, °, m) comes back as '?' + its text.
    """
    m = re.match(r"^(.*?)[\s_]*[\(\[\{]\s*([^\)\]\}]*)\s*[\)\]\}]\s*$", name)
    if m and _AXIS_IN_BRACKETS.match(m.group(2)):
        return name, None   # Torque's "G(x)": the axis, not a unit
    if m:
        unit = "g" if _G_RANGE.match(m.group(2).strip()) else parse_unit(m.group(2))
        return m.group(1).strip() or name, unit if unit else "?" + m.group(2).strip()
    m = re.match(r"^(.*?)[\s_/]+(m/s\^?2|m/s²|mg|g|mv|v|ms|us|µs|s)$", name, re.I)
    if m and m.group(1):
        return name, parse_unit(m.group(2))
    m = _FOREIGN_SUFFIX.match(name)
    if m and m.group(1):
        return name, "?" + m.group(2)   # "travel_mm", "speed_kmh": a unit, not ours
    return name, None


def si_scale(unit: str | None, sensitivity: float | None, column: str,
             warnings: list[str]) -> tuple[float, str]:
    """(factor to m/s², "m/s²") for an acceleration unit; a voltage through ``sensitivity``
    (mV per m/s², the seed's sensor's when None, and said)."""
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
        return (1.0 if unit == "mV" else 1000.0) / sens, "m/s²"
    raise RecordingError(f"unit {str(unit).lstrip('?')!r} of column '{column}' is not an "
                         "acceleration unit; expected m/s², g, mg, mV or V")

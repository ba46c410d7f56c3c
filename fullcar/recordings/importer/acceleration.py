"""Stage 7, units and checks: the vertical's unit (given, from the header, else from the
level at which it carries gravity), raw counts scaled, a voltage through the sensor's
sensitivity, every channel in SI; then the plausibility and clipping checks, said in
plain words."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import RecordingError
from ...model.vehicle import GRAVITY
from .layout import sensitivity_from_metadata
from .options import ReadOptions
from .timecolumn import Samples
from .units import ACCELERATION_UNITS, parse_unit, si_scale
from .vertical import PROJECTION_PREFIX, VerticalChoice


@dataclass(frozen=True)
class Channels:
    """The vertical ``acc`` (T,) in m/s² from column ``acc_column`` read in ``acc_unit``;
    ``channels`` every value column in SI (acceleration units to m/s²) with its ``units``."""

    acc: np.ndarray
    acc_column: str
    acc_unit: str
    channels: dict[str, np.ndarray]
    units: dict[str, str]


def to_si(samples: Samples, choice: VerticalChoice, options: ReadOptions,
          metadata: dict[str, object], warnings: list[str]) -> Channels:
    """The :class:`Channels` of ``samples`` with the vertical ``choice``."""
    a_j = choice.index
    name = samples.names[a_j]
    raw = samples.values[a_j]
    if options.count_scale is not None:
        raw = raw * options.count_scale
    acc_unit = _vertical_unit(raw, name, samples.units[a_j], choice.tilt_unit, options,
                              warnings)
    sensitivity = options.sensitivity
    if sensitivity is None and acc_unit in ("mV", "V"):
        sensitivity = sensitivity_from_metadata(metadata)
        if sensitivity is not None:
            warnings.append(f"Sensitivity {sensitivity:g} mV per m/s² taken from the file's "
                            "preamble.")
    scale, _ = si_scale(acc_unit, sensitivity, name, warnings)
    check_plausible(raw, name, acc_unit, scale, warnings)
    if options.unit is not None or samples.units[a_j] is not None or \
            name.startswith(PROJECTION_PREFIX):
        check_static_level(raw * scale, name, acc_unit, warnings)
    check_clipping(raw, name, acc_unit, scale, warnings)
    channels: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for j, n in enumerate(samples.names):
        u = samples.units[j] if j != a_j else acc_unit
        if u is None and options.count_scale is not None:
            u = acc_unit   # raw counts of the same sensor: its axes share the scale
        if u in ACCELERATION_UNITS:
            s, si = si_scale(u, sensitivity, n, warnings if j != a_j else [])
            if options.count_scale is not None:
                s *= options.count_scale
            channels[n], units[n] = (samples.values[j] * s if s != 1.0 else samples.values[j]), si
        else:
            channels[n] = samples.values[j]
            units[n] = u[1:] if u and u.startswith("?") else (u or "unknown")
    return Channels(raw * scale, name, acc_unit, channels, units)


def _vertical_unit(raw: np.ndarray, name: str, header_unit: str | None,
                   tilt_unit: str | None, options: ReadOptions, warnings: list[str]) -> str:
    """The unit of the vertical column: ``unit=``, the header's, the axes' together, else
    guessed from its mean (≈ 1 → g, ≈ 1000 → mg, else m/s²) and said."""
    if options.unit is not None:
        unit = parse_unit(options.unit)
        if unit not in ACCELERATION_UNITS:   # (ReadOptions checked it)
            raise RecordingError(f"unit must be m/s², g, mg, mV or V, got {options.unit!r}")
        return unit
    if header_unit is not None:
        return header_unit
    if tilt_unit is not None:
        warnings.append(f"Column '{name}' has no unit: read as {tilt_unit}, the unit in which "
                        "the axes together carry gravity.")
        return tilt_unit
    mean_abs = abs(float(np.mean(raw)))
    if abs(mean_abs - 1.0) < 0.15:
        unit = "g"
    elif abs(mean_abs - 1000.0) < 150:
        unit = "mg"
    else:
        unit = "m/s²"
    warnings.append(f"Column '{name}' has no unit: read as {unit} (mean {np.mean(raw):.4g}).")
    return unit


def check_plausible(raw: np.ndarray, name: str, unit: str, scale: float,
                    warnings: list[str]) -> None:
    """A car body's acceleration stays within a few g: say when the unit looks wrong."""
    mean_abs = abs(float(np.mean(raw)))
    # (on a sample of at most ~100 000 points: a percentile sorts)
    p99 = float(np.percentile(np.abs(raw[::max(1, raw.size // 100_000)]), 99)) * scale
    if unit == "g" and (abs(mean_abs - 1000) < 150 or p99 > 50 * GRAVITY):
        warnings.append(f"Column '{name}' is labelled g but its values look like milli-g "
                        f"(mean {mean_abs:.4g}); check the unit (unit='mg').")
    elif unit == "m/s²" and abs(mean_abs - 1.0) < 0.15 and np.std(raw) < 1.0:
        warnings.append(f"Column '{name}' is read as m/s² but its mean is {mean_abs:.3g}, "
                        "like gravity in g; check the unit (unit='g').")
    elif _counts_per_g(raw) is not None:
        per_g = _counts_per_g(raw)
        warnings.append(f"Column '{name}' holds whole numbers around {mean_abs:.0f}: raw sensor "
                        f"counts, it seems, with gravity at {per_g} counts (an MPU-6050 at "
                        "±2 g writes 16384 per g). Give count_scale=1/"
                        f"{per_g} and unit='g' (the sensor's counts per g).")
    elif p99 > 100 * GRAVITY:
        warnings.append(f"Column '{name}' reaches {p99 / GRAVITY:.0f} g, implausible for a "
                        "car body; check the unit and sensitivity.")


STATIC_LEVEL_MAX_G = 1.15
"""At rest no axis reads more than gravity: a vertical whose mean, in a unit the file states,
is above 1.15 g (and below the milli-g check's range) is a scale error until shown
otherwise."""


def check_static_level(acc: np.ndarray, name: str, unit: str, warnings: list[str]) -> None:
    """Say, with the level and the fix, when the vertical's static level (its mean, m/s²)
    is more than gravity: a wrong sensitivity or range setting."""
    level = abs(float(np.mean(acc))) / GRAVITY
    if STATIC_LEVEL_MAX_G < level < 20.0:
        fix = ("sensitivity= (mV per m/s²; the level says "
               f"{level:.3g}× the one used)" if unit in ("mV", "V") else
               f"count_scale={1 / level:.4g} with unit='{unit}'")
        warnings.append(f"Column '{name}' sits at {level:.2f} g on average, read in {unit}, "
                        "where gravity alone is 1 g: a scale error until shown otherwise "
                        f"(a wrong sensitivity or range). If the scale is wrong, give {fix}.")


CLIP_FLOOR_G = 1.9
"""The smallest full scale a car-body accelerometer has is ±2 g; a reading below 1.9 g
(gravity included) is far inside any sensor's range, never a clip however often it repeats
(a quantised phone sensor at rest)."""


COUNTS_PER_G = (16384, 8192, 4096, 2048, 1024, 512, 256)
"""Counts per g of common MEMS accelerometers' ranges (MPU-6050/MPU-9250 at ±2, 4, 8, 16 g:
16384 … 2048; ADXL345 full resolution: 256)."""


def _counts_per_g(raw: np.ndarray) -> int | None:
    """The counts per g of :data:`COUNTS_PER_G` that ``raw`` (whole numbers, gravity in it)
    sits at within 10 %, else None."""
    head = raw[:10_000]
    if not np.all(np.mod(head, 1) == 0):
        return None
    level = abs(float(np.mean(raw)))
    return next((c for c in COUNTS_PER_G if abs(level - c) < 0.1 * c), None)


def check_clipping(raw: np.ndarray, name: str, unit: str, scale: float,
                   warnings: list[str]) -> None:
    """Runs of samples pinned at the extreme value: a smooth signal touches its extremes
    once or twice, a clipped one sits on them — where the extreme can be a sensor's full
    scale (:data:`CLIP_FLOOR_G`); ``scale`` takes ``raw`` to m/s²."""
    lo_v, hi_v = float(np.min(raw)), float(np.max(raw))
    pinned = [(v, int(np.sum(raw == v))) for v in {lo_v, hi_v}
              if abs(v * scale) >= CLIP_FLOOR_G * GRAVITY]
    pinned = [(v, c) for v, c in pinned if c >= 3]
    if pinned and hi_v > lo_v:
        n_clip = sum(c for _, c in pinned)
        at = " and ".join(f"{v:g}" for v, _ in sorted(pinned))
        warnings.append(f"{n_clip} samples sit at the extreme value"
                        f"{'s' if len(pinned) > 1 else ''} {at} {unit}: the sensor was "
                        "probably clipped there.")

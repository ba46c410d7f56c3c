"""Stage 6, the vertical channel: which column is the car's vertical acceleration, or the
projection of one sensor's axes on gravity (:mod:`fullcar.recordings.importer.orientation`).

A column in a non-acceleration unit, a constant column (a sensor id) and a magnitude are
never the vertical. Of the rest: the one column carrying gravity (mean ≈ 1 g in its unit),
else one named as vertical (z, acc_z, vertical), else one named as an accelerometer
(LabVIEW's "accelerometer_base" before an "excitation" channel), else the first. Gravity
split between
several axes is a tilted mount, and said.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ...errors import RecordingError
from ...model.vehicle import GRAVITY
from .options import ReadOptions
from .orientation import project_on_gravity
from .timecolumn import MAGNITUDE_NAMES, Samples, find_column
from .units import TIME_SCALE, split_header

_VERTICAL_NAMES = re.compile(r"(^|[^a-z])(z|az|acc_?z|accel_?z|z_?acc|vertical|vert)"
                             r"([^a-z]|$)", re.I)
PROJECTION_PREFIX = "vertical (projection"
"""The start of the projection's channel name ("vertical (projection of ax, ay, az on
gravity)"): no column of the file."""
G_LEVELS = {"m/s²": GRAVITY, "g": 1.0, "mg": 1000.0}
"""Gravity in each unit an accelerometer writes."""


@dataclass(frozen=True)
class VerticalChoice:
    """``index`` of the vertical in ``Samples.values``; ``tilt_unit`` the unit in which the
    axes together carry gravity when no single one does (else None)."""

    index: int
    tilt_unit: str | None


def choose_vertical(samples: Samples, all_names: list[str], options: ReadOptions,
                    label: str, warnings: list[str]) -> VerticalChoice:
    """The vertical acceleration of ``samples`` (``all_names``: the table's columns,
    the time included, as ``column=`` counts them)."""
    names, units, values = samples.names, samples.units, samples.values
    accel_like = [j for j, u in enumerate(units) if not (u and u.startswith("?")) and
                  u not in TIME_SCALE]
    if options.column is None and not accel_like:
        found = ", ".join(f"'{n}'" for n in names)
        raise RecordingError(f"{label}: no acceleration column; the columns {found} are in "
                             "other units. Expected m/s², g, mg, mV or V (or name column=)")
    # A column that never changes (a sensor id, a status flag) is never the signal.
    varying = [j for j in accel_like if np.ptp(values[j]) > 0] or accel_like
    candidates = [j for j in varying if not MAGNITUDE_NAMES.search(names[j])] or varying
    tilt_unit = None
    if options.column is not None:
        chosen = all_names[find_column(options.column, all_names, "acceleration", label)]
        if chosen == samples.time_column:
            raise RecordingError(f"{label}: column {options.column!r} is the time column")
        index = names.index(chosen)
    else:
        index, tilt_unit = _guess_vertical(samples, candidates, options.unit, warnings)
    if options.vertical == "gravity":
        index = _project_axes(samples, _axis_set(accel_like, candidates, names), label,
                              warnings)
    elif options.vertical == "auto" and options.column is None:
        axes = _axis_set(accel_like, candidates, names)
        if _carry_gravity_together(samples, axes, options.unit):
            try:
                index = _project_axes(samples, axes, label, warnings)
                tilt_unit = None
            except RecordingError:   # no steady gravity after all: one axis, as guessed
                pass
    return VerticalChoice(index, tilt_unit)


def _carry_gravity_together(samples: Samples, axes: list[int], unit: str | None) -> bool:
    """True for 2–3 axes in one unit whose means together are gravity's level in it (or,
    without a unit, in any), so projecting them on gravity is meaningful."""
    if not 2 <= len(axes) <= 3 or len({samples.units[j] for j in axes}) > 1:
        return False
    norm = float(np.sqrt(sum(np.mean(samples.values[j]) ** 2 for j in axes)))
    u = samples.units[axes[0]] or unit
    levels = [G_LEVELS[u]] if u in G_LEVELS else list(G_LEVELS.values())
    return any(abs(norm - lv) < 0.15 * lv for lv in levels)


def _guess_vertical(samples: Samples, candidates: list[int], unit: str | None,
                    warnings: list[str]) -> tuple[int, str | None]:
    """(index, tilt unit) of the guessed vertical among ``candidates``, the guess said."""
    names, units = samples.names, samples.units
    means = np.array([np.mean(samples.values[j]) for j in candidates])
    carrying = []
    for k, j in enumerate(candidates):
        u = units[j] or unit
        levels = [G_LEVELS[u]] if u in G_LEVELS else list(G_LEVELS.values())
        if any(abs(abs(means[k]) - lv) < 0.15 * lv for lv in levels):
            carrying.append(j)
    named = [j for j in candidates if _VERTICAL_NAMES.search(split_header(names[j])[0])]
    accel_named = [j for j in candidates if re.search(r"acc", split_header(names[j])[0], re.I)]
    if len(carrying) == 1:
        index, why = carrying[0], "it carries gravity"
    elif named:
        index, why = named[0], "by its name"
    elif carrying:
        index, why = carrying[0], "it carries gravity"
    elif accel_named:
        index, why = accel_named[0], "the first named as an accelerometer"
    else:
        index, why = candidates[0], "the first acceleration column"
    warnings.append(f"Vertical acceleration taken from column '{names[index]}' ({why}).")
    norm = float(np.sqrt(np.sum(means ** 2))) if len(candidates) > 1 else 0.0
    tilted = [u for u, lv in G_LEVELS.items() if abs(norm - lv) < 0.15 * lv]
    if carrying and tilted and index in carrying:
        _say_tilt(names[index], float(means[candidates.index(index)]), norm, warnings)
    if carrying or not tilted:
        return index, None
    # Gravity split between axes: a tilted mount. One axis is not the vertical.
    warnings.append(
        "No single column carries gravity, but together the columns "
        f"{', '.join(repr(names[j]) for j in candidates)} do (|mean| = {norm:.3g}): the "
        "sensor is tilted and the vertical lies between its axes. One axis underestimates "
        "the vertical; give column= and unit= to choose, or vertical='gravity' to project "
        "the axes on gravity.")
    return index, tilted[0]   # gravity's level across the axes gives their unit


TILT_WARN_DEG = 10.0
"""A mount tilted more than this from the axis taken loses more than 1.5 % of the vertical
(cos 10° = 0.985): said, with the projection offered."""


def _say_tilt(name: str, mean: float, norm: float, warnings: list[str]) -> None:
    """Say how far the mount is tilted from the axis that carries most of gravity, when the
    axes' means together (``norm``) show a tilt above :data:`TILT_WARN_DEG`."""
    tilt = float(np.degrees(np.arccos(min(1.0, abs(mean) / norm))))
    if tilt > TILT_WARN_DEG:
        warnings.append(f"The mount is tilted {tilt:.0f}° from '{name}': that axis carries "
                        f"{np.cos(np.radians(tilt)):.2f} of the vertical. vertical='gravity' "
                        "projects the axes on gravity.")


def _axis_set(accel_like: list[int], candidates: list[int], names: list[str]) -> list[int]:
    """The columns that are one sensor's x, y, z: names equal but for their last x/y/z
    letter ("gFx", "gFy", "gFz"; "accelerometerAccelerationX(G)" …), the first such set in
    column order (SensorLog's raw accelerometer before its gravity and user-acceleration
    estimates), among the acceleration columns (a constant axis too: it still carries its
    share of gravity). Without a header, the varying ``candidates``; else none."""
    groups: dict[str, list[int]] = {}
    for j in accel_like:
        base, unit = split_header(names[j])
        m = re.search(r"[xyzXYZ](?=[^xyzXYZ]*$)", base)
        if m:
            key = base[:m.start()] + "?" + base[m.end():] + "|" + str(unit)
            groups.setdefault(key, []).append(j)
    for members in groups.values():
        letters = {split_header(names[j])[0].lower() for j in members}
        if 2 <= len(members) <= 3 and len(letters) == len(members):
            return members
    positional = all(re.fullmatch(r"column \d+", names[j]) for j in candidates)
    return candidates if positional else []


def _project_axes(samples: Samples, axes: list[int], label: str, warnings: list[str]) -> int:
    """Append the projection of the acceleration ``axes`` on gravity to ``samples`` as one
    more column (:func:`fullcar.recordings.importer.orientation.project_on_gravity`) and
    return its index."""
    names, units, values = samples.names, samples.units, samples.values
    if len(axes) < 2 or len({units[j] for j in axes}) > 1:
        found = ", ".join(f"'{names[j]}'" for j in axes) or "none"
        raise RecordingError(f"{label}: vertical='gravity' needs two or three acceleration "
                             f"axes in one unit; found {found}")
    try:
        proj = project_on_gravity([values[j] for j in axes], float(samples.rate or 0.0))
    except ValueError as exc:
        raise RecordingError(f"{label}: {exc} in "
                             f"{', '.join(repr(names[j]) for j in axes)} (gravity removed?);"
                             " use vertical='axis'") from None
    listed = ", ".join(names[j] for j in axes)
    values.append(proj.vertical)
    names.append(f"{PROJECTION_PREFIX} of {listed} on gravity)")
    units.append(units[axes[0]])
    # The one-axis guess and its tilt advice are superseded by the projection.
    superseded = ("Vertical acceleration taken", "The mount is tilted", "No single column")
    warnings[:] = [w for w in warnings if not w.startswith(superseded)]
    warnings.append(f"Vertical acceleration: the projection of {listed} on gravity; the mount "
                    f"is tilted {proj.tilt_deg:.1f}° from '{names[axes[proj.nearest_axis]]}'"
                    f" and turned by up to {proj.drift_deg:.1f}° during the record.")
    return len(values) - 1

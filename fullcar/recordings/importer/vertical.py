"""Stage 6, the vertical channel: which column is the car's vertical acceleration, or the
projection of one sensor's axes on gravity (:mod:`fullcar.recordings.importer.orientation`).

Only a column that is an acceleration can be the vertical: by its unit (m/s², g, mg, a
voltage), its name (acc, accel, gFz, G(z)), or, with neither telling, how it behaves (a level
near 1 g, raw counts at gravity's level, or near 0 with vibration); altitudes, travels,
speeds, positions, angles and counters never are, and a file without any is refused with its
columns listed and what each is (:func:`acceleration_kind`). A constant column (a sensor id)
and a magnitude are never the vertical either. Of the rest: the one column carrying gravity
(mean ≈ 1 g in its unit), else one named as vertical (z, acc_z, vertical), else one named as
an accelerometer (LabVIEW's "accelerometer_base" before an "excitation" channel), else the
first. Gravity split between several axes is a tilted mount, and said.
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


# -- which columns are accelerations ----------------------------------------------------

_ACC_WORDS = re.compile(r"^(a|acc|accel|accl|acce|accn|acceleration|accelerations|accelerometer|"
                        r"acc[xyz]|accel[xyz]|a[xyz]|g|gforce|gf[xyz]?|linacc|vibration|vib)$")
_NOT_ACC_WORDS = {
    "alt": "an altitude", "altitude": "an altitude", "elevation": "an altitude",
    "elev": "an altitude", "height": "a height", "relativealtitude": "an altitude",
    "travel": "a travel", "susp": "a suspension travel", "suspension": "a suspension travel",
    "shock": "a shock travel", "damper": "a damper travel", "pot": "a travel (potentiometer)",
    "displacement": "a displacement", "disp": "a displacement", "position": "a position",
    "pos": "a position", "distance": "a distance", "dist": "a distance", "odometer": "a distance",
    "speed": "a speed", "velocity": "a speed", "vel": "a speed", "kmh": "a speed",
    "mph": "a speed", "lat": "a latitude", "latitude": "a latitude", "lon": "a longitude",
    "lng": "a longitude", "longitude": "a longitude", "bearing": "an angle",
    "heading": "an angle", "course": "an angle", "angle": "an angle", "pitch": "an angle",
    "roll": "an angle", "yaw": "an angle", "lean": "an angle", "gyro": "a rotation rate",
    "gyroscope": "a rotation rate", "rotation": "a rotation rate", "rot": "a rotation rate",
    "omega": "a rotation rate", "rate": "a rate", "temp": "a temperature",
    "temperature": "a temperature", "pressure": "a pressure", "baro": "a pressure",
    "barometer": "a pressure", "rpm": "an engine speed", "throttle": "a throttle",
    "brake": "a brake signal", "steer": "a steering angle", "steering": "a steering angle",
    "gear": "a gear", "fuel": "a fuel reading", "lap": "a lap count",
    "sat": "a satellite count", "sats": "a satellite count", "satellites": "a satellite count",
    "accuracy": "an accuracy", "hdop": "a precision", "dop": "a precision", "fix": "a GPS fix",
    "count": "a counter", "counter": "a counter", "index": "a counter", "idx": "a counter",
    "sample": "a counter", "seq": "a counter", "sequence": "a counter", "id": "an id",
    "frame": "a counter", "fragment": "a counter", "mag": "a magnetic field",
    "magnetic": "a magnetic field", "magnetometer": "a magnetic field",
    "quaternion": "an orientation", "quat": "an orientation", "lux": "a light level",
    "light": "a light level", "battery": "a battery level", "humidity": "a humidity",
    "db": "a sound level", "dbfs": "a sound level", "steps": "a step count",
}
"""Words of a column's name that say what it is when it is not an acceleration: never chosen
as the vertical (a suspension travel in mm or an altitude in m look like a signal)."""
ROUGH_MIN = 0.02
"""A column with no telling name or unit, centred near 0, is an acceleration with gravity
removed only if it vibrates: the rms of its sample-to-sample steps is at least this share of
its own rms (white noise: √2; a 1.5 Hz ride sampled at 100 Hz: 0.09; an altitude or a travel
drifting over seconds: < 0.01)."""


def _name_words(name: str) -> list[str]:
    """'accelerometerAccelerationX(G)' → ['accelerometer', 'acceleration', 'x', 'g']."""
    spaced = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    return [w for w in re.split(r"[^a-z]+", spaced.lower()) if w]


def acceleration_kind(name: str, unit: str | None, values: np.ndarray,
                      count_scale: bool = False) -> tuple[bool, str]:
    """(is the column an acceleration, why) — by its unit (m/s², g, mg, a voltage), its name
    (acc, accel, gFx, G(x) …), or, with neither telling, how it behaves: a level near 1 g in
    m/s², g or mg, raw counts at a common counts-per-g, or a level near 0 with vibration.
    Altitudes, travels, speeds, positions, angles and counters (by name or unit) never are.
    ``count_scale``: the user gave one, so a column without a unit holds counts."""
    if unit is not None and unit.startswith("?"):
        return False, f"its unit {unit[1:]} is not an acceleration's"
    if unit in TIME_SCALE:
        return False, "a time"
    words = _name_words(split_header(name)[0])
    if any(_ACC_WORDS.match(w) for w in words):
        return True, "named as an acceleration"
    foreign = next((_NOT_ACC_WORDS[w] for w in words if w in _NOT_ACC_WORDS), None)
    if foreign is not None:
        return False, f"{foreign}, by its name"
    if unit is not None:
        return True, f"in {unit}"
    if count_scale:
        return True, "raw counts (count_scale given)"
    return _behaves_like_acceleration(values)


def _behaves_like_acceleration(values: np.ndarray) -> tuple[bool, str]:
    finite = values[np.isfinite(values)]
    if finite.size < 4 or float(np.ptp(finite)) == 0.0:
        return False, "constant"
    steps = np.diff(finite)
    if finite.size >= 8 and np.all(np.mod(finite[:1000], 1) == 0) and np.all(steps[:1000] == 1):
        return False, "a counter"
    level, sd = abs(float(np.mean(finite))), float(np.std(finite))
    if any(abs(level - lv) < 0.15 * lv for lv in G_LEVELS.values()):
        return True, "at gravity's level"
    if np.all(np.mod(finite[:1000], 1) == 0) and \
            any(abs(level - c) < 0.1 * c for c in (16384, 8192, 4096, 2048, 1024, 512, 256)):
        return True, "raw counts at gravity's level"
    rough = float(np.std(steps)) / sd if sd > 0 else 0.0
    if level < 3.0 * sd and rough >= ROUGH_MIN:
        return True, "centred near 0 and vibrating"
    return False, (f"neither at gravity's level nor vibrating about 0 (mean {level:.4g}, "
                   f"rms step {rough:.2g} of its spread)")


def _headerless_triplet(samples: Samples, kinds: dict[int, tuple[bool, str]]) -> list[int]:
    """Without a header, the first three (else two) neighbouring columns, none a counter or
    constant alone, whose means together are gravity's level in m/s², g or mg: a tilted
    sensor's x, y, z, each of which alone may look like neither (4.9, 0.1, 8.5 m/s²). Never
    time or position columns: their levels do not add up to gravity."""
    names, values = samples.names, samples.values
    if not names or not all(re.fullmatch(r"column \d+", n) for n in names):
        return []
    usable = [j for j in range(len(names)) if kinds[j][1] not in ("a counter",)]
    for width in (3, 2):
        for k in range(len(usable) - width + 1):
            group = usable[k:k + width]
            if group[-1] - group[0] != width - 1 or \
                    all(kinds[j][1] == "constant" for j in group):
                continue
            norm = float(np.sqrt(sum(np.nanmean(values[j]) ** 2 for j in group)))
            if any(abs(norm - lv) < 0.05 * lv for lv in G_LEVELS.values()):
                return group
    return []


def _refuse_no_acceleration(samples: Samples, why: dict[int, str], label: str) -> None:
    listed = ", ".join(f"'{n}' ({why[j]})" for j, n in enumerate(samples.names[:12]))
    more = f" and {len(samples.names) - 12} more" if len(samples.names) > 12 else ""
    time = f"the time '{samples.time_column}' and " if samples.time_column else ""
    raise RecordingError(
        f"{label}: no vertical acceleration in this file; its columns are {time}{listed}"
        f"{more}. An acceleration is named so (acc, accel, g) or in m/s², g, mg, mV or V, or "
        "behaves like one (a level near 1 g, or near 0 with vibration); name one with "
        "column= and unit= if it is")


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
    kinds = {j: acceleration_kind(names[j], units[j], values[j], options.count_scale is not None)
             for j in range(len(names))}
    # A sensor's axes go together: the tilted axes of a set one of which is an acceleration
    # are too, whatever their own level (a phone's y at -0.3 m/s²).
    for group in _axis_groups([j for j, (_, why) in kinds.items() if "by its name" not in why
                               and "unit" not in why], names):
        if any(kinds[j][0] for j in group):
            kinds.update({j: (True, "an axis of an acceleration's set") for j in group
                          if not kinds[j][0] and kinds[j][1] != "constant"})
    triplet = _headerless_triplet(samples, kinds)
    for j in triplet:
        kinds[j] = (True, "one of three columns carrying gravity together")
    accel_like = [j for j, (is_acc, _) in kinds.items() if is_acc]
    # A constant axis beside its varying siblings (x, y, z) still carries its share of gravity.
    set_pool = sorted(accel_like + [j for j, (_, why) in kinds.items() if why == "constant"])
    if options.column is None and not accel_like:
        _refuse_no_acceleration(samples, {j: w for j, (_, w) in kinds.items()}, label)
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
        index = _project_axes(samples, triplet or _axis_set(set_pool, candidates, names),
                              label, warnings)
    elif options.vertical == "auto" and options.column is None:
        axes = triplet or _axis_set(set_pool, candidates, names)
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


def _axis_groups(pool: list[int], names: list[str]) -> list[list[int]]:
    """Sets of 2–3 columns of ``pool`` that are one sensor's x, y, z: names equal but for
    their last x/y/z letter ("gFx", "gFy", "gFz"; "accelerometerAccelerationX(G)" …) and in
    one unit, in column order."""
    groups: dict[str, list[int]] = {}
    for j in pool:
        base, unit = split_header(names[j])
        m = re.search(r"[xyzXYZ](?=[^xyzXYZ]*$)", base)
        if m:
            key = base[:m.start()] + "?" + base[m.end():] + "|" + str(unit)
            groups.setdefault(key, []).append(j)
    return [members for members in groups.values()
            if 2 <= len(members) <= 3
            and len({split_header(names[j])[0].lower() for j in members}) == len(members)]


def _axis_set(accel_like: list[int], candidates: list[int], names: list[str]) -> list[int]:
    """The columns that are one sensor's x, y, z (:func:`_axis_groups`), the first such set in
    column order (SensorLog's raw accelerometer before its gravity and user-acceleration
    estimates), among the acceleration columns (a constant axis too: it still carries its
    share of gravity). Without a header, the 2–3 varying acceleration-like ``candidates``
    (never a time or position column: they are not candidates); else none."""
    groups = _axis_groups(accel_like, names)
    if groups:
        return groups[0]
    positional = all(re.fullmatch(r"column \d+", names[j]) for j in candidates)
    return candidates if positional and 2 <= len(candidates) <= 3 else []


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

"""The vehicle: the seed's Table 1 parameters as an immutable, validated record.

Symbols follow Table 1 of Hamed, Tesfa, Gu and Ball (the seed) with the errata of
``docs/model.md``: ``wf`` and ``wr`` are track widths (the roll lever arm is half of each),
``l1`` and ``l2`` are the axles' distances from the sprung mass's centre of gravity,
dampers are in N·s/m.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

GRAVITY = 9.80665
"""Standard gravity g_n in m/s² (ISO 80000-3)."""

CORNERS = ("FL", "FR", "RL", "RR")
"""Corner names in docs/model.md's order; the seed's wheels 1, 2, 3, 4."""

_POSITIVE = ("ms", "mf", "mr", "Ir", "Ip", "l1", "l2", "kf", "kr", "ktf", "ktr", "wf", "wr",
             "p_nom_bar", "bump_travel_f", "bump_travel_r", "rebound_travel_f",
             "rebound_travel_r", "roll_arm")
_NON_NEGATIVE = ("cf", "cr", "ctf", "ctr", "k_stop_f", "k_stop_r", "cf_rebound", "cr_rebound")
_OPTIONAL = ("cf_rebound", "cr_rebound")
"""Fields whose None means "as the seed": a symmetric damper (the rebound slope = ``cf``/``cr``)."""

_UPPER = {
    "ms": 20_000.0, "mf": 1_000.0, "mr": 1_000.0, "Ir": 1e5, "Ip": 1e5, "l1": 10.0, "l2": 10.0,
    "kf": 1e7, "kr": 1e7, "ktf": 1e8, "ktr": 1e8, "cf": 1e6, "cr": 1e6, "cf_rebound": 1e6,
    "cr_rebound": 1e6, "wf": 5.0, "wr": 5.0,
    "ctf": 1e5, "ctr": 1e5, "p_nom_bar": 6.0, "k_stop_f": 1e9, "k_stop_r": 1e9,
    "bump_travel_f": 1.0, "bump_travel_r": 1.0, "rebound_travel_f": 1.0,
    "rebound_travel_r": 1.0, "roll_arm": 1.0,
}
"""Physical upper bounds: a road vehicle (up to a 20 t truck) on its suspension; beyond them
a value is a typing error, and the work it would imply is refused before it starts."""

_LOWER = {
    "ms": 1.0, "mf": 0.01, "mr": 0.01, "Ir": 0.1, "Ip": 0.1, "l1": 0.01, "l2": 0.01,
    "kf": 1.0, "kr": 1.0, "ktf": 1.0, "ktr": 1.0, "wf": 0.01, "wr": 0.01, "p_nom_bar": 0.1,
    "bump_travel_f": 0.001, "bump_travel_r": 0.001, "rebound_travel_f": 0.001,
    "rebound_travel_r": 0.001, "roll_arm": 0.01,
}
"""Physical lower bounds of the positive parameters: below them a value is a typing error
(2.5e-310 kg passes "> 0" and makes 1/m overflow to inf, found by tests/app/test_hostile.py)."""

_UNITS = {
    "ms": "kg", "mf": "kg", "mr": "kg", "Ir": "kg·m²", "Ip": "kg·m²", "l1": "m", "l2": "m",
    "kf": "N/m", "kr": "N/m", "ktf": "N/m", "ktr": "N/m", "cf": "N·s/m", "cr": "N·s/m",
    "cf_rebound": "N·s/m", "cr_rebound": "N·s/m",
    "wf": "m", "wr": "m", "ctf": "N·s/m", "ctr": "N·s/m", "p_nom_bar": "bar",
    "bump_travel_f": "m", "bump_travel_r": "m", "rebound_travel_f": "m", "rebound_travel_r": "m",
    "k_stop_f": "N/m", "k_stop_r": "N/m", "roll_arm": "track widths",
}

_LABELS = {
    "ms": "sprung mass", "mf": "front unsprung mass (one wheel)",
    "mr": "rear unsprung mass (one wheel)", "Ir": "roll inertia", "Ip": "pitch inertia",
    "l1": "CG to front axle", "l2": "CG to rear axle", "kf": "front spring",
    "kr": "rear spring", "ktf": "front tyre at p_nom", "ktr": "rear tyre at p_nom",
    "cf": "front damper (compression)", "cr": "rear damper (compression)",
    "cf_rebound": "front damper in rebound (empty = as compression)",
    "cr_rebound": "rear damper in rebound (empty = as compression)",
    "wf": "front track", "wr": "rear track",
    "ctf": "front tyre damping", "ctr": "rear tyre damping",
    "p_nom_bar": "standard pressure", "k_stop_f": "front stops (0 = none)",
    "k_stop_r": "rear stops (0 = none)", "bump_travel_f": "front bump travel",
    "bump_travel_r": "rear bump travel", "rebound_travel_f": "front rebound travel",
    "rebound_travel_r": "rear rebound travel",
    "roll_arm": "roll arm (0.5 corrected, 1 = eq. (3) as printed)",
}


@dataclass(frozen=True)
class Vehicle:
    """A 7-DOF full-car ride model's parameters; ``Vehicle()`` is the seed's Table 1.

    Attributes (SI units):
        ms: sprung mass (kg).  mf, mr: unsprung mass of one front / rear wheel (kg).
        Ir, Ip: roll and pitch moments of inertia of the sprung mass (kg·m²).
        l1, l2: distance of the front / rear axle from the sprung mass's centre of gravity (m).
        kf, kr: front / rear suspension spring stiffness per corner (N/m).
        ktf, ktr: front / rear tyre vertical stiffness at the nominal pressure (N/m).
        cf, cr: front / rear damper coefficient per corner (N·s/m): the seed's symmetric
            damper, F = c v with v = ż_u − ż_s the damper velocity (positive in compression);
            with ``cf_rebound``/``cr_rebound`` set, the compression (bump) slope.
        cf_rebound, cr_rebound: front / rear damper coefficient in rebound (extension, v < 0),
            N·s/m, or None (the default, as in the seed): the same as ``cf``/``cr``. A
            two-slope damper (docs/model.md, "Dampers: compression and rebound") is F = c v for
            v ≥ 0 and c_rebound v for v < 0; real dampers have rebound 2–3× compression. The
            solver switches slope exactly where v changes sign (its guard, as a tyre's), so
            the model stays piecewise linear; modes and frequency responses, which need one
            linear system, use the compression slopes.
        wf, wr: front / rear track width (m); the roll lever arm is half of it.
        ctf, ctr: front / rear tyre vertical damping (N·s/m); Table 1 has none, so 0.
        p_nom_bar: nominal (standard) tyre pressure (bar) at which ktf, ktr hold.
        k_stop_f, k_stop_r: stiffness (N/m) of the front / rear suspension stops, one per
            corner; 0 (the default, as in the seed) means no stops. A stop is a spring in
            parallel with the corner's spring that acts only beyond its travel:
            F = k_stop (δ − bump_travel) for δ > bump_travel (compression, bump stop) and
            F = k_stop (δ + rebound_travel) for δ < −rebound_travel (extension, rebound stop),
            δ = z_u − z_s the suspension deflection from the static ride height.
        bump_travel_f, bump_travel_r: compression travel (m) from the static ride height to
            the bump stop; rebound_travel_f, rebound_travel_r: extension travel (m) to the
            rebound stop. The defaults (0.07/0.08 m bump, 0.08/0.10 m rebound) are typical of
            a small hatchback, not the seed's (it has no stops); a measured car's own values
            belong here.
        roll_arm: the roll lever arm as a fraction of the track width: 0.5 (docs/model.md's
            correction, the default: the arm is half of each track) or 1.0 (the seed's eq. (3)
            exactly as printed, the full track; roll then lands near wheel hop). Only the
            equations' arm changes; the wheels stay at ±track/2 on the road.
    """

    ms: float = 1136.0
    mf: float = 63.0
    mr: float = 60.0
    Ir: float = 400.0
    Ip: float = 2400.0
    l1: float = 1.15
    l2: float = 1.65
    kf: float = 36297.0
    kr: float = 19620.0
    ktf: float = 182470.0
    ktr: float = 182470.0
    cf: float = 3924.0
    cr: float = 2943.0
    cf_rebound: float | None = None
    cr_rebound: float | None = None
    wf: float = 1.505
    wr: float = 1.557
    ctf: float = 0.0
    ctr: float = 0.0
    p_nom_bar: float = 2.3
    k_stop_f: float = 0.0
    k_stop_r: float = 0.0
    bump_travel_f: float = 0.07
    bump_travel_r: float = 0.08
    rebound_travel_f: float = 0.08
    rebound_travel_r: float = 0.10
    roll_arm: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name in _OPTIONAL:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                  np.integer)):
                raise InputError(f"Vehicle.{f.name} must be a number in {_UNITS[f.name]}, "
                                 f"got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise InputError(f"Vehicle.{f.name} must be finite, got {value!r}")
            if f.name in _POSITIVE and value < _LOWER[f.name]:
                raise InputError(f"Vehicle.{f.name} must be ≥ {_LOWER[f.name]:g} "
                                 f"{_UNITS[f.name]} (a physical bound), got {value!r}")
            if value > _UPPER[f.name]:
                raise InputError(f"Vehicle.{f.name} must be ≤ {_UPPER[f.name]:g} "
                                 f"{_UNITS[f.name]} (a physical bound), got {value!r}")
            if f.name in _NON_NEGATIVE and value < 0:
                raise InputError(f"Vehicle.{f.name} must be ≥ 0 {_UNITS[f.name]}, got {value!r}")
            object.__setattr__(self, f.name, value)

    # -- derived quantities -------------------------------------------------------------
    @property
    def wheelbase(self) -> float:
        """l1 + l2 (m)."""
        return self.l1 + self.l2

    @property
    def corner_x(self) -> np.ndarray:
        """Longitudinal arms a = [+l1, +l1, −l2, −l2] (m), shape (4,)."""
        return np.array([self.l1, self.l1, -self.l2, -self.l2])

    @property
    def corner_y(self) -> np.ndarray:
        """Lateral lever arms b = [+wf, −wf, +wr, −wr] × roll_arm (m; ±track/2 by default), y to
        the left, shape (4,): what the equations of motion use."""
        a = self.roll_arm
        return np.array([self.wf * a, -self.wf * a, self.wr * a, -self.wr * a])

    @property
    def wheel_y(self) -> np.ndarray:
        """Lateral positions of the wheels on the road [+wf/2, −wf/2, +wr/2, −wr/2] (m)."""
        return np.array([self.wf / 2, -self.wf / 2, self.wr / 2, -self.wr / 2])

    @property
    def unsprung_masses(self) -> np.ndarray:
        """[mf, mf, mr, mr] (kg), shape (4,)."""
        return np.array([self.mf, self.mf, self.mr, self.mr])

    @property
    def nominal_tyre_stiffness(self) -> np.ndarray:
        """[ktf, ktf, ktr, ktr] (N/m) at ``p_nom_bar``, shape (4,)."""
        return np.array([self.ktf, self.ktf, self.ktr, self.ktr])

    @property
    def tyre_damping(self) -> np.ndarray:
        """[ctf, ctf, ctr, ctr] (N·s/m), shape (4,)."""
        return np.array([self.ctf, self.ctf, self.ctr, self.ctr])

    @property
    def damper_compression(self) -> np.ndarray:
        """Damper coefficients in compression (v ≥ 0) [cf, cf, cr, cr] (N·s/m), shape (4,)."""
        return np.array([self.cf, self.cf, self.cr, self.cr])

    @property
    def damper_rebound(self) -> np.ndarray:
        """Damper coefficients in rebound (v < 0) per corner (N·s/m), shape (4,): ``cf_rebound``
        and ``cr_rebound``, or the compression coefficient where None (symmetric)."""
        front = self.cf if self.cf_rebound is None else self.cf_rebound
        rear = self.cr if self.cr_rebound is None else self.cr_rebound
        return np.array([front, front, rear, rear])

    @property
    def stop_stiffness(self) -> np.ndarray:
        """[k_stop_f, k_stop_f, k_stop_r, k_stop_r] (N/m), shape (4,); 0 where no stop."""
        return np.array([self.k_stop_f, self.k_stop_f, self.k_stop_r, self.k_stop_r])

    @property
    def bump_travel(self) -> np.ndarray:
        """Compression travel to the bump stop per corner (m), shape (4,)."""
        return np.array([self.bump_travel_f, self.bump_travel_f, self.bump_travel_r,
                         self.bump_travel_r])

    @property
    def rebound_travel(self) -> np.ndarray:
        """Extension travel to the rebound stop per corner (m), shape (4,)."""
        return np.array([self.rebound_travel_f, self.rebound_travel_f, self.rebound_travel_r,
                         self.rebound_travel_r])

    def static_wheel_loads(self) -> np.ndarray:
        """Static vertical load on each tyre (N), shape (4,).

        The sprung weight splits between the axles by the lever rule (front share l2/(l1+l2)),
        half to each side, plus the wheel's own weight. Table 1: front ≈ 3.90 kN, rear ≈ 2.88 kN.
        """
        axle_front = self.ms * GRAVITY * self.l2 / self.wheelbase
        axle_rear = self.ms * GRAVITY * self.l1 / self.wheelbase
        return np.array([axle_front / 2, axle_front / 2, axle_rear / 2, axle_rear / 2]) \
            + self.unsprung_masses * GRAVITY

    # -- persistence --------------------------------------------------------------------
    def replace(self, **changes: float) -> Vehicle:
        """A copy with some fields changed (validated again), by :func:`dataclasses.replace`.

        Args:
            changes: field name → new value in the field's SI unit (e.g. ``ms=1200.0`` kg,
                ``kf=40000.0`` N/m, ``p_nom_bar`` in bar); the other fields keep this vehicle's
                values. An unknown name is refused with a TypeError; a value out of range with
                :class:`~fullcar.FullCarInputError`.
        """
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float | None]:
        """The fields as a plain dict (SI units, JSON-ready; None for an optional field left as
        the seed's)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str = "vehicle") -> Vehicle:
        """Build from a dict; unknown keys are an error naming them; missing keys keep Table 1.
        A ``calibration`` key (what ``fullcar calibrate`` notes of the car's origin) is
        metadata, not a parameter: it is skipped."""
        if not isinstance(data, dict):
            raise InputError(f"{source}: not a vehicle file (a JSON object of vehicle "
                             f"parameters expected, got {type(data).__name__})")
        data = {k: v for k, v in data.items() if k != "calibration"}
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{source}: unknown vehicle parameter(s) {', '.join(unknown)}; "
                             f"expected some of {', '.join(sorted(known))}")
        return cls(**data)

    def to_json(self) -> str:
        """JSON text of the parameters."""
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_json(cls, text: str | bytes, *, source: str = "vehicle JSON") -> Vehicle:
        """Parse JSON text; a syntax error names the line and column."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{source}: not a vehicle file (JSON expected): line {exc.lineno}, "
                             f"column {exc.colno}: {exc.msg}") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"{source}: not UTF-8 text ({exc.reason})") from None
        except RecursionError:
            # json's decoder recurses per nesting level: 10⁶ brackets exhaust the stack.
            raise InputError(f"{source}: not a vehicle file (JSON nested too deep; a vehicle "
                             "file is one flat object of numbers)") from None
        return cls.from_dict(data, source=source)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the parameters as JSON to ``path``."""
        Path(path).write_text(self.to_json() + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Vehicle:
        """Read parameters saved by :meth:`save` (or written by hand)."""
        p = Path(path)
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(f"{p}: cannot read the vehicle file ({exc.strerror})") from None
        return cls.from_json(data, source=str(p))


@dataclass(frozen=True)
class VehicleField:
    """What a form needs to edit one :class:`Vehicle` parameter: Table 1's default, the unit,
    a short label, and the accepted range lower ≤ value ≤ upper (lower 0 where zero is
    allowed), the same rules ``Vehicle()`` checks."""

    name: str
    default: float | None
    """Table 1's value; None for an optional field whose None means "as the seed"."""
    unit: str
    label: str
    lower: float
    upper: float


def vehicle_fields() -> tuple[VehicleField, ...]:
    """Every Vehicle parameter, in declaration order (the single source for forms)."""
    table1 = Vehicle()
    def default(name: str) -> float | None:
        value = getattr(table1, name)
        return None if value is None else float(value)
    return tuple(VehicleField(f.name, default(f.name), _UNITS[f.name],
                              _LABELS[f.name], _LOWER.get(f.name, 0.0), _UPPER[f.name])
                 for f in fields(Vehicle))


_DERIVED = ("static_wheel_loads", "corner_x", "corner_y", "tyre_damping", "unsprung_masses",
            "stop_stiffness", "bump_travel", "rebound_travel", "wheel_y", "wheelbase",
            "damper_compression", "damper_rebound")


@functools.lru_cache(maxsize=1024)
def _vehicle_row(vehicle: Vehicle) -> tuple[np.ndarray, tuple[tuple[str, int, int], ...]]:
    """One vehicle's parameters and derived quantities as one vector, and each name's
    (name, start, size) in it (the same layout for every vehicle)."""
    # An optional field left None is NaN here; its effect is read from the derived rows
    # (damper_rebound holds the compression slope where the rebound one is None).
    row = {f.name: np.asarray(np.nan if getattr(vehicle, f.name) is None
                              else float(getattr(vehicle, f.name))) for f in fields(Vehicle)}
    row["static_wheel_loads"] = vehicle.static_wheel_loads()
    for name in _DERIVED[1:]:
        row[name] = np.asarray(getattr(vehicle, name), dtype=float)
    layout, start = [], 0
    for name, value in row.items():
        layout.append((name, start, value.size))
        start += value.size
    return np.concatenate([v.ravel() for v in row.values()]), tuple(layout)


class VehicleTable:
    """Parameters of N vehicles, and the per-corner quantities derived from them
    (``static_wheel_loads``, ``corner_x``, …, each (N, 4); scalars (N,)): computed once per
    distinct vehicle, since a batch of scenarios mostly shares one car, and stacked in one
    array whose columns each name reads (read-only views)."""

    def __init__(self, vehicles: list[Vehicle]) -> None:
        index: dict[Vehicle, int] = {}
        rows = [index.setdefault(v, len(index)) for v in vehicles]
        distinct = [_vehicle_row(v) for v in index]
        self._table = np.stack([flat for flat, _ in distinct])[rows]
        self._table.flags.writeable = False     # shared between callers
        self._layout = {name: (start, size) for name, start, size in distinct[0][1]}

    def __getitem__(self, key: str) -> np.ndarray:
        start, size = self._layout[key]
        if size == 1:
            return self._table[:, start]
        return self._table[:, start:start + size]


_TABLES: OrderedDict[tuple[int, ...], tuple[list[Vehicle], VehicleTable]] = OrderedDict()
_TABLES_LOCK = threading.Lock()


def vehicle_table(vehicles: Sequence[Vehicle]) -> VehicleTable:
    """:class:`VehicleTable` of ``vehicles``; the same batch (the same objects) asked again
    — a simulation asks for its chunk's table many times — gets the same table."""
    key = tuple(map(id, vehicles))
    with _TABLES_LOCK:
        hit = _TABLES.get(key)
        if hit is not None:
            _TABLES.move_to_end(key)
            return hit[1]
    table = VehicleTable(list(vehicles))
    with _TABLES_LOCK:   # the list is kept with it, so the ids in the key stay these objects'
        _TABLES[key] = (list(vehicles), table)
        while len(_TABLES) > 64:
            _TABLES.popitem(last=False)
    return table

"""Named cars in the library: a lab's calibrated (or loaded) car kept beside its recordings.

A library car is a :class:`~fullcar.Vehicle` (stored as its own JSON, :meth:`Vehicle.to_json`,
read back through :meth:`Vehicle.from_json`, so every value is checked on the way in and on
the way out), a unique name, where it came from — calibrated on which recordings (their names
and the SHA-256 of their bytes, as the recordings library keys them) and on how many
crossings, or loaded from a file — and who added it when. It lives in the recordings
library's database (``recordings.sqlite`` in the data folder), with the same mechanics as the
recordings (:class:`fullcar.recordings.store.TrashedTable`): a delete moves it to the trash
for :data:`~fullcar.recordings.store.TRASH_DAYS`, restorable; every add, replace, delete,
restore and purge is logged and kept in the ``car_history`` table with who and when.

Names are labels only, never file names; one live car per name (a second is refused naming
the car, unless replacing is asked for: the old one then goes to the trash).
"""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import unicodedata
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..model.vehicle import Vehicle
from .store import RecordingStore, TrashedTable, _now

if TYPE_CHECKING:
    from ..estimation.calibration import Calibration

MAX_CAR_JSON_BYTES = 64 * 1024
"""Largest stored car: its vehicle JSON and its origin note together (a car is about 1 kB)."""
MAX_CARS = 1000
"""Most cars the library keeps, the trash's included."""
MAX_NAME_CHARS = 80
ORIGIN_KINDS = ("calibrated", "file", "by hand")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS cars (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    name        TEXT NOT NULL,
    vehicle     TEXT NOT NULL,
    origin      TEXT NOT NULL,
    added_by    TEXT NOT NULL,
    added_at    TEXT NOT NULL,
    deleted_at  TEXT,
    deleted_by  TEXT
);
CREATE UNIQUE INDEX IF NOT EXISTS cars_live_name ON cars(name) WHERE deleted_at IS NULL;
CREATE TABLE IF NOT EXISTS car_history (
    at        TEXT NOT NULL,
    who       TEXT NOT NULL,
    action    TEXT NOT NULL,
    entry_id  INTEGER NOT NULL,
    name      TEXT NOT NULL
);
"""


@dataclass(frozen=True)
class LibraryCar:
    """One car kept in the library (:class:`CarStore`)."""

    id: int
    """The row's number (a trash entry is restored by name, the newest deletion first)."""
    name: str
    """The car's unique name among the library's live cars."""
    vehicle: Vehicle
    """The car, read back through :meth:`Vehicle.from_json`."""
    origin: dict[str, Any]
    """Where it came from: ``kind`` ("calibrated", "file" or "by hand"); for a calibrated car
    ``recordings`` (each ``{"name", "sha256"}``), ``crossings``, ``calibration`` (the
    calibration's own words), ``parameters`` and ``undetermined``; for a file ``file`` and
    ``sha256``."""
    added_by: str
    """Who added it (the logged-in user, or the shell's)."""
    added_at: str
    """When, ISO 8601 UTC."""

    @property
    def words(self) -> str:
        """The car in words, as estimates name it: "the library's car 'mycar', calibrated on
        a.csv, b.csv (3 crossings)"."""
        text = f"the library's car '{self.name}'"
        o = self.origin
        if o.get("kind") == "calibrated":
            names = ", ".join(str(r.get("name", "?")) for r in o.get("recordings", ()))
            n = int(o.get("crossings", 0))
            text += f", calibrated on {names} ({n} crossing{'s' * (n != 1)})"
        elif o.get("kind") == "file":
            text += f", loaded from {o.get('file', 'a file')}"
        return text


def calibrated_origin(cal: Calibration, sha256: Sequence[str | None] | None = None
                      ) -> dict[str, Any]:
    """The origin note of a car :func:`fullcar.calibrate` made.

    Args:
        cal: the calibration.
        sha256: the SHA-256 (hex) of each recording's original bytes, in the order of
            ``cal.recordings`` (None where unknown).
    """
    shas = list(sha256) if sha256 is not None else [None] * len(cal.recordings)
    if len(shas) != len(cal.recordings):
        raise InputError(f"{len(cal.recordings)} recordings but {len(shas)} SHA-256 digests")
    return {"kind": "calibrated", "calibration": cal.name, "crossings": cal.crossings,
            "recordings": [{"name": n, "sha256": s} for n, s in zip(cal.recordings, shas)],
            "parameters": cal.table(), "undetermined": list(cal.undetermined)}


def file_origin(file_name: str, data: bytes) -> dict[str, Any]:
    """The origin note of a car read from a vehicle file: its name and the bytes' SHA-256."""
    return {"kind": "file", "file": os.path.basename(str(file_name)),
            "sha256": hashlib.sha256(data).hexdigest()}


def _check_name(name: object) -> str:
    if not isinstance(name, str):
        raise InputError(f"a car's name must be text, got {type(name).__name__}")
    text = " ".join(name.split())
    if not text:
        raise InputError("a car needs a name (e.g. 'lab Polo, March')")
    if len(text) > MAX_NAME_CHARS:
        raise InputError(f"a car's name is at most {MAX_NAME_CHARS} characters, got "
                         f"{len(text)}: {text[:40]!r}…")
    if any(unicodedata.category(c).startswith("C") for c in text):
        raise InputError(f"a car's name cannot hold control or format characters: {text!r}")
    return text


def _short(value: object, limit: int = 255) -> str:
    return str(value)[:limit]


def _check_origin(origin: Mapping[str, Any] | None) -> dict[str, Any]:
    """The origin note, its known keys checked and its text bounded."""
    o = dict(origin or {"kind": "by hand"})
    kind = o.get("kind")
    if kind not in ORIGIN_KINDS:
        raise InputError(f"a car's origin kind must be one of {', '.join(ORIGIN_KINDS)}, got "
                         f"{kind!r}")
    known = {"kind", "calibration", "crossings", "recordings", "parameters", "undetermined",
             "file", "sha256"}
    unknown = sorted(set(o) - known)
    if unknown:
        raise InputError(f"unknown car origin field(s) {', '.join(map(str, unknown))}")
    recs = []
    for r in o.get("recordings") or ():
        if not isinstance(r, Mapping) or not isinstance(r.get("name"), str):
            raise InputError("a calibrated car's recordings are {name, sha256} objects")
        sha = r.get("sha256")
        if sha is not None and not (isinstance(sha, str) and len(sha) == 64
                                    and all(c in "0123456789abcdef" for c in sha)):
            raise InputError(f"recording {r['name'][:80]!r}: sha256 must be 64 hex digits")
        recs.append({"name": _short(r["name"]), "sha256": sha})
    if "recordings" in o:
        o["recordings"] = recs
    if "crossings" in o:
        try:
            o["crossings"] = int(o["crossings"])
        except (TypeError, ValueError):
            raise InputError(f"crossings must be a whole number, got {o['crossings']!r}") \
                from None
        if o["crossings"] < 0:
            raise InputError(f"crossings cannot be negative, got {o['crossings']}")
    for key in ("calibration", "file", "sha256"):
        if o.get(key) is not None:
            o[key] = _short(o[key], 2000)
    if "undetermined" in o:
        o["undetermined"] = [_short(w, 2000) for w in o["undetermined"] or ()]
    return json.loads(json.dumps(o, default=float))   # plain JSON, or TypeError


class CarStore(TrashedTable):
    """The library's named cars, in the recordings library's database in ``data_dir``
    (default ``$FULLCAR_DATA_DIR``, else ``~/.local/share/fullcar``).

    Safe from several threads and processes, as
    :class:`~fullcar.recordings.store.RecordingStore` (it opens that library first: the
    same file, its damage check, its permissions). :meth:`delete` moves a car to the trash
    (restorable with :meth:`restore`
    for :data:`~fullcar.recordings.store.TRASH_DAYS`); every change is in :meth:`history`.

    Args:
        data_dir: the library's folder.
    """

    _TABLE = "cars"
    _HISTORY = "car_history"
    _WHAT = "car"
    _LOG_AS = "car "

    def __init__(self, data_dir: str | os.PathLike[str] | None = None) -> None:
        recordings = RecordingStore(data_dir)
        self.data_dir = recordings.data_dir
        self.path = recordings.path
        self.notice = recordings.notice
        """The recordings library's notice when it was found damaged and set aside."""
        with self._connect() as db:
            db.executescript(_SCHEMA)
        self.purge_trash()

    # -- writing ----------------------------------------------------------------------------
    def add(self, name: str, vehicle: Vehicle | str | bytes, *,
            origin: Mapping[str, Any] | None = None, who: str = "?",
            replace: bool = False) -> LibraryCar:
        """Keep ``vehicle`` in the library as ``name``.

        Args:
            name: the car's name (up to ``MAX_NAME_CHARS`` characters; spaces folded).
            vehicle: a :class:`~fullcar.Vehicle`, or vehicle JSON text (a file's bytes;
                checked by :meth:`Vehicle.from_json`, a ``calibration`` note skipped).
            origin: where it came from (:func:`calibrated_origin`, :func:`file_origin`;
                default "by hand").
            who: who adds it (kept in the history).
            replace: put it in place of a live car of this name, which goes to the trash;
                without, such a name is refused.

        Raises:
            FullCarInputError: a bad name or origin, a value the Vehicle refuses, a car over
                :data:`MAX_CAR_JSON_BYTES`, a full library, or the name taken (said by name).
        """
        label = _check_name(name)
        if not isinstance(vehicle, Vehicle) and len(vehicle) > MAX_CAR_JSON_BYTES:
            raise InputError(f"car '{label}': a vehicle file is at most "
                             f"{MAX_CAR_JSON_BYTES // 1024} kB, got {len(vehicle):,} bytes")
        text_in = vehicle.to_json() if isinstance(vehicle, Vehicle) else vehicle
        try:   # the Vehicle's own checks, on the JSON the library will keep
            car = Vehicle.from_json(text_in, source=f"car '{label}'")
        except InputError as exc:
            message = str(exc)
            raise InputError(message if message.startswith(f"car '{label}'")
                             else f"car '{label}': {message}") from None
        text, note = car.to_json(), json.dumps(_check_origin(origin))
        size = len(text.encode()) + len(note.encode())
        if size > MAX_CAR_JSON_BYTES:
            raise InputError(f"car '{label}': {size:,} bytes with its origin note; a library "
                             f"car is at most {MAX_CAR_JSON_BYTES // 1024} kB")
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                held = db.execute("SELECT count(*) FROM cars").fetchone()[0]
                if held >= MAX_CARS:
                    raise InputError(f"the library holds {held} cars, its most (the trash "
                                     "included); delete some, or wait for the trash's purge")
                old = db.execute("SELECT id, added_at, added_by FROM cars WHERE name = ? AND "
                                 "deleted_at IS NULL", (label,)).fetchone()
                if old is not None and not replace:
                    raise InputError(f"a car named '{label}' is in the library already (#"
                                     f"{old[0]}, added {old[1]} by {old[2]}); choose another "
                                     "name, or ask to replace it (its old version then goes "
                                     "to the trash)")
                if old is not None:
                    self._trash_row(db, old[0], who, "replaced (moved to the trash)")
                cur = db.execute("INSERT INTO cars (name, vehicle, origin, added_by, added_at) "
                                 "VALUES (?, ?, ?, ?, ?)",
                                 (label, text, note, _short(who, 200), _now()))
                new_id = int(cur.lastrowid or 0)
                self._record(db, who, "added", new_id, label)
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
        return self.car(label)

    def recover(self, damaged: str | os.PathLike[str], *, who: str = "?") -> tuple[int, int]:
        """Copy every readable live car of a damaged library file (one set aside,
        :attr:`~fullcar.recordings.store.RecordingStore.damaged_copy`) into this library,
        each checked as :meth:`add` checks it, with its origin and who first added it.
        A name this library has live already is kept as it is (counted lost). Returns
        (recovered, lost); a file with no cars table (older than named cars) gives (0, 0)."""
        def add(row: tuple) -> None:
            self.add(row[0], row[1], origin=json.loads(row[2]),
                     who=f"{who} (recovered; added by {row[3] or '?'})")

        return self._salvage(damaged, "name, vehicle, origin, added_by", add,
                             (InputError, ValueError, TypeError), most=MAX_CARS,
                             live_only=True, missing_ok=True)

    def delete(self, name: str, *, who: str = "?") -> None:
        """Move the car ``name`` to the trash (restorable for
        :data:`~fullcar.recordings.store.TRASH_DAYS`); ``who`` is kept in the history."""
        self._to_trash(self.car(name).id, who)

    def restore(self, name: str, *, who: str = "?") -> LibraryCar:
        """Take the car ``name`` out of the trash (its newest deletion where several are
        there) for ``who``; refused while a live car has that name."""
        label = _check_name(name)
        with self._connect() as db:
            row = db.execute("SELECT id FROM cars WHERE name = ? AND deleted_at IS NOT NULL "
                             "ORDER BY deleted_at DESC, id DESC", (label,)).fetchone()
        if row is None:
            raise KeyError(f"no car named '{label}' in the trash")
        try:
            self._from_trash(int(row[0]), who)
        except sqlite3.IntegrityError:
            raise InputError(f"a car named '{label}' is in the library already; delete it "
                             "first to restore the one in the trash") from None
        return self.car(label)

    # -- reading ----------------------------------------------------------------------------
    _COLUMNS = "id, name, vehicle, origin, added_by, added_at"

    def _car(self, row: tuple) -> LibraryCar:
        return LibraryCar(id=int(row[0]), name=row[1],
                          vehicle=Vehicle.from_json(row[2], source=f"library car '{row[1]}'"),
                          origin=json.loads(row[3]), added_by=row[4], added_at=row[5])

    def find(self, name: str) -> LibraryCar | None:
        """The live car named ``name`` (spaces folded as :meth:`add` does), or None."""
        try:
            label = _check_name(name)
        except InputError:
            return None
        with self._connect() as db:
            row = db.execute(f"SELECT {self._COLUMNS} FROM cars WHERE name = ? AND deleted_at "
                             "IS NULL", (label,)).fetchone()
        return None if row is None else self._car(row)

    def car(self, name: str) -> LibraryCar:
        """The live car named ``name`` with where it came from (KeyError naming it, and the
        cars there are, when none)."""
        found = self.find(name)
        if found is None:
            names = [c.name for c in self.list()][:10]
            there = f"; the library has {', '.join(names)}" if names else \
                "; the library has no cars yet"
            raise KeyError(f"no car named '{name}' in the library{there}")
        return found

    def get(self, name: str) -> Vehicle:
        """The car named ``name`` as a :class:`~fullcar.Vehicle` (KeyError when none).

        An estimate made with it (:func:`fullcar.estimate_pressures`) names it as the
        library's car while the returned Vehicle is alive."""
        from ..estimation.calibration import name_car

        found = self.car(name)
        # An equal car a calibration of this process named is named so too: it was kept,
        # and the library's name is the one its users know it by.
        name_car(found.vehicle, found.words, equal_too=True)
        return found.vehicle

    def trash(self) -> list[tuple[LibraryCar, str, str]]:
        """The cars in the trash, newest deletion first: (car, deleted_at, deleted_by)."""
        with self._connect() as db:
            rows = db.execute(f"SELECT {self._COLUMNS}, deleted_at, deleted_by FROM cars WHERE "
                              "deleted_at IS NOT NULL ORDER BY deleted_at DESC, id DESC"
                              ).fetchall()
        return [(self._car(r[:6]), r[6], r[7] or "?") for r in rows]

    def vehicle_file(self, name: str) -> str:
        """The car ``name`` as a vehicle file (JSON text :meth:`Vehicle.load` reads), with a
        ``calibration`` note naming it, so ``fullcar estimate --vehicle`` on the file names
        the car as the library does."""
        found = self.car(name)
        data: dict[str, Any] = found.vehicle.to_dict()
        data["calibration"] = {"name": found.words, "library_name": found.name,
                               **{k: v for k, v in found.origin.items() if k != "kind"},
                               "origin": found.origin.get("kind")}
        return json.dumps(data, indent=2) + "\n"


    def list(self) -> list[LibraryCar]:
        """The live cars, by name."""
        with self._connect() as db:
            rows = db.execute(f"SELECT {self._COLUMNS} FROM cars WHERE deleted_at IS NULL "
                              "ORDER BY name COLLATE NOCASE").fetchall()
        return [self._car(r) for r in rows]

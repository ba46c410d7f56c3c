"""The recordings library: measured drives kept in an embedded SQLite database.

Every upload is stored with its original bytes unchanged (so nothing is lost to a parser's
guess), its SHA-256 (a re-upload of the same bytes is recognised, not duplicated), the import
settings and the parsed summary, and the test's metadata entered by the user. The database
runs in WAL mode; every change is one transaction, so a process killed in the middle of a
write leaves the file readable and every record committed before it intact. File names are
only ever labels: nothing is written to disk under a name a user chose.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import os
import sqlite3
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from ..errors import InputError
from .events import find_events
from .recording import ReadOptions, Recording, RecordingError, read_with_options

DATA_DIR_ENV = "FULLCAR_DATA_DIR"
DB_NAME = "recordings.sqlite"
METADATA_FIELDS = ("date", "vehicle", "pressure_FL", "pressure_FR", "pressure_RL",
                   "pressure_RR", "speed_kmh", "bump", "case", "notes")
"""What a user records about a test drive (all optional)."""
IMPORT_OPTIONS = tuple(f.name for f in fields(ReadOptions) if f.name != "max_bytes")
"""The import options a library entry keeps (:class:`fullcar.ReadOptions`' fields)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS recordings (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    name        TEXT NOT NULL,
    sha256      TEXT NOT NULL UNIQUE,
    size        INTEGER NOT NULL,
    original    BLOB NOT NULL,
    options     TEXT NOT NULL,
    summary     TEXT NOT NULL,
    metadata    TEXT NOT NULL,
    created_at  TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS recordings_created ON recordings(created_at);
"""


def default_data_dir() -> Path:
    """``$FULLCAR_DATA_DIR``, else ``~/.local/share/fullcar`` (Docker sets /data)."""
    env = os.environ.get(DATA_DIR_ENV)
    if env:
        return Path(env)
    return Path.home() / ".local" / "share" / "fullcar"


@dataclass(frozen=True)
class Entry:
    """One library record without its bytes."""

    id: int
    name: str
    sha256: str
    size: int
    options: dict[str, Any]
    summary: dict[str, Any]
    metadata: dict[str, Any]
    created_at: str

    def label(self) -> str:
        m = self.metadata
        bits = [f"#{self.id} {self.name}"]
        if m.get("date"):
            bits.append(str(m["date"]))
        if m.get("case"):
            bits.append(f"case {m['case']}")
        n_events = len(self.summary.get("events", ()))
        if n_events:
            bits.append(f"{n_events} crossing{'s' if n_events > 1 else ''}")
        return " · ".join(bits)


def _check_metadata(metadata: dict[str, Any] | None) -> dict[str, Any]:
    meta = dict(metadata or {})
    unknown = sorted(set(meta) - set(METADATA_FIELDS))
    if unknown:
        raise InputError(f"unknown metadata field(s) {', '.join(unknown)}; expected some of "
                         f"{', '.join(METADATA_FIELDS)}")
    for key in ("pressure_FL", "pressure_FR", "pressure_RL", "pressure_RR", "speed_kmh"):
        if meta.get(key) not in (None, ""):
            try:
                meta[key] = float(meta[key])
            except (TypeError, ValueError):
                raise InputError(f"metadata {key} must be a number, got {meta[key]!r}") from None
    for key in ("date", "vehicle", "bump", "case", "notes"):
        if key in meta and meta[key] is not None:
            meta[key] = str(meta[key])[:2000]
    return meta


def _check_options(options: ReadOptions | Mapping[str, Any] | None) -> ReadOptions:
    """The options validated as one :class:`ReadOptions` (an unknown or bad one refused
    naming the field); the store keeps what differs from the defaults."""
    if isinstance(options, ReadOptions):
        return options
    if options and "max_bytes" in options:
        raise InputError("max_bytes is not an import option a library entry keeps")
    return ReadOptions.from_mapping(options)


def summarise(rec: Recording) -> dict[str, Any]:
    """What the library keeps and shows of a parsed recording, its bump crossings
    (:func:`fullcar.find_events`, default settings) included."""
    try:
        events = [dataclasses.asdict(ev) for ev in find_events(rec)]
    except InputError:   # a rate too low for the event band: a recording without events
        events = []
    return {"fs": rec.fs, "duration_s": rec.duration, "samples": int(rec.t.size),
            "acc_column": rec.acc_column, "channels": list(rec.channels),
            "warnings": list(rec.warnings),
            "time_unit": rec.metadata.get("time_unit"), "acc_unit": rec.metadata.get("acc_unit"),
            "events": json.loads(json.dumps(events, default=float))}


class RecordingStore:
    """The shared recordings library in ``data_dir/recordings.sqlite``.

    Safe to use from several threads and processes: each call opens its own connection,
    SQLite serialises the writers, WAL lets readers go on while one writes.
    """

    def __init__(self, data_dir: str | os.PathLike[str] | None = None) -> None:
        self.data_dir = Path(data_dir) if data_dir is not None else default_data_dir()
        self.data_dir.mkdir(parents=True, exist_ok=True)
        os.chmod(self.data_dir, 0o700)   # the lab's recordings: the server's user only
        self.path = self.data_dir / DB_NAME
        self.notice: str | None = None
        """One line for the user when the library was found damaged and set aside."""
        self.damaged_copy: Path | None = None
        problem = self._damage()
        if problem is not None:
            self.damaged_copy = self._set_aside()
            self.notice = (f"The recordings library {self.path} was damaged ({problem}); it was "
                           f"moved to {self.damaged_copy.name} and a new, empty library "
                           "started. `fullcar library recover "
                           f"{self.damaged_copy}` salvages the rows it can.")
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)
        os.chmod(self.path, 0o600)

    def _damage(self) -> str | None:
        """Why the library file is unusable, or None: a zero-length file, a file SQLite
        cannot read, or one that fails ``PRAGMA quick_check``."""
        if not self.path.exists():
            return None
        if self.path.stat().st_size == 0:
            return "a zero-length file"
        try:
            with self._connect() as db:
                result = db.execute("PRAGMA quick_check").fetchone()[0]
                db.execute("SELECT count(*) FROM recordings").fetchone()
        except sqlite3.DatabaseError as exc:
            return f"SQLite: {exc}"
        return None if result == "ok" else f"quick_check: {result}"

    def _set_aside(self) -> Path:
        """Move the damaged file (and its WAL/SHM) aside, named with the time."""
        stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
        target = self.path.with_name(f"{self.path.name}.damaged-{stamp}")
        for suffix in ("", "-wal", "-shm"):
            src = Path(str(self.path) + suffix)
            if src.exists():
                os.replace(src, Path(str(target) + suffix))
        return target

    def recover(self, damaged: str | os.PathLike[str]) -> tuple[int, int]:
        """Copy every readable row of a damaged library file into this one (originals,
        options and metadata; re-imported as on upload). Returns (recovered, lost)."""
        src = sqlite3.connect(f"file:{Path(damaged)}?mode=ro", uri=True)
        recovered = lost = 0
        try:
            try:
                ids = [r[0] for r in src.execute("SELECT id FROM recordings ORDER BY id")]
            except sqlite3.DatabaseError:
                ids = list(range(1, 10_001))   # the index is gone: try the plausible ids
            for entry_id in ids:
                try:
                    row = src.execute("SELECT name, original, options, metadata FROM recordings "
                                      "WHERE id = ?", (entry_id,)).fetchone()
                except sqlite3.DatabaseError:
                    lost += 1
                    continue
                if row is None:
                    continue
                try:
                    self.add(row[0], bytes(row[1]), options=json.loads(row[2]),
                             metadata=json.loads(row[3]))
                    recovered += 1
                except (ValueError, RecordingError, TypeError):
                    lost += 1
        finally:
            src.close()
        return recovered, lost

    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        try:
            db.execute("PRAGMA foreign_keys=ON")
            db.execute("PRAGMA synchronous=NORMAL")  # with WAL: durable at each commit's end
            yield db
        finally:
            db.close()

    # -- writing ----------------------------------------------------------------------------
    def add(self, name: str, data: bytes, *,
            options: ReadOptions | Mapping[str, Any] | None = None,
            metadata: dict[str, Any] | None = None) -> tuple[Entry, bool]:
        """Import and store a recording. Returns (entry, added); ``added`` is False when the
        same bytes are already in the library (the existing entry is returned).

        Raises :class:`fullcar.RecordingError` when the bytes cannot be read with these
        options (nothing is stored), ValueError for bad metadata.
        """
        opts = _check_options(options)
        meta = _check_metadata(metadata)
        sha = hashlib.sha256(data).hexdigest()
        existing = self.find(sha)
        if existing is not None:
            return existing, False
        rec = read_with_options(data, opts, name=name)
        now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                row = db.execute("SELECT id FROM recordings WHERE sha256 = ?", (sha,)).fetchone()
                if row is None:
                    cur = db.execute(
                        "INSERT INTO recordings (name, sha256, size, original, options, summary,"
                        " metadata, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                        (str(name)[:255], sha, len(data), sqlite3.Binary(data),
                         json.dumps(opts.given()), json.dumps(summarise(rec)), json.dumps(meta),
                         now))
                    new_id, added = int(cur.lastrowid or 0), True   # set after an INSERT
                else:
                    new_id, added = row[0], False
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
        return self.get(new_id), added

    def update_metadata(self, entry_id: int, **metadata: Any) -> Entry:
        """Merge ``metadata`` into the entry's test metadata."""
        entry = self.get(entry_id)
        merged = _check_metadata({**entry.metadata, **metadata})
        with self._connect() as db:
            db.execute("UPDATE recordings SET metadata = ? WHERE id = ?",
                       (json.dumps(merged), entry_id))
        return self.get(entry_id)

    def reimport(self, entry_id: int, **options: Any) -> tuple[Entry, Recording]:
        """Parse the stored original again with other import options and keep them."""
        opts = _check_options(options)
        rec = read_with_options(self.original(entry_id), opts, name=self.get(entry_id).name)
        with self._connect() as db:
            db.execute("UPDATE recordings SET options = ?, summary = ? WHERE id = ?",
                       (json.dumps(opts.given()), json.dumps(summarise(rec)), entry_id))
        return self.get(entry_id), rec

    def delete(self, entry_id: int) -> None:
        with self._connect() as db:
            cur = db.execute("DELETE FROM recordings WHERE id = ?", (entry_id,))
        if cur.rowcount == 0:
            raise KeyError(f"no recording #{entry_id} in the library")

    # -- reading ----------------------------------------------------------------------------
    def _entry(self, row: tuple) -> Entry:
        return Entry(id=row[0], name=row[1], sha256=row[2], size=row[3],
                     options=json.loads(row[4]), summary=json.loads(row[5]),
                     metadata=json.loads(row[6]), created_at=row[7])

    _COLUMNS = "id, name, sha256, size, options, summary, metadata, created_at"

    def get(self, entry_id: int) -> Entry:
        with self._connect() as db:
            row = db.execute(f"SELECT {self._COLUMNS} FROM recordings WHERE id = ?",
                             (int(entry_id),)).fetchone()
        if row is None:
            raise KeyError(f"no recording #{entry_id} in the library")
        return self._entry(row)

    def find(self, sha256: str) -> Entry | None:
        with self._connect() as db:
            row = db.execute(f"SELECT {self._COLUMNS} FROM recordings WHERE sha256 = ?",
                             (sha256,)).fetchone()
        return None if row is None else self._entry(row)

    def list(self, text: str | None = None, case: str | None = None) -> list[Entry]:
        """Entries, newest first; ``text`` filters on name and metadata, ``case`` on the
        Table 3 case."""
        with self._connect() as db:
            rows = db.execute(f"SELECT {self._COLUMNS} FROM recordings ORDER BY id DESC"
                              ).fetchall()
        out = [self._entry(r) for r in rows]
        if text:
            low = text.lower()
            out = [e for e in out if low in e.name.lower() or
                   low in json.dumps(e.metadata, ensure_ascii=False).lower()]
        if case:
            out = [e for e in out if str(e.metadata.get("case", "")).upper() == case.upper()]
        return out

    def original(self, entry_id: int) -> bytes:
        """The bytes exactly as uploaded."""
        with self._connect() as db:
            row = db.execute("SELECT original FROM recordings WHERE id = ?",
                             (int(entry_id),)).fetchone()
        if row is None:
            raise KeyError(f"no recording #{entry_id} in the library")
        return bytes(row[0])

    def open(self, entry_id: int) -> Recording:
        """The recording parsed with its stored import options."""
        entry = self.get(entry_id)
        return read_with_options(self.original(entry_id), _check_options(entry.options),
                                 name=entry.name)

    def check(self) -> str:
        """SQLite's integrity check ('ok' when the file is sound)."""
        with self._connect() as db:
            return db.execute("PRAGMA integrity_check").fetchone()[0]

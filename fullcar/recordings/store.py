"""The recordings library: measured drives kept in an embedded SQLite database.

Every upload is stored with its original bytes unchanged (so nothing is lost to a parser's
guess), its SHA-256 (a re-upload of the same bytes is recognised, not duplicated), the import
settings and the parsed summary, and the test's metadata entered by the user. The database
runs in WAL mode; every change is one transaction, so a process killed in the middle of a
write leaves the file readable and every record committed before it intact. File names are
only ever labels: nothing is written to disk under a name a user chose.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import logging
import os
import sqlite3
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from .entry_fields import check_metadata, check_options, summarise
from .recording import ReadOptions, Recording, RecordingError, read_with_options

DATA_DIR_ENV = "FULLCAR_DATA_DIR"
DB_NAME = "recordings.sqlite"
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
CREATE TABLE IF NOT EXISTS history (
    at        TEXT NOT NULL,
    who       TEXT NOT NULL,
    action    TEXT NOT NULL,
    entry_id  INTEGER NOT NULL,
    name      TEXT NOT NULL
);
"""
_ADDED_COLUMNS = (("deleted_at", "TEXT"), ("deleted_by", "TEXT"), ("added_by", "TEXT"))
"""Columns later versions added to ``recordings`` (an older library gains them on open)."""
TRASH_DAYS = 30.0
"""Days a deleted recording stays in the trash, restorable, before it is purged."""
QUOTA_ENV = "FULLCAR_LIBRARY_QUOTA_MB"
QUOTA_BYTES = 4 * 1024 ** 3
"""Default size quota of the recordings kept (4 GiB of originals, the trash included)."""
_log = logging.getLogger("fullcar.library")


def default_quota_bytes() -> int:
    """``$FULLCAR_LIBRARY_QUOTA_MB`` (MiB, a positive number) or :data:`QUOTA_BYTES`."""
    raw = os.environ.get(QUOTA_ENV, "").strip()
    if not raw:
        return QUOTA_BYTES
    try:
        mib = float(raw)
    except ValueError:
        mib = -1.0
    if not 0 < mib < 1e9:
        raise InputError(f"{QUOTA_ENV} must be a positive number of MiB, got {raw!r}")
    return int(mib * 1024 * 1024)


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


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


class TrashedTable:
    """The mechanics one table of the library's database shares with the others: a
    connection per call, delete to a trash restorable for :data:`TRASH_DAYS`, the purge after
    it, and every change logged (``fullcar.library``) and kept in a history table with who and
    when. :class:`RecordingStore` keeps recordings this way,
    :class:`fullcar.recordings.cars.CarStore` named cars; a subclass sets ``path`` and the
    names below, and its table has ``id``, ``name``, ``deleted_at`` and ``deleted_by`` columns."""

    path: Path
    _TABLE = "recordings"
    _HISTORY = "history"
    _WHAT = "recording"   # messages: "no recording #3 in the library"
    _LOG_AS = ""          # the log line: "library: car added #1 …" for "car "

    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        try:
            db.execute("PRAGMA foreign_keys=ON")
            db.execute("PRAGMA synchronous=NORMAL")  # with WAL: durable at each commit's end
            yield db
        finally:
            db.close()

    def _salvage(self, damaged: str | os.PathLike[str], columns: str,
                 add: Callable[[tuple], object], refused: tuple[type[Exception], ...], *,
                 most: int, live_only: bool = False, missing_ok: bool = False
                 ) -> tuple[int, int]:
        """Hand every readable row of this table in a damaged copy of the database (opened
        read-only) to ``add``, as ``columns``; ``live_only``: rows not in the trash. Where
        the table's index is unreadable, ids 1 … ``most`` are tried. A row that cannot be read,
        or that ``add`` refuses with one of ``refused``, is lost. ``missing_ok``: a file
        without this table gives (0, 0). Returns (recovered, lost)."""
        src = sqlite3.connect(f"file:{Path(damaged)}?mode=ro", uri=True)
        live = " AND deleted_at IS NULL" if live_only else ""
        recovered = lost = 0
        try:
            try:
                ids = [r[0] for r in src.execute(
                    f"SELECT id FROM {self._TABLE} WHERE 1{live} ORDER BY id")]
            except sqlite3.DatabaseError as exc:
                if missing_ok and "no such table" in str(exc):
                    return 0, 0
                ids = list(range(1, most + 1))   # the index is gone: try the plausible ids
            for row_id in ids:
                try:
                    row = src.execute(f"SELECT {columns} FROM {self._TABLE} WHERE id = ?{live}",
                                      (row_id,)).fetchone()
                except sqlite3.DatabaseError:
                    lost += 1
                    continue
                if row is None:
                    continue
                try:
                    add(row)
                    recovered += 1
                except refused:
                    lost += 1
        finally:
            src.close()
        return recovered, lost

    def _record(self, db: sqlite3.Connection, who: str, action: str, entry_id: int,
                name: str) -> None:
        db.execute(f"INSERT INTO {self._HISTORY} (at, who, action, entry_id, name) VALUES "
                   "(?, ?, ?, ?, ?)", (_now(), str(who)[:200], action, entry_id, str(name)[:255]))
        _log.info("library: %s%s #%d %r by %s", self._LOG_AS, action, entry_id, str(name)[:80],
                  str(who)[:80])

    def _trash_row(self, db: sqlite3.Connection, entry_id: int, who: str,
                   action: str = "moved to the trash") -> bool:
        """Within the caller's transaction: move a live row to the trash; False if none."""
        row = db.execute(f"SELECT name FROM {self._TABLE} WHERE id = ? AND deleted_at IS NULL",
                         (int(entry_id),)).fetchone()
        if row is None:
            return False
        db.execute(f"UPDATE {self._TABLE} SET deleted_at = ?, deleted_by = ? WHERE id = ?",
                   (_now(), str(who)[:200], int(entry_id)))
        self._record(db, who, action, int(entry_id), row[0])
        return True

    def _to_trash(self, entry_id: int, who: str) -> None:
        """Move the row to the trash (KeyError when no live row has this id)."""
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            moved = self._trash_row(db, entry_id, who)
            db.execute("COMMIT")
        if not moved:
            raise KeyError(f"no {self._WHAT} #{entry_id} in the library")

    def _from_trash(self, entry_id: int, who: str) -> None:
        """Take the row out of the trash (KeyError when it is not there; the table's own
        constraints, e.g. a unique name, refuse with sqlite3.IntegrityError, nothing changed)."""
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                row = db.execute(f"SELECT name FROM {self._TABLE} WHERE id = ? AND deleted_at "
                                 "IS NOT NULL", (int(entry_id),)).fetchone()
                if row is not None:
                    db.execute(f"UPDATE {self._TABLE} SET deleted_at = NULL, deleted_by = NULL "
                               "WHERE id = ?", (int(entry_id),))
                    self._record(db, who, "restored", int(entry_id), row[0])
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
        if row is None:
            raise KeyError(f"no {self._WHAT} #{entry_id} in the trash")

    def purge_trash(self, now: _dt.datetime | None = None) -> int:
        """Remove for good what has been in the trash over :data:`TRASH_DAYS` counted to
        ``now`` (default: now, UTC); returns how many."""
        cutoff = ((now or _dt.datetime.now(_dt.UTC)) - _dt.timedelta(days=TRASH_DAYS)
                  ).isoformat(timespec="seconds")
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            rows = db.execute(f"SELECT id, name FROM {self._TABLE} WHERE deleted_at IS NOT "
                              "NULL AND deleted_at < ?", (cutoff,)).fetchall()
            for entry_id, name in rows:
                db.execute(f"DELETE FROM {self._TABLE} WHERE id = ?", (entry_id,))
                self._record(db, f"trash kept for {TRASH_DAYS:g} days", "purged", entry_id,
                             name)
            db.execute("COMMIT")
        return len(rows)

    def history(self, entry_id: int | None = None) -> list[tuple[str, str, str, int, str]]:
        """Every add, delete, restore and purge (only ``entry_id``'s if given), oldest first:
        (at, who, action, id, name)."""
        query = f"SELECT at, who, action, entry_id, name FROM {self._HISTORY}"
        args: tuple = ()
        if entry_id is not None:
            query, args = query + " WHERE entry_id = ?", (int(entry_id),)
        with self._connect() as db:
            return [tuple(r) for r in db.execute(query + " ORDER BY rowid", args)]


class RecordingStore(TrashedTable):
    """The shared recordings library in ``data_dir/recordings.sqlite``.

    Safe to use from several threads and processes: each call opens its own connection,
    SQLite serialises the writers, WAL lets readers go on while one writes.

    Nothing saved is lost without a trace: :meth:`delete` moves an entry to the trash, where
    it stays restorable (:meth:`restore`) for :data:`TRASH_DAYS` before it is purged; every
    add, delete, restore and purge is logged (``fullcar.library``) and kept in the
    ``history`` table with who and when (:meth:`history`). The originals kept, the trash's
    included, stay within ``quota_bytes``.
    """

    def __init__(self, data_dir: str | os.PathLike[str] | None = None, *,
                 quota_bytes: int | None = None) -> None:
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
        self.quota_bytes = default_quota_bytes() if quota_bytes is None else quota_bytes
        """Largest total size (bytes) of the originals kept, the trash's included."""
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)
            have = {r[1] for r in db.execute("PRAGMA table_info(recordings)")}
            for column, kind in _ADDED_COLUMNS:
                if column not in have:
                    db.execute(f"ALTER TABLE recordings ADD COLUMN {column} {kind}")
        os.chmod(self.path, 0o600)
        self.purge_trash()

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
        def add(row: tuple) -> None:
            self.add(row[0], bytes(row[1]), options=json.loads(row[2]),
                     metadata=json.loads(row[3]))

        return self._salvage(damaged, "name, original, options, metadata", add,
                             (ValueError, RecordingError, TypeError), most=10_000)

    # -- writing ----------------------------------------------------------------------------
    def used_bytes(self) -> int:
        """Bytes of originals kept, the trash's included (what the quota counts)."""
        with self._connect() as db:
            return int(db.execute("SELECT COALESCE(SUM(size), 0) FROM recordings").fetchone()[0])

    def add(self, name: str, data: bytes, *,
            options: ReadOptions | Mapping[str, Any] | None = None,
            metadata: dict[str, Any] | None = None, who: str = "?") -> tuple[Entry, bool]:
        """Import and store a recording for the user ``who``. Returns (entry, added);
        ``added`` is False when the same bytes are already in the library (the existing
        entry is returned; one in the trash is restored).

        Raises :class:`fullcar.RecordingError` when the bytes cannot be read with these
        options (nothing is stored), ValueError for bad metadata or when the library's
        quota has no room for the bytes.
        """
        opts = check_options(options)
        meta = check_metadata(metadata)
        sha = hashlib.sha256(data).hexdigest()
        existing = self.find(sha)
        if existing is not None:
            return existing, False
        trashed = self._find_any(sha)
        if trashed is not None:
            return self.restore(trashed, who=who), False
        used = self.used_bytes()
        if used + len(data) > self.quota_bytes:
            raise InputError(f"the library is full: it holds {used / 1e6:.1f} MB of its "
                             f"{self.quota_bytes / 1e6:.0f} MB quota (the trash included) and "
                             f"this recording needs {len(data) / 1e6:.1f} MB; ask whoever runs "
                             "the server to raise FULLCAR_LIBRARY_QUOTA_MB or purge the trash")
        rec = read_with_options(data, opts, name=name)
        now = _now()
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                row = db.execute("SELECT id FROM recordings WHERE sha256 = ?", (sha,)).fetchone()
                if row is None:
                    cur = db.execute(
                        "INSERT INTO recordings (name, sha256, size, original, options, summary,"
                        " metadata, created_at, added_by) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                        (str(name)[:255], sha, len(data), sqlite3.Binary(data),
                         json.dumps(opts.given()), json.dumps(summarise(rec)), json.dumps(meta),
                         now, str(who)[:200]))
                    new_id, added = int(cur.lastrowid or 0), True   # set after an INSERT
                    self._record(db, who, "added", new_id, name)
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
        merged = check_metadata({**entry.metadata, **metadata})
        with self._connect() as db:
            db.execute("UPDATE recordings SET metadata = ? WHERE id = ?",
                       (json.dumps(merged), entry_id))
        return self.get(entry_id)

    def reimport(self, entry_id: int, **options: Any) -> tuple[Entry, Recording]:
        """Parse the stored original again with other import options and keep them."""
        opts = check_options(options)
        rec = read_with_options(self.original(entry_id), opts, name=self.get(entry_id).name)
        with self._connect() as db:
            db.execute("UPDATE recordings SET options = ?, summary = ? WHERE id = ?",
                       (json.dumps(opts.given()), json.dumps(summarise(rec)), entry_id))
        return self.get(entry_id), rec

    def delete(self, entry_id: int, *, who: str = "?") -> None:
        """Move the entry to the trash (restorable for :data:`TRASH_DAYS`)."""
        self._to_trash(entry_id, who)

    def restore(self, entry_id: int, *, who: str = "?") -> Entry:
        """Take the entry out of the trash; returns it."""
        self._from_trash(entry_id, who)
        return self.get(entry_id)

    def trash(self) -> list[tuple[Entry, str, str]]:
        """The trash, newest deletion first: (entry, deleted_at, deleted_by)."""
        with self._connect() as db:
            rows = db.execute(f"SELECT {self._COLUMNS}, deleted_at, deleted_by FROM recordings "
                              "WHERE deleted_at IS NOT NULL ORDER BY deleted_at DESC").fetchall()
        return [(self._entry(r[:8]), r[8], r[9] or "?") for r in rows]

    # -- reading ----------------------------------------------------------------------------
    def _entry(self, row: tuple) -> Entry:
        return Entry(id=row[0], name=row[1], sha256=row[2], size=row[3],
                     options=json.loads(row[4]), summary=json.loads(row[5]),
                     metadata=json.loads(row[6]), created_at=row[7])

    _COLUMNS = "id, name, sha256, size, options, summary, metadata, created_at"

    def get(self, entry_id: int) -> Entry:
        with self._connect() as db:
            row = db.execute(f"SELECT {self._COLUMNS} FROM recordings WHERE id = ? AND "
                             "deleted_at IS NULL", (int(entry_id),)).fetchone()
        if row is None:
            raise KeyError(f"no recording #{entry_id} in the library")
        return self._entry(row)

    def find(self, sha256: str) -> Entry | None:
        """The live entry holding the bytes of this SHA-256, or None."""
        with self._connect() as db:
            row = db.execute(f"SELECT {self._COLUMNS} FROM recordings WHERE sha256 = ? AND "
                             "deleted_at IS NULL", (sha256,)).fetchone()
        return None if row is None else self._entry(row)

    def _find_any(self, sha256: str) -> int | None:
        with self._connect() as db:
            row = db.execute("SELECT id FROM recordings WHERE sha256 = ?", (sha256,)).fetchone()
        return None if row is None else int(row[0])

    def list(self, text: str | None = None, case: str | None = None) -> list[Entry]:
        """Entries, newest first; ``text`` filters on name and metadata, ``case`` on the
        Table 3 case."""
        with self._connect() as db:
            rows = db.execute(f"SELECT {self._COLUMNS} FROM recordings WHERE deleted_at IS "
                              "NULL ORDER BY id DESC").fetchall()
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
            row = db.execute("SELECT original FROM recordings WHERE id = ? AND deleted_at IS "
                             "NULL", (int(entry_id),)).fetchone()
        if row is None:
            raise KeyError(f"no recording #{entry_id} in the library")
        return bytes(row[0])

    def open(self, entry_id: int) -> Recording:
        """The recording parsed with its stored import options."""
        entry = self.get(entry_id)
        return read_with_options(self.original(entry_id), check_options(entry.options),
                                 name=entry.name)

    def check(self) -> str:
        """SQLite's integrity check ('ok' when the file is sound)."""
        with self._connect() as db:
            return db.execute("PRAGMA integrity_check").fetchone()[0]

"""The shared recordings library in the dashboard: save, list, filter, open, export, delete
(to a trash, after asking), restore.

Every session sees the same library (one SQLite file under the data directory); a session's
own uploads stay private until it saves them. Exports are named by the entry's number, never
by a name a user chose. Saving and opening run off the event loop (:func:`off_loop`); every
save, delete and restore is logged with the logged-in user's name (the store's history).
"""

from __future__ import annotations

import io
import logging
import sqlite3
from typing import Any

import panel as pn

from app.session.jobs import off_loop, served_document
from app.views.layout import DANGER_BUTTON_CSS
from app.views.text import md_text
from app.views.uploads import Uploads
from fullcar.export import csv_safe, csv_writer
from fullcar.recordings.entry_fields import METADATA_FIELDS
from fullcar.recordings.recording import RecordingError
from fullcar.recordings.store import TRASH_DAYS, RecordingStore

_log = logging.getLogger("fullcar.library")


def session_user() -> str:
    """Who is acting: the logged-in user of the current session (from its request's
    ``user`` cookie, read on the server: the session's token no longer carries it), else
    "anonymous"."""
    doc = pn.state.curdoc
    context = getattr(doc, "session_context", None) if doc is not None else None
    request = getattr(context, "request", None)
    raw = getattr(request, "_request", None)   # Bokeh keeps the handshake's own request
    cookie = raw.cookies.get("user") if raw is not None and hasattr(raw, "cookies") else None
    if cookie is not None and pn.config.cookie_secret:
        from tornado.web import decode_signed_value

        name = decode_signed_value(pn.config.cookie_secret, "user", cookie.value)
        if name:
            return name.decode("utf-8", "replace")
    return "anonymous"


class LibraryView(pn.viewable.Viewer):
    """Widgets over a :class:`fullcar.recordings.store.RecordingStore`: the "Recordings
    library" card. It holds the session's uploads (what it saves from and opens into), not
    the session: nothing else of it is read or set here."""

    def __init__(self, uploads: Uploads, store: RecordingStore | None = None,
                 **params: Any) -> None:
        super().__init__(**params)
        self.uploads = uploads
        self.unavailable: str | None = None
        try:
            self.store: RecordingStore | None = store or RecordingStore()
        except (OSError, sqlite3.Error) as exc:
            # The simulations never depend on the library: the dashboard goes on without it.
            self.store = None
            self.unavailable = (f"The recordings library is unavailable ({exc}); simulating "
                                "and uploading work without it.")
        self.date = pn.widgets.TextInput(label="Date", placeholder="2026-12-01")
        self.vehicle = pn.widgets.TextInput(label="Vehicle", placeholder="2003 VW Polo")
        self.pressures = {c: pn.widgets.FloatInput(label=f"{c} (bar)", value=None, width=70)
                          for c in ("FL", "FR", "RL", "RR")}
        self.speed = pn.widgets.FloatInput(label="Speed (km/h)", value=None)
        self.bump = pn.widgets.TextInput(label="Bump", placeholder="campus bump, 0.45 × 0.05 m")
        self.case = pn.widgets.Select(label="Table 3 case", options=["", "A", "B", "C", "D"])
        self.notes = pn.widgets.TextAreaInput(label="Notes", height=60)
        self.save = pn.widgets.Button(label="Save the recording to the library", color="primary",
                                      css_classes=["library-save"])
        self.save.on_click(lambda _e: self.save_active())
        self.filter = pn.widgets.TextInput(label="Filter", placeholder="name, vehicle, notes…")
        self.filter_case = pn.widgets.Select(label="Case", options=["", "A", "B", "C", "D"])
        self.entries = pn.widgets.Select(label="Library", options={}, size=6,
                                         css_classes=["library-entries"])
        self.refresh_button = pn.widgets.Button(label="Refresh", width=80)
        self.open_button = pn.widgets.Button(label="Open", width=70, css_classes=["library-open"])
        self.delete_button = pn.widgets.Button(label="Delete", color="danger", width=70,
                                               css_classes=["library-delete"],
                                               stylesheets=[DANGER_BUTTON_CSS])
        self.confirm_delete = pn.widgets.Button(label="Yes, move it to the trash",
                                                color="danger", css_classes=["library-confirm"],
                                                stylesheets=[DANGER_BUTTON_CSS])
        self.cancel_delete = pn.widgets.Button(label="Cancel", width=80)
        self.confirm_row = pn.Row(self.confirm_delete, self.cancel_delete, visible=False)
        self._pending_delete: int | None = None
        self.trash = pn.widgets.Select(label=f"Trash (kept {TRASH_DAYS:g} days)", options={},
                                       css_classes=["library-trash"])
        self.restore_button = pn.widgets.Button(label="Restore", width=80,
                                                css_classes=["library-restore"])
        self.export = pn.widgets.FileDownload(callback=self._export_original,
                                              filename="recording.csv", label="Original",
                                              width=90)
        self.export_list = pn.widgets.FileDownload(callback=self._export_list,
                                                   filename="fullcar_library.csv",
                                                   label="List (CSV)", width=90)
        self.message = pn.pane.Alert("", alert_type="light", visible=False,
                                     css_classes=["library-message"])
        self.refresh_button.on_click(lambda _e: self.refresh())
        self.open_button.on_click(lambda _e: self.open_selected())
        self.delete_button.on_click(lambda _e: self.ask_delete())
        self.confirm_delete.on_click(lambda _e: self.delete_selected())
        self.cancel_delete.on_click(lambda _e: self._end_asking())
        self.restore_button.on_click(lambda _e: self.restore_selected())
        self.filter.param.watch(lambda _e: self.refresh(), "value")
        self.filter_case.param.watch(lambda _e: self.refresh(), "value")
        self.entries.param.watch(self._on_select, "value")
        self.refresh()
        if self.unavailable:
            self._say(md_text(self.unavailable), "danger")
        elif self.store is not None and self.store.notice:
            self._say(md_text(self.store.notice), "warning")

    def _say(self, text: str, kind: str = "success") -> None:
        self.message.param.update(object=text, alert_type=kind, visible=True)

    def metadata(self) -> dict:
        meta = {"date": self.date.value, "vehicle": self.vehicle.value, "bump": self.bump.value,
                "case": self.case.value, "notes": self.notes.value,
                "speed_kmh": self.speed.value,
                **{f"pressure_{c}": w.value for c, w in self.pressures.items()}}
        return {k: v for k, v in meta.items() if v not in (None, "") and k in METADATA_FIELDS}

    def show_metadata(self, meta: dict) -> None:
        """Fill the "Test metadata" form from an entry's stored ``metadata`` (every field:
        one the entry lacks is cleared, not left from the entry shown before), so saving
        the opened recording again keeps what was recorded about it."""
        def number(key: str) -> float | None:
            value = meta.get(key)
            try:
                return None if value in (None, "") else float(value)
            except (TypeError, ValueError):
                return None

        def text(key: str) -> str:
            value = meta.get(key)
            return "" if value is None else str(value)

        self.date.value = text("date")
        self.vehicle.value = text("vehicle")
        for c, w in self.pressures.items():
            w.value = number(f"pressure_{c}")
        self.speed.value = number("speed_kmh")
        self.bump.value = text("bump")
        case = text("case")
        self.case.value = case if case in self.case.options else ""
        self.notes.value = text("notes")

    def _open_store(self) -> RecordingStore | None:
        """The library, or None after saying why it is unavailable."""
        if self.store is None:
            self._say(md_text(self.unavailable), "danger")
        return self.store

    def save_active(self) -> None:
        """Store the active recording with the metadata (off the event loop)."""
        store = self._open_store()
        if store is None:
            return
        name, data = self.uploads.active_bytes()
        if data is None:
            self._say("Upload a recording (or load the example) first.", "warning")
            return
        try:
            options = self.uploads.read_options()
        except RecordingError as exc:
            self._say(md_text(exc), "danger")
            return
        meta, who = self.metadata(), session_user()
        self.save.disabled = True
        self._say(f"Saving {md_text(name or 'recording')}…", "light")

        def done(outcome) -> None:
            self.save.disabled = False
            try:
                entry, added, updated = outcome()
            except (RecordingError, ValueError) as exc:
                self._say(md_text(exc), "danger")
                return
            except Exception as exc:   # a bug (or the disk): not the recording's fault
                _log.exception("saving %r to the library failed", name)
                self._say(f"Not saved: an internal error ({md_text(type(exc).__name__)}); the "
                          "recording stays open in this session.", "danger")
                return
            self._say(f"Saved as #{entry.id}." if added else
                      f"Already in the library as #{entry.id} (same bytes); not stored twice"
                      + ("; its metadata updated from the form." if updated else "."))
            self.refresh()
            self.entries.value = entry.id

        def work() -> tuple:
            entry, added = store.add(name or "recording", data, options=options, metadata=meta,
                                     who=who)
            # The same bytes again (an opened entry saved after its form was edited): the
            # form's metadata replace the entry's, or the edit would be lost.
            changed = not added and meta and dict(entry.metadata) != meta
            if changed:
                entry = store.update_metadata(entry.id, **meta)
            return entry, added, bool(changed)

        off_loop(work, done, served_document())

    def refresh(self) -> None:
        if self.store is None:
            self.entries.options = {}
            return
        entries = self.store.list(text=self.filter.value or None,
                                  case=self.filter_case.value or None)
        self.entries.options = {e.label(): e.id for e in entries}
        self.trash.options = {f"{e.label()} · deleted {at[:16].replace('T', ' ')} by {who}": e.id
                              for e, at, who in self.store.trash()}

    def _on_select(self, event) -> None:
        if event.new is not None:
            self.export.filename = f"recording_{event.new}.csv"

    def open_selected(self) -> None:
        """Open the chosen entry into this session's recordings (read and imported off the
        event loop)."""
        store = self._open_store()
        if store is None:
            return
        entry_id = self.entries.value
        if entry_id is None:
            self._say("Choose a recording in the list.", "warning")
            return

        def opened(outcome) -> None:
            try:
                entry, data = outcome()
            except KeyError as exc:
                self._say(md_text(exc), "danger")
                self.refresh()
                return

            def shown(rec) -> None:
                if rec is not None:
                    self.show_metadata(entry.metadata)
                    self._say(f"Opened #{entry.id} {md_text(entry.name)}.")
            self.uploads.add(f"#{entry.id} {entry.name}", data, entry.options, on_done=shown)
        off_loop(lambda: (store.get(entry_id), store.original(entry_id)), opened,
                 served_document())

    def ask_delete(self) -> None:
        """Ask before deleting the chosen entry (the confirmation row shows)."""
        entry_id = self.entries.value
        if entry_id is None:
            self._say("Choose a recording in the list.", "warning")
            return
        self._pending_delete = entry_id
        self.confirm_delete.label = f"Yes, move #{entry_id} to the trash"
        self.confirm_row.visible = True
        self._say(f"Move #{entry_id} to the trash? Every session's library loses it; it can be "
                  f"restored for {TRASH_DAYS:g} days.", "warning")

    def _end_asking(self) -> None:
        self._pending_delete = None
        self.confirm_row.visible = False
        self.message.visible = False

    def delete_selected(self) -> None:
        """Move the entry asked about (:meth:`ask_delete`; the Delete button asks first) to
        the trash, or, called directly, the chosen one."""
        entry_id = self._pending_delete if self._pending_delete is not None \
            else self.entries.value
        self._pending_delete = None
        self.confirm_row.visible = False
        store = self._open_store() if entry_id is not None else None
        if entry_id is None or store is None:
            return
        try:
            store.delete(entry_id, who=session_user())
        except KeyError as exc:
            self._say(md_text(exc), "danger")
        else:
            self._say(f"Moved #{entry_id} to the trash (restorable for {TRASH_DAYS:g} days).")
        self.refresh()

    def restore_selected(self) -> None:
        """Take the entry chosen in the trash back into the library."""
        entry_id = self.trash.value
        store = self._open_store() if entry_id is not None else None
        if entry_id is None or store is None:
            self._say("Choose a recording in the trash.", "warning")
            return
        try:
            entry = store.restore(entry_id, who=session_user())
        except KeyError as exc:
            self._say(md_text(exc), "danger")
        else:
            self._say(f"Restored #{entry.id} {md_text(entry.name)}.")
        self.refresh()

    def _export_original(self) -> io.BytesIO:
        entry_id = self.entries.value
        if entry_id is None or self.store is None:
            return io.BytesIO(b"")
        return io.BytesIO(self.store.original(entry_id))

    def _export_list(self) -> io.StringIO:
        buf = io.StringIO()
        w = csv_writer(buf)
        w.writerow(["id", "name", "sha256", "size", "created_at", "fs", "duration_s",
                    *METADATA_FIELDS])
        for e in (self.store.list() if self.store is not None else []):
            w.writerow([csv_safe(x) for x in [e.id, e.name, e.sha256, e.size, e.created_at,
                                               e.summary.get("fs"), e.summary.get("duration_s"),
                                               *[e.metadata.get(k, "") for k in METADATA_FIELDS]]])
        buf.seek(0)
        return buf

    def __panel__(self) -> pn.Card:
        return pn.Card(*self.contents(), title="Recordings library", collapsed=True,
                       sizing_mode="stretch_width")

    def contents(self) -> list:
        """The library card's objects: metadata, save, filter, entries, actions. The entries
        are read from the store now, when the card is first opened: other sessions may have
        saved recordings since this view was made (a Dashboard built ahead, app/server/spare.py)."""
        self.refresh()
        return [
            pn.pane.Markdown("**Test metadata** for the active recording:"),
            self.date, self.vehicle, pn.Row(*self.pressures.values()), self.speed, self.bump,
            self.case, self.notes, self.save,
            pn.layout.Divider(),
            self.filter, self.filter_case, self.entries,
            pn.Row(self.open_button, self.delete_button, self.refresh_button),
            self.confirm_row,
            pn.Row(self.export, self.export_list), self.message,
            pn.layout.Divider(), self.trash, self.restore_button]

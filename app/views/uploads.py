"""Measured recordings in a session: upload, import options, the session's list.

Uploaded bytes stay in the session (nothing is written to disk; a file's name is only ever a
label). Each file is imported with :func:`fullcar.read_recording`; its guesses pre-fill the
import options, its warnings are shown, and "Re-import" reads the same bytes again with the
options as set. A broken file shows the importer's message and changes nothing else.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import panel as pn
import param

from app.session.config import MemoryBudget, upload_limit_bytes, upload_memory
from app.session.jobs import off_loop, served_document
from app.session.upload_memory import import_estimate, read_upload, too_dense
from app.views.layout import lazy_card
from app.views.text import md_lines, md_text
from fullcar.recordings.importer.vertical import PROJECTION_PREFIX
from fullcar.recordings.recording import (
    SEED_SENSITIVITY_MV_PER_MS2,
    ReadOptions,
    Recording,
    RecordingError,
)

_log = logging.getLogger("fullcar.uploads")

EXAMPLE = Path(__file__).resolve().parents[2] / "static" / "example_drive.csv"
MAX_FILES = 8
ACCEPTED_FILETYPES = [".csv", ".txt", ".tsv", ".dat", ".xlsx", ".zip", "text/*",
                      "application/zip", "application/x-zip-compressed",
                      "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet"]
"""What the drop zone takes: text exports, Excel workbooks (phyphox's default export) and zip
archives of CSVs (Sensor Logger, phyphox); the importer tells them apart by their first bytes
(fullcar/recordings/importer/archive.py)."""
_DELIMS = {"auto": None, "comma": ",", "semicolon": ";", "tab": "\t", "whitespace": " "}
_UNITS = ["auto", "m/s²", "g", "mg", "mV", "V"]


UPLOAD_CHUNK_BYTES = 1024 * 1024   # the browser sends files in slices of this size

def _recording_bytes(rec: Recording) -> int:
    """Memory (bytes) a recording's arrays hold."""
    arrays = [rec.t, *getattr(rec, "channels", {}).values()]
    return int(sum(getattr(a, "nbytes", 0) for a in arrays))


class BoundedFileDropper(pn.widgets.FileDropper):
    """Panel's FileDropper with the size and count limits enforced by the server as the
    chunks stream in.

    The browser's ``max_file_size`` can be lifted from the page, and Panel keeps every chunk
    until the last one arrives; here a file is refused as soon as its chunks announce or
    bring more than ``limit_bytes`` (or more than ``limit_files`` files arrive at once): what it
    sent is dropped, the rest of its chunks are ignored, and ``on_refused(name, reason)``
    says why. Peak memory per session stays near ``limit_files · limit_bytes``."""

    def __init__(self, limit_bytes: int, limit_files: int, on_refused,
                 budget: MemoryBudget | None = None, **params) -> None:
        super().__init__(chunk_size=UPLOAD_CHUNK_BYTES, **params)
        self._max_bytes = limit_bytes
        self._max_files = limit_files
        self._on_refused = on_refused
        self._budget = budget or upload_memory()
        self._received: dict[str, int] = {}
        self._refused: set[str] = set()

    def _let_go(self, name: str) -> None:
        """The server-wide budget's share of ``name``'s chunks given back."""
        self._budget.release(self._received.pop(name, 0))

    def _refuse(self, name: str, reason: str) -> None:
        self._file_buffer.pop(name, None)
        self._let_go(name)
        self._refused.add(name)
        self._on_refused(name, reason)

    def release_all(self) -> None:
        """Give back every chunk held (the session ends)."""
        for name in list(self._received):
            self._let_go(name)
        self._file_buffer.clear()

    def _process_event(self, event) -> None:
        data = event.data
        if event.event_name != "upload_event":
            return super()._process_event(event)
        name, chunk = str(data.get("name", "")), int(data.get("chunk", 0))
        size = len(data.get("data") or b"")
        if chunk == 1:   # a new upload under this name starts afresh
            self._refused.discard(name)
            self._let_go(name)
            self._received[name] = 0
            announced = (int(data.get("total_chunks", 1)) - 1) * self.chunk_size
            if announced > self._max_bytes:
                return self._refuse(name, f"{announced / 1e6:.1f} MB or more announced")
            if len(self._received) > self._max_files:
                return self._refuse(name, f"more than {self._max_files} files at once")
        if name in self._refused or name not in self._received:
            return None   # the rest of a refused file, or a chunk without its start
        if self._received[name] + size > self._max_bytes:
            return self._refuse(name, f"{(self._received[name] + size) / 1e6:.1f} MB received")
        if not self._budget.reserve(size):
            return self._refuse(name, f"the server's memory for uploads is full "
                                f"({self._budget.held_bytes / 1e6:.0f} of "
                                f"{self._budget.limit_bytes / 1e6:.0f} MB held by all sessions); "
                                "try again in a while")
        self._received[name] += size
        if chunk >= int(data.get("total_chunks", 1)):
            self._let_go(name)   # whole: Uploads.add holds it from here
        return super()._process_event(event)


class Uploads(param.Parameterized):
    """The session's recordings and the active one's import options."""

    active: param.Selector[str | None] = param.Selector(
        objects=[], label="Recording", doc="The recording shown.")
    recording = param.Parameter(default=None, doc="The active fullcar.Recording.")
    message = param.String(default="", doc="The last import's result, in words.")
    message_kind = param.String(default="light")
    revision = param.Integer(default=0, doc="Bumped whenever the active recording changes.")

    def __init__(self, max_bytes: int | None = None, **params) -> None:
        super().__init__(**params)
        self.config_error: str | None = None
        try:
            self.max_bytes = max_bytes if max_bytes is not None else upload_limit_bytes()
        except ValueError as exc:   # a misconfigured server: say so, refuse uploads, go on
            self.config_error = f"Uploads are off on this server: {exc}."
            self.max_bytes = 0
        self._raw: dict[str, bytes] = {}
        self._recordings: dict[str, Recording] = {}
        self._held: dict[str, int] = {}   # bytes each kept recording counts in the budget
        self._importing: set[str] = set()
        mb = max(1, self.max_bytes // (1024 * 1024))
        self.dropper = BoundedFileDropper(
            self.max_bytes, MAX_FILES, self._on_refused, budget=upload_memory(), multiple=True,
            max_file_size=f"{mb}MB", max_total_file_size=f"{mb * 2}MB",
            max_files=MAX_FILES, accepted_filetypes=ACCEPTED_FILETYPES,
            label="Drop CSV, XLSX or ZIP recordings here", sizing_mode="stretch_width",
            height=110,
            previews=[],   # text files: no image or PDF preview plugins to start
            css_classes=["recording-dropper"])
        self.dropper.param.watch(self._on_drop, "value")
        self.example_button = pn.widgets.Button(label="Load the example recording",
                                                color="default",
                                                sizing_mode="stretch_width")
        self.example_button.on_click(self._on_example)
        self.time_column = pn.widgets.Select(label="Time column", options=["auto"])
        self.acc_column = pn.widgets.Select(label="Vertical acceleration column",
                                            options=["auto"])
        self.unit = pn.widgets.Select(label="Unit", options=_UNITS, value="auto")
        self.fs = pn.widgets.FloatInput(label="Rate (Hz, 0 = from the file)", value=0.0,
                                        start=0.0, end=1e6)
        self.sensitivity = pn.widgets.FloatInput(label="Sensitivity (mV per m/s²)",
                                                 value=SEED_SENSITIVITY_MV_PER_MS2,
                                                 start=1e-6)
        self.delimiter = pn.widgets.Select(label="Separator", options=list(_DELIMS))
        self.decimal = pn.widgets.Select(label="Decimal mark", options=["auto", ".", ","])
        self.offset_s = pn.widgets.FloatInput(label="Manual time offset (s)", value=0.0, step=0.05)
        self.vertical = pn.widgets.Select(
            label="Vertical", value="auto",
            options={"auto (x, y, z projected on gravity where the file has them)": "auto",
                     "one axis (the column above)": "axis",
                     "x, y, z projected on gravity (a tilted mount)": "gravity"})
        self.align = pn.widgets.Checkbox(label="Align by cross-correlation", value=True)
        self.reimport = pn.widgets.Button(label="Re-import with these options",
                                          color="primary")
        self.reimport.on_click(lambda _event: self.reimport_active())

    def active_bytes(self) -> tuple[str | None, bytes | None]:
        """The active recording's name and its bytes exactly as uploaded."""
        if self.active is None:
            return None, None
        return self.active, self._raw.get(self.active)

    def original(self, name: str) -> bytes | None:
        """Recording ``name``'s bytes exactly as uploaded (None: no such upload)."""
        return self._raw.get(name)

    def recordings(self) -> dict[str, Recording]:
        """The session's imported recordings, name → Recording (a copy of the mapping)."""
        return dict(self._recordings)

    def clear(self) -> None:
        """Free the session's bytes and recordings (called when the session ends)."""
        for name in list(self._held):
            self._forget(name)
        self.dropper.release_all()
        self._raw.clear()
        self._recordings.clear()
        self.recording = None

    # -- importing ------------------------------------------------------------------------
    def _on_drop(self, event) -> None:
        for name, content in (event.new or {}).items():
            if name in self._raw or name in self._importing:
                continue
            data = content.encode("utf-8") if isinstance(content, str) else bytes(content)
            self.add(name, data)
        # A refused file leaves the widget's value too: its bytes are not kept in memory.
        kept = {k: v for k, v in (event.new or {}).items()
                if k in self._raw or k in self._importing}
        if len(kept) != len(event.new or {}):
            self.dropper.value = kept

    def _on_refused(self, name: str, reason: str) -> None:
        self._say(f"{md_text(name)}: refused while uploading ({md_text(reason)}); the upload "
                  f"limit is {self.max_bytes / 1e6:.0f} MB per file, {MAX_FILES} files.",
                  "danger")

    def add(self, name: str, data: bytes,
            options: ReadOptions | Mapping[str, Any] | None = None,
            on_done: Callable[[Recording | None], None] | None = None) -> Recording | None:
        """Import ``data`` under ``name`` with ``options`` (a library entry's, or none:
        every guess the importer's); on failure say why and keep everything else.

        Served, the import runs in a worker thread (other sessions and this one's page keep
        answering) within the server's upload memory budget, and ``on_done(recording or
        None)`` follows on the session's loop; None is returned then. Without a server it
        runs now and its recording (or None) is returned."""
        refusal = self._refusal(name, data)
        if refusal is None:
            try:
                opts = options if isinstance(options, ReadOptions) else \
                    ReadOptions.from_mapping(options)
                opts = replace(opts, max_bytes=self.max_bytes)
            except RecordingError as exc:
                refusal = md_text(exc)
        if refusal is not None:
            self._say(refusal, "danger")
            if on_done is not None:
                on_done(None)
            return None
        done: list[Recording | None] = []

        def keep(rec: Recording | None) -> None:
            if rec is not None:
                self._keep(name, data, rec)
                self._prefill(rec)
                self.active = name
                self.recording = rec
                self.revision += 1
                self._say_ok(rec)
            done.append(rec)
            if on_done is not None:
                on_done(rec)
        self._import(name, data, opts, keep)
        return done[0] if done else None

    def _refusal(self, name: str, data: bytes) -> str | None:
        """Why ``data`` cannot be imported here now (markdown), or None."""
        if self.config_error:
            return md_text(self.config_error)
        if len(data) > self.max_bytes:
            return (f"{md_text(name)}: {len(data) / 1e6:.1f} MB is over the upload limit of "
                    f"{self.max_bytes / 1e6:.0f} MB.")
        if name in self._importing:
            return f"{md_text(name)} is being imported already."
        if len(self._raw) + len(self._importing) >= MAX_FILES and name not in self._raw:
            return (f"{md_text(name)}: at most {MAX_FILES} recordings per session; remove one "
                    "first.")
        dense = too_dense(data)
        return None if dense is None else f"{md_text(name)}: refused ({md_text(dense)})."

    def _import(self, name: str, data: bytes, opts: ReadOptions,
                then: Callable[[Recording | None], None]) -> None:
        """Read ``data`` with ``opts`` off the event loop within the upload budget, then
        ``then(recording or None)``, the failure said."""
        need = import_estimate(data)
        budget = upload_memory()
        if not budget.reserve(need):
            self._say(f"{md_text(name)}: not imported now: the server's memory for uploads is "
                      f"taken ({budget.held_bytes / 1e6:.0f} of {budget.limit_bytes / 1e6:.0f} "
                      f"MB, all sessions), and this import needs up to {need / 1e6:.0f} MB. Try "
                      "again in a while.", "danger")
            then(None)
            return
        self._importing.add(name)
        self._say(f"Importing {md_text(name)} ({len(data) / 1e6:.1f} MB)…", "light")

        def work() -> Recording:
            try:
                return read_upload(data, opts, name)
            finally:   # here, not in finish: a session that ends meanwhile never runs it
                budget.release(need)

        def finish(outcome: Callable[[], Recording]) -> None:
            self._importing.discard(name)
            try:
                rec: Recording | None = outcome()
            except RecordingError as exc:
                self._say(md_text(exc), "danger")
                rec = None
            except Exception as exc:   # an importer bug, not the file's fault: say which
                self._internal_error(name, exc)
                rec = None
            then(rec)
        off_loop(work, finish, served_document())

    def _keep(self, name: str, data: bytes, rec: Recording) -> None:
        """Hold ``rec`` and its bytes in this session, counted in the upload budget."""
        self._forget(name)
        held = len(data) + _recording_bytes(rec)
        upload_memory().reserve(held)   # held already: counted even over the budget
        self._held[name] = held
        self._raw[name] = data
        self._recordings[name] = rec
        self.param.active.objects = list(self._recordings)

    def _forget(self, name: str) -> None:
        upload_memory().release(self._held.pop(name, 0))

    def _on_example(self, _event: object) -> None:
        self.load_example()

    def load_example(self) -> Recording | None:
        if not EXAMPLE.is_file():
            self._say(f"The example recording is missing ({md_text(EXAMPLE.name)}).", "danger")
            return None
        return self.add(EXAMPLE.name, EXAMPLE.read_bytes())

    def options(self) -> dict[str, Any]:
        """The import options as set in the form, as read_recording keywords ("auto" left
        out); :meth:`read_options` validates them."""
        opts: dict[str, Any] = {}
        if self.time_column.value not in ("auto", None):
            opts["time_column"] = "none" if self.time_column.value == "(none)" \
                else self.time_column.value
        if self.vertical.value != "auto":
            opts["vertical"] = self.vertical.value
        projected = str(self.acc_column.value).startswith(PROJECTION_PREFIX)
        if self.vertical.value != "gravity" and not projected and \
                self.acc_column.value not in ("auto", None):
            opts["column"] = self.acc_column.value   # one axis, the user's
        if self.unit.value != "auto":
            opts["unit"] = self.unit.value
        if self.fs.value:
            opts["fs"] = float(self.fs.value)
        sensitivity = self.sensitivity.value   # None when the field is cleared
        if sensitivity is not None and (self.unit.value in ("mV", "V") or sensitivity !=
                                        SEED_SENSITIVITY_MV_PER_MS2):
            opts["sensitivity"] = float(sensitivity)
        if _DELIMS[self.delimiter.value] is not None:
            opts["delimiter"] = _DELIMS[self.delimiter.value]
        if self.decimal.value != "auto":
            opts["decimal"] = self.decimal.value
        return opts

    def read_options(self) -> ReadOptions:
        """The form's options as one validated :class:`fullcar.ReadOptions` (the object the
        library and the store take). Raises RecordingError naming a bad field."""
        return replace(ReadOptions.from_mapping(self.options()), max_bytes=self.max_bytes)

    def reimport_active(self) -> None:
        """Read the active recording's bytes again with the form's options (off the loop)."""
        name = self.active
        if name is None:
            self._say("Upload a recording first.", "warning")
            return
        if name in self._importing:
            self._say(f"{md_text(name)} is being imported already.", "warning")
            return
        try:
            opts = self.read_options()
        except RecordingError as exc:
            self._say(md_text(exc), "danger")
            return
        data = self._raw[name]

        def keep(rec: Recording | None) -> None:
            if rec is None or name not in self._raw:   # failed, or removed meanwhile
                return
            self._keep(name, data, rec)
            if self.active != name:   # another recording was chosen meanwhile: keep it shown
                return
            self.recording = rec
            self._prefill(rec)   # the options as they were used (a projection's name included)
            self.revision += 1
            self._say_ok(rec)
        self._import(name, data, opts, keep)

    @param.depends("active", watch=True)
    def _on_active(self) -> None:
        if self.active in self._recordings and self.recording is not self._recordings[self.active]:
            self.recording = self._recordings[self.active]
            self._prefill(self.recording)
            self.revision += 1
            self._say_ok(self.recording)

    def _prefill(self, rec: Recording) -> None:
        cols = list(rec.metadata.get("columns", []))
        self.time_column.options = ["auto", "(none)", *cols]
        self.time_column.value = rec.metadata.get("time_column") or "(none)"
        time_col = rec.metadata.get("time_column")
        choices = ["auto", *[c for c in cols if c != time_col]]
        if rec.acc_column not in choices:   # a projection on gravity is no file column
            choices.append(rec.acc_column)
        self.acc_column.options = choices
        self.acc_column.value = rec.acc_column
        if self.vertical.value != "auto":   # as used: auto stays auto
            self.vertical.value = "gravity" if rec.acc_column.startswith(PROJECTION_PREFIX) \
                else "axis"
        self.unit.value = {"m/s²": "m/s²", "g": "g", "mg": "mg", "mV": "mV", "V": "V"}.get(
            str(rec.metadata.get("acc_unit")), "auto")
        self.fs.value = round(rec.fs, 6)
        self.delimiter.value = rec.metadata.get("delimiter", "auto")
        self.decimal.value = rec.metadata.get("decimal", "auto")

    def _say_ok(self, rec: Recording) -> None:
        lines = [f"**{md_text(rec.name)}**: {rec.duration:.2f} s at {rec.fs:.4g} Hz, vertical "
                 f"acceleration from '{md_text(rec.acc_column)}'."]
        if rec.warnings:
            lines.append(md_lines(rec.warnings))
        self._say("\n".join(lines), "warning" if rec.warnings else "success")

    def _internal_error(self, name: str, exc: Exception) -> None:
        _log.exception("importing %r failed", name)
        self._say(f"{md_text(name)}: FullCar's importer failed on this file with an internal "
                  f"error ({md_text(type(exc).__name__)}): a bug, not a problem of the file. "
                  "Please report it with the file; nothing else changed.", "danger")

    def _say(self, text: str, kind: str) -> None:
        self.message_kind = kind
        self.message = text

    def widgets(self) -> pn.Column:
        alert = pn.pane.Alert(md_text(self.config_error) if self.config_error else
                              "Drop a CSV or TXT recording, or load the example.",
                              alert_type="danger" if self.config_error else "light",
                              sizing_mode="stretch_width",
                              css_classes=["upload-message"])

        def show(*_events) -> None:
            alert.param.update(object=self.message or " ", alert_type=self.message_kind)

        self.param.watch(show, ["message", "message_kind"], onlychanged=False)
        options = lazy_card("Import options", lambda: [
            self.time_column, self.acc_column, self.unit, self.fs, self.sensitivity,
            self.delimiter, self.decimal, self.vertical, self.reimport])
        # Which recording, its offset and alignment mean something only once there is one:
        # they are made then, as the crossings' controls (app/views/events.py): a new
        # session's page has fewer models to build and lay out (bench/bench_live.py).
        chosen = pn.Column(sizing_mode="stretch_width", margin=0)

        def show_choice(*_events) -> None:
            if self.recording is not None and not chosen.objects:
                chosen.objects = [pn.widgets.Select.from_param(self.param.active),
                                  self.offset_s, self.align]
        self.param.watch(show_choice, ["recording"])
        show_choice()
        return pn.Column(self.dropper, self.example_button, chosen, options, alert,
                         sizing_mode="stretch_width")

"""The "Measured recordings" card: the session's uploads and the active recording's crossings.

What the card sets is written into the session (:mod:`app.session.session`): the active
recording, the crossing chosen, the manual offset, the alignment and the recording's noise
floor (measured once per recording, where its crossings were searched, not on every update).
"""

from __future__ import annotations

from typing import Any

import panel as pn
import param
from param.parameterized import batch_call_watchers
from param.parameters import NoNone

from app.session.session import Session
from app.views.checks import rate_words
from app.views.events import EventChooser
from app.views.text import md_text
from app.views.uploads import Uploads


class MeasuredView(pn.viewable.Viewer):
    """The uploads' widgets and the crossings' chooser in one card, which is filled by
    :meth:`fill` (on a served page once it has loaded: it is below the first screen, and the
    drop zone is the costliest widget to build in the browser)."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session the recordings are for.")

    def __init__(self, uploads: Uploads, **params: Any) -> None:
        super().__init__(**params)
        self.uploads = uploads
        self.events = EventChooser(self.session.settings)
        self.card = pn.Card(title="Measured recordings", sizing_mode="stretch_width")
        self._contents = [uploads.widgets(), *self.events.widgets()]
        uploads.param.watch(self._on_recording, ["revision"])
        self.events.select.param.watch(self._on_choice, "value")
        uploads.offset_s.param.watch(self._on_offset, "value")
        uploads.align.param.watch(self._on_align, "value")

    def _on_recording(self, *_events: object) -> None:
        rec = self.uploads.recording
        # One update for the new recording, its crossings and its noise floor together.
        with batch_call_watchers(self.session):
            r = self.session.result
            # The rate against the current setting's band, said once at import.
            self.events.note = "" if rec is None else rate_words(
                rec.fs, r.traces["current"] if r is not None else None,
                r.fs if r is not None else 1.0)
            # (searched, and its noise floor measured, once per recording, not per update)
            self.events.refresh(rec, md_text(rec.name) if rec is not None else "")
            self.session.param.update(recording=rec, event=self.events.chosen(),
                                      noise_rms=self.events.noise_rms,
                                      crossings=list(self.events.listed))

    def _on_choice(self, _event: object) -> None:
        # (a marked crossing joins the list before it is chosen)
        self.session.param.update(crossings=list(self.events.listed),
                                  event=self.events.chosen())

    def mark(self, t: float) -> None:
        """Choose the listed crossing within 1 s of ``t`` (s, a click on the drive's
        overview), else mark one there."""
        near = [ev for ev in self.events.listed if abs(ev.t - t) <= 1.0]
        if near:
            best = min(near, key=lambda ev: abs(ev.t - t))
            self.events.select.value = self.events.index_of(best)
        else:
            self.events.mark(t)

    def _on_offset(self, event: param.parameterized.Event) -> None:
        self.session.offset_s = float(event.new or 0.0)

    def _on_align(self, event: param.parameterized.Event) -> None:
        self.session.align = bool(event.new)

    def fill(self) -> None:
        """The card's contents, once (what ``Dashboard.fill`` defers on a served page)."""
        if not self.card.objects:
            self.card.objects = self._contents

    def __panel__(self) -> pn.Card:
        return self.card

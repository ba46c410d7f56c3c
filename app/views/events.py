"""The active recording's bump crossings (:func:`fullcar.find_events`): a table of them, a
choice that windows the comparison on one, and "Use this speed" for the scenario.

Formatting is pure functions (:func:`event_label`, :func:`events_markdown`) that tests call.
"""

from __future__ import annotations

import math

import numpy as np
import panel as pn
import param

import fullcar
from app.views.text import md_text
from app.views.verdicts import metric
from fullcar.errors import FullCarInputError
from fullcar.recordings.compare import quiet_noise_rms, search_for_rate
from fullcar.recordings.events import POST_S, PRE_S, EventSearch

WHOLE = -1
"""The choice that compares the whole recording."""
MAX_LISTED = 50
"""Events listed in the table and the choice (a long drive may have hundreds)."""


def event_label(k: int, ev: fullcar.Event) -> str:
    """'#2 31.01 s · 15.1 km/h · peak 5.6 m/s²' (speed '?' without a rear hit)."""
    speed = f"{ev.speed_kmh:.1f} km/h" if ev.speed_kmh is not None else "speed ?"
    return f"#{k + 1} {ev.t:.2f} s · {speed} · peak {ev.peak:.2f} m/s²"


def _noise_words(noise_rms: float | None) -> str:
    if noise_rms is None or not math.isfinite(noise_rms):
        return f"{metric('noise floor')} not measured"
    return f"{metric('noise floor')} {noise_rms:.3g} m/s²"


def events_markdown(found: EventSearch | None, name: str, noise_rms: float | None = None,
                    marked: int = 0) -> str:
    """The events as a Markdown table (``name`` already escaped as text), or a sentence.
    ``noise_rms``: the recording's noise floor (:func:`fullcar.recordings.compare.
    quiet_noise_rms`, the one the comparison and the estimate use); the search's own
    detection threshold is on its band-passed envelope, a different quantity, and named so.
    ``marked``: how many crossings the user marked on the overview besides."""
    if found is None:
        return ""
    detect = (f"detection threshold {found.threshold:.3g} m/s² on the "
              f"{found.band_hz[0]:g}–{found.band_hz[1]:.3g} Hz envelope")
    extra = f" {marked} marked on the overview." if marked else ""
    if not found.events:
        return (f"No bump crossings found in {name} (none stands above the {detect}; "
                f"{_noise_words(noise_rms)}). Click the drive's overview to mark one."
                + extra)
    rows = ["| # | time (s) | speed (km/h) | peak (m/s²) | confidence |",
            "|---|---|---|---|---|"]
    for k, ev in enumerate(found.events[:MAX_LISTED]):
        speed = f"{ev.speed_kmh:.1f}" if ev.speed_kmh is not None else "no rear hit"
        rows.append(f"| {k + 1} | {ev.t:.2f} | {speed} | {ev.peak:.2f} | {ev.confidence:.2f} |")
    more = len(found.events) - MAX_LISTED
    tail = f"\n\n{more} more not listed." if more > 0 else ""
    return (f"{len(found.events)} crossing{'s' if len(found.events) > 1 else ''} in {name} "
            f"({_noise_words(noise_rms)}; {detect}):\n\n" + "\n".join(rows) + tail + extra)


class EventChooser:
    """The events of the active recording — the search's, then any the user marked on the
    drive's overview — and the one chosen for the comparison."""

    def __init__(self, settings: param.Parameterized) -> None:
        self.found: EventSearch | None = None
        self.listed: list[fullcar.Event] = []
        """The crossings offered, in the choice's order: the search's (at most
        :data:`MAX_LISTED`), then the marked ones."""
        self.noise_rms: float | None = None
        """The recording's noise floor (m/s², :func:`quiet_noise_rms`), None unmeasured."""
        self.note = ""
        """Words on the recording's rate against the analysis band (set by the card)."""
        self._for: fullcar.Recording | None = None
        self._name = ""
        self._error = ""
        self.select = pn.widgets.Select(label="Compare", options={"the whole recording": WHOLE},
                                        value=WHOLE, css_classes=["event-choice"])
        self.use_speed = pn.widgets.Button(label="Use this speed", disabled=True,
                                           css_classes=["use-event-speed"])
        self.table = pn.pane.Markdown("", sizing_mode="stretch_width",
                                      css_classes=["events-table"])
        self._settings = settings   # "Use this speed" sets its speed_kmh
        # Shown once there is a recording: a new session's page builds fewer models.
        self._box = pn.Column(sizing_mode="stretch_width", margin=0)
        self.use_speed.on_click(self._on_use_speed)
        self.select.param.watch(self._on_select, "value")

    def refresh(self, recording: fullcar.Recording | None, name: str) -> None:
        """Find the events of ``recording`` (``name``: its escaped name) and its noise floor
        when it changed (once per recording, not per update)."""
        if recording is self._for:
            return
        self._for, self._name = recording, name
        self.found, self.noise_rms, self._error = None, None, ""
        if recording is not None:
            try:
                self.found = search_for_rate(recording)
            except FullCarInputError as exc:   # e.g. a recording too short to search
                self._error = f"No crossings searched in {name}: {md_text(exc)}."
        if recording is not None and self.found is not None:
            noise = quiet_noise_rms(recording, fullcar.highpass(recording.acc, recording.fs),
                                    self.found.quiet)
            self.noise_rms = noise if math.isfinite(noise) else None
        self.listed = list(self.found.events[:MAX_LISTED]) if self.found is not None else []
        self._offer(WHOLE)
        if recording is not None and not self._box.objects:
            self._box.objects = [self.select, self.use_speed, self.table]

    def mark(self, t: float) -> None:
        """A crossing the search missed, marked at ``t`` (s, the front axle's arrival) on the
        overview: listed after the search's and chosen. Without a rear hit its speed is
        unknown, the comparison and the estimate use its window."""
        rec = self._for
        if rec is None:
            return
        lo, hi = max(0.0, t - PRE_S), min(rec.duration, t + POST_S)
        part = fullcar.highpass(rec.acc, rec.fs)[int(lo * rec.fs):int(hi * rec.fs) + 1]
        peak = float(np.max(np.abs(part))) if part.size else 0.0
        energy = float(np.sum(part ** 2) / rec.fs) if part.size else 0.0
        self.listed.append(fullcar.Event(t=float(t), t_rear=None, speed_kmh=None, peak=peak,
                                         energy=energy, confidence=0.0, window=(lo, hi)))
        self._offer(len(self.listed) - 1)

    def _offer(self, value: int) -> None:
        searched = len(self.found.events[:MAX_LISTED]) if self.found is not None else 0
        options = {"the whole recording": WHOLE}
        for k, ev in enumerate(self.listed):
            mark = " (marked)" if k >= searched else ""
            options[event_label(k, ev) + mark] = k
        self.select.param.update(options=options, value=value)
        self.redraw()

    def redraw(self) -> None:
        """The table's text: the rate's note, then the crossings (or why none)."""
        if self._for is None:
            self.table.object = ""
            return
        searched = len(self.found.events[:MAX_LISTED]) if self.found is not None else 0
        body = self._error or events_markdown(self.found, self._name, self.noise_rms,
                                              marked=len(self.listed) - searched)
        self.table.object = (self.note + "\n\n" if self.note else "") + body

    def index_of(self, ev: fullcar.Event | None) -> int | None:
        """``ev``'s place in :attr:`listed` (None: not listed)."""
        return next((k for k, e in enumerate(self.listed) if e is ev), None)

    def strongest(self) -> fullcar.Event | None:
        """The search's most confident crossing (what the estimate fits by default)."""
        events = self.found.events if self.found is not None else []
        return max(events, key=lambda e: e.confidence) if events else None

    def chosen(self) -> fullcar.Event | None:
        """The event the comparison is windowed on, None for the whole recording."""
        k = self.select.value
        if k is None or k == WHOLE or k >= len(self.listed):
            return None
        return self.listed[k]

    def _on_select(self, _event: object) -> None:
        ev = self.chosen()
        self.use_speed.disabled = ev is None or ev.speed_kmh is None

    def _on_use_speed(self, _event: object) -> None:
        ev = self.chosen()
        if ev is not None and ev.speed_kmh is not None:
            # The event's speed, within the slider's range, for the scenario.
            lo, hi = self._settings.param["speed_kmh"].bounds
            self._settings.param.update(speed_kmh=round(min(max(ev.speed_kmh, lo), hi), 1))

    def widgets(self) -> list[pn.viewable.Viewable]:
        """The crossing chooser, "Use this speed" and the crossings table, in a column that
        fills when the first recording arrives."""
        return [self._box]

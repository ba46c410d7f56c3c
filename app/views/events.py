"""The active recording's bump crossings (:func:`fullcar.find_events`): a table of them, a
choice that windows the comparison on one, and "Use this speed" for the scenario.

Formatting is pure functions (:func:`event_label`, :func:`events_markdown`) that tests call.
"""

from __future__ import annotations

import panel as pn
import param

import fullcar
from app.views.text import md_text
from fullcar.errors import FullCarInputError
from fullcar.recordings.events import EventSearch, search_events

WHOLE = -1
"""The choice that compares the whole recording."""
MAX_LISTED = 50
"""Events listed in the table and the choice (a long drive may have hundreds)."""


def event_label(k: int, ev: fullcar.Event) -> str:
    """'#2 31.01 s · 15.1 km/h · peak 5.6 m/s²' (speed '?' without a rear hit)."""
    speed = f"{ev.speed_kmh:.1f} km/h" if ev.speed_kmh is not None else "speed ?"
    return f"#{k + 1} {ev.t:.2f} s · {speed} · peak {ev.peak:.2f} m/s²"


def events_markdown(found: EventSearch | None, name: str) -> str:
    """The events as a Markdown table (``name`` already escaped as text), or a sentence."""
    if found is None:
        return ""
    if not found.events:
        return (f"No bump crossings found in {name} (none stands {found.threshold:.3g} m/s² "
                f"above a noise level of {found.noise_rms:.3g} m/s²).")
    rows = ["| # | time (s) | speed (km/h) | peak (m/s²) | confidence |",
            "|---|---|---|---|---|"]
    for k, ev in enumerate(found.events[:MAX_LISTED]):
        speed = f"{ev.speed_kmh:.1f}" if ev.speed_kmh is not None else "no rear hit"
        rows.append(f"| {k + 1} | {ev.t:.2f} | {speed} | {ev.peak:.2f} | {ev.confidence:.2f} |")
    more = len(found.events) - MAX_LISTED
    tail = f"\n\n{more} more not listed." if more > 0 else ""
    return (f"{len(found.events)} crossing{'s' if len(found.events) > 1 else ''} in {name} "
            f"(noise level {found.noise_rms:.3g} m/s²):\n\n" + "\n".join(rows) + tail)


class EventChooser:
    """The events of the active recording and the one chosen for the comparison."""

    def __init__(self, settings: param.Parameterized) -> None:
        self.found: EventSearch | None = None
        self._for: fullcar.Recording | None = None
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
        """Find the events of ``recording`` (``name``: its escaped name) when it changed."""
        if recording is self._for:
            return
        self._for = recording
        self.found, note = None, ""
        if recording is not None:
            try:
                self.found = search_events(recording)
            except FullCarInputError as exc:   # e.g. a rate too low for the event band
                note = f"No crossings searched in {name}: {md_text(exc)}."
        options = {"the whole recording": WHOLE}
        if self.found is not None:
            options.update({event_label(k, ev): k
                            for k, ev in enumerate(self.found.events[:MAX_LISTED])})
        self.select.param.update(options=options, value=WHOLE)
        self.table.object = note or events_markdown(self.found, name)
        if recording is not None and not self._box.objects:
            self._box.objects = [self.select, self.use_speed, self.table]

    def chosen(self) -> fullcar.Event | None:
        """The event the comparison is windowed on, None for the whole recording."""
        k = self.select.value
        if self.found is None or k is None or k == WHOLE or k >= len(self.found.events):
            return None
        return self.found.events[k]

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

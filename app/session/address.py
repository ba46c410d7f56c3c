"""The scenario in the page's URL: a copied link reproduces it, and the address follows the
setting once the views have caught up with it, not at every step of a drag."""

from __future__ import annotations

from bokeh.document import Document
from panel.io.location import Location

from app.session.settings import SCENARIO_PARAMS, Settings

REST_MS = 600
"""How long a setting rests before the address takes it (ms): longer than the pauses of a
hand dragging a slider, short enough that a link copied right after is current."""


class Address:
    """A copy of ``settings``' scenario parameters synced with the page's query string by
    Panel's ``location`` (both ways).

    Panel's Location adds a browser history entry for every change of the query string; synced
    with the settings themselves, a 2 s drag added one per update (the Back button then walked
    back through every value the slider passed). Here the copy takes the setting once it has
    rested for :data:`REST_MS` (:meth:`follow_soon`, called by the Dashboard when an update
    has caught up with the setting), and a link's values, read into the copy when the page is
    opened, become the setting at once."""

    def __init__(self, settings: Settings, location: Location) -> None:
        self.settings = settings
        self.copy = Settings(**self._values(settings))
        location.sync(self.copy, {k: k for k in SCENARIO_PARAMS})   # (reads the link now)
        self.copy.param.watch(
            lambda *events: settings.param.update(**{e.name: e.new for e in events}),
            list(SCENARIO_PARAMS))
        settings.param.update(**self._values(self.copy))
        self._moves = 0   # changes of the setting so far (a timer's own is stale if it grew)
        settings.param.watch(self._moved, list(SCENARIO_PARAMS))

    def _moved(self, *_events: object) -> None:
        self._moves += 1

    def follow_soon(self, doc: Document) -> None:
        """The address takes the current setting in :data:`REST_MS`, unless it moves again
        before then."""
        moves = self._moves
        doc.add_timeout_callback(lambda: self.follow() if self._moves == moves else None,
                                 REST_MS)

    def follow(self) -> None:
        """The address takes the current setting (one history entry, if it changed)."""
        self.copy.param.update(**self._values(self.settings))

    @staticmethod
    def _values(source: Settings) -> dict:
        return {k: getattr(source, k) for k in SCENARIO_PARAMS}

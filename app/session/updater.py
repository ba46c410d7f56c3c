"""A session's update, latest wins: a change of a setting, the car or the measured inputs →
:func:`app.session.compute.compute_or_error` of a snapshot → :attr:`Session.result` (the plots
follow it), then :attr:`Session.text_result` (the text panes follow that).

Without a server (tests, notebooks) the views follow at once. Served, the work runs in a
worker thread (:func:`app.session.jobs.off_loop`) and the latest setting wins: while one update
computes, further changes (a slider being dragged) only mark the views stale, and the next
update starts from the setting as it is then — no queue builds up, the event loop keeps
answering, and the released value is always the last one drawn.
"""

from __future__ import annotations

import time

from bokeh.document import Document
from panel.io import hold

from app.session.address import Address
from app.session.compute import Result, compute_or_error
from app.session.jobs import off_loop, served_document
from app.session.session import MEASURED_INPUTS, Session
from app.session.settings import SCENARIO_PARAMS

TEXT_REST_MS = 250
"""How long a served setting rests before the text panes follow it (ms; the plots follow every
update): their Markdown was ~15 of the server's ~23 ms per update during a drag (py-spy), and
the browser lays each changed pane out again before it sends the slider's next value."""


class Updater:
    """Keeps ``session``'s results current with its inputs (watched from construction)."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self.computing = False   # a served update is running (in a worker, then _finish)
        self.stale = False       # something changed since that update took its snapshot
        self.timing = ""         # the last update's, for the status line (show_text)
        self.address: Address | None = None   # the scenario in the page's URL, if synced
        session.settings.param.watch(self.changed, list(SCENARIO_PARAMS))
        car = session.vehicle_settings
        car.param.watch(self.changed, list(car.param)[1:])   # (every param but its name)
        session.param.watch(self.changed, list(MEASURED_INPUTS))

    def changed(self, *_events: object) -> None:
        """Something an update reads changed: update now, or (served) latest wins."""
        doc = served_document()
        if doc is None:
            self.update()
            return
        self.stale = True
        if not self.computing:
            self.start(doc)

    def start(self, doc: Document) -> None:
        """A served update from the setting as it is now (the worker computes, ``finish``
        shows)."""
        self.computing, self.stale = True, False
        try:
            snapshot = self.session.snapshot()
        except ValueError as exc:   # an implausible vehicle value
            self.computing = False
            self.session.fail(f"Not simulated: {exc}")
            return
        t0 = time.perf_counter()
        off_loop(lambda: compute_or_error(snapshot),
                 lambda outcome: self.finish(outcome(), t0, doc), doc)

    def finish(self, outcome: Result | str, t0: float, doc: Document) -> None:
        """A served update's outcome, on the event loop: the plots take it now; then the next
        update if the setting moved meanwhile, else the text once the setting rests."""
        try:
            self.apply(outcome, t0, text_now=False)
        finally:
            self.computing = False
            if self.stale:
                self.start(doc)
            else:   # caught up: the text, and the address, follow once it rests
                shown = self.session.result

                def rested() -> None:
                    if self.session.result is shown:
                        self.show_text()
                doc.add_timeout_callback(rested, TEXT_REST_MS)
                if self.address is not None:
                    self.address.follow_soon(doc)

    def update(self) -> None:
        """Recompute and push every view's data inside one hold(), now (on this thread)."""
        t0 = time.perf_counter()
        try:
            snapshot = self.session.snapshot()
        except ValueError as exc:
            self.session.fail(f"Not simulated: {exc}")
            return
        self.apply(compute_or_error(snapshot), t0)

    def apply(self, outcome: Result | str, t0: float, text_now: bool = True) -> None:
        """The plots take ``outcome`` (the views follow :attr:`Session.result` inside one
        hold); the text too unless ``text_now`` is false (``finish``)."""
        if isinstance(outcome, str):
            self.session.fail(outcome)
            return
        t1 = time.perf_counter()
        with hold():
            self.session.param.update(result=outcome, error="")
        self.session.last_compute_ms = (t1 - t0) * 1e3
        self.timing = (f"simulated and analysed in {self.session.last_compute_ms:.1f} ms, "
                       f"plots in {(time.perf_counter() - t1) * 1e3:.1f} ms")
        if text_now:
            self.show_text()

    def show_text(self) -> None:
        """The text panes and the status line take the latest result, in one message."""
        with hold():
            self.session.param.update(text_result=self.session.result, status=self.timing)

"""The one way a session runs heavy work — a dashboard update, the sweeps, an estimate, the
detectability curve, the seed explorer — so that other sessions keep answering.

Served (a Bokeh server session is current), the work runs in a worker thread off the event
loop and what it gives is taken back on the session's event loop at its next tick, under its
document lock (a model changed from anywhere else would race the session). Without a server
(tests, notebooks) there is no loop to keep free: the work and what follows it run at once, on
the calling thread. :func:`served_document` decides which; :func:`off_loop` moves the work;
:func:`run_job` is what every view's button calls.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import TypeVar

import panel as pn
from bokeh.document import Document

from app.server.sessions import session_gone

T = TypeVar("T")


def served_document() -> Document | None:
    """The current session's Document when served, else None (no server: tests, notebooks)."""
    doc = pn.state.curdoc
    if doc is None or doc.session_context is None:
        return None
    return doc


def off_loop(work: Callable[[], T], then: Callable[[Callable[[], T]], None],
             doc: Document | None) -> None:
    """``then(outcome)`` with ``outcome()`` giving ``work()``'s result (or raising its
    exception): with ``doc`` (served), ``work`` in a worker thread and ``then`` on ``doc``'s
    event loop at its next tick; without, both now on this thread."""
    if doc is None:
        then(work)
        return
    served: Document = doc
    job = asyncio.get_running_loop().run_in_executor(None, work)

    def done(finished: asyncio.Future) -> None:   # (on the event loop)
        # A session that ended meanwhile gets nothing: its Document is destroyed, and a
        # callback added to it would stay there (with ``then`` and the result) for good if
        # that Document outlives its session (app/server/documents.py).
        if not session_gone(served):
            served.add_next_tick_callback(lambda: then(finished.result))

    job.add_done_callback(done)


def _idle(_busy: bool) -> None:
    pass


def run_job(work: Callable[[], T], show: Callable[[T], None], refuse: Callable[[str], None],
            busy: Callable[[bool], None] = _idle) -> None:
    """Run ``work()`` (:func:`off_loop`: threaded when served, at once without a server),
    then ``show(result)`` — or ``refuse(message)`` where it refused its input with a
    ValueError. ``busy(True)`` marks the view as computing until then (a button disabled,
    a progress bar). Build ``work`` from copies of the settings it needs, read now: the
    session may change them while it runs. Any other exception is raised again where
    ``show`` would have run, after ``busy(False)``."""
    busy(True)

    def finish(outcome: Callable[[], T]) -> None:
        try:
            try:
                result = outcome()
            except ValueError as exc:
                refuse(str(exc))
                return
            show(result)
        finally:
            busy(False)
    off_loop(work, finish, served_document())

"""Running code in a browser session from another thread, and once its browser has the page
(the server's start, app/main.py and app/server/spare.py). Imports nothing of the dashboard:
a start whose dashboard cannot be imported still sends its waiting pages to the page that
says so."""

from __future__ import annotations

import logging
from collections.abc import Callable

import panel as pn
from bokeh.document import Document
from panel.io.state import set_curdoc
from tornado.ioloop import IOLoop

_log = logging.getLogger("fullcar.dashboard")


def session_gone(doc: Document) -> bool:
    """Whether ``doc``'s session has ended (or it never had one)."""
    return doc.session_context is None or bool(getattr(doc.session_context, "destroyed",
                                                       False))


def in_session(doc: Document, callback: Callable[[], None], delay_ms: int = 0,
               loop: IOLoop | None = None) -> None:
    """Run ``callback`` on ``doc``'s event loop, with ``doc`` as Panel's current document (a
    session's models are changed there), at its next tick or after ``delay_ms``. From another
    thread, ``loop`` is the session's event loop: the document is touched on it only (Bokeh's
    documents are not for threads). Nothing if the session has ended."""
    def run() -> None:
        with set_curdoc(doc):
            callback()

    def schedule() -> None:
        if session_gone(doc):
            _log.info("a page that waited for the solver has gone before it was filled")
            return
        if delay_ms:
            doc.add_timeout_callback(run, delay_ms)
        else:
            doc.add_next_tick_callback(run)

    if loop is None:
        schedule()
    else:
        loop.add_callback(schedule)   # (Tornado's one call that may come from any thread)


def when_connected(callback: Callable[[], None]) -> None:
    """Run ``callback`` in the current session once its browser has the page (Panel's
    ``onload``: now, if it has). Not before: Panel (1.9) holds back a change made between the
    browser's pull of the document and its "document ready" as one the document's
    serialization will carry, and the browser has pulled it already — the change never
    arrives (seen: the dashboard's page, filled then, stayed the loading line)."""
    pn.state.onload(callback)

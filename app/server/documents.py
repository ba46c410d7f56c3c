"""Which Document a new session of this app starts in.

Bokeh's ``ApplicationContext.create_session_if_needed`` makes a new session's Document with the
module-level name ``Document()`` (bokeh/server/contexts.py) before it runs the app's code.
:func:`install` points that name at :func:`new_document` and wraps the method to say, for the
call, which application the Document is for: other apps served by the same process get a new
``Document()`` as before. The server's start hook installs it before Bokeh listens
(:mod:`app.server_lifecycle`), so no session of this app has a Document made otherwise.

Until the Dashboard is served (:func:`app.server.kernels.dashboard_served`, app/main.py's own
condition) a session waits for the solver or sees the compile's progress: its Document is a
plain one, remembered in :data:`plain`. From then on it is the page made ahead
(:func:`app.server.spare.hand_over`). Imports nothing of the dashboard: it is installed while
the dashboard's modules are still to be imported.
"""

from __future__ import annotations

import contextvars
import weakref

from bokeh.document import Document

from app.server import kernels

_creating: contextvars.ContextVar[object | None] = contextvars.ContextVar(
    "fullcar_creating_session_for", default=None)
"""The Bokeh ApplicationContext whose ``create_session_if_needed`` is running (in this task)."""
_ours: list[object] = []
"""The ApplicationContexts of this app (one per ``panel serve``)."""
plain: weakref.WeakSet[Document] = weakref.WeakSet()
"""Documents made plain for this app's sessions before the Dashboard was served (while they
live): such a session builds its own page if app/main.py finds the Dashboard served by then."""


def install(application_context: object) -> bool:
    """From now on the sessions of ``application_context`` (this app's, from
    ``on_server_loaded``) get their Document from :func:`new_document`; False (nothing done)
    for None (not a server's: a test's stand-in). If a later Bokeh no longer makes its
    Documents this way, nothing is handed over and every session builds its page itself
    (tests/app/test_spare.py fails to say so)."""
    from bokeh.server import contexts

    if application_context is None:
        return False
    if application_context not in _ours:
        _ours.append(application_context)
    if getattr(contexts.ApplicationContext, "_fullcar_wrapped", False):
        return True
    original = contexts.ApplicationContext.create_session_if_needed

    async def create_session_if_needed(self, *args, **kwargs):
        token = _creating.set(self)
        try:
            return await original(self, *args, **kwargs)
        finally:
            _creating.reset(token)

    contexts.ApplicationContext.create_session_if_needed = (   # type: ignore[method-assign]
        create_session_if_needed)
    contexts.ApplicationContext._fullcar_wrapped = True   # type: ignore[attr-defined]
    contexts.Document = new_document   # type: ignore[assignment,misc]
    return True


def new_document() -> Document:
    """A new session's Document: for this app, a plain one (remembered) until the Dashboard
    is served, then the page made ahead (:func:`app.server.spare.hand_over`); for other apps
    a new one."""
    if _creating.get() not in _ours:
        return Document()
    if not kernels.dashboard_served():
        doc = Document()
        plain.add(doc)
        doc.on_session_destroyed(lambda _context: drop_pending_callbacks(doc))
        return doc
    # (imported by the start before it served the Dashboard)
    from app.server import spare

    return spare.hand_over()


def drop_pending_callbacks(doc: Document) -> None:
    """At its session's end, a Document's timeout, periodic and next-tick callbacks still
    pending are dropped. Why: a Document made before the start froze its objects
    (app/server_lifecycle.py) is never collected, and Bokeh's and Panel's ends of a session
    leave these in place: each would keep what it refers to (a Dashboard, a result) for good.
    Bokeh's private set; where a later Bokeh has none, nothing is done."""
    pending = getattr(doc.callbacks, "_session_callbacks", None)
    if isinstance(pending, set):
        pending.clear()

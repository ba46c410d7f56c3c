"""The next session's Dashboard and page, built ahead, off the event loop, while the server idles.

A new session's page waits for its Dashboard (widgets, figures, the first computation) and for
the page's Bokeh models (about 220, ~1 ms each on the server): measured on this 2-core machine
(2026-12-18), the server answered a new session's page in 0.45 s against 0.12 s for a page of
one figure and one slider (bench/floor_app), and a browser with nothing cached cannot start
on the page's scripts before that answer. So both are built ahead: one :class:`Prepared` when
the server starts (:mod:`app.server_lifecycle`) and, each time a session takes it, the next in
a worker thread once that session's page has loaded in its browser (Panel's ``onload``: the
server's work for that page is done by then).

The page's models belong to the Bokeh Document they are made in (Panel binds its callbacks to
it), so the Document itself is made ahead and given to the next session:
:mod:`app.server.documents` (installed by the start hook) has Bokeh's ``ApplicationContext``
take its new session's Document from here (:func:`hand_over`), for this app only, once the
Dashboard is served (Bokeh makes it with ``Document()`` before it runs the app's code).
:func:`session_page` in ``app/main.py`` then finds the page already in its document. A
session that arrives while the next is still being built waits for it — never longer than
building its own; if building one failed, the session builds its own as before.
One spare at most.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field

import panel as pn
from bokeh.document import Document
from panel.io import hold
from panel.io.document import init_doc
from panel.io.state import set_curdoc
from tornado.ioloop import IOLoop

from app.dashboard import Dashboard
from app.server import documents
from app.server.sessions import in_session, session_gone, when_connected
from app.views.layout import TITLE, page_shell

_log = logging.getLogger("fullcar.dashboard")
_server_log = logging.getLogger("fullcar.server")   # (app/server/hardening.py writes it out)
_lock = threading.Lock()
_spare: Future[Prepared] | None = None
MADE_AHEAD = "a new session starts in a page made ahead"
"""Logged (``fullcar.server``, INFO) each time a session is given a Document made ahead."""
NEXT_MADE_AHEAD = "the next session's page is made ahead"
"""Logged (``fullcar.server``, INFO) each time a spare's page has been made."""


@dataclass
class Prepared:
    """A Dashboard and, where pages are made ahead, its page's models in their Document."""

    dashboard: Dashboard
    document: Document | None = None
    loaded: list[Callable[[], None]] = field(default_factory=list)
    """What the page wants run once it has loaded in the browser (its late part)."""


# -- the Dashboard (and its page) built ahead ---------------------------------------------------
_make_pages = False
"""Whether a spare comes with its page's Document (:func:`serve_documents_made_ahead`)."""


def take_prepared() -> Prepared:
    """The spare built ahead (waiting for it if it is being built), or a new Dashboard."""
    global _spare
    with _lock:
        future, _spare = _spare, None
    if future is not None:
        try:
            return future.result()
        except Exception:   # a bug: logged where it was built; this session builds its own
            pass
    return Prepared(Dashboard())


def take() -> Dashboard:
    """The Dashboard built ahead (waiting for it if it is being built), or a new one."""
    return take_prepared().dashboard


def build_next(wait: bool = False) -> None:
    """Start building the next session's Dashboard (and page) in a worker thread, unless one
    is built or being built; ``wait``: build it here (the server's start)."""
    global _spare
    with _lock:
        if _spare is not None:
            return
        future: Future[Prepared] = Future()
        _spare = future
    if wait:
        _fill(future)
    else:
        threading.Thread(target=_fill, args=(future,), daemon=True,
                         name="fullcar-spare-dashboard").start()


def make_page(dashboard: Dashboard, doc: Document,
              later: Callable[[Callable[[], None]], None]) -> None:
    """The dashboard's page — its sidebar and views in :func:`app.views.layout.page_shell` — as
    ``doc``'s root, its Bokeh models made; ``later(callback)`` is given what is to run once
    the page has loaded (:meth:`Dashboard.fill`)."""
    with set_curdoc(doc):
        page = page_shell()
        dashboard.fill(page, later=later)
        page.server_doc(doc, title=TITLE)


LATE_PART_MS = 1000
"""A page filled once the solver loaded (:func:`fill_waiting_page`) gets its late part (the
measured recordings' drop zone) this long after the rest, as a page made ahead gets it once
it has loaded: the browser builds the first screen first."""


def fill_waiting_page(doc: Document, page: pn.Row, attach: Callable[[Dashboard], None],
                      loop: IOLoop) -> None:
    """For a session that arrived while the server loaded the solver
    (:func:`app.views.layout.loading_page`), once its browser has the page: its Dashboard
    built on a thread of its own, then, on the session's event ``loop``, the page filled with
    it (its models made there, ~0.3 s) and ``attach(dashboard)`` run in the session. Called
    from the thread that released the waiting sessions, or from the event loop itself (a
    session that registered after the release).

    Why only once its browser has the page: a tab reloaded while the solver loaded leaves a
    session that Bokeh keeps for ~15–30 s and whose browser never connects; built at the
    release, each such Dashboard would come before the live tab's."""
    if session_gone(doc):   # (its browser left while the solver loaded: nothing to build)
        _server_log.info("a page that waited for the solver has gone before it was filled")
        return

    def build() -> None:   # (on its own thread)
        # Built on a Document of its own (the reason: _fill's), not the session's: this
        # thread must not touch a live session's Document (the Dashboard's first update holds
        # one).
        with set_curdoc(Document()):
            dashboard = Dashboard()

        def fill() -> None:
            # The page was made before the start froze its objects (app/server_lifecycle.py):
            # frozen, it stays alive after the session, and it would keep this Dashboard
            # alive with it (measured in a server: one Dashboard more per such session).
            # Registered first: a fill that fails part-way has set the page's objects.
            doc.on_session_destroyed(lambda _context: _let_go_of_dashboard(page))
            with hold(doc):
                dashboard.fill(page, later=lambda late: in_session(doc, late, LATE_PART_MS))
                attach(dashboard)
            _server_log.info(FILLED_AFTER_LOAD)

        in_session(doc, fill, loop=loop)

    def connected() -> None:
        threading.Thread(target=build, daemon=True, name="fullcar-waiting-dashboard").start()

    in_session(doc, lambda: when_connected(connected), loop=loop)


def _let_go_of_dashboard(page: pn.Row) -> None:
    """At its session's end, a waiting page's hold on its Dashboard (its views) is dropped."""
    try:
        page.objects = []
    except Exception:   # (the session is over: nothing to show, only the memory to free)
        _log.exception("emptying a page that waited for the solver failed")


FILLED_AFTER_LOAD = "a page that waited for the solver is filled"
"""Logged (``fullcar.server``, INFO) each time a page served while the solver loaded is filled."""


# A Dashboard built on a thread is built with its Document as Panel's current one: a widget
# being made reads it (its theme, from the session's arguments), and a thread without one of
# its own falls back to Bokeh's global document, which the event loop changes meanwhile.
# Seen in a test run: Panel's `curdoc and curdoc.session_context` read a document, then None
# (AttributeError: the next visitor's page was not made ahead).
def _fill(future: Future[Prepared]) -> None:
    try:
        doc = Document()
        with set_curdoc(doc):   # (why: above)
            prepared = Prepared(Dashboard())
        if _make_pages:
            prepared.document = doc
            make_page(prepared.dashboard, prepared.document, prepared.loaded.append)
            _server_log.info(NEXT_MADE_AHEAD)
        future.set_result(prepared)
    except Exception as exc:
        _log.exception("building a spare dashboard failed")
        future.set_exception(exc)


# -- handing the Document made ahead to the next session ---------------------------------------
_handed: dict[Document, Prepared] = {}
"""Documents made ahead and given to a session, until its ``app/main.py`` claims them."""


def serve_documents_made_ahead(application_context: object) -> None:
    """From now on, spares come with their page's Document, and the sessions of
    ``application_context`` (this app's, from ``on_server_loaded``) start in it
    (:func:`app.server.documents.install`, done already by the server's start hook)."""
    global _make_pages
    if documents.install(application_context):
        _make_pages = True


def hand_over() -> Document:
    """A new session's Document once the Dashboard is served
    (:func:`app.server.documents.new_document`): the spare's, with its page, else a new one;
    kept in ``_handed`` for the session's :func:`session_page`."""
    prepared = take_prepared()
    if prepared.document is None:   # its build failed, or it was built before pages were
        doc = Document()
    else:
        doc = prepared.document
        _server_log.info("%s (%d models)", MADE_AHEAD, len(doc.models))
    _handed[doc] = prepared
    return doc


def session_page(doc: Document | None) -> Prepared:
    """This session's Dashboard with its page in ``doc`` (the session's): the one made ahead
    where the session was given it (:func:`hand_over`), else one made now: its Dashboard the
    spare's where that has no page, else a new one. The page's late part is given to
    ``pn.state.onload``."""
    if doc is None:
        raise RuntimeError("app/main.py runs in a session: `panel serve app/`")
    prepared = _handed.pop(doc, None)
    if prepared is None and doc in documents.plain:
        # Made just before the Dashboard was served, and served by the time app/main.py ran:
        # not a Bokeh that makes Documents another way (_let_go), a page of its own.
        documents.plain.discard(doc)
        prepared = Prepared(Dashboard())
    elif prepared is None:
        prepared = take_prepared()
        if prepared.document is not None:
            prepared = _let_go(prepared)
    if prepared.document is doc:
        # What Panel's server_doc does only for a document in a session, done now it is one.
        init_doc(doc)
        for callback in prepared.loaded:
            pn.state.onload(callback)
    else:
        prepared.document, prepared.loaded = doc, []
        make_page(prepared.dashboard, doc, pn.state.onload)
    return prepared


def _let_go(prepared: Prepared) -> Prepared:
    """A page made ahead that no session was given: Bokeh made this session's Document some
    other way than :func:`serve_documents_made_ahead` expects. Spares are built without pages
    from now on (each session makes its page, as before), the page made ahead is cleaned up
    as Panel does at a session's end (its views out of Panel's registry), and a new
    Dashboard is returned (the one made ahead is bound to its page). At most this one page
    is let go so: no more are made."""
    global _make_pages
    from panel.io.document import _cleanup_doc

    _make_pages = False
    _log.warning("a session did not start in the page made ahead for it: Bokeh made its "
                 "Document another way; pages are no longer made ahead")
    if prepared.document is not None:   # what Panel does with a session's page at its end
        _cleanup_doc(prepared.document)
    return Prepared(Dashboard())

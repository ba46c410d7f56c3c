"""The Dashboard and its page built ahead for the next session (app/server/spare.py)."""

import threading

import pytest

from app.dashboard import Dashboard
from app.server import kernels, spare
from tests.app.loops import run_fresh


@pytest.fixture(autouse=True)
def no_spare():
    spare._spare = None
    yield
    spare._spare = None


def test_the_spare_is_handed_over_once_and_then_a_new_one_is_built():
    spare.build_next(wait=True)
    ahead = spare._spare.result().dashboard
    first = spare.take()
    assert first is ahead                          # the one built ahead
    second = spare.take()
    assert isinstance(second, Dashboard) and second is not first   # none left: its own


def test_a_session_arriving_during_the_build_waits_for_it(monkeypatch):
    release = threading.Event()
    built = []

    def slow_dashboard():
        release.wait(10)
        built.append(Dashboard.__new__(Dashboard))
        return built[-1]
    monkeypatch.setattr(spare, "Dashboard", slow_dashboard)
    spare.build_next()                             # in a worker thread, held at the event
    spare.build_next()                             # one at a time: this one does nothing
    threading.Timer(0.2, release.set).start()
    got = spare.take()
    assert built == [got]                          # waited for that one, built no other


def test_a_failed_build_leaves_the_session_to_build_its_own(monkeypatch):
    def broken():
        raise RuntimeError("a bug")
    monkeypatch.setattr(spare, "Dashboard", broken)
    spare.build_next(wait=True)
    monkeypatch.setattr(spare, "Dashboard", lambda: "its own")
    assert spare.take() == "its own"


def test_a_dashboard_built_on_a_thread_sees_its_own_document_not_bokehs_global(monkeypatch):
    # On a thread Panel's current document falls back to Bokeh's global one, which the event
    # loop swaps meanwhile (seen: a widget's theme read a document, then None, and the next
    # page was not made ahead). The spare is built with its own Document as the current one.
    import panel as pn
    from bokeh.document import Document
    from bokeh.io.doc import curdoc, set_curdoc

    seen = []

    def recording_dashboard():
        seen.append(pn.state.curdoc)
        return Dashboard.__new__(Dashboard)
    monkeypatch.setattr(spare, "Dashboard", recording_dashboard)
    monkeypatch.setattr(spare, "_make_pages", False)
    other = Document()
    previous = curdoc()
    set_curdoc(other)   # (what Bokeh's global holds while another session is served)
    try:
        thread = threading.Thread(target=spare.build_next, kwargs={"wait": True})
        thread.start()
        thread.join(30)
    finally:
        set_curdoc(previous)
    assert len(seen) == 1 and isinstance(seen[0], Document) and seen[0] is not other


# -- the page's Document made ahead and handed to the next session ----------------------------
@pytest.fixture
def documents_made_ahead(monkeypatch):
    """spare.serve_documents_made_ahead for one real Bokeh ApplicationContext of an app run
    the way app/main.py runs; Bokeh's module and the spare's globals restored after."""

    import panel as pn
    from bokeh.application import Application
    from bokeh.application.handlers import FunctionHandler
    from bokeh.server import contexts
    from panel.io.state import set_curdoc
    from tornado.httputil import HTTPHeaders, HTTPServerRequest, RequestStartLine
    from tornado.ioloop import IOLoop

    monkeypatch.setattr(contexts, "Document", contexts.Document)
    monkeypatch.setattr(contexts.ApplicationContext, "create_session_if_needed",
                        contexts.ApplicationContext.create_session_if_needed)
    monkeypatch.setattr(contexts.ApplicationContext, "_fullcar_wrapped", False, raising=False)
    monkeypatch.setattr(spare.documents, "_ours", [])
    monkeypatch.setattr(spare, "_handed", {})
    monkeypatch.setattr(spare, "_make_pages", False)
    # The server's state once the solver is loaded (pages are handed over only then): this
    # file run alone would otherwise see the state of a process that never started it.
    monkeypatch.setattr(kernels, "_progress", kernels.Progress(stage="ready"))
    monkeypatch.setattr(kernels, "_served", True)
    got: dict = {}

    def main_py(doc):   # what app/main.py does with its session's document
        with set_curdoc(doc):
            got[doc] = spare.session_page(doc)

    def context(url, app):
        return contexts.ApplicationContext(Application(FunctionHandler(app)), url=url)

    def new_session(ctx, session_id):
        async def create():
            ctx._loop = IOLoop.current()   # a session's callbacks need its server's loop
            request = HTTPServerRequest(
                start_line=RequestStartLine("GET", ctx.url, "HTTP/1.1"),
                headers=HTTPHeaders({"Host": "127.0.0.1"}))   # a page's request
            return await ctx.create_session_if_needed(session_id, request)
        return run_fresh(create()).document

    ours, other = context("/app", main_py), context("/other", lambda doc: None)
    spare.serve_documents_made_ahead(ours.server_context.application_context)
    yield ours, other, new_session, got, pn


def test_a_session_starts_in_the_document_made_ahead_with_its_page(documents_made_ahead):
    ours, _other, new_session, got, pn = documents_made_ahead
    spare.build_next(wait=True)
    ahead = spare._spare.result()
    assert ahead.document is not None and ahead.document.roots   # the page's models, made
    doc = new_session(ours, "s1")
    assert doc is ahead.document and got[doc] is ahead             # handed over, claimed
    # The late part (the recordings' drop zone) waits for the page's load in the browser.
    assert not ahead.dashboard.measured.card.objects
    waiting = [cb for cb, _threaded in pn.state._onload.get(doc, [])]
    assert waiting == ahead.loaded and waiting
    for cb in waiting:
        cb()
    assert ahead.dashboard.measured.card.objects


def test_another_apps_sessions_and_a_session_without_a_spare_make_their_own(
        documents_made_ahead):
    ours, other, new_session, got, _pn = documents_made_ahead
    spare.build_next(wait=True)
    ahead = spare._spare.result()
    doc = new_session(other, "o1")     # another app served by the same process
    assert doc is not ahead.document and not doc.roots
    assert spare._spare is not None and spare._spare.result() is ahead   # left for ours
    doc = new_session(ours, "s1")
    assert doc is ahead.document
    doc = new_session(ours, "s2")      # none built ahead: the session builds its page itself
    assert doc.roots and got[doc].document is doc and got[doc] is not ahead


def test_a_session_not_given_its_page_makes_its_own_and_pages_stop(documents_made_ahead):
    # Were a later Bokeh to make its Documents another way, the page made ahead would reach
    # no session: the session makes its own (with a new Dashboard: the one made ahead is
    # bound to its page), the page is let go, and spares come without pages from then on.
    from bokeh.document import Document
    from panel.io.state import set_curdoc, state
    _ours, _other, _new_session, _got, _pn = documents_made_ahead
    spare.build_next(wait=True)
    ahead = spare._spare.result()
    doc = Document()
    with set_curdoc(doc):
        mine = spare.session_page(doc)
    assert mine.document is doc and doc.roots and mine.dashboard is not ahead.dashboard
    assert not any(view_doc is ahead.document for _v, _r, view_doc, _c in state._views.values())
    spare.build_next(wait=True)
    assert spare._spare.result().document is None          # no more pages made ahead


def test_a_session_made_before_the_dashboard_is_served_takes_no_page_made_ahead(
        documents_made_ahead, monkeypatch):
    # Between the solver's load and the moment sessions are served the Dashboard (the
    # start's freeze runs then), app/main.py has a new session wait: its Document is a plain
    # one, nothing of it kept in _handed, the spare left for a later session. If the
    # Dashboard is served by the time app/main.py runs, the session makes its own page, and
    # pages made ahead go on (not let go as if Bokeh made Documents another way).
    from panel.io.state import set_curdoc
    spare.build_next(wait=True)
    ahead = spare._spare.result()
    monkeypatch.setattr(kernels, "_served", False)
    documents = spare.documents
    token = documents._creating.set(documents._ours[0])   # (what Bokeh's creation says)
    try:
        doc = documents.new_document()
    finally:
        documents._creating.reset(token)
    assert doc is not ahead.document and doc not in spare._handed
    assert spare._spare is not None and spare._spare.result() is ahead
    monkeypatch.setattr(kernels, "_served", True)
    with set_curdoc(doc):
        mine = spare.session_page(doc)
    assert mine.document is doc and doc.roots and mine.dashboard is not ahead.dashboard
    assert spare._make_pages and spare._spare.result() is ahead


def test_a_waiting_session_that_has_gone_gets_no_dashboard_built(monkeypatch):
    from bokeh.document import Document
    built = []
    monkeypatch.setattr(spare, "Dashboard", lambda: built.append(1))
    spare.fill_waiting_page(Document(), None, lambda _d: None, None)   # (no session: gone)
    assert built == []


def test_a_plain_documents_pending_callbacks_are_dropped_at_its_sessions_end(
        documents_made_ahead, monkeypatch):
    # A Document made before the Dashboard is served may be frozen with the start's objects:
    # what its pending timeout or next-tick callbacks hold would stay alive with it.
    documents = spare.documents
    monkeypatch.setattr(kernels, "_served", False)
    token = documents._creating.set(documents._ours[0])
    try:
        doc = documents.new_document()
    finally:
        documents._creating.reset(token)
    doc.callbacks._session_callbacks.add(object())   # (a timeout still pending)
    for callback in doc.session_destroyed_callbacks:   # (what Bokeh runs at the end)
        callback(None)
    assert doc.callbacks._session_callbacks == set()

"""A later start (issue 34, item 1): the server answers while the solver's kernels load from
numba's cache on a thread; a session that arrives meanwhile gets a page that says so, filled
with the dashboard once the solver is ready (app/main.py, app/server/spare.py)."""

from __future__ import annotations

import asyncio
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from app.server import kernels, spare
from app.views.layout import LOADING_TEXT
from tests.app.loops import run_fresh

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def loading(monkeypatch, start_threads_joined):
    """The server's state while the kernels load in the background (app/server/kernels.py)."""
    monkeypatch.setattr(kernels, "_progress", kernels.Progress(stage="loading"))
    monkeypatch.setattr(kernels, "_started", True)
    monkeypatch.setattr(kernels, "_served", False)
    monkeypatch.setattr(kernels, "_waiting", [])
    monkeypatch.setattr(spare, "_spare", None)
    monkeypatch.setattr(spare, "LATE_PART_MS", 50)
    return kernels


CONTEXTS: list = []
"""The test's ApplicationContexts, kept alive (a Document holds its session weakly)."""


def _app_main_session(session_id: str):
    """A coroutine that makes a session of app/main.py (in an ApplicationContext, as `panel
    serve app/` runs it) and returns its Document."""
    from bokeh.server import contexts
    from panel.io.application import build_single_handler_application
    from tornado.httputil import HTTPHeaders, HTTPServerRequest, RequestStartLine
    from tornado.ioloop import IOLoop

    ctx = contexts.ApplicationContext(
        build_single_handler_application(str(ROOT / "app" / "main.py")), url="/app")
    CONTEXTS.append(ctx)

    async def create():
        ctx._loop = IOLoop.current()
        request = HTTPServerRequest(start_line=RequestStartLine("GET", "/app", "HTTP/1.1"),
                                    headers=HTTPHeaders({"Host": "127.0.0.1"}))
        return (await ctx.create_session_if_needed(session_id, request)).document
    return create


def _browser_has_the_page(doc) -> None:
    """What Panel does when the browser says the page is ready (its "document ready" event,
    handled with the document's lock, as a session's callbacks are)."""
    from panel.io.state import state
    doc.add_next_tick_callback(lambda: state._schedule_on_load(doc, None))


def _texts(doc) -> str:
    return " ".join(str(getattr(m, "text", "")) for m in doc.models)


async def _until(condition, timeout_s: float = 20.0) -> None:
    """Run the event loop until ``condition()`` holds (the session's callbacks run on it)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        await asyncio.sleep(0.02)


def test_a_session_arriving_while_the_solver_loads_is_filled_when_it_is_ready(loading,
                                                                           monkeypatch):
    # Its Dashboard is built only once its browser has the page: a tab reloaded during the
    # load leaves a session whose browser never connects, and its Dashboard would be built
    # before the live tab's.
    from app.dashboard import Dashboard
    built = []

    def counted():
        built.append(1)
        return Dashboard()
    monkeypatch.setattr(spare, "Dashboard", counted)

    async def run():
        doc = await _app_main_session("s1")()
        # At once: the page, saying that the solver loads; no dashboard yet.
        assert LOADING_TEXT.split("**")[1] in _texts(doc)
        assert doc.get_model_by_name("trace_current") is None
        assert len(doc.models) < 20
        # The solver is ready (on the loading thread, as the server's hook runs it) before
        # the browser has the page: the page is filled once it has (Panel would hold the
        # change back as one the page's pull carries, and the browser has pulled it).
        kernels._progress.stage = "ready"
        thread = threading.Thread(target=kernels.release_waiting, name="fullcar-test-release")
        thread.start()
        thread.join()
        await asyncio.sleep(0.3)   # (the session's loop runs what the thread scheduled)
        assert doc.get_model_by_name("trace_current") is None and built == []
        _browser_has_the_page(doc)

        def drawn():
            trace = doc.get_model_by_name("trace_current")
            return trace is not None and len(trace.data["y"]) > 0
        await _until(drawn)
        assert LOADING_TEXT.split("**")[1] not in _texts(doc)   # the line has gone
        assert kernels.served() and built == [1]
        # The late part (the recordings' drop zone) follows the first screen.
        await _until(lambda: any(type(m).__name__ == "FileDropper" for m in doc.models))
    run_fresh(run())


def test_a_session_waiting_for_a_failed_load_is_sent_to_the_page_that_says_so(loading):
    async def run():
        doc = await _app_main_session("s2")()
        from panel.io.state import state
        location = state._locations[doc]
        _browser_has_the_page(doc)
        kernels._progress.stage = "failed"
        threading.Thread(target=kernels.release_waiting, name="fullcar-test-release").start()
        await _until(lambda: location.reload)
        assert doc.get_model_by_name("trace_current") is None
    run_fresh(run())


def test_a_waiting_page_is_sent_on_when_the_dashboard_cannot_even_be_imported(
        loading, monkeypatch):
    # A broken deploy: the load fails importing the dashboard's modules; the waiting page
    # must still reload into the page that says so, not stay on its loading line.
    import sys

    async def run():
        doc = await _app_main_session("s3")()
        from panel.io.state import state
        location = state._locations[doc]
        _browser_has_the_page(doc)
        monkeypatch.setitem(sys.modules, "app.server.spare", None)   # (its import fails)
        kernels._progress.stage = "failed"
        threading.Thread(target=kernels.release_waiting, name="fullcar-test-release").start()
        await _until(lambda: location.reload)
    run_fresh(run())


def test_the_first_start_page_reloads_only_once_the_browser_has_it(loading, monkeypatch):
    # On a fresh install the compile may end while a session's first-start page is being
    # made, or before its browser has it (seconds, right after a start): a reload sent then
    # never reaches the browser, which would stay on "Ready" (Panel holds the change back as
    # one the page's pull carries). Here app/main.py reads "compiling", and the solver is
    # ready by the time the page is drawn.
    from panel.io.state import state
    progress, reads = kernels._progress, []
    progress.stage = "compiling"

    def later_ready():
        reads.append(1)
        if len(reads) > 1:
            progress.stage = "ready"
        return progress
    monkeypatch.setattr(kernels, "progress", later_ready)

    async def run():
        doc = await _app_main_session("f1")()
        location = state._locations[doc]
        assert doc.title.endswith("compiling the solver") and progress.stage == "ready"
        assert not location.reload
        # The page's updates run once a second: none may reload before the browser has it.
        # (A window of time, not a condition: the assertion is that nothing happens in it.)
        await asyncio.sleep(1.5)
        assert not location.reload
        _browser_has_the_page(doc)
        await _until(lambda: location.reload)
    run_fresh(run())


def test_a_session_waiting_when_the_start_finds_no_cache_goes_to_the_compiles_page(loading):
    # The server's hook looks into numba's cache on its thread; a session that arrives
    # before it has found the kernels missing waits as for a load, and is then sent on (its
    # page reloads into the first-start page, which shows the compile's progress).
    from panel.io.state import state

    async def run():
        doc = await _app_main_session("c1")()
        location = state._locations[doc]
        assert LOADING_TEXT.split("**")[1] in _texts(doc)
        _browser_has_the_page(doc)
        thread = threading.Thread(target=kernels._begin_compile, name="fullcar-test-compile")
        thread.start()
        thread.join()
        await _until(lambda: location.reload)
        assert kernels.progress().stage == "compiling" and not kernels.served()
        # One that decided to wait just before is sent on at once, not kept for the compile.
        sent = []
        kernels.when_served(lambda: sent.append(1))
        assert sent == [1] and not kernels._waiting
    run_fresh(run())


def test_a_waiting_session_that_ended_before_the_load_is_left_alone(loading, caplog):
    # Bokeh empties a session's app/main.py globals when the session ends (a tab closed, or
    # never connected, during a load): its waiting callback must not need them (seen: a
    # NameError logged with its traceback at the release).
    async def run():
        doc = await _app_main_session("e1")()
        ctx = CONTEXTS[-1]
        await ctx._discard_session(ctx.get_session("e1"), lambda _session: True)
        kernels._progress.stage = "ready"
        thread = threading.Thread(target=kernels.release_waiting, name="fullcar-test-release")
        thread.start()
        thread.join()
        await asyncio.sleep(0.3)   # (what the release scheduled on the loop runs)
        assert doc.session_context is None   # (ended: nothing was filled)
    import logging
    # (the server's loggers may not propagate: app/server/hardening.py writes them out)
    loggers = [logging.getLogger(name) for name in ("fullcar.server", "fullcar.dashboard")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.addHandler(caplog.handler)
        logger.setLevel("INFO")
    try:
        run_fresh(run())
    finally:
        for logger, level in zip(loggers, levels):
            logger.removeHandler(caplog.handler)
            logger.setLevel(level)
    assert not [r for r in caplog.records if r.levelname == "ERROR"], caplog.text
    assert "has gone before it was filled" in caplog.text


def test_a_later_start_hook_returns_before_the_kernels_load():
    # Bokeh listens once the start hook returns: with compiled kernels (a later start), the
    # hook leaves numba, the kernels and the dashboard to a thread.
    probe = f"""
import sys, time
sys.path.insert(0, {str(ROOT)!r})
import fullcar
import app.server.kernels as kernels
kernels.compiled_on_disk = lambda: True
fullcar.warm_up = lambda: time.sleep(30) or 30.0
from app import server_lifecycle
t = time.perf_counter()
server_lifecycle.on_server_loaded(None)
print(round(time.perf_counter() - t, 2), kernels.progress().stage, kernels.loading(),
      "app.dashboard" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60)
    took, stage, loading, dashboard = out.stdout.split()
    assert float(took) < 10 and (stage, loading, dashboard) == ("loading", "True", "False")


def test_the_start_hook_gives_sessions_their_documents_before_bokeh_listens():
    # A session whose Document was made before the hook took over Bokeh's would be taken
    # for a Bokeh that makes Documents another way: pages made ahead would stop for good.
    probe = f"""
import sys, threading
sys.path.insert(0, {str(ROOT)!r})
import app.server.kernels as kernels
held = threading.Event()
kernels.compiled_on_disk = lambda: held.wait(30) or True
from bokeh.server import contexts
from app import server_lifecycle
from app.server import documents

class Server:
    application_context = object()

server_lifecycle.on_server_loaded(Server())
token = documents._creating.set(Server.application_context)
doc = contexts.Document()
print(contexts.Document is documents.new_document, doc in documents.plain,
      kernels.progress().stage, "app.dashboard" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.split() == ["True", "True", "loading", "False"]


def test_a_failure_after_the_load_says_what_failed_and_after_the_release_fails_nothing(
        loading, monkeypatch):
    import fullcar

    monkeypatch.setattr(fullcar, "warm_up", lambda: 0.0)

    def broken_dashboard():
        raise ImportError("no module named app.dashboard")
    kernels._load_in_background(broken_dashboard)
    p = kernels.progress()
    assert p.stage == "failed" and p.message.startswith("the dashboard could not start")
    # Once sessions are served the Dashboard, a failure is logged, not turned into "failed".
    monkeypatch.setattr(kernels, "_progress", kernels.Progress(stage="ready"))
    kernels._fail(RuntimeError("can't start new thread"))
    assert kernels.progress().stage == "ready" and kernels.served()


def test_the_start_says_its_lines_best_effort(monkeypatch):
    import io
    closed = io.StringIO()
    closed.close()
    monkeypatch.setattr(sys, "stdout", closed)
    kernels.say("fullcar: solver kernels ready in 0.4 s")   # (a pipe gone: no error)


WHEN_READY_PROBE = """
import sys, threading, time
sys.path.insert(0, {root!r})
import gc
import app.server.kernels as kernels
import fullcar
held = threading.Event()
fullcar.warm_up = lambda: held.wait(30) and 0.0   # (the load, held until the session came)
from app import server_lifecycle
server_lifecycle.SPARE_AFTER_WAITING_S = 0.1

class Server:
    application_context = object()
    sessions = []

server_lifecycle.on_server_loaded(Server())
deadline = time.monotonic() + 30
while "fullcar-start" not in [t.name for t in threading.enumerate()]:
    time.sleep(0.01)
sent = []
if {waiting!r}:
    kernels.when_served(lambda: sent.append(kernels.ready()))
held.set()
from app.server import spare   # (waits for the start's own import of it)
while (spare._spare is None or not spare._spare.done()) and time.monotonic() < deadline:
    time.sleep(0.05)
print(kernels.served(), sent, gc.get_freeze_count() > 0, spare._make_pages,
      spare._spare.result().document is not None)
"""


@pytest.mark.parametrize("waiting", [False, True])
def test_once_loaded_the_start_serves_freezes_and_makes_a_page(waiting):
    # The start hook's own when_ready, run as the server runs it (in a process of its own:
    # it freezes that process's objects): the waiting session is sent on with the solver
    # ready, the start's objects are frozen, and the next visitor's page is made ahead
    # either way (at once, or on the timer).
    probe = WHEN_READY_PROBE.format(root=str(ROOT), waiting=waiting)
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=90)
    words = out.stdout.strip().splitlines()[-1]
    expected = f"True {[True] if waiting else []} True True True"
    assert words == expected, out.stdout[-2000:] + out.stderr[-2000:]

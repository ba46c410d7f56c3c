"""The one job runner (app/session/jobs.py): at once without a server; in a worker thread,
then on the session's event loop, when served."""

import asyncio
import threading

import pytest
from panel.io.state import set_curdoc

from app.session.jobs import run_job, served_document
from tests.app.loops import run_fresh


def test_without_a_server_the_job_runs_now_on_this_thread():
    seen = []
    run_job(lambda: threading.get_ident(), lambda ident: seen.append(("show", ident)),
            lambda why: seen.append(("refuse", why)), lambda flag: seen.append(("busy", flag)))
    assert served_document() is None
    assert seen == [("busy", True), ("show", threading.get_ident()), ("busy", False)]


def test_a_refused_input_is_said_and_a_bug_is_raised_after_busy_ends():
    seen = []

    def refused():
        raise ValueError("too big")
    run_job(refused, seen.append, lambda why: seen.append(f"refused: {why}"),
            lambda flag: seen.append(flag))
    assert seen == [True, "refused: too big", False]
    seen.clear()

    def bug():
        raise TypeError("a bug")
    with pytest.raises(TypeError):
        run_job(bug, seen.append, seen.append, lambda flag: seen.append(flag))
    assert seen == [True, False]


def test_served_the_work_runs_in_a_worker_and_is_shown_on_the_loop():
    seen: list = []

    async def session() -> None:
        loop = asyncio.get_running_loop()
        loop_thread = threading.get_ident()

        class ServedDocument:   # what the runner reads of a served Document
            session_context = True

            def add_next_tick_callback(self, callback) -> None:
                loop.call_soon(callback)

        done = asyncio.Event()
        with set_curdoc(ServedDocument()):
            run_job(threading.get_ident,
                    lambda ident: seen.append((ident != loop_thread,
                                               threading.get_ident() == loop_thread)),
                    seen.append, lambda flag: None if flag else done.set())
            assert seen == []               # returned before the work was done
            await asyncio.wait_for(done.wait(), 10)
    run_fresh(session())
    assert seen == [(True, True)]           # worked in another thread, shown on the loop's


def test_a_result_for_a_session_that_ended_meanwhile_is_dropped():
    # Its Document is destroyed; a callback added to it would stay there, with the result
    # and what shows it, for good where that Document outlives its session (one made before
    # the server's start froze its objects: app/server/documents.py).
    import asyncio

    from app.session.jobs import off_loop

    added, shown = [], []

    class Ended:
        session_context = None   # (what Panel's end of a session leaves)

        def add_next_tick_callback(self, callback):
            added.append(callback)

    async def run():
        off_loop(lambda: 42, shown.append, Ended())
        await asyncio.sleep(0.2)
    run_fresh(run())
    assert added == [] and shown == []

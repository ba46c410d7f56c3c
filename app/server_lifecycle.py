"""Bokeh's server hooks for the ``app/`` directory app: ``panel serve app/`` calls
:func:`on_server_loaded` once when it starts, with or without ``--setup``."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import gc  # noqa: E402
import threading  # noqa: E402

import threadpoolctl  # noqa: E402

BLAS_THREADS = 1
"""Threads numpy's and scipy's BLAS may use per product in the server. The server's own
threads (sessions' updates, heavy views) already share the cores; a BLAS call that also
spreads over them waits for a core another thread holds: on this 2-core machine under load,
a dashboard update's 5 × 3001 by 3001 × 504 product took 92 ms instead of 2.3 ms, and the
server-side work per slider change 29.9 ms median, 118 ms p95 instead of 17.3 and 19.0."""


def freeze_startup_objects() -> int:
    """Move every object alive now into Python's permanent generation (``gc.freeze``), so the
    collector's full passes no longer walk them; returns how many were frozen.

    Why: a full collection walks every tracked object, and the server's modules (numba's
    and llvmlite's above all) hold ~260,000 that live as long as the process. Measured on
    this 2-core machine (2026-12-17): a full pass over those alone took 158 ms; with five
    sessions' dashboards alive 229 ms, and 72 ms once the start's objects were frozen. Full
    passes come every few new sessions and stop every session's updates while they run
    (seen: 240–310 ms inside one new session's page). Objects made later are collected as
    before. A session whose Document came before the freeze (one that arrived during the
    load, or the compile) keeps that Document and its first page alive after it ends (frozen
    objects are freed by their references' count only, never as a cycle); what it got after
    the freeze — its Dashboard, its pending callbacks — is let go at its end
    (:func:`app.server.spare.fill_waiting_page`, :mod:`app.server.documents`)."""
    # The young generations only: at this point a full pass found nothing more to free
    # (measured 2026-12-22: 0 objects, 0.08-0.1 s, on the path of a first visitor who came
    # during the load), the young ones take 0.3 ms.
    gc.collect(1)
    gc.freeze()
    return gc.get_freeze_count()


SPARE_AFTER_WAITING_S = 3.0
"""Where sessions waited for the solver's load, the next session's page is built ahead this
many seconds after they were sent on, not at once: their pages are filled once their
browsers have them (which may take seconds), and those browsers then need both cores to
build the Dashboard's models, with no event that says when they are done."""


def on_server_loaded(server_context: object) -> None:
    """Prepare the process (:func:`app.server.startup.prepare_process`: the hardening, also
    for a plain ``panel serve app/``), keep BLAS to :data:`BLAS_THREADS` per call, and start
    the solver (:mod:`app.server.kernels`) on a thread, so the server answers as soon as
    Bokeh listens: loaded where numba's cache has it, else compiled in a child process while
    sessions get a page that shows the progress. Once it is loaded, import the dashboard,
    freeze what the start made (:func:`freeze_startup_objects`), fill the pages of the
    sessions that arrived meanwhile (app/main.py) and build the next visitor's Dashboard and
    page ahead."""
    # Bokeh put the app's folder on sys.path while it ran this file and has restored it since:
    # the repository root goes back on, or `app` cannot be imported here (issue 34).
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    from app.server.startup import prepare_process

    prepare_process()
    threadpoolctl.threadpool_limits(limits=BLAS_THREADS, user_api="blas")
    # Only what the server needs to answer is imported here: the page that says the solver
    # is loading (or compiling, on a fresh install) must come at once (issue 34), and the
    # dashboard's modules (~0.4 s of imports) and numba (~0.6 s) are not needed for it. They
    # come on the loading thread.
    from app.server import documents, kernels

    context = getattr(server_context, "application_context", None)
    # Every session of this app gets its Document from app/server/documents.py from now on,
    # before Bokeh listens: plain ones until the Dashboard is served, then pages made ahead.
    documents.install(context)

    def when_ready() -> None:
        from app.server import spare  # (imports the dashboard's modules)

        # Sessions of this app start in a Document whose page was made ahead (spare.py).
        spare.serve_documents_made_ahead(context)
        # A session that arrived while the solver loaded has its Document and page from
        # before the freeze (they stay alive after it ends); its Dashboard is built after
        # the freeze and let go at the session's end (freeze_startup_objects says how).
        kernels.say(f"fullcar: {freeze_startup_objects()} objects of the start frozen")
        # The pages of the sessions that waited for the solver are filled, each Dashboard
        # built once its browser has the page (after the freeze: a session's objects must
        # stay collectable once it ends); then the next visitor's Dashboard and page.
        if kernels.release_waiting():
            timer = threading.Timer(SPARE_AFTER_WAITING_S, spare.build_next)
            timer.daemon = True
            timer.start()
        else:
            spare.build_next(wait=True)

    def linear_preview() -> dict | None:
        from app.views.first_start import linear_preview as preview

        return preview()

    kernels.start(on_ready=when_ready, on_linear=linear_preview, background=True)

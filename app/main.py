"""Entry point of ``panel serve app/``: one Dashboard per browser session."""

from __future__ import annotations

import sys
from pathlib import Path

# `panel serve app/` puts app/ itself on sys.path; the repository root makes `app` and the
# library importable as packages, the same way the tests import them.
ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from typing import TYPE_CHECKING  # noqa: E402

import panel as pn  # noqa: E402
from tornado.ioloop import IOLoop  # noqa: E402

from app.server import kernels  # noqa: E402

if TYPE_CHECKING:
    from app.dashboard import Dashboard

# Sliders send their value while dragged; the dashboard draws the latest setting as fast as it
# can compute it (app/session/updater.py), so a pressure can be felt.
pn.extension("filedropper", throttled=False)


def _attach(dashboard: Dashboard) -> None:
    """What a session's Dashboard needs of its session: the scenario in the URL, its uploads
    freed when the browser tab goes."""
    dashboard.sync_url()

    # Free the session's uploads when its browser tab goes (bound now: module globals are
    # gone then).
    def _free_uploads(_session_context: object, d: Dashboard = dashboard) -> None:
        d.uploads.clear()

    pn.state.on_session_destroyed(_free_uploads)


def _serve_dashboard() -> None:
    # Imported here: while the solver compiles, a session needs only the progress page.
    from app.server import spare

    # The Dashboard and its page, built ahead where the server had a moment
    # (app/server/spare.py): this session's document has the page's models already, or they
    # are made now.
    _attach(spare.session_page(pn.state.curdoc).dashboard)
    # Once this page has loaded (after its late part), the next session's Dashboard and page
    # are built ahead (app/server/spare.py).
    pn.state.onload(spare.build_next)


def _serve_while_loading() -> None:
    # The solver is being loaded from numba's cache (app/server/kernels.py, on a thread: the
    # server answered at once). The page comes now with a line that says so, and the browser
    # fetches the page's scripts meanwhile; the dashboard fills it once the solver is ready.
    from app.views.layout import TITLE, loading_page

    doc = pn.state.curdoc
    assert doc is not None   # (a session's: see the test below)
    location = pn.state.location
    loop = IOLoop.current()
    page = loading_page()
    page.servable(title=TITLE)

    # (on the releasing thread, or here if released meanwhile). What it uses is bound now:
    # if the session ends first, Panel's end of it empties this module's globals.
    def served(ready=kernels.ready, attach=_attach) -> None:
        from app.server.sessions import in_session, when_connected

        if ready():
            # (with the dashboard's modules)
            from app.server.spare import fill_waiting_page

            fill_waiting_page(doc, page, attach, loop)
        else:   # it failed (perhaps importing those): reloaded, the page says so (below)
            in_session(doc, lambda: when_connected(
                lambda: setattr(location, "reload", True)), loop=loop)

    kernels.when_served(served)


def _serve_first_start() -> None:
    # Right after an install the server compiles the solver (app/server/kernels.py): this
    # session sees the progress and a preview, then reloads into the Dashboard.
    from app.views.first_start import first_start_page
    from app.views.layout import TITLE

    location = pn.state.location
    page, update = first_start_page(
        kernels.progress, lambda: setattr(location, "reload", True),
        on_end=lambda let_go: pn.state.on_session_destroyed(lambda _context: let_go()))
    page.servable(title=f"{TITLE}: compiling the solver")

    # Updated from when the browser has the page on: a reload sent before would be lost
    # (the solver may be ready by then: the browser takes seconds to load the page).
    def connected() -> None:
        update()
        pn.state.add_periodic_callback(update, period=1000)

    pn.state.onload(connected)


# The start's state read once: read twice, it could change between the reads (the loading
# thread serves sessions the Dashboard from one moment on), and a session would get the
# first-start page with the solver ready. Not served yet, a session waits
# (kernels.when_served, atomic with that moment: it fills the page at once if it has passed).
# (The first branch's condition is kernels.dashboard_served(), which app/server/spare.py
# reads to hand out pages made ahead.)
_served, _stage = kernels.served(), kernels.progress().stage
if pn.state.curdoc is None or not kernels.started() or (_served and _stage == "ready"):
    _serve_dashboard()
elif not _served and _stage in ("loading", "ready"):
    _serve_while_loading()
else:
    _serve_first_start()

"""Entry point of ``panel serve app/``: one Dashboard per browser session."""

import sys
from pathlib import Path

# `panel serve app/` puts app/ itself on sys.path; the repository root makes `app` and the
# library importable as packages, the same way the tests import them.
ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import panel as pn  # noqa: E402

from app.server import kernels  # noqa: E402

# Sliders send their value while dragged; the dashboard draws the latest setting as fast as it
# can compute it (app/session/updater.py), so a pressure can be felt.
pn.extension("filedropper", throttled=False)


def _serve_dashboard() -> None:
    # Imported here: while the solver compiles, a session needs only the progress page.
    from app.dashboard import Dashboard
    from app.server import spare

    # The Dashboard and its page, built ahead where the server had a moment
    # (app/server/spare.py): this session's document has the page's models already, or they
    # are made now.
    dashboard = spare.session_page(pn.state.curdoc).dashboard
    dashboard.sync_url()

    # Free the session's uploads when its browser tab goes (bound now: module globals are
    # gone then).
    def _free_uploads(_session_context: object, d: Dashboard = dashboard) -> None:
        d.uploads.clear()

    pn.state.on_session_destroyed(_free_uploads)
    # Once this page has loaded (after its late part), the next session's Dashboard and page
    # are built ahead (app/server/spare.py).
    pn.state.onload(spare.build_next)


def _serve_first_start() -> None:
    # Right after an install the server compiles the solver (app/server/kernels.py): this
    # session sees the progress and a preview, then reloads into the Dashboard.
    from app.views.first_start import first_start_page
    from app.views.layout import TITLE

    location = pn.state.location
    page, update = first_start_page(kernels.progress,
                                    lambda: setattr(location, "reload", True))
    pn.state.add_periodic_callback(update, period=1000)
    page.servable(title=f"{TITLE}: compiling the solver")


if kernels.ready() or pn.state.curdoc is None or not kernels.started():
    _serve_dashboard()
else:
    _serve_first_start()

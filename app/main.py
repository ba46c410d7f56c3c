"""Entry point of ``panel serve app/``: one Dashboard per browser session."""

import sys
from pathlib import Path

# `panel serve app/` puts app/ itself on sys.path; the repository root makes `app` and the
# library importable as packages, the same way the tests import them.
ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import panel as pn  # noqa: E402
from panel.io.resources import LOCAL_DIST  # noqa: E402
from panel.io.state import set_curdoc  # noqa: E402

from app import spare  # noqa: E402
from app.dashboard import Dashboard  # noqa: E402

# Sliders send their value while dragged; the dashboard draws the latest setting as fast as it
# can compute it (Dashboard._changed), so a pressure can be felt.
pn.extension("filedropper", throttled=False)

dashboard = spare.take()   # built ahead where the server had a moment (app/spare.py)
dashboard.sync_url()
# Free the session's uploads when its browser tab goes (bound now: module globals are gone then).
def _free_uploads(_session_context: object, d: Dashboard = dashboard) -> None:
    d.uploads.clear()


pn.state.on_session_destroyed(_free_uploads)
# The page goes out with its root empty and the Bokeh models (~0.3 s of the server's work for
# a new session) are made in the next tick, while the browser fetches the page's scripts.
page = dashboard.shell()
_doc = pn.state.curdoc
assert _doc is not None   # (a served page always has its document)


def _fill(d: Dashboard = dashboard, doc=_doc) -> None:
    with set_curdoc(doc):
        d.fill(page, later=_once_loaded)
    # Once this page has loaded (after its own late part), the next session's Dashboard is
    # built ahead (app/spare.py).
    pn.state.onload(spare.build_next)


def _once_loaded(callback, doc=_doc) -> None:
    """``callback`` once the page has loaded in its browser (Panel's onload), with the
    page's stylesheets resolved against this server: models made after the page was sent
    take their stylesheets' base from the document's ``dist_url``, which Panel sets when it
    renders the page and otherwise replaces by its CDN (unreachable offline; seen once under
    load in an earlier attempt at this deferral, cause not found)."""
    def run() -> None:
        doc._template_variables.setdefault("dist_url", LOCAL_DIST)
        callback()
    pn.state.onload(run)


_doc.add_next_tick_callback(_fill)
page.servable(title="FullCar")

"""Entry point of ``panel serve app/``: one Dashboard per browser session."""

import sys
from pathlib import Path

# `panel serve app/` puts app/ itself on sys.path; the repository root makes `app` and the
# library importable as packages, the same way the tests import them.
ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import panel as pn  # noqa: E402

from app import spare  # noqa: E402
from app.dashboard import Dashboard  # noqa: E402
from app.layout import page_shell  # noqa: E402

# Sliders send their value while dragged; the dashboard draws the latest setting as fast as it
# can compute it (Dashboard._changed), so a pressure can be felt.
pn.extension("filedropper", throttled=False)

dashboard = spare.take()   # built ahead where the server had a moment (app/spare.py)
dashboard.sync_url()
# Free the session's uploads when its browser tab goes (bound now: module globals are gone then).
def _free_uploads(_session_context: object, d: Dashboard = dashboard) -> None:
    d.uploads.clear()


pn.state.on_session_destroyed(_free_uploads)
# The page's Bokeh models are made now, before Panel renders the page. Made in the next tick
# instead (tried: the page's answer came 0.6-0.8 s sooner, the first data not clearly sooner
# on two cores), more sessions got Panel's CDN stylesheet fallback (app/hardening.py now
# points that fallback at this server).
page = page_shell()
dashboard.fill(page, later=pn.state.onload)
# Once this page has loaded (after its late part), the next session's Dashboard is built
# ahead (app/spare.py).
pn.state.onload(spare.build_next)
page.servable(title="FullCar")

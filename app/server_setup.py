"""Setup script for ``panel serve app/ --setup app/server_setup.py``: runs once in the server
process before it starts and installs :mod:`app.server.hardening` (``fullcar serve`` passes it)."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import bokeh.resources  # noqa: E402

from app.server.hardening import install  # noqa: E402

install()
# The page loads only the BokehJS parts the dashboard uses: no figure draws with WebGL, so
# bokeh-gl.min.js (194 kB to fetch, parse and compile on every new session) stays out.
bokeh.resources.Resources._default_components = [
    c for c in bokeh.resources.Resources._default_components if c != "bokeh-gl"]

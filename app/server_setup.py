"""Setup script for ``panel serve app/ --setup app/server_setup.py``: runs once in the server
process before it starts and prepares it (:func:`app.server.startup.prepare_process`:
hardening, message cap, resources). ``fullcar serve`` passes it; a plain ``panel serve app/``
gets the same from :mod:`app.server_lifecycle`."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from app.server.startup import prepare_process  # noqa: E402

prepare_process()

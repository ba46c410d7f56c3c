"""Setup script for ``panel serve app/ --setup app/server_setup.py``: runs once in the server
process before it starts and installs :mod:`app.hardening` (``fullcar serve`` passes it)."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from app.hardening import install  # noqa: E402

install()

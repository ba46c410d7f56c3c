"""Bokeh's server hooks for the ``app/`` directory app: ``panel serve app/`` calls
:func:`on_server_loaded` once when it starts, with or without ``--setup``."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import fullcar  # noqa: E402


def on_server_loaded(_server_context: object) -> None:
    """Load the solver's compiled kernels (or, right after an install, compile them, ~25 s)
    before the first visitor instead of in the first visitor's session."""
    print(f"fullcar: solver kernels ready in {fullcar.warm_up():.1f} s", flush=True)

"""Bokeh's server hooks for the ``app/`` directory app: ``panel serve app/`` calls
:func:`on_server_loaded` once when it starts, with or without ``--setup``."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import threadpoolctl  # noqa: E402

import fullcar  # noqa: E402

BLAS_THREADS = 1
"""Threads numpy's and scipy's BLAS may use per product in the server. The server's own
threads (sessions' updates, heavy views) already share the cores; a BLAS call that also
spreads over them waits for a core another thread holds: on this 2-core machine under load,
a dashboard update's 5 × 3001 by 3001 × 504 product took 92 ms instead of 2.3 ms, and the
server-side work per slider change 29.9 ms median, 118 ms p95 instead of 17.3 and 19.0."""


def on_server_loaded(_server_context: object) -> None:
    """Keep BLAS to :data:`BLAS_THREADS` per call, then load the solver's compiled kernels
    (or, right after an install, compile them) and build the first visitor's Dashboard
    before the first visitor instead of in the first visitor's session."""
    threadpoolctl.threadpool_limits(limits=BLAS_THREADS, user_api="blas")
    print(f"fullcar: solver kernels ready in {fullcar.warm_up():.1f} s", flush=True)
    # The first visitor's Dashboard, built now (app/spare.py).
    from app import spare
    spare.build_next(wait=True)

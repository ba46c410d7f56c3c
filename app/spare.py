"""A Dashboard built ahead for the next session, off the event loop, while the server idles.

A new session's page waits for its Dashboard (widgets, figures, the first computation: about
0.2–0.3 s of the 0.6–1 s the server spends before the page can be sent). One is built when
the server starts (:mod:`app.server_lifecycle`) and, each time a session takes it, the next
is built in a worker thread once that session's page has loaded in its browser (Panel's
``onload``: the server's work for that page is done by then). A session that arrives while
the next is still being built waits for it — never longer than building its own. One spare
at most.
"""

from __future__ import annotations

import logging
import threading
from concurrent.futures import Future

from app.dashboard import Dashboard

_log = logging.getLogger("fullcar.dashboard")
_lock = threading.Lock()
_spare: Future[Dashboard] | None = None


def take() -> Dashboard:
    """The Dashboard built ahead (waiting for it if it is being built), or a new one."""
    global _spare
    with _lock:
        future, _spare = _spare, None
    if future is not None:
        try:
            return future.result()
        except Exception:   # a bug: logged where it was built; this session builds its own
            pass
    return Dashboard()


def build_next(wait: bool = False) -> None:
    """Start building the next session's Dashboard in a worker thread, unless one is built
    or being built; ``wait``: build it here (the server's start)."""
    global _spare
    with _lock:
        if _spare is not None:
            return
        future: Future[Dashboard] = Future()
        _spare = future
    if wait:
        _fill(future)
    else:
        threading.Thread(target=_fill, args=(future,), daemon=True,
                         name="fullcar-spare-dashboard").start()


def _fill(future: Future[Dashboard]) -> None:
    try:
        future.set_result(Dashboard())
    except Exception as exc:
        _log.exception("building a spare dashboard failed")
        future.set_exception(exc)

"""The solver's kernels in the server: loaded at the start, or compiled beside it on a fresh
install while the page says so.

Right after an install numba compiles the kernels (:mod:`fullcar.compiling`: about
``EXPECTED_COMPILE_S`` s on 2 cores). Done inside the server's start hook, the server would not
answer at all meanwhile (measured 122 s of a blank tab); done on a thread of the server, it
would hold the interpreter's lock against every session. So the compile runs in a child
process (``python -m fullcar.compiling``), which writes numba's cache and reports each
compiled function on its stdout; the server answers at once with a page that shows the
progress (:mod:`app.views.first_start`), computes a preview with the linear solver as soon as
its stage is done (the child has cached it: loading takes a moment), and, when the child
ends, loads everything from the cache and runs ``on_ready`` (the first Dashboard built ahead).

Where the kernels are compiled already (every start but the first), :func:`start` loads them
(~1 s with numba's own import) and runs ``on_ready`` — in the start hook itself, or, given
``background=True`` (the server's hook, :mod:`app.server_lifecycle`), on a thread, so the
server answers as soon as Bokeh listens: a session that arrives meanwhile is given a page
that says the solver is loading and registers with :func:`when_served`, which fills it once
the sessions are released (:func:`release_waiting`, which ``on_ready`` calls part-way).
With ``background=True`` even the look into numba's cache (which imports numba) is on that
thread: until it has found the kernels missing, sessions wait as for a load, and are then
sent to the compile's progress page.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import fullcar
from fullcar.compiling import EXPECTED_COMPILE_S, EXPECTED_FUNCTIONS, compiled_on_disk

LOG = logging.getLogger("fullcar.server")


@dataclass
class Progress:
    """Where the start is: ``stage`` "loading", "compiling", "ready" or "failed"."""

    stage: str = "loading"
    started: float = field(default_factory=time.monotonic)
    functions: int = 0
    linear_done: bool = False
    finished_s: float | None = None
    message: str = ""
    preview: dict | None = None
    """The linear preview (:func:`app.views.first_start.linear_preview`), once computed."""

    @property
    def elapsed_s(self) -> float:
        return (self.finished_s if self.finished_s is not None
                else time.monotonic() - self.started)

    @property
    def fraction(self) -> float:
        """0–1 for the progress bar: the larger of the functions and the time so far against
        the first compile's usual count and duration, held below 1 until it is done."""
        if self.stage == "ready":
            return 1.0
        return min(0.99, max(self.functions / EXPECTED_FUNCTIONS,
                             self.elapsed_s / EXPECTED_COMPILE_S))


COMPILE_COMMAND = [sys.executable, "-m", "fullcar.compiling"]
"""The child's command (:func:`fullcar.compiling.main`); its stdout lines say the progress."""

_progress = Progress()
_lock = threading.Lock()
_started = False
_waiting_lock = threading.Lock()
_waiting: list[Callable[[], None]] = []
_served = False


def progress() -> Progress:
    """The start's progress (read-only for the page)."""
    return _progress


def started() -> bool:
    """Whether :func:`start` ran in this process (the server's start hook did)."""
    return _started


def ready() -> bool:
    """Whether the kernels are loaded in this process."""
    return _progress.stage == "ready"


def dashboard_served() -> bool:
    """Whether a new session is served the Dashboard: the sessions are released and the
    solver is ready (else it waits for :func:`when_served`, or sees the first-start page)."""
    return _served and _progress.stage == "ready"


def loading() -> bool:
    """Whether the start is looking into numba's cache or loading the kernels from it in the
    background (or has loaded them, the sessions not yet released): a session then waits for
    :func:`when_served`."""
    return _started and not _served and _progress.stage in ("loading", "ready")


def served() -> bool:
    """Whether the sessions have been released (:func:`release_waiting`, which ``on_ready``
    calls part-way, or the start once ``on_ready`` returned; also after a failed start)."""
    return _served


def when_served(callback: Callable[[], None]) -> None:
    """Call ``callback`` once the sessions are released (on the releasing thread) — the
    solver loaded, or the load failed (then :func:`ready` is False) — or now (on this thread:
    app/main.py's, the event loop) if they are; also (with
    :func:`ready` False) once the start has found it must compile instead
    (:func:`_begin_compile`)."""
    with _waiting_lock:
        # (compiling: a session that decided to wait just before the start found no cache
        # is sent on at once, to the page that shows the compile's progress)
        if not _served and _progress.stage != "compiling":
            _waiting.append(callback)
            return
    callback()


def release_waiting() -> int:
    """From now on sessions get the Dashboard (:func:`served`); the callbacks of the sessions
    that waited (:func:`when_served`) run here. Returns how many waited."""
    global _served
    with _waiting_lock:
        _served = True
        waiting = list(_waiting)
        _waiting.clear()
    _run_each(waiting)
    return len(waiting)


def _run_each(callbacks: list[Callable[[], None]]) -> None:
    for callback in callbacks:
        try:
            callback()
        except Exception:   # one session's page: the others still get theirs
            LOG.exception("sending on a page that waited for the solver failed")


def start(on_ready: Callable[[], None],
          on_linear: Callable[[], dict | None] | None = None, background: bool = False
          ) -> None:
    """Load the kernels if numba's cache has them, then call ``on_ready``; else compile them
    in a child process: ``on_linear()`` (its result kept as the preview) runs on a thread when
    the linear stage is done, ``on_ready()`` when all is. Without ``background`` the cache is
    read and the kernels loaded here (a compile runs on a thread: start returns at once);
    with it, all of that happens on a thread and start returns at once (the server's hook:
    reading numba's cache imports numba and the kernels' modules, ~0.6 s before Bokeh would
    listen). Sessions are served the Dashboard once the sessions are released
    (:func:`release_waiting`: by ``on_ready``, or after it)."""
    global _started
    import fullcar.compiling

    _started = True
    fullcar.compiling._noticed = True   # the server says it itself, below
    if background:
        threading.Thread(target=_start_in_background, args=(on_ready, on_linear),
                         daemon=True, name="fullcar-start").start()
        return
    if compiled_on_disk() is not False:   # compiled already, or not knowable: load here
        _load_here(on_ready)
        return
    _begin_compile()
    threading.Thread(target=_compile_in_child, args=(on_ready, on_linear), daemon=True,
                     name="fullcar-compile").start()


def _start_in_background(on_ready: Callable[[], None],
                         on_linear: Callable[[], dict | None] | None) -> None:
    """:func:`start`'s work on its thread: the cache read, then the load, or the compile in a
    child process (supervised from this thread) where the cache has not the kernels or
    cannot be read (:func:`fullcar.compiling.compiled_on_disk` None)."""
    try:
        cached = compiled_on_disk()   # (numba's import, and the kernels' modules)
    except Exception as exc:   # (numba itself cannot be imported: a broken install)
        _fail(exc)
        return
    if cached:   # compiled already: load
        _load_in_background(on_ready)
    else:   # (None, numba's cache not readable this way: the child loads it if it is there,
        # and the server never compiles on its own thread, against every session's updates)
        if cached is None:
            _progress.message = UNREADABLE_CACHE
        _begin_compile()
        _compile_in_child(on_ready, on_linear)


UNREADABLE_CACHE = ("this numba's cache cannot be read ahead, so the kernels are loaded, or "
                    "compiled where missing, in a child process")
"""The progress's message where :func:`fullcar.compiling.compiled_on_disk` cannot tell."""


def _begin_compile() -> None:
    """The stage is "compiling" from now on; sessions that waited for a load meanwhile
    (:func:`when_served`) are sent on: their callbacks run with the solver not ready (their
    pages reload into the first-start page, which shows the compile's progress)."""
    with _waiting_lock:
        _progress.stage = "compiling"
        waiting = list(_waiting)
        _waiting.clear()
    _run_each(waiting)
    say(f"fullcar: compiling the solver's kernels once for this machine (about "
         f"{EXPECTED_COMPILE_S:.0f} s on 2 cores); the page shows the progress meanwhile",
         sys.stderr)


def _load_here(on_ready: Callable[[], None]) -> None:
    seconds = fullcar.warm_up()
    say(f"fullcar: solver kernels ready in {seconds:.1f} s")
    _progress.finished_s = _progress.elapsed_s
    _progress.stage = "ready"
    on_ready()
    release_waiting()   # (if on_ready has not)


def _load_in_background(on_ready: Callable[[], None]) -> None:
    try:
        with _lock:
            _load_here(on_ready)
    except Exception as exc:
        _fail(exc)


def _fail(exc: Exception) -> None:
    """The start failed: sessions are sent to the page that says so (stage "failed") — unless
    they are served the Dashboard already (a failure after the release: logged only)."""
    LOG.error("starting the solver failed", exc_info=exc)
    if _served:
        return
    what = ("the dashboard could not start" if _progress.stage == "ready"
            else "the solver could not load")
    _progress.stage, _progress.message = "failed", f"{what}: {exc}"
    release_waiting()   # (a waiting session is sent to the page that says so)


def say(text: str, stream=None) -> None:
    """A line on the server's terminal, best effort: a closed pipe (``| tee`` gone) must not
    fail the start."""
    try:
        print(text, file=stream if stream is not None else sys.stdout, flush=True)
    except (OSError, ValueError):
        pass


def _compile_in_child(on_ready: Callable[[], None],
                      on_linear: Callable[[], dict | None] | None) -> None:
    cmd = list(COMPILE_COMMAND)
    # The child imports the same fullcar as this server (a source checkout need not be
    # installed: the server found it through sys.path).
    root = os.path.dirname(os.path.dirname(os.path.abspath(fullcar.__file__)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    try:
        child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True, env=env)
        assert child.stdout is not None
        for line in child.stdout:
            kind, _, rest = line.strip().partition(" ")
            if kind == "function":
                _progress.functions += 1
            elif kind == "stage" and rest.startswith("linear"):
                _progress.linear_done = True
                if on_linear is not None:
                    threading.Thread(target=_preview, args=(on_linear,), daemon=True,
                                     name="fullcar-linear-preview").start()
        stderr = child.stderr.read() if child.stderr is not None else ""
        if child.wait() != 0:
            raise RuntimeError(f"{' '.join(cmd)} exited with {child.returncode}: "
                               f"{stderr.strip()[-2000:]}")
    except Exception as exc:   # compile here instead: slower for sessions, still right
        LOG.error("compiling the kernels in a child process failed (%s); compiling them in "
                  "the server instead", exc)
        _progress.message = "compiling in the server itself (the child process failed)"
    try:
        with _lock:
            _load_here(on_ready)
        say(f"fullcar: the solver's kernels compiled in {_progress.elapsed_s:.0f} s; later "
             "starts load them in about 1 s", sys.stderr)
    except Exception as exc:
        _fail(exc)


def _preview(on_linear: Callable[[], dict | None]) -> None:
    try:
        _progress.preview = on_linear()
    except Exception:   # a preview is a courtesy: the page still shows the progress
        LOG.exception("the linear preview failed")

"""The solver's compiled kernels: whether this machine has them yet, a notice when it does not,
and a compile in stages that reports its progress (``python -m fullcar.compiling``).

numba compiles the kernels in :mod:`fullcar.solver._kernels` the first time they run after an
install and keeps the machine code in its cache (beside the sources, or in
``$NUMBA_CACHE_DIR``); later processes load it in about a second. Measured on this project's
2-core build machine (2026-12-22, numba 0.68): the compile takes about
:data:`EXPECTED_COMPILE_S` seconds of one core, ~166 compile events, 90 % of it in the contact
solver's walk (:mod:`fullcar.solver._kernels.walk`, whose functions take the chunk's data as
one large tuple); the linear solver's kernels alone (with the bounds that fill the tyre rows'
tails, :mod:`fullcar.solver._kernels.bounds`) take ~15 s. Nothing here changes a result.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Callable, Iterator

EXPECTED_COMPILE_S = 110.0
"""About how long the first compile takes on a 2-core machine (s), said to the user while it
runs. Measured 98.9 s at :data:`COMPILE_OPT` on a quiet machine (2026-12-22, the twelfth
session; at numba's default level 116–140 s in the eleventh, 120.5 and 127.5 s in the
twelfth)."""
EXPECTED_LINEAR_COMPILE_S = 15.0
"""About how long the linear solver's kernels alone take to compile (s), the first stage:
14 s measured 2026-12-22 (thirteenth session) in a script's first linear run, ~15 s before."""
EXPECTED_FUNCTIONS = 166
"""About how many function specializations the first compile makes (numba's compile events
during :func:`compile_stages`: 166 counted 2026-12-22 in the twelfth session, 165 before the
tyre-load statistics' kernel, 68 of them numba's own implementations
of numpy functions): the progress's denominator."""
COMPILE_OPT = "2"
"""LLVM's optimisation level (``NUMBA_OPT``) of the compile in its own process
(``python -m fullcar.compiling``: the server's first start, the Docker image's build) where
the user has set none. Measured 2026-12-22 on this project's 2-core machine, each on a fresh
cache: 98.9 s against 120.5 s at numba's default 3; the 10,000-scenario sweep's CPU the same
(0.853 and 0.838 against 0.857 and 0.840 ms per scenario, alternating) and every result bit
for bit the same (a 144-point sweep, a linear-tyre one, Table 3's traces and tyre-load
minima). Only in that process: set in a user's own, it would change the level of all their
numba code."""
STAGES = ("linear", "contact")
"""The compile's stages: the linear solver's kernels (tyres that stay on the road), then the
contact solver's (a wheel that leaves the road)."""

_noticed = False
_known_incomplete = False   # the cache said: not all compiled (first_use_notice)


def _root_dispatchers() -> list:
    """The kernels every simulation of a wheel leaving the road runs: their callees are
    compiled with them, so their cache says whether the whole solver is compiled."""
    from .solver._kernels import direct, linear, walk

    return [walk.advance, linear.modal_scan, linear.modal_setup, direct.direct_terms]


def compiled_on_disk() -> bool | None:
    """Whether numba's cache holds this machine's code for the current kernels' sources: True,
    False (the next simulation compiles), or None when numba's cache cannot be read this way
    (its layout is numba's own: a later numba may change it)."""
    try:
        for dispatcher in _root_dispatchers():
            if not dispatcher._cache._cache_file._load_index():
                return False
        return True
    except Exception:   # numba's private cache layout moved: say "unknown", never fail
        return None


NOTICE_AFTER_S = 1.0
"""A simulation run while the kernels are not all compiled says so on stderr once it has run
this long (s) and numba compiles: one that only loads them, or compiles the few it needs at
once, says nothing (:func:`first_use_notice`)."""


@contextlib.contextmanager
def first_use_notice(stream=None) -> Iterator[None]:
    """Around a simulation while the kernels are not all compiled: once it has run
    :data:`NOTICE_AFTER_S` and numba has started compiling (its ``numba:compile`` event,
    which a load from the cache does not send), say on ``stream`` (default stderr) that it
    compiles, and how long it took after. Checked again at each run until the whole solver
    is compiled: a linear run compiles the linear solver's kernels only, the contact
    solver's come with the first wheel that leaves the road, and a user whose wheels never
    leave it keeps a solver that is never all compiled.

    Why not a line before each such run: a script whose runs all keep the tyres on the road
    was told "compiling … compiled in 0 s" at every run, and a long linear run "compiled in
    2 s" with nothing compiled (seen 2026-12-22). One notice at a time in the process: a
    sweep's chunks start on several threads at once."""
    global _noticed, _known_incomplete
    if _noticed:
        yield
        return
    # The cache is read (~0.4 ms) until it says "not all compiled", then again only after a
    # run that compiled: a user whose wheels never leave the road reads it once, not per run.
    if not _known_incomplete:
        if compiled_on_disk() is not False:
            _noticed = True
            yield
            return
        _known_incomplete = True
    with _announced_after(NOTICE_AFTER_S, stream) as compiled:
        yield
    if compiled[0]:
        _noticed = compiled_on_disk() is not False


_notice_lock = threading.RLock()
_notice_out: list[object | None] = [None]
"""The run whose notice is out, until it ends (one at a time in the process)."""


@contextlib.contextmanager
def _announced_after(delay_s: float, stream=None) -> Iterator[list[bool]]:
    """Around a run that may compile: once ``delay_s`` has passed and numba has started a
    compile, say on ``stream`` (default stderr) that the kernels compile, unless another
    run's notice is out; if this run said it, say how long it took at its end. Yields a
    one-item list, True once numba has started a compile during the run."""
    from numba.core import event

    out = stream if stream is not None else sys.stderr
    start = time.perf_counter()
    token = object()
    compiling = [False]
    finished = [False]

    def announce() -> None:   # (from the timer, or from the compiling thread's event)
        with _notice_lock:
            if (finished[0] or not compiling[0] or _notice_out[0] is not None
                    or time.perf_counter() - start < delay_s):
                return
            _notice_out[0] = token
            print(f"fullcar: compiling the solver's kernels for this machine, once after an "
                  f"install (the linear solver's ~{EXPECTED_LINEAR_COMPILE_S:.0f} s; about "
                  f"{EXPECTED_COMPILE_S:.0f} s in all on 2 cores, with the first wheel that "
                  "leaves the road; numba keeps them, later runs load them in about 1 s)…",
                  file=out, flush=True)

    class Compiles(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            compiling[0] = True
            announce()

        def on_end(self, ev: event.Event) -> None:
            pass

    listener = Compiles()
    event.register("numba:compile", listener)
    timer = threading.Timer(delay_s, announce)
    timer.daemon = True
    timer.start()
    try:
        yield compiling
    finally:
        timer.cancel()
        event.unregister("numba:compile", listener)
        with _notice_lock:
            finished[0] = True
            said = _notice_out[0] is token
            if said:
                _notice_out[0] = None
        if said:
            print(f"fullcar: the solver's kernels compiled in "
                  f"{time.perf_counter() - start:.0f} s; kept for later runs", file=out,
                  flush=True)


def compile_stages(report: Callable[[str], None]) -> float:
    """Compile (or load) the kernels stage by stage (:data:`STAGES`), calling ``report`` with
    one line per compiled function (``function <name> <seconds since start>``) and per
    finished stage (``stage <name> <seconds since start>``); returns the total seconds."""
    from numba.core import event

    from .simulation import Scenario, simulate

    global _noticed
    _noticed = True   # the report says it
    start = time.perf_counter()

    class Listener(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            pass

        def on_end(self, ev: event.Event) -> None:
            name = getattr(ev.data.get("dispatcher"), "__name__", "?")
            report(f"function {name} {time.perf_counter() - start:.2f}")

    listener = Listener()
    event.register("numba:compile", listener)
    try:
        # The linear solver alone first: "linear" contact (a tyre may pull) never walks.
        simulate(Scenario(contact="linear"), fs=200.0, duration=3.0,
                 outputs=["body_acc_FL"])
        report(f"stage linear {time.perf_counter() - start:.2f}")
        from .simulation import warm_up

        warm_up()
        report(f"stage contact {time.perf_counter() - start:.2f}")
    finally:
        event.unregister("numba:compile", listener)
    return time.perf_counter() - start


def _exit_with_parent() -> None:
    """End this process when the one that started it ends (a server stopped mid-compile must
    not leave a compiler running): its parent's id changes when it is gone."""
    import os
    import threading

    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(3)

    threading.Thread(target=watch, daemon=True, name="fullcar-parent-watch").start()


def use_compile_opt() -> None:
    """``NUMBA_OPT`` = :data:`COMPILE_OPT` for this process, unless it is set or numba is
    imported already (numba reads it at its import)."""
    import os

    if "numba" not in sys.modules:
        os.environ.setdefault("NUMBA_OPT", COMPILE_OPT)


def main() -> int:
    """``python -m fullcar.compiling``: compile in stages (at :data:`COMPILE_OPT`), progress
    on stdout, one line each; the process ends with its parent."""
    use_compile_opt()
    _exit_with_parent()
    # The package's module, not this one: run as ``-m`` this file is ``__main__``, a second
    # module whose ``_noticed`` the library's notice never reads (it said on stderr that it
    # compiles, beside this report).
    from fullcar import compiling

    total = compiling.compile_stages(lambda line: print(line, flush=True))
    print(f"done {total:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

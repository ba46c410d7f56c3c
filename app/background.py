"""Work off the session's event loop: a dashboard update and the heavy views (sweeps, the
seed explorer, estimates) run in worker threads; what they give is shown back on the loop.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from typing import Any

import panel as pn

from app.state import Result, compute

_log = logging.getLogger("fullcar.dashboard")


def compute_or_error(snapshot: tuple) -> Result | str:
    """compute() for a snapshot (settings, vehicle, recording, offset_s, align, event,
    noise_rms), or the sentence that says why not. Never raises: it runs in a worker thread."""
    settings, vehicle, recording, offset_s, align, event, noise_rms = snapshot
    try:
        return compute(settings, vehicle, recording, offset_s=offset_s, align=align,
                       event=event, noise_rms=noise_rms)
    except ValueError as exc:  # an implausible setting: say so, keep the last views
        return f"Not simulated: {exc}"
    except MemoryError:
        return ("Not simulated: this setting needs more memory than the server has free; "
                "shorten the road or raise the speed, and try again.")
    except Exception as exc:  # a bug, not the user's doing: say so plainly, log it
        _log.exception("dashboard update failed")
        return (f"Not simulated: an internal error ({type(exc).__name__}); the views show "
                "the last setting. Please report it with the scenario JSON (Downloads).")


async def run_off_loop(work: Callable[[], Any], show: Callable[[Any], None],
                       say: Callable[[str], None], busy: Callable[[bool], None]) -> None:
    """Run ``work()`` in a worker thread, then ``show(result)`` — or ``say(message)`` for a
    refused input — back on the session's event loop under its document lock (a model
    changed from anywhere else would race the session). ``busy(flag)`` marks the view as
    computing. Without a server (tests, notebooks) the callbacks run at once."""
    doc = pn.state.curdoc

    def on_loop(fn: Callable[[], None]) -> None:
        if doc is not None and doc.session_context:
            doc.add_next_tick_callback(fn)
        else:
            fn()
    busy(True)
    try:
        result = await asyncio.to_thread(work)
    except ValueError as exc:
        message = str(exc)   # exc is gone once the except block ends

        def refused() -> None:
            say(message)
            busy(False)
        on_loop(refused)
        return

    def done() -> None:
        show(result)
        busy(False)
    on_loop(done)

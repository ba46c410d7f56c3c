"""Work off the session's event loop: a dashboard update and the heavy views (sweeps, the
seed explorer, estimates) run in worker threads; what they give is shown back on the loop.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

import panel as pn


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

"""Running a test's coroutine in an event loop of its own."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Coroutine
from typing import Any


def run_fresh(coroutine: Coroutine[Any, Any, Any]) -> Any:
    """``asyncio.run(coroutine)``; on a thread of its own where this thread has a loop
    running already: Playwright's sync API (tests/ui) leaves one running in the process, and
    ``asyncio.run`` refuses to run then (the suite's order, tests/ui last, hid it)."""
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return asyncio.run(coroutine)
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["value"] = asyncio.run(coroutine)
        except BaseException as exc:   # (raised again on the test's thread)
            box["error"] = exc

    thread = threading.Thread(target=run, name="test-fresh-loop")
    thread.start()
    thread.join()
    if "error" in box:
        raise box["error"]
    return box.get("value")

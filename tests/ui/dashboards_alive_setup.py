"""A `panel serve --setup` script for tests/ui/test_session_memory.py: every 0.5 s, after a
full collection, the server prints how many Dashboards are alive (when it changes)."""

import gc
import threading
import time


def _count() -> None:
    last = None
    while True:
        time.sleep(0.5)
        gc.collect()
        alive = sum(1 for o in gc.get_objects() if type(o).__name__ == "Dashboard")
        if alive != last:
            print(f"dashboards alive: {alive}", flush=True)
            last = alive


threading.Thread(target=_count, daemon=True, name="test-dashboards-alive").start()

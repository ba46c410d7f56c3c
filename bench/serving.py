"""What the browser benchmarks share: `panel serve app/` on a free port, Chromium's flags and
the JavaScript that times data arriving in the page."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("FULLCAR_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-dev-shm-usage"]
READY_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
            "Bokeh.documents[0].get_model_by_name('trace_current') && "
            "Bokeh.documents[0].get_model_by_name('trace_current').data.y.length > 0")
WATCH_JS = """() => {
  const doc = Bokeh.documents[0];
  window.__changed = {};
  for (const name of ['trace_current', 'energy_bars']) {
    doc.get_model_by_name(name).properties.data.change.connect(
      () => { window.__changed[name] = performance.now(); });
  }
}"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def dashboard_server(*extra: str, env: dict | None = None, app: str = "app"
                     ) -> Iterator[tuple[subprocess.Popen, str]]:
    """`panel serve app/` on 127.0.0.1 and a free port; yields (process, app URL). The
    solver's kernels are compiled here first where they are not yet (right after an
    install); the server loads them from numba's cache as it always does. ``app``: another
    app directory under the repository (bench/floor_app), served the same way."""
    import fullcar
    fullcar.warm_up()
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "panel", "serve", f"{app}/", "--port", str(port), "--address",
         "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}", "--liveness",
         "--setup", "app/server_setup.py", "--websocket-max-message-size",
         str(8 * 1024 * 1024), *extra],   # as `fullcar serve` runs it
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(120):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/liveness", timeout=1)
                break
            except OSError:
                time.sleep(0.5)
        yield proc, f"http://127.0.0.1:{port}/{Path(app).name}"
    finally:
        proc.terminate()
        proc.wait(10)


def cpu_seconds(pids: list[int]) -> dict[int, float]:
    """User + system CPU seconds each process has used so far (/proc; gone ones left out)."""
    tick = os.sysconf("SC_CLK_TCK")
    used = {}
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        used[pid] = (int(fields[11]) + int(fields[12])) / tick   # utime, stime
    return used


def cpu_since(before: dict[int, float], pids: list[int]) -> float:
    """CPU seconds ``pids`` used since ``before`` (:func:`cpu_seconds`); a process started
    since counts from 0."""
    now = cpu_seconds(pids)
    return sum(t - before.get(pid, 0.0) for pid, t in now.items())


def chromium_pids() -> list[int]:
    """Every Chromium process on this machine (the browser, its renderers, GPU and helpers)."""
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/comm") as fh:
                    if "chrom" in fh.read():
                        pids.append(int(entry))
            except OSError:
                continue
    return pids


def drag_and_time(page, dx: float, timeout_ms: float = 15000) -> float:
    """Drag the FL pressure slider by ``dx`` px, release, and return ms from the release to
    the last of the traces' and energy bars' data changes (WATCH_JS first; the
    spectrograms have a tab of their own)."""
    handle = page.locator(".slider-pressure_FL .noUi-handle").first
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.evaluate("() => { window.__changed = {}; }")
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx, y, steps=3)
    t_up = page.evaluate("() => performance.now()")
    page.mouse.up()
    page.wait_for_function("() => Object.keys(window.__changed).length === 2",
                           timeout=timeout_ms)
    return page.evaluate("() => Math.max(...Object.values(window.__changed))") - t_up

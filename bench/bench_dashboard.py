"""Benchmark: dashboard responsiveness, server side and in a real browser.

Run:  python bench/bench_dashboard.py [--changes 30]

(1) Server-side work per slider change: a Dashboard (no server) gets pressure changes; the
    time from the param change to every Bokeh source updated (one batched simulate() of the
    five cases on screen, energies, spectrograms, modes) — median and 95th percentile.
    Beside it, what the same five cases cost through a loop over scipy.signal.lsim.
(2) Slider release to every plot updated, in headless Chromium (Debian's, via Playwright)
    against `panel serve app/` on a free port: the FL pressure slider is dragged and released;
    the clock runs from the release to the last of the traces', energy bars' and
    spectrogram's data-change events in the browser.
Goals: (1) ≤ 20 ms; (2) ≤ 150 ms median on this machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CHROMIUM = os.environ.get("FULLCAR_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]

WATCH_JS = """() => {
  const doc = Bokeh.documents[0];
  window.__changed = {};
  for (const name of ['trace_current', 'energy_bars', 'spec_current']) {
    const src = doc.get_model_by_name(name);
    src.properties.data.change.connect(() => { window.__changed[name] = performance.now(); });
  }
}"""


def server_side(changes: int) -> tuple[list[float], float]:
    import scipy.signal

    import fullcar
    from app.dashboard import Dashboard
    from fullcar.model import output_matrices

    d = Dashboard()
    times = []
    values = np.linspace(1.0, 3.2, changes)
    for v in values:
        t0 = time.perf_counter()
        d.settings.pressure_FL = float(round(v, 2))
        times.append((time.perf_counter() - t0) * 1e3)
    # The same five cases through lsim, one at a time, for scale.
    t0 = time.perf_counter()
    for sc in d.result.scenarios.values():
        kt = sc.tyre_stiffness
        a, b = fullcar.state_space(sc.vehicle, kt)
        c, dd, _ = output_matrices(sc.vehicle, kt[None], ["body_acc_FL"])
        u = np.stack([d.result.t * 0] * 4, 1)
        scipy.signal.lsim((a, b, c[0], dd[0]), u, d.result.t)
    lsim_ms = (time.perf_counter() - t0) * 1e3
    return times, lsim_ms


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def browser_side(changes: int) -> list[float]:
    from playwright.sync_api import sync_playwright

    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "panel", "serve", "app/", "--port", str(port),
                             "--address", "127.0.0.1", "--allow-websocket-origin",
                             f"127.0.0.1:{port}", "--liveness"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(120):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/liveness", timeout=1)
                break
            except OSError:
                time.sleep(0.5)
        lat = []
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = b.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(f"http://127.0.0.1:{port}/app")
            page.wait_for_function("() => window.Bokeh && Bokeh.documents.length && "
                                   "Bokeh.documents[0].get_model_by_name('trace_current')",
                                   timeout=60000)
            page.wait_for_timeout(1500)
            page.evaluate(WATCH_JS)
            handle = page.locator(".slider-pressure_FL .noUi-handle").first
            for i in range(changes):
                box = handle.bounding_box()
                x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                page.evaluate("() => { window.__changed = {}; }")
                page.mouse.move(x, y)
                page.mouse.down()
                page.mouse.move(x + (25 if i % 2 else -25), y, steps=3)
                t_up = page.evaluate("() => performance.now()")
                page.mouse.up()
                page.wait_for_function("() => Object.keys(window.__changed).length === 3",
                                       timeout=10000)
                done = page.evaluate("() => Math.max(...Object.values(window.__changed))")
                lat.append(done - t_up)
                page.wait_for_timeout(200)
            b.close()
        return lat
    finally:
        proc.terminate()
        proc.wait(10)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--changes", type=int, default=30)
    ap.add_argument("--no-browser", action="store_true")
    args = ap.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}")
    times, lsim_ms = server_side(args.changes)
    print()
    print("| measure | median | 95th percentile | goal |")
    print("|---|---:|---:|---:|")
    print(f"| server-side work per slider change (5 cases) | {statistics.median(times):.1f} ms |"
          f" {np.percentile(times, 95):.1f} ms | ≤ 20 ms |")
    print(f"| the same 5 simulations via a scipy.signal.lsim loop (no analysis) | "
          f"{lsim_ms:.1f} ms | — | — |")
    if not args.no_browser and Path(CHROMIUM).exists():
        lat = browser_side(args.changes)
        print(f"| slider release → every plot updated, headless Chromium | "
              f"{statistics.median(lat):.0f} ms | {np.percentile(lat, 95):.0f} ms | "
              "≤ 150 ms median |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Load test: 10 concurrent browser sessions moving sliders and uploading, then 100 sessions
opened and closed, against `panel serve app/` on this machine (loopback only).

Run:  python bench/bench_load.py [--sessions 10] [--seconds 120] [--cycles 100]

Phase 1: ``--sessions`` pages in headless Chromium (Debian's, via Playwright) stay open; round
robin, one drags its FL pressure slider and the time from release to its traces', energy
bars' and spectrogram's data arriving is recorded; every 10th action uploads the example
recording instead. Errors (console errors, page errors, timeouts) are counted.
Phase 2: ``--cycles`` sessions are opened (page loaded) and closed one after another; the
server's resident memory is read from /proc before (after a warm-up) and after (once Bokeh
has discarded the closed sessions).
Goals: no errors, p95 update latency ≤ 1 s, memory back within 50 MB after phase 2.
Every loop is bounded in count and time and stops by itself.
"""

from __future__ import annotations

import argparse
import os
import platform
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("FULLCAR_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        "--disable-dev-shm-usage"]
WATCH_JS = """() => {
  const doc = Bokeh.documents[0];
  window.__changed = {};
  for (const name of ['trace_current', 'energy_bars', 'spec_current']) {
    doc.get_model_by_name(name).properties.data.change.connect(
      () => { window.__changed[name] = performance.now(); });
  }
}"""
READY_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
            "Bokeh.documents[0].get_model_by_name('trace_current') && "
            "Bokeh.documents[0].get_model_by_name('trace_current').data.y.length > 0")


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sessions", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--cycles", type=int, default=100)
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    port = _free_port()
    env = {**os.environ, "FULLCAR_DATA_DIR": tempfile.mkdtemp(prefix="fullcar-load-")}
    server = subprocess.Popen(
        [sys.executable, "-m", "panel", "serve", "app/", "--port", str(port), "--address",
         "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}", "--liveness",
         "--check-unused-sessions", "1000", "--unused-session-lifetime", "1000"],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}/app"
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}; server pid {server.pid}")
    try:
        for _ in range(120):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/liveness", timeout=1)
                break
            except OSError:
                time.sleep(0.5)
        latencies, errors, uploads = [], [], 0
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            pages = []
            for i in range(args.sessions):
                ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
                page = ctx.new_page()
                page.on("console", lambda m, i=i: errors.append(f"{i}: {m.text}")
                        if m.type == "error" else None)
                page.on("pageerror", lambda e, i=i: errors.append(f"{i}: {e}"))
                page.goto(url)
                page.wait_for_function(READY_JS, timeout=90000)
                page.evaluate(WATCH_JS)
                pages.append(page)
            t_end = time.time() + args.seconds
            k = 0
            while time.time() < t_end and k < 100_000:
                page = pages[k % len(pages)]
                try:
                    if k % 10 == 9:
                        page.locator(".recording-dropper input[type=file]").first \
                            .set_input_files(str(ROOT / "static" / "example_drive.csv"))
                        uploads += 1
                    else:
                        handle = page.locator(".slider-pressure_FL .noUi-handle").first
                        box = handle.bounding_box()
                        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                        page.evaluate("() => { window.__changed = {}; }")
                        page.mouse.move(x, y)
                        page.mouse.down()
                        page.mouse.move(x + (20 if (k // len(pages)) % 2 else -20), y, steps=2)
                        t_up = page.evaluate("() => performance.now()")
                        page.mouse.up()
                        page.wait_for_function(
                            "() => Object.keys(window.__changed).length === 3", timeout=15000)
                        done = page.evaluate("() => Math.max(...Object.values(window.__changed))")
                        latencies.append(done - t_up)
                except Exception as exc:  # a timeout or a broken page counts as an error
                    errors.append(f"{k}: {type(exc).__name__}: {str(exc)[:120]}")
                k += 1
            for page in pages:
                page.context.close()
            # Phase 2: sessions opened and closed.
            time.sleep(5)
            warm = browser.new_context().new_page()
            warm.goto(url)
            warm.wait_for_function(READY_JS, timeout=90000)
            warm.context.close()
            time.sleep(5)
            before = rss_mb(server.pid)
            for _ in range(args.cycles):
                ctx = browser.new_context()
                page = ctx.new_page()
                page.goto(url)
                page.wait_for_function(READY_JS, timeout=90000)
                ctx.close()
            time.sleep(8)  # Bokeh discards unused sessions after a second here
            after = rss_mb(server.pid)
            browser.close()
    finally:
        server.terminate()
        server.wait(10)
    lat = np.array(latencies)
    print()
    print("| measure | value | goal |")
    print("|---|---:|---:|")
    print(f"| concurrent sessions, duration | {args.sessions}, {args.seconds:.0f} s | 10, a few "
          "minutes |")
    print(f"| slider updates / uploads | {lat.size} / {uploads} | — |")
    if lat.size:
        print(f"| update latency median / p95 | {statistics.median(lat):.0f} ms / "
              f"{np.percentile(lat, 95):.0f} ms | p95 ≤ 1000 ms |")
    print(f"| errors | {len(errors)} | 0 |")
    print(f"| server memory before → after {args.cycles} sessions opened and closed | "
          f"{before:.0f} → {after:.0f} MB ({after - before:+.0f} MB) | within 50 MB |")
    for e in errors[:10]:
        print("error:", e)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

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
import statistics
import tempfile
import time

import numpy as np
from serving import (
    CHROMIUM,
    CHROMIUM_ARGS,
    READY_JS,
    ROOT,
    WATCH_JS,
    dashboard_server,
    drag_and_time,
)


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sessions", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--cycles", type=int, default=100)
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    env = {**os.environ, "FULLCAR_DATA_DIR": tempfile.mkdtemp(prefix="fullcar-load-")}
    # Bokeh discards a closed session after a second here (default: minutes), so phase 2
    # measures what is left once sessions are gone.
    with dashboard_server("--check-unused-sessions", "1000", "--unused-session-lifetime",
                          "1000", env=env) as (server, url), sync_playwright() as p:
        print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
              f"{platform.python_version()}; server pid {server.pid}")
        latencies, errors, uploads = [], [], 0
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        pages = []
        for i in range(args.sessions):
            ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
            page = ctx.new_page()
            page.on("console", lambda m, i=i: errors.append(f"{i}: {m.text} {m.location}")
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
                    latencies.append(drag_and_time(page, 20 if (k // len(pages)) % 2 else -20))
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
        time.sleep(8)
        after = rss_mb(server.pid)
        browser.close()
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

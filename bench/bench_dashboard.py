"""Benchmark: dashboard responsiveness, server side and in a real browser.

Run:  python bench/bench_dashboard.py [--changes 30]

(1) Server-side work per slider change: a Dashboard (no server) gets pressure changes; the
    time from the param change to every Bokeh source updated (one batched simulate() of the
    five cases on screen, energies, spectrograms, modes) — median and 95th percentile.
    Beside it, what the same five cases cost through a loop over scipy.signal.lsim.
(2) Slider release to every plot updated, in headless Chromium (Debian's, via Playwright)
    against `panel serve app/` on a free port: the FL pressure slider is dragged and released;
    the clock runs from the release to the last of the traces' and energy bars' data-change
    events in the browser (the spectrograms have a tab of their own).
Goals: (1) ≤ 20 ms; (2) ≤ 150 ms median on this machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from serving import (  # noqa: E402
    CHROMIUM,
    CHROMIUM_ARGS,
    READY_JS,
    WATCH_JS,
    dashboard_server,
    drag_and_time,
)


def server_side(changes: int) -> tuple[list[float], float]:
    import scipy.signal
    import threadpoolctl

    import fullcar
    from app.dashboard import Dashboard
    from app.server_lifecycle import BLAS_THREADS
    from fullcar.model.equations import output_matrices

    # As the server runs it (app/server_lifecycle.py): BLAS on one thread per product.
    threadpoolctl.threadpool_limits(limits=BLAS_THREADS, user_api="blas")
    d = Dashboard()
    times = []
    values = np.linspace(1.0, 3.2, changes)
    for v in values:
        t0 = time.perf_counter()
        d.session.settings.pressure_FL = float(round(v, 2))
        times.append((time.perf_counter() - t0) * 1e3)
    # The same five cases through lsim, one at a time, for scale.
    t0 = time.perf_counter()
    for sc in d.session.result.scenarios.values():
        kt = sc.tyre_stiffness
        a, b = fullcar.state_space(sc.vehicle, kt)
        c, dd, _ = output_matrices(sc.vehicle, kt[None], ["body_acc_FL"])
        u = np.stack([d.session.result.t * 0] * 4, 1)
        scipy.signal.lsim((a, b, c[0], dd[0]), u, d.session.result.t)
    lsim_ms = (time.perf_counter() - t0) * 1e3
    return times, lsim_ms


def browser_side(changes: int) -> list[float]:
    from playwright.sync_api import sync_playwright

    lat = []
    with dashboard_server() as (_proc, url), sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = b.new_page(viewport={"width": 1500, "height": 1100})
        page.goto(url)
        page.wait_for_function(READY_JS, timeout=60000)
        page.wait_for_timeout(1500)
        page.evaluate(WATCH_JS)
        for i in range(changes):
            lat.append(drag_and_time(page, 25 if i % 2 else -25))
            page.wait_for_timeout(200)
        b.close()
    return lat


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

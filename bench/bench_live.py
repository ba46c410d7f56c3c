"""Browser benchmark: does the dashboard feel live? First view and plots that follow a drag.

Run:  python bench/bench_live.py [--sessions 5] [--drags 3] [--drag-seconds 2]

Against `panel serve app/` (as `fullcar serve` runs it) on a free port, in headless Chromium
(Debian's, via Playwright):
(1) first view: the time from opening the page to the first simulated data in the page, for the
    first session after the server starts (cold) and for ``--sessions`` new sessions after it
    (warm, median; each in a new browser profile, nothing cached; opened one right after the
    other, the goal's row, and again each right after one of the floor's, below, the
    dashboard's server idle meanwhile), and for as many new tabs of one profile that has
    visited before (a returning user); the time to the page complete (the measured
    recordings' card, filled once the page has loaded); the bytes transferred.
(2) live drag: the FL pressure slider is held and moved for ``--drag-seconds`` (one 0.05 bar
    step every 50 ms, as a hand would), then released, two ways: by Playwright's mouse,
    whose every move waits for the page to take it (so the renderer's time per update
    paces the moves: at most 1000 / (50 ms + that wait) moves a second), and by mouse events
    dispatched in the page every 16 ms, the position one step further every 50 ms (a hand
    that does not wait: the moves the page has not taken yet merge, as a real mouse's do).
    Counted in the browser: how often the traces' data changed during the drag (updates per
    second), and the time from the release to the last change. Checked: the last drawn
    energy change equals the one :func:`app.session.compute.compute` gives for the released
    value (the released value is drawn last), after each kind.
(3) the floor: the same warm first view and drags of bench/floor_app (one figure with a trace
    of as many points as the dashboard draws per trace, one slider whose moves send it new
    data; served the same way, its server up beside the dashboard's), the least a Panel page
    with live data costs on this machine and with this benchmark's mouse (Playwright's moves
    wait for the page), and the dashboard's first view as a multiple of it. The floor's first
    views alternate with the dashboard's second row, so that ratio compares two pages timed
    in the same phase of the machine (whose speed wanders by up to 2x within minutes). For
    both, the CPU seconds the server and Chromium (all its processes) used from opening the
    page to the first data — on a machine where the browser and the server share the cores,
    their sum over the cores bounds the time from below.
Goals (issue 15): ≥ 10 updates/s during the drag; release → last draw ≤ 200 ms; first view
≤ 1.5 s warm (median), ≤ 3 s cold.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from serving import (  # noqa: E402
    CHROMIUM,
    CHROMIUM_ARGS,
    READY_JS,
    chromium_pids,
    cpu_seconds,
    cpu_since,
    dashboard_server,
)

COUNT_JS = """() => {
  window.__draws = [];
  if (window.__counting) return;   // one listener per page: each drag would add another
  window.__counting = true;
  Bokeh.documents[0].get_model_by_name('trace_current').properties.data.change.connect(
    () => { window.__draws.push(performance.now()); });
}"""
"""Collects the times the current setting's trace changed, from the first drag on; before
2026-12-17 a listener was added per drag, so a page's second drag counted each change twice,
its third three times (the "warm-up" the earlier notes reported)."""


COMPLETE_JS = ("() => Bokeh.documents.length > 0 && [...Bokeh.documents[0].all_models].some("
               "m => m.constructor.__name__ === 'FileDropper')")
"""The page complete: the measured recordings' card (filled once the page has loaded) in it."""
COMPLETE: list[float] = []
"""Seconds from opening the page to :data:`COMPLETE_JS`, one per :func:`first_view` call."""
CPU: list[tuple[float, float]] = []
"""(server, Chromium) CPU seconds from opening the page to the first data, one per call."""


def first_view(browser, url: str, ctx=None, server_pid: int | None = None,
               complete: bool = True) -> tuple[float, int]:
    """Seconds from opening the page to the first data (and, in :data:`COMPLETE`, to the
    page complete; in :data:`CPU`, the server's and Chromium's CPU seconds to the first
    data); bytes transferred. Each call is a new session in a new browser profile (nothing
    cached), or, given ``ctx``, a new tab of that profile (a returning user: the browser's
    HTTP and code caches kept). ``complete=False``: a page without the late part (the
    floor)."""
    own = ctx is None
    if own:
        ctx = browser.new_context(viewport={"width": 1366, "height": 768})
    page = ctx.new_page()
    received = [0]
    page.on("response", lambda r: received.__setitem__(0, received[0] + int(
        r.headers.get("content-length", "0") or 0)))
    server = [server_pid] if server_pid else []
    cpu0 = cpu_seconds(server + chromium_pids())
    t0 = time.perf_counter()
    page.goto(url)
    page.wait_for_function(READY_JS, timeout=90000, polling=20)
    elapsed = time.perf_counter() - t0
    CPU.append((cpu_since(cpu0, server), cpu_since(cpu0, chromium_pids())))
    if complete:
        page.wait_for_function(COMPLETE_JS, timeout=90000, polling=20)
        COMPLETE.append(time.perf_counter() - t0)
    if own:
        ctx.close()
    else:
        page.close()
    return elapsed, received[0]


def ready_page(browser, url: str):
    """A page of ``url`` in a new browser profile, once its first data is in (for drags)."""
    page = browser.new_context(viewport={"width": 1366, "height": 768}).new_page()
    page.goto(url)
    page.wait_for_function(READY_JS, timeout=90000)
    return page


@dataclass
class Measured:
    """What :func:`main` measured: first views (s, with bytes where timed so) of each row,
    their CPU (server, Chromium), and the drags' counts (:func:`_draws_between`)."""

    cold: float
    cold_bytes: int
    warm: list[tuple[float, int]]
    warm_cpu: list[tuple[float, float]]
    spaced: list[tuple[float, int]]
    spaced_complete: list[float]
    floor: list[float]
    floor_cpu: list[tuple[float, float]]
    back: list[tuple[float, int]]
    drags: list[dict]
    hands: list[dict]
    floor_moves: list[dict]
    floor_hands: list[dict]
    last_ok: bool


def floor_drags(browser, url: str, drags: int, seconds: float) -> tuple[list[dict], list[dict]]:
    """bench/floor_app's drags at ``url``, by Playwright's mouse and by the page's events."""
    page = ready_page(browser, url)
    moves = [drag(page, seconds) for _ in range(drags)]
    hands = [hand_drag(page, seconds) for _ in range(drags)]
    page.context.close()
    return moves, hands


def slider_value(page) -> float:
    title = page.locator(".slider-pressure_FL .bk-slider-title").first.inner_text()
    return float(re.search(r":\s*(\d+(?:\.\d+)?)", title).group(1))


def drag(page, seconds: float) -> dict:
    """Hold the FL slider and move it for ``seconds`` by Playwright's mouse (each move waits
    for the page to take it); the browser's draw times."""
    direction = toward_the_far_end(page)
    handle = page.locator(".slider-pressure_FL .noUi-handle").first
    box = handle.bounding_box()
    track = page.locator(".slider-pressure_FL .noUi-target").first.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    px_per_step = track["width"] * 0.05 / (3.5 - 0.8)   # one 0.05 bar step of 0.8 … 3.5 bar
    page.evaluate(COUNT_JS)
    page.mouse.move(x, y)
    page.mouse.down()
    t_down = page.evaluate("() => performance.now()")
    steps = int(seconds / 0.05)
    for i in range(1, steps + 1):
        page.mouse.move(x + direction * px_per_step * i, y)
        page.wait_for_timeout(50)   # a hand's pace, not a wait for the server
    t_up = page.evaluate("() => performance.now()")
    page.mouse.up()
    return _draws_between(page, t_down, t_up)


HAND_JS = """(el, a) => new Promise(resolve => {
  // noUiSlider (BokehJS's slider) listens for mouse events in Chromium; it starts a drag on
  // the handle's touch area and follows moves anywhere in the document.
  const r = el.getBoundingClientRect(); const x0 = r.x + r.width / 2, y = r.y + r.height / 2;
  const ev = (type, x) => new MouseEvent(type, {bubbles: true, composed: true,
      cancelable: true, clientX: x, clientY: y, buttons: type === 'mouseup' ? 0 : 1,
      button: 0, view: window});
  el.dispatchEvent(ev('mousedown', x0));
  const t_down = performance.now(); let x = x0;
  const id = setInterval(() => {
    const dt = performance.now() - t_down;
    x = x0 + a.direction * a.px_per_step * Math.floor(dt / 50);
    el.dispatchEvent(ev('mousemove', x));
    if (dt >= a.seconds * 1000) {
      clearInterval(id);
      const t_up = performance.now();
      el.dispatchEvent(ev('mouseup', x));
      resolve({t_down, t_up});
    }
  }, 16);
})"""
"""A drag by mouse events dispatched in the page: the handle one 0.05 bar step further every
50 ms, an event every 16 ms (a mouse's rate) whether or not the page has taken the last."""


def toward_the_far_end(page) -> int:
    """+1 or -1: the direction in which the FL slider has the longer way to go."""
    return 1 if slider_value(page) < (0.8 + 3.5) / 2 else -1


def hand_drag(page, seconds: float) -> dict:
    """:data:`HAND_JS` for ``seconds`` on the FL slider; the browser's draw times."""
    area = page.locator(".slider-pressure_FL .noUi-touch-area").first
    track = page.locator(".slider-pressure_FL .noUi-target").first.bounding_box()
    page.evaluate(COUNT_JS)
    times = area.evaluate(HAND_JS, {"seconds": seconds, "direction": toward_the_far_end(page),
                                    "px_per_step": track["width"] * 0.05 / (3.5 - 0.8)})
    return _draws_between(page, times["t_down"], times["t_up"])


def _draws_between(page, t_down: float, t_up: float) -> dict:
    """Once no draw has come for 1.5 s: the draws per second between ``t_down`` and
    ``t_up`` (page ms), and the ms from ``t_up`` to the last draw."""
    page.wait_for_function("() => window.__draws.length > 0 && performance.now() - "
                           "window.__draws[window.__draws.length - 1] > 1500", timeout=30000,
                           polling=100)
    draws = page.evaluate("() => window.__draws")
    during = [t for t in draws if t_down <= t <= t_up]
    return {"updates_per_s": len(during) / ((t_up - t_down) / 1000),
            "release_to_last_ms": max(0.0, draws[-1] - t_up), "draws": len(draws)}


def released_value_drawn(page) -> bool:
    """The bars' current-setting delta equals the library's for the slider's value."""
    from app.session.compute import compute
    from app.session.settings import Settings, VehicleSettings

    value = slider_value(page)
    drawn = page.evaluate("() => Array.from(Bokeh.documents[0].get_model_by_name("
                          "'energy_bars').data.delta)")
    expected = compute(Settings(pressure_FL=value), VehicleSettings().vehicle()).deltas
    want = expected["current"][0]
    return any(abs(d - want) < 1e-6 * max(1.0, abs(want)) for d in drawn)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sessions", type=int, default=5)
    ap.add_argument("--drags", type=int, default=3)
    ap.add_argument("--drag-seconds", type=float, default=2.0)
    ap.add_argument("--serve-args", default="", help="extra `panel serve` flags to compare")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    env = {**os.environ, "FULLCAR_DATA_DIR": tempfile.mkdtemp(prefix="fullcar-live-")}
    serve_args = args.serve_args.split()
    with dashboard_server(*serve_args, env=env) as (server, url), \
            dashboard_server(app="bench/floor_app") as (floor_server, floor_url), \
            sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        cold, cold_bytes = first_view(browser, url, server_pid=server.pid)
        warm = [first_view(browser, url, server_pid=server.pid) for _ in range(args.sessions)]
        warm_cpu = CPU[1:1 + args.sessions]
        first_view(browser, floor_url, complete=False)   # the floor's cold: not counted
        spaced, spaced_complete, floor, floor_cpu = [], [], [], []
        for _ in range(args.sessions):
            # The floor and the dashboard alternately, so both are timed in the same phase of
            # the machine. The floor's session (~1 s) leaves the dashboard's server idle: a
            # user arriving at a server that has finished with the last one (the next
            # session's page, made once a page has loaded, app/server/spare.py, is ready).
            floor.append(first_view(browser, floor_url, server_pid=floor_server.pid,
                                    complete=False)[0])
            floor_cpu.append(CPU[-1])
            spaced.append(first_view(browser, url))
            spaced_complete.append(COMPLETE[-1])
        returning = browser.new_context(viewport={"width": 1366, "height": 768})
        first_view(browser, url, returning)          # the profile's first visit, not counted
        back = [first_view(browser, url, returning) for _ in range(args.sessions)]
        returning.close()
        page = ready_page(browser, url)
        drags = [drag(page, args.drag_seconds) for _ in range(args.drags)]
        last_ok = released_value_drawn(page)
        hands = [hand_drag(page, args.drag_seconds) for _ in range(args.drags)]
        last_ok = last_ok and released_value_drawn(page)
        page.context.close()
        floor_moves, floor_hands = floor_drags(browser, floor_url, args.drags,
                                               args.drag_seconds)
        browser.close()
    report(args, Measured(cold, cold_bytes, warm, warm_cpu, spaced, spaced_complete, floor,
                          floor_cpu, back, drags, hands, floor_moves, floor_hands, last_ok))
    return 0


def report(args, m: Measured) -> None:
    """The table: what :func:`main` measured, beside the goals."""
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}")
    print()
    print("| measure | value | goal |")
    print("|---|---:|---:|")
    print(f"| first view, cold (first session after the start) | {m.cold:.2f} s | ≤ 3 s |")
    warm_s = statistics.median(w[0] for w in m.warm)
    print(f"| first view, warm (median of {args.sessions}) | {warm_s:.2f} s | ≤ 1.5 s |")
    floor_s = statistics.median(m.floor)
    spaced_s = statistics.median(w[0] for w in m.spaced)
    print(f"| floor: bench/floor_app (one figure, one slider), warm (median of "
          f"{args.sessions}, each before one of the dashboard's below) | {floor_s:.2f} s | — |")
    print(f"| first view, warm: dashboard / floor | {warm_s / floor_s:.2f} | — |")
    for name, cpu in (("dashboard", m.warm_cpu), ("floor", m.floor_cpu)):
        print(f"| CPU to the first view, warm, {name}: server / Chromium (median) | "
              f"{statistics.median(c[0] for c in cpu):.2f} s / "
              f"{statistics.median(c[1] for c in cpu):.2f} s | — |")
    complete = COMPLETE[1:1 + args.sessions]
    print(f"| page complete, warm (the recordings' drop zone in it; median of "
          f"{args.sessions}) | {statistics.median(complete):.2f} s | — |")
    print(f"| first view, warm, each after one of the floor's (its server idle ~1 s; median "
          f"of {args.sessions}) | {spaced_s:.2f} s | — |")
    print(f"| the same: dashboard / floor, timed alternately | {spaced_s / floor_s:.2f} | — |")
    print(f"| page complete, warm, each after one of the floor's (median of {args.sessions}) "
          f"| {statistics.median(m.spaced_complete):.2f} s | — |")
    print(f"| first view, warm, a returning browser (new tab, its caches kept; median of "
          f"{args.sessions}) | {statistics.median(w[0] for w in m.back):.2f} s | — |")
    print(f"| bytes transferred, first view | {m.cold_bytes / 1e6:.2f} MB | — |")
    def each(runs: list[dict]) -> str:
        return " ".join(f"{d['updates_per_s']:.1f}" for d in runs)
    for how, mine, floors in (("Playwright's mouse", m.drags, m.floor_moves),
                              ("the page's mouse events", m.hands, m.floor_hands)):
        print(f"| updates per second during a {args.drag_seconds:g} s drag, {how} (median "
              f"of {args.drags}) | {statistics.median(d['updates_per_s'] for d in mine):.1f} "
              "| ≥ 10 |")
        print(f"| floor: the same | "
              f"{statistics.median(d['updates_per_s'] for d in floors):.1f} | — |")
        print(f"| each drag, {how}: dashboard / floor | {each(mine)} / {each(floors)} | — |")
    print(f"| release → last draw (median of all drags) | "
          f"{statistics.median(d['release_to_last_ms'] for d in m.drags + m.hands):.0f} ms | "
          "≤ 200 ms |")
    print(f"| the released value drawn last | {'yes' if m.last_ok else 'NO'} | yes |")


if __name__ == "__main__":
    raise SystemExit(main())

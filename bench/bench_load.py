"""Load test: 10 concurrent browser sessions moving sliders and uploading, then 100 sessions
opened and closed, against `panel serve app/` on this machine (loopback only).

Run:  python bench/bench_load.py [--sessions 10] [--seconds 120] [--cycles 100]

Phase 1: ``--sessions`` pages in headless Chromium (Debian's, via Playwright) stay open; round
robin, one drags its FL pressure slider and the time from release to its traces', energy
bars' and spectrogram's data arriving is recorded; every 10th action uploads the example
recording instead. Errors (console errors, page errors, timeouts) are counted.
One more session is hostile (``--no-hostile`` leaves it out): on its turns it fires, without
waiting for the answers, the heaviest legitimate setting (1 km/h over a 5 m plank, STFT windows
of 4 s at 95 % overlap), a random road whose run would exceed the limit, a 60-byte CSV whose time
column jumps (it would expand to 100 M samples), a file over the upload limit sent with the
page's own limits lifted, a sweep, and (issue 32) raw HTTP abuse: a 50 MB announced request
body, 20 parallel POSTs to /login, 10 half-sent requests left open, and a pathological upload
(rows of one number: 2 bytes a row, 40 MB, inside the upload limit of 48 MB). Its actions are
not timed; the others' p95 must hold, and /liveness, polled every 0.5 s by a thread, must
answer within 1 s.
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
import tempfile
import threading
import time
import urllib.parse
import urllib.request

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


UPLOAD_LIMIT_MB = 48   # the server's limit in this bench; the hostile file exceeds it
PATHOLOGICAL_MB = 40   # issue 32: a 40 MB file of one-number rows, inside the limit
HEAVY_QUERY = ("?speed_kmh=1&bump_length=5&bump_height=0.2&window_s=4&overlap=0.95",
               "?road=random%20road%20(ISO%208608)&road_length=500&speed_kmh=1")
LIFT_PAGE_LIMITS = """() => { for (const m of Bokeh.documents[0].all_models)
  if (m.constructor.__name__ === 'FileDropper') { m.max_file_size = null;
    m.max_total_file_size = null; } }"""


def hostile_files(folder: str) -> tuple[str, str]:
    """An expanding CSV (one time jump) and one over the upload limit."""
    expanding = os.path.join(folder, "expanding.csv")
    with open(expanding, "w") as fh:
        fh.write("t,a\n0,1\n0.001,2\n0.002,3\n100000,4\n")
    big = os.path.join(folder, "big.csv")
    with open(big, "w") as fh:
        rows = UPLOAD_LIMIT_MB * 1024 * 1024 // 8 + 50_000
        fh.write("t,a\n" + "".join(f"{i / 1000:.3f},{i % 9}\n" for i in range(rows)))
    return expanding, big


def pathological_file(folder: str, mb: float = PATHOLOGICAL_MB) -> str:
    """Rows of one number (2 bytes a row), ``mb`` MB inside the upload limit (generated in the
    run's temporary folder, never committed): 13 s and +850 MB of import for 40 MB before
    issue 32."""
    path = os.path.join(folder, "one-number-rows.csv")
    with open(path, "wb") as fh:
        fh.write(b"a\n" + b"1\n" * (int(mb * 1e6) // 2))
    return path


HELD: list[socket.socket] = []   # the half-sent requests (the server should close them)


def raw_abuse(url: str, kind: str) -> None:
    """The hostile session's HTTP-level actions, straight to the server's port."""
    parts = urllib.parse.urlsplit(url)
    address = (parts.hostname, parts.port)
    if kind == "big body":
        with socket.create_connection(address, timeout=10) as s:
            s.sendall(b"POST /login HTTP/1.1\r\nHost: x\r\nContent-Length: 52428800\r\n\r\n")
            try:
                s.sendall(b"x" * 1_000_000)
            except OSError:
                pass
    elif kind == "parallel guesses":
        def guess() -> None:
            try:
                urllib.request.urlopen(url.rsplit("/", 1)[0] + "/login",
                                       data=b"username=lab&password=guess", timeout=10)
            except OSError:
                pass
        threads = [threading.Thread(target=guess) for _ in range(20)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(15)
    elif kind == "slow headers":
        for _ in range(10):
            s = socket.create_connection(address, timeout=10)
            s.sendall(b"GET /liveness HTTP/1.1\r\nHost: x\r\nX-Slow: ")
            HELD.append(s)


def liveness_probe(url: str, stop: threading.Event, seconds: list[float],
                   when: list[float] | None = None) -> None:
    """/liveness every 0.5 s until ``stop``; each answer's time (s), 10 s for none, and in
    ``when`` the monotonic time each probe started (to tell which action a slow one followed)."""
    ping = url.rsplit("/", 1)[0] + "/liveness"
    while not stop.wait(0.5):
        t0 = time.monotonic()
        try:
            urllib.request.urlopen(ping, timeout=10).read()
            seconds.append(time.monotonic() - t0)
        except OSError:
            seconds.append(10.0)
        if when is not None:
            when.append(t0)


AFTER_ACTION_S = 5.0
"""A /liveness probe started within this long after a hostile action is counted as its."""


def worst_after(fired: list[tuple[float, str]], when: list[float], live: list[float]
                ) -> dict[str, float]:
    """Per hostile kind, the slowest /liveness answer (s) among the probes started within
    :data:`AFTER_ACTION_S` after an action of that kind."""
    worst: dict[str, float] = {}
    for t_fired, kind in fired:
        for t0, took in zip(when, live):
            if t_fired <= t0 <= t_fired + AFTER_ACTION_S:
                worst[kind] = max(worst.get(kind, 0.0), took)
    return worst


HOSTILE_KINDS = ("heavy setting", "over-long road", "expanding file", "oversized file",
                 "sweep", "big body", "parallel guesses", "slow headers",
                 "pathological upload")


def hostile_action(page, url: str, turn: int, files: tuple[str, ...],
                   only: str | None = None) -> str:
    """One hostile action, fired without waiting for the server's answer; returns its kind
    (``only``: always that kind)."""
    kind = only or HOSTILE_KINDS[turn % len(HOSTILE_KINDS)]
    if kind in ("big body", "parallel guesses", "slow headers"):
        raw_abuse(url, kind)
        return kind
    dropper = page.locator(".recording-dropper input[type=file]").first
    if kind in ("heavy setting", "over-long road"):
        page.goto(url + HEAVY_QUERY[kind != "heavy setting"], wait_until="commit")
    else:
        page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0",
                               timeout=30000)
        if kind == "expanding file":
            dropper.set_input_files(files[0])
        elif kind == "pathological upload":
            dropper.set_input_files(files[2])
        elif kind == "oversized file":
            page.evaluate(LIFT_PAGE_LIMITS)
            dropper.set_input_files(files[1])
        else:   # the sweep views live in their own tab
            page.locator(".view-tabs .bk-tab", has_text="Sweeps").first.click(timeout=10000)
            page.locator(".sweep-compute button").first.click(timeout=10000)
    return kind


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sessions", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--cycles", type=int, default=100)
    ap.add_argument("--no-hostile", action="store_true", help="leave the hostile session out")
    ap.add_argument("--pathological-mb", type=float, default=PATHOLOGICAL_MB,
                    help="size of the hostile session's file of one-number rows (MB)")
    ap.add_argument("--hostile-only", choices=HOSTILE_KINDS, default=None,
                    help="the hostile session fires only this kind of action")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    folder = tempfile.mkdtemp(prefix="fullcar-load-")
    env = {**os.environ, "FULLCAR_DATA_DIR": folder,
           "FULLCAR_UPLOAD_LIMIT_MB": str(UPLOAD_LIMIT_MB)}
    if not args.pathological_mb < UPLOAD_LIMIT_MB:
        ap.error(f"--pathological-mb must be under the bench's upload limit, {UPLOAD_LIMIT_MB}")
    files = (*hostile_files(folder), pathological_file(folder, args.pathological_mb))
    live: list[float] = []
    live_when: list[float] = []
    fired_at: list[tuple[float, str]] = []
    stop_probe = threading.Event()
    hostile_kinds: dict[str, int] = {}
    hostile_errors: list[str] = []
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
        hostile = None
        if not args.no_hostile:
            hostile = browser.new_context(viewport={"width": 1400, "height": 1000}).new_page()
            hostile.goto(url)
            hostile.wait_for_function(READY_JS, timeout=90000)
        probe = threading.Thread(target=liveness_probe, args=(url, stop_probe, live, live_when),
                                 daemon=True)
        probe.start()
        t_end = time.time() + args.seconds
        k = 0
        turns = len(pages) + (hostile is not None)
        while time.time() < t_end and k < 100_000:
            if hostile is not None and k % turns == turns - 1:
                try:
                    t_fired = time.monotonic()
                    kind = hostile_action(hostile, url, k // turns, files, args.hostile_only)
                    hostile_kinds[kind] = hostile_kinds.get(kind, 0) + 1
                    fired_at.append((t_fired, kind))
                except Exception as exc:   # the hostile page's own trouble is not counted
                    hostile_errors.append(f"{type(exc).__name__}: {str(exc)[:100]}")
                k += 1
                continue
            page = pages[k % turns]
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
        stop_probe.set()
        probe.join(15)
        for page in pages + ([hostile] if hostile is not None else []):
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
        held_open = 0
        for s in HELD:   # closed by the server's header timeout (10 s) long since?
            s.settimeout(0.1)
            try:
                held_open += s.recv(1) != b""
            except TimeoutError:
                held_open += 1
            except OSError:
                pass
            s.close()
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
    if live:
        print(f"| /liveness median / p95 / max (every 0.5 s) | {statistics.median(live) * 1e3:.0f}"
              f" / {np.percentile(live, 95) * 1e3:.0f} / {max(live) * 1e3:.0f} ms | ≤ 1000 ms |")
    if HELD:
        print(f"| half-sent requests still open at the end | {held_open} of {len(HELD)} | 0 |")
    if not args.no_hostile:
        fired = ", ".join(f"{n} {kind}" for kind, n in hostile_kinds.items()) or "none"
        print(f"| hostile session's actions (not timed) | {fired} | — |")
        print(f"| pathological upload (one-number rows) | {args.pathological_mb:g} MB | 40 MB |")
        for kind, took in sorted(worst_after(fired_at, live_when, live).items()):
            print(f"| /liveness max within {AFTER_ACTION_S:g} s after a {kind} | "
                  f"{took * 1e3:.0f} ms | ≤ 1000 ms |")
    print(f"| server memory before → after {args.cycles} sessions opened and closed | "
          f"{before:.0f} → {after:.0f} MB ({after - before:+.0f} MB) | within 50 MB |")
    for e in errors[:10]:
        print("error:", e)
    for e in hostile_errors[:5]:
        print("hostile session (not counted):", e)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

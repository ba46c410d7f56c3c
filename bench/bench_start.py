"""Benchmark: how soon `panel serve app/` (the README's command) answers, after an install, later.

Run:  python bench/bench_start.py [--repeats 3] [--fresh-repeats 1] [--floor 3] [--no-browser]
      [--timeline 1]

For each start, the server is spawned exactly as the README says (the `panel` script, only
``--port`` and ``--address`` added), and timed from the spawn:

* answered — the server's first HTTP answer: BokehJS's script, polled every 20 ms (a request
  that makes no session: polling ``/app`` itself would make a session of each answer, and the
  first would take the page made ahead for the browser's; the benchmark did so before
  2026-12-22);
* page — in headless Chromium (Debian's; its tab opened before the spawn), sent to ``/app``
  at that moment: when ``/app``'s HTML arrived, and the page's first data (a later start: the
  dashboard's FL trace) or the first-start page's progress bar (a fresh install), from the
  spawn and from the browser's request;
* preview — a fresh install only: the first-start page's linear preview of Table 3
  (``--preview``; the compile's linear stage must finish first);
* the floor (``--floor N``): bench/floor_app (one figure, one slider: the least a Panel page
  with live data costs, as bench_live.py's floor) started and timed the same way — what
  Panel's import and a bare page take on this machine, below which no start can go.

"Later start": numba's cache as it is (compiled: bench/serving.py compiles it first if not).
"Fresh install": an empty ``NUMBA_CACHE_DIR`` of its own (the server compiles in a child
process, :mod:`app.server.kernels`; the server is stopped once timed, and the child with it).
Goals (issue 34): a fresh install answers within 3 s, first data within 30 s; a later start's
first data within 3 s. The machine's load (1-minute average) is printed beside each run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

from serving import CHROMIUM, CHROMIUM_ARGS, READY_JS, ROOT, free_port

PROGRESS_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && [...Bokeh.documents[0]"
               ".all_models].some(m => m.constructor.__name__ === 'Progress')")
ANSWER_PATH = "/static/js/bokeh.min.js"
"""What the benchmark polls for the server's first answer: a file, no session made."""
PREVIEW_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && [...Bokeh.documents[0]"
              ".all_models].some(m => m.constructor.__name__ === 'Figure')")


def _answered(url: str, proc: subprocess.Popen, t0: float, limit_s: float = 120.0) -> float:
    """Seconds from t0 to the first HTTP 200 of ``url`` (a HEAD request)."""
    while time.perf_counter() - t0 < limit_s:
        try:
            with urllib.request.urlopen(urllib.request.Request(url, method="HEAD"),
                                        timeout=2) as r:
                if r.status == 200:
                    return time.perf_counter() - t0
        except OSError:
            time.sleep(0.02)
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}")
    raise RuntimeError(f"no answer within {limit_s:.0f} s")


def _stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()


def one_start(browser, fresh: bool, preview: bool, app: str = "app") -> dict[str, float]:
    """One start of ``panel serve <app>/``, timed (s from the spawn): answered, html (``/app``'s
    page arrived), page (its first data, or the progress page), request (when the browser
    asked for the page) and (fresh, ``preview``) preview."""
    port = free_port()
    env = dict(os.environ)
    if app != "app":   # (the floor imports app.views.decimation)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    cache = tempfile.mkdtemp(prefix="fullcar-fresh-cache-") if fresh else None
    if cache:
        env["NUMBA_CACHE_DIR"] = cache
    ctx = page = None
    if browser is not None:   # the tab is open before the spawn, as a user's browser is
        ctx = browser.new_context()
        page = ctx.new_page()
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.Popen(["panel", "serve", f"{app}/", "--port", str(port), "--address",
                             "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        base = f"http://127.0.0.1:{port}"
        out = {"load": load, "answered": _answered(base + ANSWER_PATH, proc, t0)}
        if page is not None:
            url = f"{base}/{Path(app).name}"
            out["request"] = time.perf_counter() - t0
            page.goto(url, wait_until="commit")
            out["html"] = time.perf_counter() - t0
            page.wait_for_function(PROGRESS_JS if fresh else READY_JS, timeout=120000,
                                   polling=20)
            out["page"] = time.perf_counter() - t0
            if fresh and preview:
                page.wait_for_function(PREVIEW_JS, timeout=180000, polling=100)
                out["preview"] = time.perf_counter() - t0
        return out
    finally:
        if ctx is not None:
            ctx.close()
        _stop(proc)
        if cache:
            shutil.rmtree(cache, ignore_errors=True)


TIMELINE_LINES = ("Bokeh app running", "WebSocket connection opened", "solver kernels ready",
                  "objects of the start frozen", "page that waited for the solver is filled",
                  "a new session starts in a page made ahead")
"""The server's lines a timeline keeps (its log, ``--log-level info``)."""


def one_timeline(browser) -> list[tuple[float, str]]:
    """One later start, as :func:`one_start` makes it, with its events in order (s from the
    spawn, what): the server's lines of :data:`TIMELINE_LINES`, read as they come, and the
    browser's (the page's HTML, its websocket, its first Bokeh document, its first data)."""
    port = free_port()
    ctx = browser.new_context()
    page = ctx.new_page()
    marks: list[tuple[float, str]] = []
    t0 = time.perf_counter()

    def mark(what: str) -> None:
        marks.append((time.perf_counter() - t0, what))

    proc = subprocess.Popen(["panel", "serve", "app/", "--port", str(port), "--address",
                             "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}",
                             "--log-level", "info"], cwd=ROOT,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"},
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            if any(key in line for key in TIMELINE_LINES):
                mark("server: " + line.strip().split(" INFO ")[-1][:90])

    threading.Thread(target=read, daemon=True).start()
    try:
        base = f"http://127.0.0.1:{port}"
        mark(f"server answered (polled at {_answered(base + ANSWER_PATH, proc, t0):.2f} s)")
        page.on("websocket", lambda _ws: mark("browser: websocket opened"))
        page.goto(base + "/app", wait_until="commit")
        mark("browser: the page's HTML")
        page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0",
                               timeout=60000, polling=20)
        mark("browser: its first Bokeh document")
        page.wait_for_function(READY_JS, timeout=60000, polling=20)
        mark("browser: first data")
        time.sleep(0.3)   # (a server line logged just after is kept)
    finally:
        ctx.close()
        _stop(proc)
    return sorted(marks)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="later starts")
    ap.add_argument("--fresh-repeats", type=int, default=1, help="fresh-install starts")
    ap.add_argument("--floor", type=int, default=0,
                    help="starts of bench/floor_app, alternating with the later starts")
    ap.add_argument("--preview", action="store_true",
                    help="on a fresh install, wait for the linear preview too")
    ap.add_argument("--no-browser", action="store_true", help="time the HTTP answer only")
    ap.add_argument("--timeline", type=int, default=0,
                    help="later starts whose events are printed in order (the server's log "
                         "and the browser's)")
    args = ap.parse_args(argv)
    if shutil.which("panel") is None:
        raise SystemExit("the `panel` script is not on PATH (pip install -e .)")
    import fullcar
    fullcar.warm_up()      # a later start's cache is the compiled one
    runs: list[tuple[str, dict[str, float]]] = []
    pw = browser = None
    if not args.no_browser:
        from playwright.sync_api import sync_playwright
        pw = sync_playwright().start()
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    try:
        for i in range(max(args.repeats, args.floor)):   # alternately: the same phase
            if i < args.floor:
                runs.append(("floor", one_start(browser, False, False, "bench/floor_app")))
            if i < args.repeats:
                runs.append(("later start", one_start(browser, False, args.preview)))
        for _ in range(args.fresh_repeats):
            runs.append(("fresh install", one_start(browser, True, args.preview)))
        for i in range(args.timeline if browser is not None else 0):
            print(f"timeline of a later start ({i + 1}; load {os.getloadavg()[0]:.2f}):")
            for t, what in one_timeline(browser):
                print(f"  {t:6.2f} s  {what}")
    finally:
        if browser is not None:
            browser.close()
            pw.stop()
    print(f"| `panel serve …/` from its spawn ({os.cpu_count()} cores) | answered | page's "
          "HTML | page | page, from the browser's request | preview | load |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for kind, r in runs:
        cells = [f"{r[k]:.2f} s" if k in r else "—" for k in ("answered", "html", "page")]
        cells.append(f"{r['page'] - r['request']:.2f} s" if "page" in r else "—")
        cells.append(f"{r['preview']:.2f} s" if "preview" in r else "—")
        what = {"later start": "`app/`, later start (page: first data)",
                "floor": "`bench/floor_app/` (page: its data)",
                "fresh install": "`app/`, fresh install (page: the progress page)"}[kind]
        print(f"| {what} | {' | '.join(cells)} | {r['load']:.2f} |")
    later = [r["page"] for kind, r in runs if kind == "later start" and "page" in r]
    floor = [r["page"] for kind, r in runs if kind == "floor" and "page" in r]
    if later and floor:   # (the one comparison a user has: a bare Panel page, same machine)
        print(f"a later start's first data / the bare page's, best to best: "
              f"{min(later) / min(floor):.2f}× ({min(later):.2f} s / {min(floor):.2f} s)")
    print("goals: a fresh install answers ≤ 3 s and shows first data ≤ 30 s; a later start's "
          "first data ≤ 3 s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

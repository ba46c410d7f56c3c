"""Benchmark: how soon `panel serve app/` (the README's command) answers, after an install, later.

Run:  python bench/bench_start.py [--repeats 3] [--fresh-repeats 1] [--no-browser]

For each start, the server is spawned exactly as the README says (the `panel` script, only
``--port`` and ``--address`` added), and timed from the spawn:

* answered — the first HTTP 200 of ``/app`` (polled every 20 ms);
* page — in headless Chromium (Debian's), opened at that moment: the page's first data (a later
  start: the dashboard's FL trace) or the first-start page's progress bar (a fresh install);
* preview — a fresh install only: the first-start page's linear preview of Table 3
  (``--preview``; the compile's linear stage must finish first).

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
import time
import urllib.request

from serving import CHROMIUM, CHROMIUM_ARGS, READY_JS, ROOT, free_port

PROGRESS_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && [...Bokeh.documents[0]"
               ".all_models].some(m => m.constructor.__name__ === 'Progress')")
PREVIEW_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && [...Bokeh.documents[0]"
              ".all_models].some(m => m.constructor.__name__ === 'Figure')")


def _answered(url: str, proc: subprocess.Popen, t0: float, limit_s: float = 120.0) -> float:
    """Seconds from t0 to the first HTTP 200 of ``url``."""
    while time.perf_counter() - t0 < limit_s:
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                if r.status == 200:
                    return time.perf_counter() - t0
        except OSError:
            time.sleep(0.02)
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}")
    raise RuntimeError(f"no answer within {limit_s:.0f} s")


def one_start(browser, fresh: bool, preview: bool) -> dict[str, float]:
    """One start, timed (s from the spawn): answered, page, and (fresh, ``preview``) preview."""
    port = free_port()
    env = dict(os.environ)
    cache = tempfile.mkdtemp(prefix="fullcar-fresh-cache-") if fresh else None
    if cache:
        env["NUMBA_CACHE_DIR"] = cache
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.Popen(["panel", "serve", "app/", "--port", str(port), "--address",
                             "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        url = f"http://127.0.0.1:{port}/app"
        out = {"load": load, "answered": _answered(url, proc, t0)}
        if browser is not None:
            ctx = browser.new_context()
            page = ctx.new_page()
            page.goto(url)
            page.wait_for_function(PROGRESS_JS if fresh else READY_JS, timeout=120000,
                                   polling=20)
            out["page"] = time.perf_counter() - t0
            if fresh and preview:
                page.wait_for_function(PREVIEW_JS, timeout=180000, polling=100)
                out["preview"] = time.perf_counter() - t0
            ctx.close()
        return out
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        if cache:
            shutil.rmtree(cache, ignore_errors=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="later starts")
    ap.add_argument("--fresh-repeats", type=int, default=1, help="fresh-install starts")
    ap.add_argument("--preview", action="store_true",
                    help="on a fresh install, wait for the linear preview too")
    ap.add_argument("--no-browser", action="store_true", help="time the HTTP answer only")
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
        for kind, n in (("later start", args.repeats), ("fresh install", args.fresh_repeats)):
            for _ in range(n):
                runs.append((kind, one_start(browser, kind == "fresh install", args.preview)))
    finally:
        if browser is not None:
            browser.close()
            pw.stop()
    print(f"| `panel serve app/` from its spawn ({os.cpu_count()} cores) | answered | "
          "page | preview | load |")
    print("|---|---:|---:|---:|---:|")
    for kind, r in runs:
        cells = [f"{r[k]:.2f} s" if k in r else "—" for k in ("answered", "page", "preview")]
        what = "first data" if kind == "later start" else "progress page"
        print(f"| {kind} (page: {what}) | {' | '.join(cells)} | {r['load']:.2f} |")
    print("goals: a fresh install answers ≤ 3 s and shows first data ≤ 30 s; a later start's "
          "first data ≤ 3 s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

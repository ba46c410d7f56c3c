"""Browser tests: `panel serve app/` in a subprocess on a free port, Debian's Chromium via
Playwright (no browser download)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "test-artifacts"
UPLOAD_LIMIT_MB = 3
CHROMIUM = os.environ.get("FULLCAR_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-dev-shm-usage"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def server():
    """The dashboard exactly as the README starts it, on a free port."""
    # The solver's kernels compiled here first (right after an install: 25–120 s), into the
    # cache beside the sources the server then loads them from (~0.3 s): its start below is
    # timed without them.
    import fullcar
    fullcar.warm_up()
    port = _free_port()
    ARTIFACTS.mkdir(exist_ok=True)
    log = open(ARTIFACTS / "panel-serve.log", "w")  # the server's output, kept for debugging
    data_dir = tempfile.mkdtemp(prefix="fullcar-ui-data-")
    # A small upload limit, above every file the tests upload, so a test can exceed it.
    env = {**os.environ, "FULLCAR_DATA_DIR": data_dir,
           "FULLCAR_UPLOAD_LIMIT_MB": str(UPLOAD_LIMIT_MB)}
    # With the server's hardening (security headers, CSP) as `fullcar serve` runs it: the
    # tests see that the page works under that policy.
    proc = subprocess.Popen(
        [sys.executable, "-m", "panel", "serve", "app/", "--port", str(port), "--address",
         "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}", "--liveness",
         "--setup", "app/server_setup.py"],
        cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    # The app's server hook (app/server_lifecycle.py) loads the solver's compiled kernels
    # before serving (compiled above).
    deadline = time.time() + 150
    while time.time() < deadline:
        try:
            with urllib.request.urlopen(url + "/liveness", timeout=2) as r:
                if r.status == 200:
                    break
        except OSError:
            time.sleep(0.3)
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}; see {log.name}")
    else:
        proc.kill()
        raise RuntimeError(f"panel serve did not answer within 150 s; see {log.name}")
    yield url
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()


@pytest.fixture(scope="session")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.skip(f"Chromium not found at {CHROMIUM}: apt-get install chromium")
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


class DashboardPage:
    """A page on the dashboard with helpers that read the Bokeh document's sources."""

    def __init__(self, page, url: str) -> None:
        self.page = page
        self.errors: list[str] = []
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(str(e)))
        page.goto(url + "/app")
        page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0 && "
                               "Bokeh.documents[0].get_model_by_name('trace_current') && "
                               "Bokeh.documents[0].get_model_by_name('trace_current')"
                               ".data.y.length > 0", timeout=30000)
        # The recordings' card is filled once the page has loaded (Dashboard.fill).
        page.locator(".recording-dropper").first.wait_for(state="attached", timeout=30000)

    def open_tab(self, title: str, model: str) -> None:
        """Open a view tab and wait until its plot ``model`` is in the page (tabs are
        dynamic: a tab's plots arrive when it is opened)."""
        self.page.locator(".view-tabs .bk-tab", has_text=title).first.click()
        self.page.wait_for_function("(n) => Bokeh.documents[0].get_model_by_name(n)",
                                    arg=model, timeout=30000)

    def source(self, name: str, column: str) -> list:
        return self.page.evaluate(
            "([n, c]) => Array.from(Bokeh.documents[0].get_model_by_name(n).data[c])",
            [name, column])

    def wait_source_change(self, name: str, column: str, old: list, timeout: float = 15000):
        self.page.wait_for_function(
            "([n, c, old]) => { const d = Array.from(Bokeh.documents[0].get_model_by_name(n)"
            ".data[c]); return d.length !== old.length || d.some((v, i) => v !== old[i]); }",
            arg=[name, column, old], timeout=timeout)


@pytest.fixture
def dashboard(browser, server):
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = context.new_page()
    yield DashboardPage(page, server)
    context.close()

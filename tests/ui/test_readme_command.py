"""`panel serve app/` exactly as the README says (no --setup, no flags but a free port): the
same hardened, offline page as `fullcar serve`, no traceback in its log (issues 33 and 34);
and on a fresh install, a page that answers while the solver compiles."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

from app.server.spare import FILLED_AFTER_LOAD, MADE_AHEAD, NEXT_MADE_AHEAD
from tests.ui.conftest import ARTIFACTS, ROOT, DashboardPage, _free_port

pytestmark = pytest.mark.ui
LOCAL_HOSTS = {"localhost", "127.0.0.1"}
PANEL = shutil.which("panel", path=str(Path(sys.executable).parent)) or shutil.which("panel")
TRACEBACK_WORDS = ("Traceback", "Error in server loaded hook", "ModuleNotFoundError")


def _serve_as_the_readme_says(log_name: str, env: dict[str, str]):
    """`panel serve app/` from the repository's root on a free port (the README's command;
    --port only so tests do not collide on 5006). Returns (process, url, log path)."""
    port = _free_port()
    ARTIFACTS.mkdir(exist_ok=True)
    log_path = ARTIFACTS / log_name
    log = open(log_path, "w")
    # The `panel` script itself, not `python -m panel`: that would put the current folder on
    # sys.path and hide an import that works only from the repository's root.
    proc = subprocess.Popen([PANEL, "serve", "app/", "--port", str(port)], cwd=ROOT,
                            stdout=log, stderr=subprocess.STDOUT, env={**os.environ, **env})
    log.close()
    return proc, f"http://localhost:{port}", log_path


def _wait_answering(proc, url: str, log_path: Path, timeout_s: float = 150.0) -> None:
    """Until the page answers (a plain `panel serve` has no /liveness)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}; see {log_path}")
        try:
            with urllib.request.urlopen(url + "/app", timeout=5) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.3)
    raise RuntimeError(f"panel serve did not answer within {timeout_s:.0f} s; see {log_path}")


def _stop(proc) -> None:
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def readme_server():
    import fullcar
    fullcar.warm_up()   # compiled (as every start after the first): the start hook loads them
    data_dir = tempfile.mkdtemp(prefix="fullcar-readme-data-")
    proc, url, log_path = _serve_as_the_readme_says("panel-serve-readme.log",
                                                    {"FULLCAR_DATA_DIR": data_dir})
    try:
        _wait_answering(proc, url, log_path)
        yield url, log_path
    finally:
        _stop(proc)


def test_the_readme_command_gives_the_hardened_offline_page_without_a_traceback(
        browser, readme_server):
    url, log_path = readme_server
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = context.new_page()
    elsewhere: list[str] = []

    def note(request) -> None:
        parts = urllib.parse.urlsplit(request.url)
        if parts.scheme in ("http", "https", "ws", "wss") and parts.hostname not in LOCAL_HOSTS:
            elsewhere.append(request.url)

    page.on("request", note)
    page.on("websocket", lambda ws: note(type("R", (), {"url": ws.url})()))
    try:
        dashboard = DashboardPage(page, url)
        # Drag the FL pressure: the traces change.
        old = dashboard.source("trace_current", "y")
        handle = page.locator(".slider-pressure_FL .noUi-handle").first
        box = handle.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x - 60, y, steps=8)
        page.mouse.up()
        dashboard.wait_source_change("trace_current", "y", old)
        # Import a drive and estimate from it.
        page.get_by_text("Load the example recording").click()
        page.wait_for_function(
            "() => Bokeh.documents[0].get_model_by_name('trace_measured').data.y.length > 0",
            timeout=30000)
        page.get_by_text("Estimate pressures", exact=True).first.click()
        page.locator(".estimate-button button").click()
        page.get_by_text(re.compile(r"Estimated from example_drive\.csv")).wait_for(
            timeout=60000)
        errors = [e for e in dashboard.errors if "favicon" not in e]
    finally:
        context.close()
    assert elsewhere == [], f"requests left this machine: {elsewhere[:5]}"
    assert errors == [], errors
    with urllib.request.urlopen(url + "/app", timeout=10) as r:   # hardening's headers
        assert "frame-ancestors 'none'" in r.headers["Content-Security-Policy"]
        assert r.headers["X-Frame-Options"] == "DENY"
    log = log_path.read_text()
    assert not [w for w in TRACEBACK_WORDS if w in log], log[-3000:]
    assert "hardening installed" in log
    # The first visitor came while the solver loaded (the page filled once it was ready), or
    # after (the page made ahead at the start); the next visitor's page is made ahead.
    assert MADE_AHEAD in log or FILLED_AFTER_LOAD in log, log[-3000:]
    deadline = time.monotonic() + 60
    while NEXT_MADE_AHEAD not in log_path.read_text():
        assert time.monotonic() < deadline, log_path.read_text()[-3000:]
        time.sleep(0.1)
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    try:
        DashboardPage(context.new_page(), url)
    finally:
        context.close()
    log = log_path.read_text()
    assert MADE_AHEAD in log, log[-3000:]
    assert not [w for w in TRACEBACK_WORDS if w in log], log[-3000:]


def _processes_with(marker: str) -> list[int]:
    """Processes whose environment holds ``marker`` (Linux /proc)."""
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if marker.encode() in Path(f"/proc/{pid}/environ").read_bytes():
                found.append(int(pid))
        except OSError:
            continue
    return found


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs Linux /proc")
def test_a_fresh_install_answers_at_once_with_the_compiles_progress(browser, tmp_path):
    # An empty numba cache is a fresh install: the solver compiles in a child process while
    # the page says so (about 2 minutes of one core; the test stops the server well before).
    cache = tmp_path / "numba-cache-fresh-install"
    cache.mkdir()
    proc, url, log_path = _serve_as_the_readme_says(
        "panel-serve-fresh.log", {"NUMBA_CACHE_DIR": str(cache),
                                  "FULLCAR_DATA_DIR": str(tmp_path / "data")})
    context = browser.new_context()
    try:
        _wait_answering(proc, url, log_path, timeout_s=60)
        # A browser at once, as a user's: whatever page it gets first (the start may still
        # be looking into numba's cache: a page that says the solver loads), it ends on the
        # compile's progress bar.
        page = context.new_page()
        page.goto(url + "/app")
        page.wait_for_function(
            "() => window.Bokeh && Bokeh.documents.length > 0 && [...Bokeh.documents[0]"
            ".all_models].some(m => m.constructor.__name__ === 'Progress')", timeout=30000)
        # The page's title while it compiles; the first moment after the server listens, the
        # start may still be looking into numba's cache (a page then says the solver loads,
        # and is sent on to this one).
        deadline = time.monotonic() + 30
        while True:
            with urllib.request.urlopen(url + "/app", timeout=10) as r:
                html = r.read().decode()
            if "compiling the solver" in html:
                break
            assert time.monotonic() < deadline, html[-2000:]
            time.sleep(0.2)
        deadline = time.monotonic() + 30
        while "fullcar.compiling" not in _cmdlines(_processes_with(str(cache))):
            assert time.monotonic() < deadline, "no compiling child process started"
            time.sleep(0.2)
    finally:
        context.close()
        _stop(proc)
    # The child ends with its server (no compiler left running).
    deadline = time.monotonic() + 15
    while _processes_with(str(cache)):
        assert time.monotonic() < deadline, "the compiling child outlived its server"
        time.sleep(0.2)
    log = log_path.read_text()
    assert "compiling the solver's kernels once" in log
    assert not [w for w in TRACEBACK_WORDS if w in log], log[-3000:]


def _cmdlines(pids: list[int]) -> str:
    out = []
    for pid in pids:
        try:
            out.append(Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode())
        except OSError:
            continue
    return "\n".join(out)

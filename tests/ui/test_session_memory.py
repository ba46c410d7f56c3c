"""A server's memory after its sessions end (app/server/spare.py, app/server_lifecycle.py): a
closed tab's Dashboard is freed, also for a session that waited for the solver's load, whose
page came before the start froze its objects (frozen, it would keep that Dashboard alive)."""

from __future__ import annotations

import re
import subprocess
import time
import urllib.request

import pytest

from app.server.spare import FILLED_AFTER_LOAD
from tests.ui.conftest import ARTIFACTS, ROOT, _free_port
from tests.ui.test_readme_command import PANEL, _stop

pytestmark = pytest.mark.ui
READY_JS = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
            "Bokeh.documents[0].get_model_by_name('trace_current') && "
            "Bokeh.documents[0].get_model_by_name('trace_current').data.y.length > 0")


def _alive(log_path) -> int | None:
    counts = re.findall(r"dashboards alive: (\d+)", log_path.read_text())
    return int(counts[-1]) if counts else None


def test_closed_tabs_dashboards_are_freed_also_one_that_waited_for_the_solver(browser):
    port = _free_port()
    ARTIFACTS.mkdir(exist_ok=True)
    log_path = ARTIFACTS / "panel-serve-session-memory.log"
    with open(log_path, "w") as log:
        # The README's command, plus the counter and Bokeh's check for ended sessions made
        # quick (its defaults keep a closed tab's session for up to ~30 s).
        proc = subprocess.Popen(
            [PANEL, "serve", "app/", "--port", str(port), "--setup",
             "tests/ui/dashboards_alive_setup.py", "--check-unused-sessions", "500",
             "--unused-session-lifetime", "3000"], cwd=ROOT, stdout=log,
            stderr=subprocess.STDOUT)
    url = f"http://localhost:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:   # (a static file: polling /app would make sessions)
            try:
                urllib.request.urlopen(url + "/static/js/bokeh.min.js", timeout=2)
                break
            except OSError:
                assert proc.poll() is None and time.monotonic() < deadline, \
                    log_path.read_text()[-3000:]
                time.sleep(0.05)
        for _ in range(2):   # the first tab at once (it waits for the load), then one more
            context = browser.new_context()
            page = context.new_page()
            page.goto(url + "/app")
            page.wait_for_function(READY_JS, timeout=60000, polling=50)
            context.close()
        log = log_path.read_text()
        assert "objects of the start frozen" in log, log[-3000:]
        # Both tabs closed: only the Dashboard made ahead for the next visitor is left. (On
        # this 2-core machine the first tab always came during the load; on one that loads
        # the solver before the first tab comes, no page waits, and this checks the pages
        # made ahead only: the message says which.)
        waited = FILLED_AFTER_LOAD in log
        deadline = time.monotonic() + 30
        while _alive(log_path) != 1:
            assert time.monotonic() < deadline, (f"a page waited: {waited}\n"
                                                 + log_path.read_text()[-3000:])
            time.sleep(0.2)
    finally:
        _stop(proc)

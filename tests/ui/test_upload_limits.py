"""An upload over the server's limit is refused as it streams in, even with the page's own
limit lifted from the browser (the server runs with FULLCAR_UPLOAD_LIMIT_MB=3)."""

import re

from conftest import UPLOAD_LIMIT_MB, DashboardPage

LIFT_PAGE_LIMITS = """() => {
  let lifted = 0;
  for (const m of Bokeh.documents[0].all_models) {
    if (m.constructor.__name__ === 'FileDropper') {
      m.max_file_size = null; m.max_total_file_size = null; lifted += 1;
    }
  }
  return lifted;
}"""


def test_lifting_the_pages_upload_limit_does_not_lift_the_servers(dashboard: DashboardPage,
                                                                   tmp_path):
    page = dashboard.page
    assert page.evaluate(LIFT_PAGE_LIMITS) == 1
    big = tmp_path / "big.csv"
    rows = int(UPLOAD_LIMIT_MB * 1024 * 1024 / 8) + 20_000   # ≥ 8 bytes a row: over the limit
    big.write_text("t,a\n" + "".join(f"{i / 1000:.3f},{i % 9}\n" for i in range(rows)))
    assert big.stat().st_size > UPLOAD_LIMIT_MB * 1024 * 1024
    page.locator(".recording-dropper input[type=file]").first.set_input_files(str(big))
    page.get_by_text(re.compile(r"big\.csv: refused while uploading")).wait_for(timeout=30000)
    # The session goes on.
    before = dashboard.source("energy_bars", "delta")
    page.locator(".preset-B button").click()
    dashboard.wait_source_change("energy_bars", "delta", before)
    assert not [e for e in dashboard.errors if "Content Security Policy" in e], dashboard.errors


def test_a_pathological_upload_is_refused_and_the_server_keeps_answering(
        dashboard: DashboardPage, tmp_path):
    # Found (issue 32): 40 MB of one-number rows, inside every limit, froze the server 8.2 s
    # (/liveness unanswered) and took +1.95 GB. Here: 1.25 M rows of 2 bytes (within the test
    # server's 3 MB limit) are refused before any import; /liveness answers within 1 s.
    import threading
    import time
    import urllib.parse
    import urllib.request

    page = dashboard.page
    dense = tmp_path / "one-number-rows.csv"
    dense.write_bytes(b"a\n" + b"1\n" * 1_250_000)   # 2.5 MB: under the page's own limit too
    parts = urllib.parse.urlsplit(page.url)
    ping = f"{parts.scheme}://{parts.netloc}/liveness"
    waits: list[float] = []
    stop = threading.Event()

    def probe() -> None:
        while not stop.wait(0.2):
            t0 = time.monotonic()
            try:
                urllib.request.urlopen(ping, timeout=10).read()
            except OSError:
                waits.append(10.0)
                continue
            waits.append(time.monotonic() - t0)

    thread = threading.Thread(target=probe, daemon=True)
    thread.start()
    try:
        page.locator(".recording-dropper input[type=file]").first.set_input_files(str(dense))
        page.get_by_text(re.compile(r"one-number-rows\.csv: refused \(.*bytes a row")
                         ).wait_for(timeout=60000)
    finally:
        stop.set()
        thread.join(15)
    assert waits and max(waits) < 1.0, waits

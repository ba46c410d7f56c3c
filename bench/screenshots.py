"""The README's screenshots: the dashboard at 1366×768 and 1920×1080, as a new user sees it.

Run:  python bench/screenshots.py   (writes static/screenshot-1366x768.png and
static/screenshot-1920x1080.png, and prints whether either size scrolls sideways)
"""

from __future__ import annotations

import os
import tempfile

from serving import CHROMIUM, CHROMIUM_ARGS, READY_JS, ROOT, dashboard_server

SIZES = ((1366, 768), (1920, 1080))


def main() -> int:
    from playwright.sync_api import sync_playwright

    env = {**os.environ, "FULLCAR_DATA_DIR": tempfile.mkdtemp(prefix="fullcar-shots-")}
    with dashboard_server(env=env) as (_server, url), sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for width, height in SIZES:
            page = browser.new_context(viewport={"width": width, "height": height}).new_page()
            page.goto(url)
            page.wait_for_function(READY_JS, timeout=90000)
            page.wait_for_load_state("networkidle")
            scroll, client = page.evaluate("() => [document.documentElement.scrollWidth, "
                                           "document.documentElement.clientWidth]")
            out = ROOT / "static" / f"screenshot-{width}x{height}.png"
            page.screenshot(path=str(out))
            print(f"{width}×{height}: page {scroll} px wide in a {client} px window "
                  f"({'no sideways scrolling' if scroll <= client else 'SCROLLS SIDEWAYS'}); "
                  f"{out.relative_to(ROOT)}")
        browser.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

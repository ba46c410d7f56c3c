"""Stored XSS (issue 16): a hostile file name and column name, in the uploader's session and in
another session that opens the saved library entry. The payloads are valid CommonMark HTML
(an <img> whose onerror fires as soon as it is inserted), so a pane that rendered them as
markup would open a dialog or leave an element with an event handler."""

from __future__ import annotations

import numpy as np
import pytest

from tests.ui.conftest import DashboardPage

pytestmark = pytest.mark.ui

FILE_NAME = '<img src=x onerror="alert(1)">.csv'
COLUMN = '<img src=y onerror="alert(2)">'
HANDLERS = "[onerror], [onload], [onclick], [onmouseover], [ontoggle], img[src=x], img[src=y]"


def _csv() -> bytes:
    t = np.arange(2000) / 500.0
    acc = 9.81 + 0.5 * np.sin(2 * np.pi * 1.5 * t) * (t > 1.0)
    rows = "\n".join(f"{a:.4f},{b:.5f}" for a, b in zip(t, acc))
    return f"time (s),{COLUMN} (m/s^2)\n{rows}\n".encode()


def _watch_dialogs(page) -> list[str]:
    seen: list[str] = []

    def on_dialog(d):
        seen.append(d.message)
        d.dismiss()
    page.on("dialog", on_dialog)
    return seen


def _assert_no_markup(page, dialogs: list[str]) -> None:
    assert dialogs == []
    assert page.locator(HANDLERS).count() == 0   # Playwright's CSS pierces shadow roots


def test_hostile_names_stay_text_for_the_uploader_and_for_another_session(browser, server):
    a = DashboardPage(browser.new_context(viewport={"width": 1500, "height": 1100}).new_page(),
                      server)
    dialogs_a = _watch_dialogs(a.page)
    a.page.locator(".recording-dropper input[type=file]").first.set_input_files(
        {"name": FILE_NAME, "mimeType": "text/csv", "buffer": _csv()})
    # The upload message names the file and the column, literally.
    a.page.get_by_text(FILE_NAME, exact=False).first.wait_for(timeout=30000)
    a.page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('trace_measured').data.y.length > 0",
        timeout=30000)
    _assert_no_markup(a.page, dialogs_a)
    a.page.get_by_text("Recordings library").first.click()
    a.page.locator(".library-save button").click()
    a.page.get_by_text("Saved as #").first.wait_for(timeout=15000)
    _assert_no_markup(a.page, dialogs_a)

    b = DashboardPage(browser.new_context(viewport={"width": 1500, "height": 1100}).new_page(),
                      server)
    dialogs_b = _watch_dialogs(b.page)
    b.page.get_by_text("Recordings library").first.click()
    entries = b.page.locator(".library-entries select")
    entries.wait_for(timeout=15000)
    option = entries.locator("option", has_text=FILE_NAME)
    option.first.wait_for(state="attached", timeout=15000)
    entries.select_option(value=option.first.get_attribute("value"))
    b.page.locator(".library-open button").click()
    b.page.get_by_text("Opened #", exact=False).first.wait_for(timeout=30000)
    b.page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('trace_measured').data.y.length > 0",
        timeout=30000)
    assert b.page.get_by_text(FILE_NAME, exact=False).count() >= 1
    _assert_no_markup(b.page, dialogs_b)

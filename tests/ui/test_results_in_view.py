"""Results beside the action (issue 33): at 1366×768 the estimate's result is in the viewport
after its button is clicked, the sidebar scrolling on its own while the plots stay."""

from __future__ import annotations

import re

import pytest

from tests.ui.conftest import DashboardPage

pytestmark = pytest.mark.ui


def _in_viewport(page, locator) -> bool:
    box = locator.bounding_box()
    view = page.viewport_size
    return box is not None and box["y"] >= 0 and box["y"] + min(box["height"], 40) <= \
        view["height"] and box["x"] + box["width"] <= view["width"] + 1


def test_the_estimates_result_is_in_view_after_the_click_at_1366x768(browser, server):
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    try:
        dash = DashboardPage(context.new_page(), server)
        page = dash.page
        page.get_by_text("Load the example recording").click()
        page.wait_for_function(
            "() => Bokeh.documents[0].get_model_by_name('trace_measured').data.y.length > 0",
            timeout=30000)
        page.get_by_text("Estimate pressures", exact=True).first.click()   # its card opens
        button = page.locator(".estimate-button button")
        button.scroll_into_view_if_needed()
        traces = page.locator(".bk-Canvas").first
        button.click()
        result = page.locator(".estimate-result", has_text=re.compile(r"Verdict:"))
        result.first.wait_for(timeout=60000)
        assert _in_viewport(page, result.first)
        assert _in_viewport(page, button)
        # The main column did not scroll away: the traces' plot is still on screen.
        assert page.evaluate("() => window.scrollY") == 0
        assert _in_viewport(page, traces)
    finally:
        context.close()

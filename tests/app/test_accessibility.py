"""Accessibility without a browser (issue 33): the WCAG 2.1 contrast function the browser
test measures with, against the standard's known values; the colours the dashboard sets
against the backgrounds they sit on; the page's accessible-names script where the first view
carries it. tests/ui/test_accessibility_browser.py measures the served page itself."""

from __future__ import annotations

import re
from pathlib import Path

import panel as pn
import pytest

from app.views.layout import (
    ACCESSIBLE_NAMES_JS,
    ALERT_CONTRAST_CSS,
    DANGER_BUTTON_CSS,
    contrast_ratio,
    css_rgba,
    over,
    relative_luminance,
)

WHITE, BLACK = (255, 255, 255), (0, 0, 0)


def _hex(h: str) -> tuple[float, float, float]:
    return css_rgba(h)[:3]


def test_the_contrast_ratio_matches_wcags_known_values():
    assert contrast_ratio(BLACK, WHITE) == pytest.approx(21.0)
    assert contrast_ratio(WHITE, BLACK) == pytest.approx(21.0)   # either order
    assert contrast_ratio(WHITE, WHITE) == pytest.approx(1.0)
    # #767676 is the lightest grey with 4.5:1 on white (4.54:1, the usual table value).
    assert contrast_ratio(_hex("#767676"), WHITE) == pytest.approx(4.54, abs=0.005)
    assert contrast_ratio(_hex("#777777"), WHITE) < 4.5
    assert relative_luminance(WHITE) == pytest.approx(1.0)
    assert relative_luminance(BLACK) == 0.0
    assert relative_luminance(_hex("#808080")) == pytest.approx(0.2159, abs=1e-4)
    # The measurements: Bootstrap's white on its warning yellow, Panel's warning text.
    assert contrast_ratio(WHITE, _hex("#ffc107")) == pytest.approx(1.63, abs=0.005)
    assert contrast_ratio(_hex("#997404"), _hex("#fff3cd")) == pytest.approx(3.9, abs=0.005)
    assert contrast_ratio(WHITE, _hex("#d9534f")) == pytest.approx(3.96, abs=0.005)


def test_computed_colours_are_read_and_composited():
    assert css_rgba("rgb(217, 83, 79)") == (217, 83, 79, 1.0)
    assert css_rgba("rgba(0, 0, 0, 0)") == (0, 0, 0, 0.0)
    assert css_rgba("transparent")[3] == 0.0
    assert css_rgba("color(srgb 1 0 0.5 / 0.25)") == (255, 0, 127.5, 0.25)
    assert css_rgba("#0072B5") == (0, 0x72, 0xB5, 1.0)
    with pytest.raises(ValueError, match="not an sRGB"):
        css_rgba("oklch(0.5 0.1 200)")
    assert over((0, 0, 0, 0.5), WHITE) == (127.5, 127.5, 127.5)
    assert over((10, 20, 30, 1.0), WHITE) == (10, 20, 30)
    assert over((10, 20, 30, 0.0), WHITE) == WHITE


def _theme() -> dict[str, str]:
    """Panel's default theme's colour variables (the backgrounds our text sits on)."""
    css = (Path(pn.__file__).parent / "theme" / "css" / "default.css").read_text()
    return dict(re.findall(r"--([\w-]+):\s*(#[0-9a-fA-F]{6})", css))


@pytest.mark.parametrize("kind", ["warning", "info", "secondary"])
def test_the_alerts_text_reaches_4_5_on_its_own_background(kind):
    theme = _theme()
    ours = re.search(rf":host\(\.alert-{kind}\)\s*\{{\s*color:\s*(#[0-9a-f]{{6}})",
                     ALERT_CONTRAST_CSS).group(1)
    background = _hex(theme[f"{kind}-bg-subtle"])
    assert contrast_ratio(_hex(ours), background) >= 4.5
    # and the theme's own colour is the one below it (the reason for the sheet)
    assert contrast_ratio(_hex(theme[f"{kind}-text-color"]), background) < 4.5


def test_every_alert_of_the_dashboard_gets_the_sheet():
    assert ALERT_CONTRAST_CSS in pn.pane.Alert("x", alert_type="warning").stylesheets
    assert ALERT_CONTRAST_CSS not in pn.pane.Markdown("x").stylesheets   # Alerts only


def test_a_danger_buttons_white_label_reaches_4_5_in_every_state():
    backgrounds = re.findall(r"background-color:\s*(#[0-9a-f]{6})", DANGER_BUTTON_CSS)
    assert len(backgrounds) == 3
    for bg in backgrounds:
        assert contrast_ratio(WHITE, _hex(bg)) >= 4.5, bg


def test_the_library_delete_buttons_carry_it(tmp_path):
    from app.views.library import LibraryView
    from app.views.uploads import Uploads
    from fullcar.recordings.store import RecordingStore
    view = LibraryView(Uploads(max_bytes=1_000_000), store=RecordingStore(tmp_path))
    assert DANGER_BUTTON_CSS in view.delete_button.stylesheets
    assert DANGER_BUTTON_CSS in view.confirm_delete.stylesheets


def test_the_first_card_carries_the_accessible_names_script():
    from app.session.session import Session
    from app.views.controls import SettingsControls
    controls = SettingsControls(session=Session())
    pressures = controls.cards[0]
    scripts = [o for o in pressures.objects if isinstance(o, pn.pane.HTML)
               and ACCESSIBLE_NAMES_JS in str(o.object)]
    assert len(scripts) == 1 and "Table 3 presets:" in scripts[0].object
    # It names slider handles and card headers, and runs once per page.
    for needle in ('[role="slider"]', "button.card-header", "aria-label", "window.fullcarNames",
                   "attachShadow", "MutationObserver"):
        assert needle in ACCESSIBLE_NAMES_JS
    assert "</script" not in ACCESSIBLE_NAMES_JS.lower()

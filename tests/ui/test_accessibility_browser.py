"""Accessibility of the served page (issue 33): every slider handle and every card header has
an accessible name, and the Reset and Delete buttons and the warning text reach WCAG 2.1's
4.5:1 contrast against what is behind them, as Chromium computes and renders them.

The page is walked through every (open) shadow root, as Bokeh and Panel draw each widget in
one; the names are read both from the DOM (aria-label / aria-labelledby) and from Chromium's
own accessibility tree (what a screen reader is given)."""

from __future__ import annotations

import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeout

from app.views.layout import contrast_ratio, css_rgba, over

pytestmark = pytest.mark.ui

WCAG_AA = 4.5

# Every element of the page matching a selector, through the shadow roots.
_DEEP = """
const deep = (selector) => {
  const out = [];
  const walk = (root) => {
    out.push(...root.querySelectorAll(selector));
    for (const el of root.querySelectorAll("*")) if (el.shadowRoot) walk(el.shadowRoot);
  };
  walk(document);
  return out;
};
const labelled = (el) => {
  const label = (el.getAttribute("aria-label") || "").trim();
  if (label) return label;
  const ids = (el.getAttribute("aria-labelledby") || "").split(/\\s+/).filter(Boolean);
  const root = el.getRootNode();
  return ids.map((id) => (root.getElementById(id) || {}).textContent || "").join(" ").trim();
};
"""

UNNAMED = _DEEP + """
return {
  sliders: deep('[role="slider"]').map((el) => labelled(el)),
  headers: deep("button.card-header").map((el) => labelled(el)),
};
"""

# An element's text colour and the backgrounds under it, up the composed tree (a shadow
# root's host is its parent) to the page's root.
COLOURS = _DEEP + """
const [host, inner] = args;
const el = deep(host).map((h) => h.shadowRoot && h.shadowRoot.querySelector(inner))
                      .find((x) => x);
if (!el) return null;
const backgrounds = [];
for (let n = el; n; n = n.parentElement || (n.getRootNode().host || null)) {
  backgrounds.push(getComputedStyle(n).backgroundColor);
}
const cs = getComputedStyle(el);
return {text: el.textContent.trim().slice(0, 60), color: cs.color, opacity: cs.opacity,
        backgrounds};
"""


def _js(body: str) -> str:
    return f"(args) => {{ {body} }}"


def _ratio(colours: dict) -> float:
    """The text's contrast on its effective background: the backgrounds composited from the
    first opaque one (else the page's white) up to the element, the text over that."""
    layers = [css_rgba(css) for css in colours["backgrounds"]]
    opaque = next((i for i, c in enumerate(layers) if c[3] >= 1.0), len(layers))
    bg: tuple[float, ...] = (255.0, 255.0, 255.0)   # the browser's canvas
    for layer in reversed(layers[:opaque + 1]):
        bg = over(layer, bg)
    fg = css_rgba(colours["color"])
    fg = (*fg[:3], fg[3] * float(colours["opacity"]))
    return contrast_ratio(over(fg, bg), bg)


def _open_card(page, title: str) -> None:
    page.get_by_text(title, exact=True).first.click()


def test_every_slider_handle_and_card_header_has_an_accessible_name(dashboard):
    page = dashboard.page
    # Cards opened after the load make their sliders then (lazy cards): named too.
    for title in ("Analysis", "Tyre model"):
        _open_card(page, title)
    page.wait_for_function(_js(_DEEP + "return deep('[role=\"slider\"]').length >= 14;"),
                           timeout=30000)
    # The names are set as the views render: wait for them (then report what lacks one).
    everything_named = UNNAMED.replace("return {", "const o = {") + \
        "return o.sliders.concat(o.headers).every((n) => n);"
    try:
        page.wait_for_function(_js(everything_named), timeout=15000)
    except PlaywrightTimeout:
        pass   # the assertions below say which
    names = page.evaluate(_js(UNNAMED))
    assert len(names["sliders"]) >= 14 and len(names["headers"]) >= 11
    assert all(names["sliders"]), f"slider handles without a name: {names['sliders']}"
    assert all(names["headers"]), f"card headers without a name: {names['headers']}"
    # Named by the slider's title, without its value.
    assert {"RL pressure (bar)", "Speed (km/h)", "STFT window (s)"} <= set(names["sliders"])
    assert {"Tyre pressures", "Recordings library", "Analysis"} <= set(names["headers"])
    # What Chromium gives a screen reader: every slider in its accessibility tree has a name.
    cdp = page.context.new_cdp_session(page)
    nodes = cdp.send("Accessibility.getFullAXTree")["nodes"]
    sliders = [n.get("name", {}).get("value", "") for n in nodes
               if n.get("role", {}).get("value") == "slider"]
    assert len(sliders) >= 14 and all(sliders), sliders
    assert not dashboard.errors   # the naming script runs without an error


def test_reset_the_presets_delete_and_the_warning_text_reach_4_5_to_1(dashboard):
    # Measured: Reset 14.4, the chosen preset (A, filled) 5.15, the others 17.6, Delete 6.5,
    # the warnings 7.2 (to 1).
    page = dashboard.page
    _open_card(page, "Recordings library")
    page.locator(".library-delete button").wait_for(state="visible", timeout=30000)
    # A library warning: Open with nothing chosen.
    page.locator(".library-open button").click()
    page.locator(".library-message.alert-warning").wait_for(state="visible", timeout=15000)
    page.mouse.move(0, 0)   # nothing hovered
    # The model's own warnings (wheels leaving the road over the default bump).
    page.locator(".model-warnings").first.wait_for(state="visible", timeout=30000)
    measured = {}
    for what, host, inner in [("Reset", ".preset-reset", "button"),
                              *((f"preset {c}", f".preset-{c}", "button") for c in "ABCD"),
                              ("Delete", ".library-delete", "button"),
                              ("model warning", ".model-warnings", "li"),
                              ("library warning", ".library-message", "p")]:
        colours = page.evaluate(_js(COLOURS), [host, inner])
        assert colours is not None, f"{what}: no {inner} in {host}"
        measured[what] = (round(_ratio(colours), 2), colours)
    low = {k: v for k, v in measured.items() if v[0] < WCAG_AA}
    assert not low, f"below {WCAG_AA}:1: {low}"

"""Layout helpers: what is not visible is not built in the browser until it is opened."""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path

import panel as pn

TITLE = "FullCar"
"""The page's title (the browser tab's)."""

CSS = Path(__file__).resolve().parents[2] / "static" / "fullcar.css"
"""FullCar's own stylesheet, given to the page's root."""


def page_shell() -> pn.Row:
    """The page's root, empty, with :data:`CSS`."""
    return pn.Row(sizing_mode="stretch_width",
                  stylesheets=[CSS.read_text()] if CSS.is_file() else [])


LOADING_TEXT = ("**FullCar is loading its solver** (machine code kept from its first start, "
                "about two seconds): the dashboard appears here by itself.")
"""What a page says while the server loads the solver (a start after the first)."""


def loading_page() -> pn.Row:
    """A page that arrived while the server loads the solver (:func:`app.main`): the page's
    root (:func:`page_shell`) with a line that says so, until
    :func:`app.server.spare.fill_waiting_page` fills it with the dashboard."""
    page = page_shell()
    page.objects = [pn.pane.Markdown(LOADING_TEXT, margin=20, css_classes=["fullcar-loading"])]
    return page


ACCESSIBLE_NAMES_JS = """
(() => {
  // Accessible names the widgets lack (issue 33): Bokeh's sliders are noUiSlider handles
  // (role="slider") with no name, a Card's header is a button whose title sits in another
  // shadow root. Each handle is named by its slider's title (without the value), each card
  // header by its title; kept up as views render, re-render and are relabelled.
  if (window.fullcarNames) { window.fullcarNames.scan(document); return; }
  const seen = new WeakSet();
  const set = (el, name) => {
    if (name && el.getAttribute("aria-label") !== name) el.setAttribute("aria-label", name);
  };
  const skip = new Set(["STYLE", "LINK", "SCRIPT", "svg"]);
  const shown = (node) => {   // the text of a node and its shadow roots, as drawn
    let words = "";
    for (const n of (node.shadowRoot || node).childNodes) {
      if (n.nodeType === Node.TEXT_NODE) words += n.data;
      else if (n.nodeType === Node.ELEMENT_NODE && !skip.has(n.tagName)) words += " " + shown(n);
    }
    return words;
  };
  const name = (root) => {
    for (const handle of root.querySelectorAll('[role="slider"]')) {
      const group = handle.closest(".bk-input-group");
      const title = group && group.querySelector(".bk-slider-title");
      if (!title) continue;
      let words = "";   // the title's own text, not the value's span
      for (const n of title.childNodes) if (n.nodeType === Node.TEXT_NODE) words += n.data;
      set(handle, words.replace(/:\\s*$/, "").trim() || shown(title).trim());
    }
    for (const button of root.querySelectorAll("button.card-header"))
      set(button, shown(button).replace(/\\s+/g, " ").trim());
  };
  // The shadow roots are named again once a second, not watched: MutationObservers on
  // every root halved a drag's updates (bench_live, the page's mouse events: 6.4–7.4 a
  // second against 16.4 without the script, debounced or not). A pass over all roots is a
  // few ms; a relabelled slider is named within a second. attachShadow below collects each
  // new root as it is made; a root whose element left the page is dropped.
  const roots = new Set([document]);
  const watch = (root) => {
    if (seen.has(root)) return;
    seen.add(root);
    roots.add(root);
    scan(root);
  };
  const scan = (node) => {
    if (node.shadowRoot) watch(node.shadowRoot);
    for (const el of node.querySelectorAll("*")) if (el.shadowRoot) watch(el.shadowRoot);
    name(node);
  };
  const shownOnce = new WeakSet();   // a root made before its element joins the page waits
  const pass = () => {
    for (const root of roots) {
      if (root === document || root.host.isConnected) { shownOnce.add(root); name(root); }
      else if (shownOnce.has(root)) roots.delete(root);   // its element left the page
    }
  };
  const attach = Element.prototype.attachShadow;
  Element.prototype.attachShadow = function (init) {
    const root = attach.call(this, init);
    watch(root);
    return root;
  };
  setInterval(pass, 1000);
  window.fullcarNames = {scan: (node) => { scan(node); pass(); }};
  window.fullcarNames.scan(document);
})();
"""
"""Names the page's sliders and card headers for screen readers (an inline script: the
server's CSP allows inline script, no external one). Run by :func:`with_accessible_names`."""


def with_accessible_names(html: str, **params) -> pn.pane.HTML:
    """An HTML pane of ``html`` that also carries :data:`ACCESSIBLE_NAMES_JS`: one pane of the
    first view holds it (the Tyre pressures card's "Table 3 presets:" line), so no Bokeh
    model is added for it; run once per page, it names every slider and card header shown
    then and later."""
    return pn.pane.HTML(f"{html}<script>{ACCESSIBLE_NAMES_JS}</script>", **params)


ALERT_CONTRAST_CSS = """
:host(.alert-warning) { color: #664d03; }
:host(.alert-info) { color: #055160; }
:host(.alert-secondary) { color: #41464b; }
"""
"""Alert text at WCAG's 4.5:1 on the alerts' own backgrounds: Panel's default theme writes a
warning in #997404 on #fff3cd (3.9:1), info #087990 on #cff4fc (4.34:1), secondary #6c757d
on #f8f9fa (4.45:1); these are Bootstrap 5.3's "emphasis" colours, 7.2, 7.7 and 9.1:1."""

DANGER_BUTTON_CSS = """
.bk-btn-danger { background-color: #b02a37; border-color: #9a2530; color: #ffffff; }
.bk-btn-danger:hover, .bk-btn-danger:focus { background-color: #9a2530; border-color: #842029; }
.bk-btn-danger:active, .bk-btn-danger.bk-active { background-color: #842029; }
"""
"""A danger Button's white label at 4.5:1 or more: Bokeh's #d9534f gave 3.96:1 (the library's
Delete), #b02a37 gives 6.5:1, its hover #9a2530 7.8:1. A Button's ``stylesheets``."""

# Every Alert of the dashboard (its model warnings, the uploads', the estimate's, the
# library's messages) gets the sheet as its default: an Alert's colours are set inside its
# own shadow root, which no page stylesheet (static/fullcar.css) reaches. Setting a class's
# parameter default is param's own way; an Alert given stylesheets= of its own must add it.
# (a checker sees the Parameter object, not the default it sets)
pn.pane.Alert.stylesheets = [ALERT_CONTRAST_CSS]   # type: ignore[assignment]


def css_rgba(text: str) -> tuple[float, float, float, float]:
    """A computed CSS colour as (r, g, b, alpha), channels 0–255: the browser's
    ``rgb(…)``/``rgba(…)`` and ``color(srgb …)`` forms, or ``#rrggbb``."""
    t = text.strip().lower()
    if t.startswith("#") and len(t) == 7:
        return (int(t[1:3], 16), int(t[3:5], 16), int(t[5:7], 16), 1.0)
    if t == "transparent":
        return (0.0, 0.0, 0.0, 0.0)
    if t.startswith(("rgb(", "rgba(")):
        parts = t[t.index("(") + 1:-1].replace("/", ",").replace(",", " ").split()
        r, g, b = (float(x) for x in parts[:3])
        return (r, g, b, float(parts[3]) if len(parts) > 3 else 1.0)
    if t.startswith("color(srgb "):
        parts = t[len("color(srgb "):-1].replace("/", " ").split()
        r, g, b = (255 * float(x) for x in parts[:3])
        return (r, g, b, float(parts[3]) if len(parts) > 3 else 1.0)
    raise ValueError(f"not an sRGB colour: {text!r}")


def over(top: tuple[float, ...], bottom: tuple[float, ...]) -> tuple[float, float, float]:
    """``top`` (r, g, b, alpha) composited over the opaque ``bottom`` (r, g, b)."""
    a = top[3] if len(top) > 3 else 1.0
    return (top[0] * a + bottom[0] * (1 - a), top[1] * a + bottom[1] * (1 - a),
            top[2] * a + bottom[2] * (1 - a))


def relative_luminance(rgb: tuple[float, ...]) -> float:
    """WCAG 2.1's relative luminance of an sRGB colour (channels 0–255):
    0.2126 R + 0.7152 G + 0.0722 B of the linearised channels."""
    def linear(c: float) -> float:
        c /= 255.0
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    r, g, b = (linear(c) for c in rgb[:3])
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def contrast_ratio(fg: tuple[float, ...], bg: tuple[float, ...]) -> float:
    """WCAG 2.1's contrast ratio (L1 + 0.05) / (L2 + 0.05) of two opaque colours, the
    lighter's luminance L1 over the darker's: 1 to 21; text needs 4.5 (§1.4.3)."""
    hi, lo = sorted((relative_luminance(fg), relative_luminance(bg)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


def lazy_card(title: str, build: Callable[[], list], **params) -> pn.Card:
    """A collapsed Card whose contents are made, and sent to the browser, when it is first
    opened: a collapsed Card's children are otherwise built and laid out with the page.
    ``build()`` returns the Card's objects; it is called once."""
    # No placeholder: the header alone until it is opened (one model fewer per card).
    card = pn.Card(title=title, collapsed=True, sizing_mode="stretch_width", **params)

    built = False

    def opened(event) -> None:
        nonlocal built
        if not event.new and not built:
            built = True
            card.objects = build()
    card.param.watch(opened, "collapsed")
    return card



def download_buttons(files: list[tuple[Callable[[], io.StringIO | io.BytesIO], str, str]]
                     ) -> list:
    """A download button per (callback, file name, label)."""
    return [pn.widgets.FileDownload(callback=callback, filename=filename, label=label,
                                    color="light") for callback, filename, label in files]


INTRO = ("# FullCar\nHow tyre pressure changes a car's ride: the 7-DOF full-car model of Hamed, "
         "Tesfa, Gu & Ball, over a bump, with the front-left body acceleration's STFT and "
         "energy against the standard-pressure baseline.")
"""The page's title and its one-sentence summary (Markdown)."""


def intro() -> str:
    """INTRO, with a link to the documentation where this server serves it (``fullcar
    serve`` sets FULLCAR_DOCS_URL when it serves the built docs at /docs)."""
    url = os.environ.get("FULLCAR_DOCS_URL", "")
    if not url.startswith("/"):   # this server's own path only: never a link elsewhere
        return INTRO
    return INTRO + f" [Documentation]({url}): the model, a user guide, the API, examples."


def view_tabs(first: tuple[str, pn.viewable.Viewable], lazy_titles: tuple[str, ...]
              ) -> tuple[pn.Tabs, list[pn.Column]]:
    """The view tabs: ``first``, then an empty Column per lazy title (filled when its tab is
    first opened). Dynamic: a tab's plots reach the browser when it is opened, so a new
    session builds and sends the first tab only."""
    columns = [pn.Column(sizing_mode="stretch_width") for _ in lazy_titles]
    tabs = pn.Tabs(first, *zip(lazy_titles, columns), dynamic=True,
                   sizing_mode="stretch_width", css_classes=["view-tabs"])
    return tabs, columns


def disabling(button: pn.widgets.Button) -> Callable[[bool], None]:
    """A job's ``busy`` for a button: disabled while the job runs."""
    def busy(flag: bool) -> None:
        button.disabled = flag
    return busy

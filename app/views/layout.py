"""Layout helpers: what is not visible is not built in the browser until it is opened."""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path

import panel as pn

CSS = Path(__file__).resolve().parents[2] / "static" / "fullcar.css"
"""FullCar's own stylesheet, given to the page's root."""


def page_shell() -> pn.Row:
    """The page's root, empty, with :data:`CSS`."""
    return pn.Row(sizing_mode="stretch_width",
                  stylesheets=[CSS.read_text()] if CSS.is_file() else [])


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

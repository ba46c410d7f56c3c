"""Layout helpers: what is not visible is not built in the browser until it is opened."""

from __future__ import annotations

from collections.abc import Callable

import panel as pn


def lazy_card(title: str, build: Callable[[], list], **params) -> pn.Card:
    """A collapsed Card whose contents are made, and sent to the browser, when it is first
    opened: a collapsed Card's children are otherwise built and laid out with the page.
    ``build()`` returns the Card's objects; it is called once."""
    card = pn.Card(pn.pane.Markdown("…", margin=(0, 10)), title=title, collapsed=True,
                   sizing_mode="stretch_width", **params)

    built = False

    def opened(event) -> None:
        nonlocal built
        if not event.new and not built:
            built = True
            card.objects = build()
    card.param.watch(opened, "collapsed")
    return card

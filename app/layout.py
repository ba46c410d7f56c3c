"""Layout helpers: what is not visible is not built in the browser until it is opened."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import panel as pn
import param

if TYPE_CHECKING:
    from app.state import Settings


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


def slider_for(p: param.Parameter, name: str) -> pn.widgets.FloatSlider:
    """A slider for a Number parameter, full width, with a CSS class the tests can find."""
    return pn.widgets.FloatSlider.from_param(p, label=p.label, step=p.step,
                                             sizing_mode="stretch_width",
                                             css_classes=[f"slider-{name}"])


def with_help(widget: pn.viewable.Viewable, doc: str) -> pn.Row:
    """A widget with its help text behind an (i) icon (sliders have no description)."""
    return pn.Row(widget, pn.widgets.TooltipIcon(value=doc, width=20, margin=(18, 0, 0, 0)),
                  sizing_mode="stretch_width")


def preset_row(cases: list, apply: Callable[[str], None]) -> pn.Row:
    """Table 3's cases as buttons (their description as the tooltip) and Reset (case A)."""
    buttons = []
    for case in cases:
        b = pn.widgets.Button(label=case.label, color="light",
                              description=f"Table 3 case {case.label}: {case.description}",
                              width=46, margin=(5, 3), css_classes=[f"preset-{case.label}"])
        b.on_click(_caller(apply, case.label))
        buttons.append(b)
    reset = pn.widgets.Button(label="Reset", color="warning", width=64, margin=(5, 3),
                              description="All pressures back to standard.",
                              css_classes=["preset-reset"])
    reset.on_click(lambda _e: apply("A"))
    return pn.Row(*buttons, reset)


def _caller(apply: Callable[[str], None], label: str) -> Callable[[object], None]:
    def on_click(_event: object) -> None:
        apply(label)
    return on_click


ROAD_SETTINGS = {"bump": ("bump_shape", "bump_height", "bump_length", "bump_width",
                          "bump_offset"),
                 "random": ("iso_class", "road_length", "road_seed")}
"""The settings of each kind of road, shown only while that road is chosen."""


def road_card(settings: Settings, widget: Callable[[str], pn.viewable.Viewable]
              ) -> pn.Card:
    """Speed and road: the speed, the road's kind, and that road's own settings — the
    other kind's made when it is first chosen (fewer widgets for a new session to lay
    out)."""
    made: dict[str, list] = {}
    features = pn.Column(sizing_mode="stretch_width", margin=0)

    def show(*_events: object) -> None:
        kind = "bump" if settings.road == "bump" else "random"
        if kind not in made:
            made[kind] = [widget(name) for name in ROAD_SETTINGS[kind]]
        features.objects = made[kind]
    show()
    settings.param.watch(show, "road")
    return pn.Card(widget("speed_kmh"), widget("road"), features, title="Speed and road",
                   sizing_mode="stretch_width")

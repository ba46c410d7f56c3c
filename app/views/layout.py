"""Layout helpers: what is not visible is not built in the browser until it is opened."""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import panel as pn
import param

from app.views.exports import (
    has_warnings,
    measured_markdown,
    modes_text,
    rows_markdown,
    warnings_markdown,
)

if TYPE_CHECKING:
    from bokeh.plotting import figure as Figure

    from app.session.settings import Settings, VehicleSettingsBase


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


class LiveSlider(pn.widgets.FloatSlider):
    """A FloatSlider whose moves reach the server's callbacks at once.

    Panel holds each change from the browser for ``_debounce`` = 50 ms (panel/reactive.py,
    ``Syncable._server_change``) to merge the ones that follow; the dashboard merges a drag's
    moves itself (the latest setting wins, :meth:`app.dashboard.Dashboard._changed`), so the
    hold only delayed every update. Measured 2026-12-18 on this 2-core machine (a probe
    dragging the FL pressure by mouse events dispatched in the page, a 0.05 bar step every
    50 ms, three drags per page): 6.5 11.0 11.0 and 6.5 10.8 10.4 updates/s with the hold,
    10.0 19.0 18.8 and 10.0 17.8 18.7 without; bench/bench_live.py's Playwright drag
    9.5 9.9 10.0 and 10.2 9.1 9.9 against 10.6 11.0 10.8 and 10.3 11.0 11.0."""

    _debounce: ClassVar[int] = 0


def slider_for(p: param.Parameter, name: str) -> LiveSlider:
    """A slider for a Number parameter, full width, with a CSS class the tests can find;
    its moves reach the setting without Panel's hold (:class:`LiveSlider`)."""
    return LiveSlider.from_param(p, label=p.label, step=p.step, sizing_mode="stretch_width",
                                 css_classes=[f"slider-{name}"])


def with_help(widget: pn.viewable.Viewable, doc: str) -> pn.Row:
    """A widget with its help text behind an (i) icon (sliders have no description)."""
    return pn.Row(widget, pn.widgets.TooltipIcon(value=doc, width=20, margin=(18, 0, 0, 0)),
                  sizing_mode="stretch_width")


def setting_widget(settings: Settings, name: str, **kw) -> pn.viewable.Viewable:
    """The widget for one of ``settings``' parameters: an integer box, a slider or a check box
    with the parameter's doc behind an (i) icon, or a select with the doc as its description."""
    p = settings.param[name]
    if isinstance(p, param.Integer):
        return with_help(pn.widgets.IntInput.from_param(p, label=p.label,
                                                        sizing_mode="stretch_width"), p.doc or "")
    if isinstance(p, param.Number):
        return with_help(slider_for(p, name), p.doc or "")
    if isinstance(p, param.Selector):
        return pn.widgets.Select.from_param(p, label=p.label, description=p.doc,
                                            sizing_mode="stretch_width", **kw)
    return with_help(pn.widgets.Checkbox.from_param(p, label=p.label), p.doc or "")


def vehicle_contents(vehicle: VehicleSettingsBase, file_input: pn.widgets.FileInput) -> list:
    """The Vehicle card: every Table 1 parameter in a box, the JSON loader and a download of
    the car as JSON."""
    return [pn.Param(vehicle, show_name=False,
                     widgets={k: {"type": pn.widgets.FloatInput} for k in list(vehicle.param)[1:]}),
            pn.pane.Markdown("Load a vehicle JSON:"), file_input,
            pn.widgets.FileDownload(callback=lambda: io.StringIO(vehicle.vehicle().to_json()),
                                    filename="vehicle.json", label="Save vehicle JSON",
                                    color="light")]


def download_buttons(files: list[tuple[Callable[[], io.StringIO], str, str]]) -> list:
    """A download button per (callback, file name, label)."""
    return [pn.widgets.FileDownload(callback=callback, filename=filename, label=label,
                                    color="light") for callback, filename, label in files]


PRESSURE_HELP = ("Gauge pressure of each tyre, bar; the seed's standard is 2.3 bar, its "
                 "deflated tyres 1.5 bar.")
"""The pressure sliders' one line of help (an (i) icon each would be three Bokeh models more
per slider for a new session to make and build, all saying the same)."""


def pressures_card(sliders: list, presets: pn.Row, drive: pn.viewable.Viewable) -> pn.Card:
    """Tyre pressures: their line of help, a slider per wheel, Table 3's presets and the
    driving side."""
    return pn.Card(pn.pane.Markdown(PRESSURE_HELP, margin=(0, 10),
                                    css_classes=["pressure-help"]),
                   *sliders, pn.pane.Markdown("Table 3 presets:", margin=(0, 10)), presets,
                   drive, title="Tyre pressures", sizing_mode="stretch_width")


def preset_description(case) -> str:
    """A Table 3 preset button's tooltip: the case and which wheels it deflates."""
    return f"Table 3 case {case.label}: {case.description}"


def preset_row(cases: list, apply: Callable[[str], None]) -> pn.Row:
    """Table 3's cases as buttons (their description as the tooltip) and Reset (case A)."""
    buttons = []
    for case in cases:
        b = pn.widgets.Button(label=case.label, color="light",
                              description=preset_description(case),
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


INTRO = ("# FullCar\nHow tyre pressure changes a car's ride: the 7-DOF full-car model of Hamed, "
         "Tesfa, Gu & Ball, over a bump, with the front-left body acceleration's STFT and "
         "energy against the standard-pressure baseline.")
"""The page's title and its one-sentence summary (Markdown)."""


def result_panes(result: param.Parameter) -> tuple[pn.pane.Markdown, pn.pane.Alert,
                                                    pn.pane.Markdown, pn.pane.Markdown]:
    """The modes, the model's warnings, the energy table and the comparison with a recording,
    each bound to ``result`` (a Result parameter) through a pure formatting function of it
    (app/views/exports.py). Fixed heights, so a pane whose text changes never lays the page out
    again."""
    return (pn.pane.Markdown(pn.bind(modes_text, result), sizing_mode="stretch_width",
                             height=300, css_classes=["modes-table"]),
            pn.pane.Alert(pn.bind(warnings_markdown, result), alert_type="warning",
                          visible=pn.bind(has_warnings, result), sizing_mode="stretch_width",
                          css_classes=["model-warnings"]),
            pn.pane.Markdown(pn.bind(rows_markdown, result), sizing_mode="stretch_width",
                             height=230, css_classes=["energy-table"]),
            pn.pane.Markdown(pn.bind(measured_markdown, result), sizing_mode="stretch_width",
                             height=80, css_classes=["comparison-metrics"]))


def ride_column(traces: Figure, energy: Figure, panes: list, status: pn.pane.Str) -> pn.Column:
    """The first tab: the time traces above, the energy bars beside the text ``panes``, the
    update's ``status`` line below."""
    return pn.Column(pn.pane.Bokeh(traces, sizing_mode="stretch_width"),
                     pn.Row(pn.pane.Bokeh(energy, sizing_mode="stretch_width"),
                            pn.Column(*panes, sizing_mode="stretch_width"),
                            sizing_mode="stretch_width"),
                     status, sizing_mode="stretch_width")


def view_tabs(first: tuple[str, pn.viewable.Viewable], lazy_titles: tuple[str, ...]
              ) -> tuple[pn.Tabs, list[pn.Column]]:
    """The view tabs: ``first``, then an empty Column per lazy title (filled when its tab is
    first opened). Dynamic: a tab's plots reach the browser when it is opened, so a new
    session builds and sends the first tab only."""
    columns = [pn.Column(sizing_mode="stretch_width") for _ in lazy_titles]
    tabs = pn.Tabs(first, *zip(lazy_titles, columns), dynamic=True,
                   sizing_mode="stretch_width", css_classes=["view-tabs"])
    return tabs, columns

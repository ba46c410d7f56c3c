"""The settings' cards in the sidebar — tyre pressures with Table 3's presets, speed and road,
the tyre model, the analysis, the vehicle — as one view (:class:`SettingsControls`) and the
widget helpers they are made of. Every widget is linked to a param of the session's settings.
"""

from __future__ import annotations

import functools
import io
from collections.abc import Callable
from typing import Any, ClassVar

import panel as pn
import param
from param.parameters import NoNone

import fullcar
from app.session.session import Session
from app.session.settings import Settings, VehicleSettingsBase, corner_labels
from app.views.layout import lazy_card, with_accessible_names
from fullcar.seed.cases import table3_cases


class LiveSlider(pn.widgets.FloatSlider):
    """A FloatSlider whose moves reach the server's callbacks at once.

    Panel holds each change from the browser for ``_debounce`` = 50 ms (panel/reactive.py,
    ``Syncable._server_change``) to merge the ones that follow; the dashboard merges a drag's
    moves itself (the latest setting wins, :meth:`app.session.updater.Updater.changed`), so the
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



PRESSURE_HELP = ("Gauge pressure of each tyre, bar; the seed's standard is 2.3 bar, its "
                 "deflated tyres 1.5 bar.")
"""The pressure sliders' one line of help (an (i) icon each would be three Bokeh models more
per slider for a new session to make and build, all saying the same)."""


def pressures_card(sliders: list, presets: pn.Row, drive: pn.viewable.Viewable) -> pn.Card:
    """Tyre pressures: their line of help, a slider per wheel, Table 3's presets and the
    driving side. The presets' line carries the page's accessible-names script (the first
    card is on every first view)."""
    return pn.Card(pn.pane.Markdown(PRESSURE_HELP, margin=(0, 10),
                                    css_classes=["pressure-help"]),
                   *sliders, with_accessible_names("Table 3 presets:", margin=(0, 10)), presets,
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
    # Outlined, not Bootstrap's "warning" yellow: its white label was 1.95:1 on it.
    reset = pn.widgets.Button(label="Reset", color="default", variant="outline",
                              width=64, margin=(5, 3),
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



class SettingsControls(pn.viewable.Viewer):
    """The settings' cards, their widgets linked to the session's settings and car."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose settings these set.")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        s = self.session.settings
        self.pressure_sliders = {c: slider_for(s.param[f"pressure_{c}"], f"pressure_{c}")
                                 for c in fullcar.CORNERS}
        self.presets = preset_row(table3_cases(s.drive), self.apply_preset)
        self._relabel()
        s.param.watch(self._relabel, ["drive"])
        self._mark_active()
        s.param.watch(self._mark_active, [f"pressure_{c}" for c in fullcar.CORNERS] + ["drive"])
        widget = functools.partial(setting_widget, s)
        pressures = pressures_card(list(self.pressure_sliders.values()), self.presets,
                                   widget("drive"))
        road = road_card(s, widget)
        # Collapsed cards are filled when first opened (app/views/layout.py lazy_card): a
        # new session's page then builds only what it shows.
        tyre = lazy_card("Tyre model", lambda: [widget("contact"), widget("tyre_law"),
                                                widget("p_fz1"), widget("contact_patch")])
        analysis = lazy_card("Analysis", lambda: [widget("signal"), widget("window_s"),
                                                  widget("overlap"), widget("f_max"),
                                                  widget("low_band_hz")])
        self.vehicle_file = pn.widgets.FileInput(accept=".json", label="Load vehicle JSON")
        self.vehicle_file.param.watch(self.load_vehicle, "value")
        vehicle = lazy_card("Vehicle (Table 1)", lambda: vehicle_contents(
            self.session.vehicle_settings, self.vehicle_file))
        self.cards = [pressures, road, tyre, analysis, vehicle]
        """Tyre pressures, speed and road, tyre model, analysis, vehicle (in that order)."""

    def _relabel(self, *_events: object) -> None:
        labels = corner_labels(self.session.settings.drive)
        for c, w in self.pressure_sliders.items():
            w.label = f"{labels[c]} pressure (bar)"
        # The presets' wheels follow the driving side too (B is the passenger's wheel).
        for button, case in zip(self.presets.objects,
                                table3_cases(self.session.settings.drive)):
            button.description = preset_description(case)

    def _mark_active(self, *_events: object) -> None:
        """The preset whose pressures the sliders hold is shown pressed (primary), the
        others plain: which case is on screen, at a glance."""
        s = self.session.settings
        car: Any = self.session.vehicle_settings
        now = s.pressures()
        for button, case in zip(self.presets.objects,
                                table3_cases(s.drive, standard_bar=car.p_nom_bar)):
            on = all(abs(a - b) < 5e-3 for a, b in zip(now, case.pressures))
            button.color = "primary" if on else "light"

    def apply_preset(self, label: str) -> None:
        """Table 3 case A–D for the current driving side (A is also the reset)."""
        s = self.session.settings
        # (VehicleSettings' params are made from the Vehicle's fields: a checker cannot see them)
        car: Any = self.session.vehicle_settings
        case = {c.label: c for c in table3_cases(s.drive, standard_bar=car.p_nom_bar)}[label]
        s.param.update(**{f"pressure_{c}": p for c, p in zip(fullcar.CORNERS, case.pressures)})

    def load_vehicle(self, event: Any) -> None:
        """The car from a vehicle JSON file's bytes (``event.new``), or say why not."""
        if not event.new:
            return
        try:
            v = fullcar.Vehicle.from_json(event.new, source=self.vehicle_file.filename or
                                          "vehicle JSON")
        except ValueError as exc:
            self.session.fail(str(exc))
            return
        self.session.vehicle_settings.load(v)

    def __panel__(self) -> pn.Column:
        return pn.Column(*self.cards, sizing_mode="stretch_width")

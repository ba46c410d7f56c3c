"""The whole drive at a glance: the active recording, high-passed, with its listed crossings,
the one compared and the ones the last estimate fitted — and a click on it marks a crossing
the search missed (or chooses the listed one next to the click).

Drawn at the screen's resolution (:func:`app.views.decimation.minmax_decimate`), once per
recording; the markers follow the session's crossings, its choice and its estimate.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import panel as pn
import param
from bokeh.events import Tap
from bokeh.models import ColumnDataSource
from param.parameters import NoNone

import fullcar
from app.session.session import Session
from app.views.decimation import minmax_decimate
from app.views.plots import CASE_COLOURS, figure, lean


class DriveOverview(pn.viewable.Viewer):
    """The active recording over its whole length, its crossings marked; ``on_tap(t)`` is
    called with the time (s) of a click."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose recording is drawn.")

    def __init__(self, on_tap: Callable[[float], None],
                 place: Callable[[pn.viewable.Viewable], None], **params: Any) -> None:
        super().__init__(**params)
        self.on_tap, self._place = on_tap, place
        self.drive = ColumnDataSource({"t": [], "y": []}, name="overview_drive")
        self.listed = ColumnDataSource({"t": [], "y": [], "label": []},
                                       name="overview_crossings")
        self.chosen = ColumnDataSource({"t": [], "y": []}, name="overview_chosen")
        self.fitted = ColumnDataSource({"left": [], "right": []}, name="overview_fitted")
        self._fig: Any = None
        # Placed on the page at the first recording: a new session's page has no models of it.
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width", css_classes=["drive-overview"])
        self._top = 1.0
        self.session.param.watch(self._recording, "recording")
        self.session.param.watch(self._marks, ["crossings", "event", "estimate_fitted"])

    @property
    def figure(self) -> Any:
        """The overview's figure, made on first use."""
        if self._fig is None:
            self._fig = self._make()
        return self._fig

    def _make(self) -> Any:
        fig = figure(height=150, sizing_mode="stretch_width", name="overview",
                     title="The whole drive (high-passed): ▼ listed crossings, ● compared, "
                           "shaded: fitted by the estimate — click to mark a crossing",
                     x_axis_label="time in the recording (s)",
                     y_axis_label="acceleration (m/s²)", tools="xpan,xwheel_zoom,reset,tap")
        fig.quad(left="left", right="right", bottom=-1e6, top=1e6, source=self.fitted,
                 color=CASE_COLOURS["fitted"], alpha=0.25)
        fig.line("t", "y", source=self.drive, color="#555555", line_width=1)
        fig.scatter("t", "y", source=self.listed, marker="inverted_triangle", size=11,
                    color=CASE_COLOURS["measured"], line_color="#000000")
        fig.scatter("t", "y", source=self.chosen, marker="circle", size=13, fill_alpha=0,
                    line_color="#000000", line_width=2)
        fig.on_event(Tap, self._tapped)
        lean(fig)
        return fig

    def _recording(self, event: param.parameterized.Event) -> None:
        rec: fullcar.Recording | None = event.new
        if rec is not None and self.pane.object is None:
            self.pane.object = self.figure
            self._place(self.pane)
        self.pane.visible = rec is not None
        if rec is None:
            self.drive.data = {"t": [], "y": []}
            return
        hp = fullcar.highpass(rec.acc, rec.fs)
        t, y = minmax_decimate(np.arange(hp.size) / rec.fs, hp)
        self._top = float(np.max(np.abs(hp))) if hp.size else 1.0
        self.drive.data = {"t": t, "y": y}
        self.figure.y_range.update(start=-1.15 * self._top, end=1.15 * self._top)
        self._marks()

    def _marks(self, *_events: object) -> None:
        s = self.session
        top = 1.05 * self._top
        self.listed.data = {"t": [e.t for e in s.crossings], "y": [top] * len(s.crossings),
                            "label": [f"#{k + 1}" for k in range(len(s.crossings))]}
        self.chosen.data = ({"t": [s.event.t], "y": [top]} if s.event is not None
                            else {"t": [], "y": []})
        self.fitted.data = {"left": [e.window[0] for e in s.estimate_fitted],
                            "right": [e.window[1] for e in s.estimate_fitted]}

    def _tapped(self, event: Tap) -> None:
        if event.x is not None and self.session.recording is not None:
            self.on_tap(float(event.x))

    def __panel__(self) -> pn.pane.Bokeh:
        return self.pane

"""The first tab, "Time & energy": the time traces, the energy bars and the text beside them
(the energy table, the comparison with a recording), and the model's warnings above the tabs.

The figures follow :attr:`Session.result` (every update); the text panes are pure formatting
functions (app/views/exports.py) of :attr:`Session.text_result` (the result once the setting
has rested, app/session/updater.py).
"""

from __future__ import annotations

from typing import Any

import panel as pn
import param
from param.parameters import NoNone

from app.session.compute import Result
from app.session.session import Session
from app.views.exports import has_warnings, measured_markdown, rows_markdown, warnings_markdown
from app.views.plots import EnergyBars, TracesPlot


def result_panes(result: param.Parameter) -> tuple[pn.pane.Alert, pn.pane.Markdown,
                                                    pn.pane.Markdown]:
    """The model's warnings, the energy table and the comparison with a recording, each bound
    to ``result`` (a Result parameter) through a pure formatting function of it. The table's
    height is fixed, so its changing numbers never lay the page out again; the comparison's
    grows with its text (a fixed 80 px ran its verdict under the next heading), and it
    changes only once the setting has rested (``text_result``)."""
    return (pn.pane.Alert(pn.bind(warnings_markdown, result), alert_type="warning",
                          visible=pn.bind(has_warnings, result), sizing_mode="stretch_width",
                          css_classes=["model-warnings"]),
            pn.pane.Markdown(pn.bind(rows_markdown, result), sizing_mode="stretch_width",
                             height=270, css_classes=["energy-table"]),
            pn.pane.Markdown(pn.bind(measured_markdown, result), sizing_mode="stretch_width",
                             min_height=80, css_classes=["comparison-metrics"]))


class RideView(pn.viewable.Viewer):
    """The traces and energy bars of the session's result, the text beside them and the
    update's status line; ``beside``: more panes under the comparison; ``under``: under the
    traces (the drive's overview)."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose result is drawn.")

    def __init__(self, beside: tuple[pn.viewable.Viewable, ...] = (),
                 under: tuple[pn.viewable.Viewable, ...] = (), **params: Any) -> None:
        super().__init__(**params)
        self.traces = TracesPlot()
        self.energy = EnergyBars()
        self.warning_pane, self.table_pane, self.metrics_pane = \
            result_panes(self.session.param.text_result)
        self.beside, self.under = list(beside), list(under)
        self._column: pn.Column | None = None
        self.session.param.watch(self._draw, "result")
        self.session.param.watch(self._fitted, "estimation")

    def _draw(self, event: param.parameterized.Event) -> None:
        result: Result | None = event.new
        if result is None:
            return
        traces = dict(result.traces)
        c = result.comparison
        if c is not None:
            traces["measured"], traces["measured_t"] = c.measured, c.t
        else:
            self.traces.clear_measured()
        self.traces.update(result.t, traces, f"{result.signal} ({result.unit})")
        self.energy.update(result.deltas, result.reported)

    def _fitted(self, event: param.parameterized.Event) -> None:
        if event.new is not None:   # the estimate's fitted trace over the measured one
            self.traces.show_fitted(event.new.t, event.new.fitted)

    def __panel__(self) -> pn.Column:
        status = pn.pane.Str(self.session.param.status,
                             styles={"color": "#595959", "font-size": "11px"}, height=24,
                             sizing_mode="stretch_width", css_classes=["update-status"])
        energy = pn.pane.Bokeh(self.energy.figure, sizing_mode="stretch_width")
        self._column = pn.Column(pn.pane.Bokeh(self.traces.figure, sizing_mode="stretch_width"),
                         *self.under,
                         pn.Row(energy, pn.Column(self.table_pane, self.metrics_pane,
                                                  *self.beside, sizing_mode="stretch_width"),
                                sizing_mode="stretch_width"),
                         status, sizing_mode="stretch_width")
        return self._column

    def add_under(self, pane: pn.viewable.Viewable) -> None:
        """``pane`` under the traces from now on (the drive's overview, once there is a
        recording: a new session's page holds no models for it)."""
        self.under.append(pane)
        if self._column is not None:
            self._column.insert(1 + len(self.under) - 1, pane)

"""The two analysis tabs, each built when first opened: "Spectrograms" (the baseline's, the
current setting's and the measured recording's STFT on one colour scale) and "Frequency
response" (|H| and phase for A–D and the current setting, the change against A beside the
bump's spectrum, and the current car's modes). Each is filled with the session's result when
made and follows it after."""

from __future__ import annotations

from typing import Any

import panel as pn
import param
from param.parameters import NoNone

from app.session.compute import Result
from app.session.session import Session
from app.views.exports import modes_text
from app.views.plots import FrequencyPlot, SpectrogramPanel


class SpectrogramsView(pn.viewable.Viewer):
    """The spectrograms of the session's result."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose result is drawn.")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.plot = SpectrogramPanel()
        self._draw(self.session.result)
        self.session.param.watch(lambda event: self._draw(event.new), "result")

    def _draw(self, result: Result | None) -> None:
        if result is not None:
            self.plot.update(result.spectrograms)

    def contents(self) -> list:
        """The tab's objects: the three spectrograms in a row, the current setting's
        difference from the baseline under them."""
        figs = self.plot.figures
        return [pn.Row(*(figs[k] for k in self.plot.titles), sizing_mode="stretch_width"),
                pn.Row(figs["difference"], sizing_mode="stretch_width")]

    def __panel__(self) -> pn.Column:
        return pn.Column(*self.contents(), sizing_mode="stretch_width")


class FrequencyView(pn.viewable.Viewer):
    """The frequency responses of the session's result and the current car's modes."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose result is drawn.")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.plot = FrequencyPlot()
        # The modes table follows the rested result, as the other text panes do.
        rested: param.Parameter = self.session.param.text_result
        self.modes_pane = pn.pane.Markdown(pn.bind(modes_text, rested),
                                           sizing_mode="stretch_width", height=300,
                                           css_classes=["modes-table"])
        self._draw(self.session.result)
        self.session.param.watch(lambda event: self._draw(event.new), "result")

    def _draw(self, result: Result | None) -> None:
        if result is not None and result.frf is not None:
            self.plot.update(result.frf)
            # |H|'s unit: the signal's per metre of road input.
            self.plot.magnitude.yaxis.axis_label = f"|H| (({result.unit})/m)"

    def contents(self) -> list:
        """The tab's objects: magnitude, phase, change against A, then the modes."""
        return [pn.pane.Bokeh(self.plot.magnitude, sizing_mode="stretch_width"),
                pn.pane.Bokeh(self.plot.phase, sizing_mode="stretch_width"),
                pn.pane.Bokeh(self.plot.change, sizing_mode="stretch_width"),
                pn.pane.Markdown("### Modes of the current car"), self.modes_pane]

    def __panel__(self) -> pn.Column:
        return pn.Column(*self.contents(), sizing_mode="stretch_width")

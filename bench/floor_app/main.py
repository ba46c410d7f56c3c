"""The floor for bench_live.py: the least a Panel page with live data costs on this machine.

One Bokeh figure with one line of as many points as the dashboard draws per trace
(app/views/decimation.py DISPLAY_POINTS: 1,200 since 2026-12-18, 3,001 before; in a source of the
same name, so the benchmark's readiness check is the same) and one slider (the same range,
step and CSS class as the dashboard's FL pressure, so the benchmark drags it the same way)
whose every move sends the trace new data, served the way the dashboard is (`panel serve …
--setup app/server_setup.py`). Whatever the dashboard costs beyond this page, for a new
session or a drag, is the dashboard's own; this page's cost is Panel's, BokehJS's, the
browser's and the benchmark's on this machine.
"""

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

from app.views.decimation import DISPLAY_POINTS

pn.extension(throttled=False)
t = np.linspace(0.0, 3.0, DISPLAY_POINTS)   # the 3 s the dashboard's traces span
source = ColumnDataSource(data={"t": t, "y": np.sin(2 * np.pi * 1.5 * t)},
                          name="trace_current")
fig = figure(height=300, sizing_mode="stretch_width", title="Time trace",
             tools="pan,xwheel_zoom,box_zoom,reset,save")
fig.line("t", "y", source=source)
slider = pn.widgets.FloatSlider(name="FL pressure (bar)", start=0.8, end=3.5, step=0.05,
                                value=2.3, sizing_mode="stretch_width",
                                css_classes=["slider-pressure_FL"])
rng = np.random.default_rng(0)


def moved(event) -> None:
    """New data for every move (as the dashboard's trace of the current setting gets)."""
    source.data = {"t": t, "y": event.new * np.sin(2 * np.pi * 1.5 * t)
                   + 0.01 * rng.standard_normal(t.size)}


# As the dashboard's sliders (app/views/controls.py LiveSlider): no 50 ms hold of each move.
slider._debounce = 0
slider.param.watch(moved, "value")
pn.Row(pn.Column(slider, width=340), pn.pane.Bokeh(fig, sizing_mode="stretch_width"),
       sizing_mode="stretch_width").servable(title="FullCar floor")

"""An update sends the browser only what changed: while a pressure slider is dragged, the
Table 3 cases' traces and the baseline's spectrogram stay as they are (issue 15: light
payloads), and everything follows a change that moves them.

The figures are put in a Bokeh Document, as served, and the tests read the Document's change
events: what the browser would be sent. In a document Bokeh sends a source's data on every
assignment, equal or not (without one an equal assignment is silent, which is what these tests
watched before 2026-12-18 while every served update re-sent all the traces), so app/views/plots.py's
``set_data`` sends only the columns that changed; the traces' tests also guard that the
unchanged cases come out bitwise equal."""

from __future__ import annotations

import numpy as np
import pytest
from bokeh.document import Document
from bokeh.document.events import ColumnDataChangedEvent, ModelChangedEvent

from app.dashboard import Dashboard
from app.views.decimation import minmax_decimate


@pytest.fixture
def dash():
    d = Dashboard()
    d.document = Document()
    for fig in (d.ride.traces.figure, d.ride.energy.figure):
        d.document.add_root(fig)
    return d


def _watch(dash, sources: dict) -> list[str]:
    """The names (keys of ``sources``) of the sources whose data the Document would send,
    one per message, from now on."""
    names = {src.id: name for name, src in sources.items()}
    for src in sources.values():
        if src.document is None:
            dash.document.add_root(src)
    sent: list[str] = []

    def on_change(event) -> None:
        if isinstance(event, ColumnDataChangedEvent | ModelChangedEvent) and \
                getattr(event, "attr", None) == "data" and event.model.id in names:
            sent.append(names[event.model.id])
    dash.document.on_change(on_change)
    return sent


def _columns(dash, source) -> list[list[str]]:
    """The columns of ``source`` each message from now on would send (all for a new data)."""
    cols: list[list[str]] = []

    def on_change(event) -> None:
        if getattr(event, "model", None) is source and getattr(event, "attr", None) == "data":
            cols.append(sorted(event.cols) if isinstance(event, ColumnDataChangedEvent)
                        and event.cols is not None else sorted(source.data))
    dash.document.on_change(on_change)
    return cols


def test_a_pressure_change_resends_only_the_current_settings_trace(dash):
    changed = _watch(dash, dash.ride.traces.sources)
    dash.session.settings.pressure_FL = 1.9
    assert changed == ["current"]
    want = minmax_decimate(dash.session.result.t, dash.session.result.traces["current"])[1]
    np.testing.assert_array_equal(dash.ride.traces.sources["current"].data["y"], want)


def test_a_pressure_change_sends_the_changed_columns_only(dash):
    # The energy bars' factors stay: only their deltas go, and the current trace once (its
    # decimated samples' times may move with the values: min–max, app/views/decimation.py).
    trace = _columns(dash, dash.ride.traces.sources["current"])
    bars = _columns(dash, dash.ride.energy.source)
    reported = _columns(dash, dash.ride.energy.reported)
    dash.session.settings.pressure_FL = 1.9
    assert len(trace) == 1 and bars == [["delta"]] and reported == []


def test_set_data_sends_what_changed_and_nothing_for_equal_data():
    from bokeh.models import ColumnDataSource

    from app.views.plots import set_data
    doc = Document()
    src = ColumnDataSource(data={"t": np.arange(3.0), "y": np.array([1.0, np.nan, 2.0]),
                                 "x": [("A", "full"), ("A", "low"), ("B", "full")]})
    doc.add_root(src)
    sent = []
    doc.on_change(lambda e: sent.append(sorted(e.cols) if isinstance(
        e, ColumnDataChangedEvent) and e.cols is not None else "all"))
    same = {"t": np.arange(3.0), "y": np.array([1.0, np.nan, 2.0]),
            "x": [("A", "full"), ("A", "low"), ("B", "full")]}
    assert set_data(src, same) is False and sent == []           # equal, NaN included
    assert set_data(src, {**same, "y": np.array([1.0, 0.0, 2.0])}) and sent == [["y"]]
    assert set_data(src, {"t": [], "y": []}) and sent[-1] == "all"   # other columns
    assert dict(src.data) == {"t": [], "y": []}
    assert set_data(src, {"t": np.arange(2.0), "y": np.ones(2)}) and sent[-1] == "all"
    np.testing.assert_array_equal(src.data["y"], np.ones(2))


def test_a_change_that_moves_every_case_resends_every_trace(dash):
    changed = _watch(dash, dash.ride.traces.sources)
    dash.session.settings.speed_kmh = 25.0
    assert sorted(changed) == ["A", "B", "C", "D", "current"]
    changed.clear()
    dash.session.settings.drive = "LHD"   # B and C swap wheels; A and D stay
    assert sorted(changed) == ["B", "C"]
    for n in ("A", "B", "C", "D"):
        result = dash.session.result
        np.testing.assert_array_equal(dash.ride.traces.sources[n].data["y"],
                                      minmax_decimate(result.t, result.traces[n])[1])


def test_the_baseline_spectrogram_is_not_resent_while_a_pressure_moves(dash):
    panel = dash.spectrograms.plot   # (built on first use, filled with the current result)
    changed = _watch(dash, panel.sources)
    dash.session.settings.pressure_FL = 2.2   # quieter than A: the colour scale's top stays A's
    assert changed == ["current"]
    changed.clear()
    dash.session.settings.speed_kmh = 25.0
    assert sorted(changed) == ["baseline", "current"]


def test_the_baseline_image_follows_the_colour_scale_when_the_current_is_louder(dash):
    # The images are clipped 61 dB under the loudest cell on screen: when the current
    # setting becomes the loudest, the baseline's clipped image changes and is sent again.
    panel = dash.spectrograms.plot
    top = panel.mapper.high
    changed = _watch(dash, panel.sources)
    dash.session.settings.pressure_FL = 3.5   # stiffer: louder than A
    assert panel.mapper.high > top + 0.1
    assert sorted(changed) == ["baseline", "current"]
    image = np.asarray(panel.sources["baseline"].data["image"][0])
    assert image.min() >= panel.mapper.high - 61.0 - 1e-9


def test_a_pressure_change_reaches_no_legend(dash):
    # BokehJS rebuilds a legend on any change reaching it through its items (their
    # renderers, their data): a pressure change must change nothing the legends reference.
    # The current trace's item shows a stand-in whose visibility follows the real line's.
    from bokeh.models import CustomJS, Legend

    legends = [m for fig in (dash.ride.traces.figure, dash.ride.energy.figure)
               for m in fig.references() if isinstance(m, Legend)]
    assert len(legends) == 1   # the traces' (the energy bars' axis names their bands)
    reached = {m.id for legend in legends for m in legend.references()}
    changed: set[str] = set()
    dash.document.on_change(lambda e: changed.add(e.model.id) if hasattr(e, "model") else None)
    dash.session.settings.pressure_FL = 1.9
    assert changed and not changed & reached
    current = next(r for r in dash.ride.traces.figure.renderers
                   if getattr(r, "data_source", None) is dash.ride.traces.sources["current"])
    item = next(i for i in legends[0].items if i.label.value == "current setting")
    (shown,) = item.renderers
    assert shown is not current and np.isnan(shown.data_source.data["y"]).all()
    links = shown.js_property_callbacks["change:visible"]   # found by name, not held
    assert any(isinstance(cb, CustomJS) and cb.args.get("name") == current.name
               for cb in links)
    assert dash.document.get_model_by_name(current.name) is current

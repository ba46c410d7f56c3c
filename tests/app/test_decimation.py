"""Traces drawn at the screen's resolution (app/views/decimation.py) and drawn again, down to every
sample, for the time window a zoom or pan leaves in view (app/views/plots.py TracesPlot).

The references are the traces' own samples: every drawn point must be one of them, the peaks
planted in them must be drawn, and a zoomed window must be drawn sample for sample."""

from __future__ import annotations

import numpy as np
import pytest
from bokeh.events import RangesUpdate

from app.views.decimation import DISPLAY_POINTS, minmax_decimate, window_decimate
from app.views.plots import TracesPlot

FS = 1000.0


def _trace(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 7 Hz sine sampled at 1 kHz with 40 spikes (±5, well outside the sine) at random
    samples; returns t (s), y and the spikes' indices."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    y = np.sin(2 * np.pi * 7 * t) + 0.05 * rng.standard_normal(n)
    spikes = rng.choice(n, 40, replace=False)
    y[spikes] = rng.choice([-5.0, 5.0], 40)
    return t, y, spikes


def _are_samples(t: np.ndarray, y: np.ndarray, td: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """The indices of the drawn points (td, yd) in (t, y), asserting each is a sample."""
    at = np.searchsorted(t, td)
    np.testing.assert_array_equal(t[at], td)
    np.testing.assert_array_equal(y[at], yd)
    return at


def _spikes_drawn(t, y, spikes, td, yd, n_drawn_over: int) -> None:
    """Each spike drawn at its value within one bucket of its time: the drawn trace's
    buckets hold ``n_drawn_over / (DISPLAY_POINTS / 2)`` samples (two equal spikes in one
    bucket are drawn once)."""
    width = max(n_drawn_over / (DISPLAY_POINTS // 2), 1.0) / FS
    for s in spikes:
        near = np.abs(td - t[s]) <= width
        assert np.any(yd[near] == y[s]), f"the spike at {t[s]:.3f} s is not drawn"


def test_minmax_decimation_keeps_peaks():
    t = np.arange(100_000) / 1000
    y = np.sin(t)
    y[54_321] = 9.0
    td, yd = minmax_decimate(t, y, 1000)
    assert yd.size <= 1000 and yd.max() == 9.0 and np.all(np.diff(td) >= 0)


def test_the_whole_trace_is_drawn_within_the_budget_with_every_spike():
    t, y, spikes = _trace(3001)
    td, yd = window_decimate(t, y, None)
    assert td.size <= DISPLAY_POINTS and np.all(np.diff(td) > 0)
    _are_samples(t, y, td, yd)
    _spikes_drawn(t, y, spikes, td, yd, t.size)
    assert window_decimate(t[:500], y[:500], None)[0].size == 500   # short: every sample


def test_a_zoomed_window_is_drawn_sample_for_sample_and_the_rest_coarse():
    t, y, _ = _trace(3001)
    td, yd = window_decimate(t, y, (1.0005, 1.2))
    at = _are_samples(t, y, td, yd)
    assert np.all(np.diff(td) > 0)
    inside = np.flatnonzero((t >= 1.0005) & (t <= 1.2))
    # every sample in the window, and the one either side so the line reaches the edges
    want = np.arange(inside[0] - 1, inside[-1] + 2)
    assert set(want) <= set(at)
    outside = at[(at < want[0]) | (at > want[-1])]
    assert 0 < outside.size <= DISPLAY_POINTS
    assert td.size < t.size   # the rest is not drawn in full


def test_a_wide_window_of_a_long_recording_stays_within_twice_the_budget():
    t, y, spikes = _trace(200_000)
    window = (40.0, 140.0)    # 100,000 samples in view
    td, yd = window_decimate(t, y, window)
    _are_samples(t, y, td, yd)
    assert td.size <= 2 * DISPLAY_POINTS and np.all(np.diff(td) > 0)
    _spikes_drawn(t, y, spikes, td, yd, t.size)    # inside the window and outside it
    in_view = (td >= 40.0) & (td <= 140.0)
    assert in_view.sum() > 0.9 * DISPLAY_POINTS   # the budget spent on the window


@pytest.mark.parametrize("window", [(-5.0, 10.0), (3.5, 9.0), (1.2, 1.0005), (2.0, 2.0)])
def test_windows_past_the_ends_reversed_or_empty_still_draw_the_trace(window):
    t, y, spikes = _trace(3001)
    td, yd = window_decimate(t, y, window)
    _are_samples(t, y, td, yd)
    assert np.all(np.diff(td) > 0) and td.size <= 2 * DISPLAY_POINTS
    _spikes_drawn(t, y, spikes, td, yd, t.size)


def test_a_zoom_in_the_browser_redraws_the_traces_for_its_window():
    plot = TracesPlot()
    t, y, _ = _trace(3001)
    plot.update(t, {"A": -y, "current": y}, "a")
    assert len(plot.sources["current"].data["t"]) <= DISPLAY_POINTS
    # what BokehJS sends once a zoom or pan ends
    plot.figure._trigger_event(RangesUpdate(plot.figure, x0=1.0005, x1=1.2, y0=-6, y1=6))
    in_view = np.flatnonzero((t >= 1.0005) & (t <= 1.2))
    for name, trace in (("current", y), ("A", -y)):
        at = _are_samples(t, trace, np.asarray(plot.sources[name].data["t"]),
                          np.asarray(plot.sources[name].data["y"]))
        assert set(in_view) <= set(at)
    # the next update (a slider moved) is drawn for the same window
    plot.update(t, {"A": -y, "current": 2 * y}, "a")
    at = _are_samples(t, 2 * y, np.asarray(plot.sources["current"].data["t"]),
                      np.asarray(plot.sources["current"].data["y"]))
    assert set(in_view) <= set(at)
    # the reset tool's event (the whole range, padded): back within the budget
    plot.figure._trigger_event(RangesUpdate(plot.figure, x0=-0.15, x1=3.15, y0=-6, y1=6))
    assert len(plot.sources["current"].data["t"]) <= DISPLAY_POINTS



def test_a_cleared_recording_does_not_come_back_with_a_zoom():
    plot = TracesPlot()
    t, y, _ = _trace(3001)
    plot.update(t, {"current": y, "measured": 0.5 * y}, "a")
    assert len(plot.sources["measured"].data["t"]) > 0
    assert plot.items["measured"].visible and not plot.items["fitted"].visible
    plot.clear_measured()
    plot.figure._trigger_event(RangesUpdate(plot.figure, x0=1.0, x1=1.2, y0=-6, y1=6))
    assert len(plot.sources["measured"].data["t"]) == 0
    assert len(plot.sources["current"].data["t"]) > 0
    # the legend lists a recording's traces only while they are drawn
    assert not plot.items["measured"].visible and plot.items["current"].visible

"""An update sends the browser only what changed: while a pressure slider is dragged, the
Table 3 cases' traces and the baseline's spectrogram stay as they are (issue 15: light
payloads), and everything follows a change that moves them.

Bokeh sends (and fires ``on_change`` for) only an assignment whose value differs from the one
held, comparing arrays by value, so the traces' tests guard that the unchanged cases come out
bitwise equal; a spectrogram's image is a list of arrays, which Bokeh cannot compare, so
SpectrogramPanel skips an unchanged image itself (its test fails without that)."""

from __future__ import annotations

import numpy as np
import pytest

from app.dashboard import Dashboard


@pytest.fixture
def dash():
    return Dashboard()


def _watch(sources: dict) -> list[str]:
    changed: list[str] = []
    for name, src in sources.items():
        src.on_change("data", lambda _attr, _old, _new, name=name: changed.append(name))
    return changed


def test_a_pressure_change_resends_only_the_current_settings_trace(dash):
    changed = _watch(dash.traces.sources)
    dash.settings.pressure_FL = 1.9
    assert changed == ["current"]
    want = dash.result.traces["current"]
    np.testing.assert_array_equal(dash.traces.sources["current"].data["y"], want)


def test_a_change_that_moves_every_case_resends_every_trace(dash):
    changed = _watch(dash.traces.sources)
    dash.settings.speed_kmh = 25.0
    assert sorted(changed) == ["A", "B", "C", "D", "current"]
    changed.clear()
    dash.settings.drive = "LHD"   # B and C swap wheels; A and D stay
    assert sorted(changed) == ["B", "C"]
    for n in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(dash.traces.sources[n].data["y"], dash.result.traces[n])


def test_the_baseline_spectrogram_is_not_resent_while_a_pressure_moves(dash):
    panel = dash.spectrograms   # (built on first use, filled with the current result)
    changed = _watch(panel.sources)
    dash.settings.pressure_FL = 2.2   # quieter than A: the colour scale's top stays A's
    assert changed == ["current"]
    changed.clear()
    dash.settings.speed_kmh = 25.0
    assert sorted(changed) == ["baseline", "current"]


def test_the_baseline_image_follows_the_colour_scale_when_the_current_is_louder(dash):
    # The images are clipped 61 dB under the loudest cell on screen: when the current
    # setting becomes the loudest, the baseline's clipped image changes and is sent again.
    panel = dash.spectrograms
    top = panel.mapper.high
    changed = _watch(panel.sources)
    dash.settings.pressure_FL = 3.5   # stiffer: louder than A
    assert panel.mapper.high > top + 0.1
    assert sorted(changed) == ["baseline", "current"]
    image = np.asarray(panel.sources["baseline"].data["image"][0])
    assert image.min() >= panel.mapper.high - 61.0 - 1e-9

"""The recording-and-estimate workflow as a researcher meets it (issue 33): one noise floor
everywhere, a plain verdict per comparison and fit, the estimate on the crossing the table
lists, a crossing marked by hand, the rate checked at import, per-case metrics."""

import re

import numpy as np
import pytest

import fullcar
from app.dashboard import Dashboard
from app.session.compute import compute
from app.session.settings import Settings
from app.views.checks import energy_band_hz, rate_words
from app.views.verdicts import METRICS, comparison_verdict, estimate_verdict
from fullcar.recordings.compare import event_window_s, quiet_noise_rms, search_for_rate
from tests.drives import drive, phone_csv

NUMBER = r"(\d+(?:\.\d+)?)"


@pytest.fixture
def dash():
    return Dashboard()


def _noise_in(text: str) -> float:
    """The number after 'noise floor' (its tooltip's HTML skipped)."""
    return float(re.search(r"noise floor</span>\s*" + NUMBER, text).group(1))


def test_one_noise_floor_in_the_table_the_comparison_the_estimate_and_detectability(dash):
    t, acc = drive((10.0, 15.0, 20.0), (12.0, 31.0, 47.0), fs=100.0, noise_rms=0.08)
    dash.uploads.add("drive.csv", phone_csv(t, acc, tilt_deg=0.0))
    rec = dash.uploads.recording
    floor = quiet_noise_rms(rec, fullcar.highpass(rec.acc, rec.fs))
    shown = float(f"{floor:.3g}")
    assert _noise_in(dash.measured.events.table.object) == shown
    assert _noise_in(dash.ride.metrics_pane.object) == shown
    assert dash.session.result.comparison.metrics["noise_rms"] == pytest.approx(floor)
    dash.estimate_view.estimate()
    assert dash.session.estimation.noise_rms == pytest.approx(floor, rel=1e-12)
    assert _noise_in(dash.estimate_view.pane.object) == shown
    assert dash.estimate_view.noise.value == pytest.approx(floor)   # detectability's noise
    assert dash.estimate_view.noise.format == "0.[0000]"          # shown to 4 digits
    # The search's own threshold is named as what it is, not as a second "noise".
    assert "detection threshold" in dash.measured.events.table.object
    assert "noise level" not in dash.measured.events.table.object


def test_each_comparison_and_fit_ends_in_one_verdict_and_metrics_have_tooltips(dash):
    dash.uploads.load_example()
    text = dash.ride.metrics_pane.object
    assert text.count("**Verdict:**") == 1
    share = dash.session.result.comparison.metrics["explained"]
    assert f"the model explains {100 * share:.0f} % of the whole recording's energy" in text
    assert share > 0.9 and "close agreement" in text
    for name in ("explained", "RMS error", "correlation", "peak ratio", "energy ratio",
                 "noise floor", "spectrogram difference"):
        assert f'title="{METRICS[name]}">' in text.replace("&quot;", '"'), name
    dash.estimate_view.estimate()
    fit = dash.estimate_view.pane.object
    assert fit.startswith("**Verdict:**") and "estimate **usable**" in fit
    # A fit of the wrong car is called not usable, with the misfit test as its reason.
    est = dash.session.estimation
    bad = fullcar.Estimation(**{**est.__dict__, "fitted": 0.05 * est.fitted})
    words = estimate_verdict(bad)
    assert "not usable" in words and "explains too little" in words
    c = dash.session.result.comparison
    poor = type(c)(**{**c.__dict__, "metrics": {**c.metrics, "explained": 0.1}})
    assert "poor agreement" in comparison_verdict(poor, "this crossing")


def test_the_estimate_fits_the_tables_crossing_and_says_which(dash):
    # A drive whose strongest listed crossing is not where the model correlates best over
    # the whole file: the estimate must still fit the table's one, and say so.
    t, acc = drive((10.0, 15.0, 20.0), (12.0, 31.0, 47.0), fs=100.0)
    dash.uploads.add("drive.csv", phone_csv(t, acc, tilt_deg=0.0))
    listed = dash.session.crossings
    assert dash.measured.events.select.value == -1               # "the whole recording"
    dash.estimate_view.estimate()
    strongest = max(listed, key=lambda e: e.confidence)
    k = listed.index(strongest)
    text = dash.estimate_view.pane.object
    assert f"on crossing #{k + 1} at {strongest.t:.2f} s, the table's most confident" in text
    assert dash.session.estimate_fitted == [strongest]
    est = dash.session.estimation
    assert strongest.window[0] - 0.5 <= est.lag_s <= strongest.window[1]
    # The overview shades the fitted crossing's window.
    assert dash.overview.fitted.data["left"] == [strongest.window[0]]
    # The chosen one, when one is chosen.
    dash.measured.events.select.value = 0
    dash.estimate_view.estimate()
    assert f"on crossing #1 at {listed[0].t:.2f} s, the one chosen" in \
        dash.estimate_view.pane.object
    assert listed[0].window[0] - 0.5 <= dash.session.estimation.lag_s <= listed[0].window[1]


def test_a_crossing_is_marked_on_the_overview_and_compared(dash):
    t, acc = drive((15.0,), (20.0,), duration_s=40.0, fs=100.0)
    dash.uploads.add("drive.csv", phone_csv(t, acc, tilt_deg=0.0))
    assert dash.overview.pane.visible and dash.overview.pane in dash.ride.under
    assert len(dash.overview.drive.data["t"]) > 100
    assert dash.overview.listed.data["t"] == [e.t for e in dash.session.crossings]
    before = len(dash.session.crossings)
    dash.overview._tapped(type("Tap", (), {"x": 8.0})())     # a click on a quiet stretch
    assert len(dash.session.crossings) == before + 1
    assert dash.session.event is dash.session.crossings[-1]
    assert dash.session.event.t == 8.0 and dash.session.event.window == (7.7, 9.5)
    assert "(marked)" in list(dash.measured.events.select.options)[-1]
    assert "the crossing at 8.00 s" in dash.ride.metrics_pane.object
    # A click next to a listed crossing chooses it instead of marking another.
    dash.measured.mark(dash.session.crossings[0].t + 0.4)
    assert dash.session.event is dash.session.crossings[0]
    assert len(dash.session.crossings) == before + 1


def test_a_slow_recording_is_searched_and_said_too_slow(dash):
    fs = 16.7
    t, acc = drive((15.0,), (20.0,), duration_s=40.0, fs=fs)
    dash.uploads.add("slow.csv", phone_csv(t, acc, tilt_deg=0.0))
    rec = dash.uploads.recording
    assert rec.fs == pytest.approx(fs, rel=1e-3)
    table = dash.measured.events.table.object
    assert "window_s" not in table                       # searched, with its own window
    assert search_for_rate(rec) is not None and event_window_s(rec.fs) > 0.1
    assert "**too slow**" in table and "Record at" in table
    r = dash.session.result
    band = energy_band_hz(r.traces["current"], r.fs)
    assert 10.0 < band < 20.0                            # the seed's bump reaches ~14 Hz
    assert "this recording has it" in rate_words(100.0, r.traces["current"], r.fs)


def test_a_cases_rms_does_not_depend_on_the_current_setting():
    a = compute(Settings(), fullcar.Vehicle())
    b = compute(Settings(pressure_FL=1.0, pressure_FR=1.0, pressure_RL=1.0, pressure_RR=1.0),
                fullcar.Vehicle())
    assert b.t[-1] > a.t[-1]                              # the common run grew
    assert b.table[0]["rms"] == a.table[0]["rms"]          # case A's RMS did not change
    assert a.windows["A"] == b.windows["A"]
    n = int(round(a.windows["A"] * a.fs)) + 1
    assert a.table[0]["rms"] == pytest.approx(float(np.sqrt(np.mean(a.traces["A"][:n] ** 2))))


def test_the_report_and_the_signals_csv_carry_the_study(dash):
    import csv
    import io

    from app.views.report import recording_hash
    dash.uploads.load_example()
    dash.estimate_view.estimate()
    raw = dash.downloads.signals_file().getvalue()
    assert raw.startswith(b"\xef\xbb\xbf")                      # UTF-8's byte-order mark
    rows = list(csv.reader(io.StringIO(raw.decode("utf-8-sig"))))
    head = rows[0]
    assert head[0] == "t (s)" and "body_acc_FL measured, high-passed (m/s²)" in head
    assert "body_acc_FL fitted to measured (m/s²)" in head
    r, est = dash.session.result, dash.session.estimation
    assert len(rows) == r.t.size + 1
    col = head.index("body_acc_FL fitted to measured (m/s²)")
    k = int(np.searchsorted(r.t, est.t[10]))
    assert float(rows[k + 1][col]) == pytest.approx(float(np.interp(r.t[k], est.t, est.fitted)),
                                                    rel=1e-6, abs=1e-9)
    page = dash.downloads.report().getvalue()
    rec = dash.uploads.recording
    assert "example_drive.csv" in page and recording_hash(rec) in page
    assert page.count("<svg") == 1 and "estimate <strong>usable</strong>" in page
    assert "Verdict:" in page and "<script" not in page and "http://" not in \
        page.replace('xmlns="http://www.w3.org/2000/svg"', "")


def test_layout_points_presets_ranges_units_and_the_difference_spectrogram(dash):
    from app.views.plots import CASE_COLOURS
    presets = dash.controls.presets.objects
    assert [b.color for b in presets[:4]] == ["primary", "light", "light", "light"]
    dash.controls.apply_preset("C")
    assert [b.color for b in presets[:4]] == ["light", "light", "primary", "light"]
    dash.session.settings.pressure_FL = 2.0                 # no preset any more
    assert "primary" not in [b.color for b in presets[:4]]
    assert CASE_COLOURS["measured"] != "#E69F00"             # not a second orange
    dash.estimate_view.detect()
    plot = dash.estimate_view.plot
    top = max(s.location for s in dash.estimate_view.spans.values())
    assert plot.y_range.start == 0 and plot.y_range.end > top
    freq = dash.frequency
    assert freq.plot.magnitude.yaxis[0].axis_label == "|H| ((m/s²)/m)"
    assert len(freq.plot.modes.data["mode"]) == len(freq.plot.modes.data["f"]) > 0
    spec = dash.spectrograms.plot
    image = spec.diff_source.data["image"][0]
    assert image.shape == dash.session.result.spectrograms["current"].energy[0].shape
    assert np.nanmax(np.abs(image)) > 0.1                    # the FL change shows
    from bokeh.models.annotations import ColorBar
    bars = [r for f in (*spec.figures.values(), dash.sweeps.heat_fig)
            for r in f.right if isinstance(r, ColorBar)]
    assert len(bars) == 3 and all(b.title for b in bars)

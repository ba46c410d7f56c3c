"""The dashboard's text as pure functions of results (app/views/exports.py, app/views/estimate.py,
app/views/events.py): what each says, and that user text in it stays text."""

import dataclasses

import numpy as np

import fullcar
from app.session.compute import compute
from app.session.settings import Settings
from app.views.estimate import detect_markdown, estimate_markdown, estimate_text
from app.views.events import event_label, events_markdown
from app.views.exports import has_warnings, measured_markdown, modes_text, warnings_markdown
from fullcar.estimation.detectability import detectability
from fullcar.recordings.events import EventSearch

HOSTILE = '<img src=x onerror="alert(1)">'


def test_result_texts():
    r = compute(Settings(), fullcar.Vehicle())
    assert measured_markdown(None) == "" and modes_text(None) == ""
    assert measured_markdown(r).startswith("No measured recording")
    assert "heave" in modes_text(r)
    assert has_warnings(r) == bool(r.warnings)
    hostile = dataclasses.replace(r, measured_error=f"{HOSTILE}.csv: broken",
                                  warnings=[f"column {HOSTILE}"])
    for text in (measured_markdown(hostile), warnings_markdown(hostile)):
        assert "<img" not in text and "&lt;img" in text
    assert warnings_markdown(dataclasses.replace(r, warnings=[])) == " "
    assert not has_warnings(dataclasses.replace(r, warnings=[]))


def test_estimate_and_detectability_texts():
    sc = fullcar.Scenario(pressures=(1.7, 2.3, 2.3, 2.3), speed_kmh=12.0, t_start=1.0)
    run = fullcar.simulate(sc, fs=200.0, duration=5.0, outputs=["body_acc_FL"])
    y = run["body_acc_FL"][0] + fullcar.GRAVITY
    y = y + 0.02 * np.random.default_rng(0).normal(size=y.size)
    rec = fullcar.Recording(name=f"{HOSTILE}.csv", fs=200.0, t=run.t, acc=y, acc_column="a",
                            channels={}, units={})
    est = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=12.5))
    text = estimate_text(est, "")
    assert text == estimate_markdown(est, rec.name)
    assert "**Estimated from" in text and "<img" not in text and "1 crossing;" in text
    assert "car: Table 1" in text and "not calibrated" in text   # the car the fit assumed
    assert f"FL {est['FL'].value:.2f} bar" in text and "speed " in text
    assert estimate_text(est, "Not estimated: why") == "Not estimated: why"
    assert estimate_text(None, "") == ""
    d = detectability(sc, wheel="FL", noise_rms=0.05, fs=100.0)
    words = detect_markdown(d)
    assert f"{d.min_drop_bar:.3f} bar" in words and "FMVSS 138 warns at 0.42" in words
    assert ("(revealed)" in words) == d.reveals("FMVSS 138")


def test_event_texts():
    ev = fullcar.Event(t=12.013, t_rear=13.1, speed_kmh=10.14, peak=4.336, energy=2.0,
                       confidence=0.53, window=(11.7, 14.6))
    assert event_label(0, ev) == "#1 12.01 s · 10.1 km/h · peak 4.34 m/s²"
    lone = dataclasses.replace(ev, t_rear=None, speed_kmh=None)
    assert "speed ?" in event_label(1, lone)
    empty = EventSearch([], 0.0123, 0.0456, (2.0, 20.0), np.ones(3, dtype=bool))
    assert "No bump crossings found in x.csv" in events_markdown(empty, "x.csv")
    assert "0.0456" in events_markdown(empty, "x.csv")
    table = events_markdown(EventSearch([ev, lone], 0.01, 0.05, (2.0, 20.0),
                                        np.ones(3, dtype=bool)), "x.csv")
    assert "2 crossings in x.csv" in table and "no rear hit" in table
    assert events_markdown(None, "x") == ""

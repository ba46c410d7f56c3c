"""find_events on drives made by the independent integrator (tests/drives.py): crossings at
known times and speeds in a minute of road and phone noise, read from a tilted phone's CSV."""

import numpy as np
import pytest

import fullcar
import fullcar.recordings.store
from fullcar.recordings.events import search_events
from tests.drives import crossing, drive, phone_csv

SPEEDS, ARRIVALS = (10.0, 15.0, 20.0), (12.0, 31.0, 47.0)


def _matched(events, arrivals):
    """For each true arrival the event nearest to it, and the events matching none."""
    nearest = [min(events, key=lambda e: abs(e.t - t0)) for t0 in arrivals]
    false = [e for e in events if all(abs(e.t - t0) > 1.0 for t0 in arrivals)]
    return nearest, false


@pytest.mark.parametrize("fs", [100.0, 50.0])
def test_three_crossings_in_a_minute_from_a_tilted_phone(fs):
    t, acc = drive(SPEEDS, ARRIVALS, fs=fs)
    rec = fullcar.read_recording(phone_csv(t, acc, tilt_deg=25.0), name="drive.csv",
                                 vertical="gravity")
    events = fullcar.find_events(rec)
    nearest, false = _matched(events, ARRIVALS)
    assert len(false) <= 1, false
    for ev, t0, v in zip(nearest, ARRIVALS, SPEEDS):
        assert ev.t == pytest.approx(t0, abs=0.15)
        assert ev.speed_kmh == pytest.approx(v, rel=0.10)
        assert ev.t_rear == pytest.approx(t0 + fullcar.Vehicle().wheelbase / (v / 3.6),
                                          abs=0.2)
        assert ev.peak > 1.0 and 0 < ev.confidence <= 1 and ev.energy > 0
        assert ev.window[0] < ev.t < ev.window[1]


def test_the_energy_is_the_crossings_own():
    # Alone on a silent road, an event's energy is the crossing's Σ a²/fs (high-passed).
    fs = 100.0
    seg = crossing(15.0, fs, duration=6.0)
    rec = fullcar.Recording(name="one", fs=fs, t=np.arange(seg.size) / fs, acc=seg,
                            acc_column="a", channels={"a": seg}, units={"a": "m/s²"})
    (ev,) = fullcar.find_events(rec)
    sel = slice(int(ev.window[0] * fs), int(np.ceil(ev.window[1] * fs)) + 1)
    hp = fullcar.highpass(seg, fs)
    assert ev.energy == pytest.approx(float(np.sum(hp[sel] ** 2) / fs), rel=1e-9)
    assert ev.energy == pytest.approx(float(np.sum(hp ** 2) / fs), rel=0.05)  # the window holds it


def test_a_quiet_road_has_no_events_and_its_noise_is_measured():
    t, acc = drive((), (), fs=100.0, noise_rms=0.05, road_rms=0.0)
    rec = fullcar.Recording(name="quiet", fs=100.0, t=t, acc=9.80665 + acc, acc_column="a",
                            channels={}, units={})
    found = search_events(rec)
    assert len(found.events) <= 1
    # White noise 0.05 m/s² rms through the documented band-pass (2nd-order Butterworth,
    # 2–20 Hz, forward and backward: power gain |H|⁴): rms 0.05·√(2/fs ∫|H|⁴ df) = 0.0275;
    # the median of a 0.1 s moving RMS of noise this wide sits below its rms (a χ with few
    # degrees of freedom: measured 0.0253, −8 %).
    import scipy.signal
    sos = scipy.signal.butter(2, (2.0, 20.0), "bandpass", fs=100.0, output="sos")
    f, h = scipy.signal.sosfreqz(sos, worN=8192, fs=100.0)
    rms = 0.05 * np.sqrt(np.trapezoid(np.abs(h) ** 4, f) / 50.0)
    assert found.noise_rms == pytest.approx(rms, rel=0.15)
    assert found.quiet.mean() > 0.9


@pytest.mark.parametrize("kwargs, words", [
    ({"band_hz": (5.0, 2.0)}, "band_hz"),
    ({"band_hz": (0.0, 10.0)}, "band_hz"),
    ({"window_s": 0.0}, "window_s"),
    ({"threshold": float("nan")}, "threshold"),
    ({"speed_kmh_range": (50.0, 10.0)}, "speed_kmh_range"),
    ({"speed_kmh_range": "fast"}, "speed_kmh_range"),
])
def test_bad_settings_name_the_field(kwargs, words):
    t, acc = drive((), (), duration_s=5.0)
    rec = fullcar.Recording(name="x", fs=100.0, t=t, acc=acc, acc_column="a", channels={},
                            units={})
    with pytest.raises(fullcar.FullCarInputError, match=words):
        fullcar.find_events(rec, **kwargs)


def test_one_event_compared_like_for_like():
    # The 15 km/h crossing of the drive, against fullcar's simulation of it at 1 kHz: the
    # simulation goes to the recording's 100 Hz (anti-aliased) and high-pass, and only the
    # event's window of the minute is compared.
    t, acc = drive(SPEEDS, ARRIVALS, fs=100.0)
    rec = fullcar.Recording(name="drive", fs=100.0, t=t, acc=9.80665 + acc, acc_column="a",
                            channels={}, units={})
    ev = min(fullcar.find_events(rec), key=lambda e: abs(e.t - 31.0))
    sc = fullcar.Scenario(speed_kmh=15.0, road=fullcar.Bump(height=0.02, length=0.45))
    r = fullcar.simulate([sc], fs=1000.0, duration=4.0, outputs=["body_acc_FL"])
    c = fullcar.compare(rec, r["body_acc_FL"][0], r.fs, event=ev)
    m = c.metrics
    assert c.fs == 100.0
    # The simulation's arrival (t_start) falls on the drive's 31.0 s.
    assert m["lag_s"] + sc.t_start == pytest.approx(31.0, abs=0.02)
    assert m["correlation"] > 0.97
    # White noise 0.05 plus the 0.5–4 Hz wander 0.08, high-passed: measured on quiet stretches.
    assert 0.05 < m["noise_rms"] < 0.1
    # The noise's energy taken out, the event's energy is the model's (same physics).
    assert m["energy_ratio_above_noise"] == pytest.approx(1.0, abs=0.015)   # measured 0.004
    assert m["energy_ratio"] > m["energy_ratio_above_noise"]
    whole = fullcar.compare(rec, r["body_acc_FL"][0], r.fs)
    assert whole.metrics["lag_s"] == pytest.approx(m["lag_s"], abs=0.6)   # some crossing


def test_the_library_keeps_a_recordings_events(tmp_path):
    t, acc = drive(SPEEDS, ARRIVALS, fs=100.0)
    store = fullcar.recordings.store.RecordingStore(tmp_path)
    entry, _ = store.add("drive.csv", phone_csv(t, acc, tilt_deg=0.0))
    kept = entry.summary["events"]
    nearest = [min(kept, key=lambda e: abs(e["t"] - t0)) for t0 in ARRIVALS]
    for e, t0, v in zip(nearest, ARRIVALS, SPEEDS):
        assert e["t"] == pytest.approx(t0, abs=0.15) and e["speed_kmh"] == pytest.approx(v, rel=0.1)
    assert f"{len(kept)} crossings" in entry.label()
    assert store.get(entry.id).summary["events"] == kept          # as stored, read back


def test_a_nearly_silent_road_gives_one_event_per_crossing():
    # With a DAQ's noise (2 mm/s²), the filters' pre-echo before a crossing and the body's
    # ringing after it stand above the threshold: they are the crossing's, not events.
    t, acc = drive(SPEEDS, ARRIVALS, fs=100.0, noise_rms=0.002, road_rms=0.0)
    rec = fullcar.Recording(name="daq", fs=100.0, t=t, acc=9.80665 + acc, acc_column="a",
                            channels={}, units={})
    events = fullcar.find_events(rec)
    assert len(events) == 3, [(e.t, e.speed_kmh) for e in events]
    for ev, t0, v in zip(events, ARRIVALS, SPEEDS):
        assert ev.t == pytest.approx(t0, abs=0.15) and ev.speed_kmh == pytest.approx(v, rel=0.1)

"""Aligning a recording with a simulation."""

import numpy as np
import pytest

import fullcar
from fullcar.recordings.compare import resample_to


def _synthetic_recording(delay_s=1.237, fs_rec=200.0, noise=0.0, seed=0):
    r = fullcar.simulate(fullcar.Scenario(), fs=1000.0, duration=4.0, outputs=["body_acc_FL"])
    sim = r["body_acc_FL"][0]
    t_rec = np.arange(0, 8.0, 1 / fs_rec)
    meas = np.interp(t_rec - delay_s, r.t, sim, left=0.0, right=0.0)
    rng = np.random.default_rng(seed)
    meas = meas + 9.81 + noise * np.std(sim) * rng.normal(size=t_rec.size)
    rows = "\n".join(f"{a:.6f},{b:.7f}" for a, b in zip(t_rec, meas))
    rec = fullcar.read_recording(("t (s),acc_z (m/s^2)\n" + rows).encode(), name="syn.csv")
    return rec, sim, r.fs


def test_alignment_recovers_a_known_delay_and_agrees():
    rec, sim, fs = _synthetic_recording()
    c = fullcar.compare(rec, sim, fs)
    assert c.fs == 200.0
    assert c.lag_s == pytest.approx(1.237, abs=1 / 200)
    assert c.metrics["correlation"] > 0.99
    assert c.metrics["energy_ratio"] == pytest.approx(1.0, abs=0.05)
    assert c.metrics["peak_ratio"] == pytest.approx(1.0, abs=0.05)
    assert c.difference_db.shape == c.spectrogram_measured.energy.shape[1:]


def test_noise_lowers_correlation_and_manual_offset_moves_the_lag():
    rec, sim, fs = _synthetic_recording(noise=1.0, seed=3)
    c = fullcar.compare(rec, sim, fs)
    assert c.lag_s == pytest.approx(1.237, abs=2 / 200)
    assert 0.3 < c.metrics["correlation"] < 0.95
    assert c.metrics["energy_ratio"] > 1.5  # the noise's energy
    fixed = fullcar.compare(rec, sim, fs, align=False, offset_s=0.5)
    assert fixed.lag_s == 0.5 and fixed.metrics["correlation"] < c.metrics["correlation"]


def test_resample_keeps_a_slow_tone():
    fs = 1000.0
    t = np.arange(0, 2, 1 / fs)
    x = np.sin(2 * np.pi * 2 * t)
    y = resample_to(x, fs, 100.0)
    t2 = np.arange(y.size) / 100.0
    assert np.abs(y - np.sin(2 * np.pi * 2 * t2))[20:-20].max() < 1e-3


def test_no_overlap_is_a_clear_error():
    rec, sim, fs = _synthetic_recording()
    with pytest.raises(ValueError, match="do not overlap"):
        fullcar.compare(rec, sim, fs, align=False, offset_s=100.0)

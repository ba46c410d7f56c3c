"""detectability: the Fisher information of the estimator, checked against a Monte Carlo of
estimate_pressures on recordings from the independent integrator."""

import itertools

import numpy as np
import pytest

import fullcar
from fullcar.estimation.detectability import THRESHOLDS, detectability, detectability_curve
from tests.reference import reference_body_acc_fl

BASE = fullcar.Scenario(speed_kmh=12.0, road=fullcar.Bump(height=0.02),
                        pressures=(1.7, 2.3, 2.3, 2.3), t_start=1.0)


def test_the_fisher_figure_matches_a_monte_carlo_of_the_estimator():
    fs, noise = 500.0, 0.05
    d = detectability(BASE, wheel="FL", noise_rms=noise, fs=fs)
    t = np.arange(0, 5.0, 1 / fs)
    y = reference_body_acc_fl(BASE, t)
    values = []
    for seed in range(100):
        acc = fullcar.GRAVITY + y + noise * np.random.default_rng(1000 + seed).normal(size=t.size)
        rec = fullcar.Recording(name="mc", fs=fs, t=t, acc=acc, acc_column="a", channels={},
                                units={})
        values.append(fullcar.estimate_pressures(rec, BASE.with_(speed_kmh=13.0))["FL"].value)
    # Measured (150 seeds): the spread 0.0071 bar, the Fisher figure 0.0077 (+8 %).
    assert d.std_bar == pytest.approx(float(np.std(values)), rel=0.20)
    assert d.min_drop_bar == pytest.approx(2 * 1.644854 * d.std_bar, rel=1e-9)


def test_noise_events_and_rate_scale_as_the_formula_says():
    one = detectability(BASE, wheel="FL", noise_rms=0.05, fs=200.0)
    assert detectability(BASE, wheel="FL", noise_rms=0.10, fs=200.0).min_drop_bar == \
        pytest.approx(2 * one.min_drop_bar, rel=1e-9)
    assert detectability(BASE, wheel="FL", noise_rms=0.05, fs=200.0, events=4).min_drop_bar == \
        pytest.approx(one.min_drop_bar / 2, rel=1e-9)
    # White noise of a given RMS per sample: 4× the samples, half the standard error (to
    # the sampling's own effect on the sensitivities: measured 5 %).
    fast = detectability(BASE, wheel="FL", noise_rms=0.05, fs=800.0)
    assert fast.min_drop_bar == pytest.approx(one.min_drop_bar / 2, rel=0.12)


def test_faster_crossings_reveal_smaller_drops_up_to_the_wheel_hop_band():
    # A slow crossing is nearly static (the tyre's stiffness barely shapes the body's
    # response); as the bump's passage time falls towards the wheel-hop period (~0.1 s,
    # reached near 16 km/h for 0.45 m), the response depends more on the tyre.
    curve = detectability_curve(BASE, "FL", [6, 8, 10, 12, 15], noise_rms=0.05, fs=100.0)
    drops = [d.min_drop_bar for d in curve]
    assert all(a > b for a, b in itertools.pairwise(drops)), drops


def test_thresholds_and_words():
    d = detectability(BASE, wheel="FL", noise_rms=0.05, fs=100.0)
    assert d.thresholds_bar == {k: pytest.approx(f * 1.7) for k, f in THRESHOLDS.items()}
    assert d.thresholds_bar["FMVSS 138"] == pytest.approx(0.425)
    assert d.reveals("UN R141") == (d.min_drop_bar <= 0.34)
    noisy = detectability(BASE, wheel="FL", noise_rms=5.0, fs=50.0)
    assert not noisy.reveals("FMVSS 138")


@pytest.mark.parametrize("kwargs, words", [
    ({"noise_rms": 0.0, "fs": 100.0}, "noise_rms"),
    ({"noise_rms": 0.05, "fs": 1.0}, "fs must be"),
    ({"noise_rms": 0.05, "fs": 100.0, "events": 0}, "events must be"),
    ({"noise_rms": 0.05, "fs": 100.0, "wheel": "XX"}, "wheel must be"),
])
def test_bad_settings_are_refused_by_name(kwargs, words):
    with pytest.raises(fullcar.FullCarInputError, match=words):
        detectability(BASE, **kwargs)

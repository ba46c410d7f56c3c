"""Random roads: the simulated output's PSD against |H_road(f)|² S_road(f) from the frequency
response and ISO 8608's displacement PSD, and sweeps on a random road."""

import itertools

import numpy as np
import pytest
import scipy.signal

import fullcar

# ISO 8608, Table 1: G_d(n0) at n0 = 0.1 cycles/m, the classes' geometric means (m³).
ISO8608_GD0 = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6}

SPEED_KMH, LENGTH, FS = 72.0, 2000.0, 400.0


def _predicted(h, f, tracks, wheelbase, v, iso_class):
    """|H_road|² S_road: the temporal road PSD G_d(n)/v at n = f/v (ISO 8608, w = 2); rear
    inputs (l1 + l2)/v behind the front; left and right tracks coherent ("same") or
    independent."""
    s_road = ISO8608_GD0[iso_class] * ((f / v) / 0.1) ** -2.0 / v
    lag = np.exp(-2j * np.pi * f * wheelbase / v)
    if tracks == "same":
        return np.abs(h[0] + h[1] + (h[2] + h[3]) * lag) ** 2 * s_road
    return (np.abs(h[0] + h[2] * lag) ** 2 + np.abs(h[1] + h[3] * lag) ** 2) * s_road


@pytest.mark.parametrize("tracks", ["independent", "same"])
def test_output_psd_equals_frequency_response_times_road_psd(tracks):
    # 16 roads of 2 km at 72 km/h (the ensemble tames the random phases' scatter); fs high
    # enough that the road's first-order hold costs < 2 % of power at 20 Hz.
    v = SPEED_KMH / 3.6
    cases = [fullcar.Scenario(road=fullcar.RandomRoad("B", length=LENGTH, seed=s, tracks=tracks),
                              speed_kmh=SPEED_KMH, contact="linear") for s in range(16)]
    r = fullcar.simulate(cases, fs=FS, duration=0.5 + LENGTH / v, outputs=["body_acc_FL"])
    steady = (r.t > 5.5) & (r.t < LENGTH / v - 5.0)   # past the tapers at both ends
    f, psd = scipy.signal.welch(r["body_acc_FL"][:, steady], fs=FS, nperseg=4096, axis=-1)
    psd = psd.mean(axis=0)
    h = fullcar.frequency_response(cases[0], f[1:])["body_acc_FL"][0]
    pred = _predicted(h, f[1:], tracks, cases[0].vehicle.wheelbase, v, "B")
    edges = 0.5 * 2 ** (np.arange(17) / 3)                 # third-octave bands 0.5–20 Hz
    for lo, hi in itertools.pairwise(edges):
        band = (f[1:] >= lo) & (f[1:] < hi)
        ratio = psd[1:][band].mean() / pred[band].mean()
        assert ratio == pytest.approx(1.0, abs=0.10), f"{lo:.2f}–{hi:.2f} Hz: {ratio:.3f}"


def test_sweep_on_a_random_road_matches_the_analysis_of_each_scenario():
    road = fullcar.RandomRoad("C", length=60.0, seed=1)
    base = fullcar.Scenario(road=road, speed_kmh=40.0)
    table = fullcar.sweep(base, {"pressure_FL": [1.5, 2.3, 3.0]}, duration=8.0)
    for row in table.itertuples():
        sc = base.with_(pressures=(row.pressure_FL, 2.3, 2.3, 2.3))
        r = fullcar.simulate(sc, duration=8.0, outputs=["body_acc_FL"])
        y = r["body_acc_FL"][0]
        assert row.energy == pytest.approx(fullcar.signal_energy(y, r.fs), rel=1e-9)
        assert row.iso_aw == pytest.approx(fullcar.ride_comfort(y, r.fs).a_w, rel=1e-9)
    assert table.energy.is_monotonic_increasing or table.energy.is_monotonic_decreasing

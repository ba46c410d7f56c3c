"""fullcar.metrics against analytic values: the one place each quantity is computed."""

import numpy as np
import pytest

from fullcar.metrics import highpass, one_sided_weights, signal_energy, to_db


@pytest.mark.parametrize("n_fft, expected", [(8, [1, 2, 2, 2, 1]), (7, [1, 2, 2, 2])])
def test_one_sided_weights_fold_the_mirror_bins(n_fft, expected):
    assert one_sided_weights(n_fft // 2 + 1, n_fft).tolist() == expected
    # Parseval with them: Σ x² = (1/N) Σ_k w_k |X_k|² over the one-sided bins.
    x = np.random.default_rng(1).normal(size=n_fft)
    spec = np.fft.rfft(x)
    w = one_sided_weights(spec.size, n_fft)
    assert np.sum(w * np.abs(spec) ** 2) / n_fft == pytest.approx(np.sum(x ** 2), rel=1e-12)


def test_to_db_is_ten_log_ten_and_finite_at_zero():
    assert to_db(np.array([1.0, 10.0, 1000.0])).tolist() == pytest.approx([0.0, 10.0, 30.0])
    assert to_db(2.0, ref=2.0) == pytest.approx(0.0)
    assert np.isfinite(to_db(0.0)) and to_db(0.0) < -3000


@pytest.mark.parametrize("f, gain", [(0.5, 0.5), (0.25, 1 / 17), (2.0, 1 / (1 + 1 / 256))])
def test_highpass_is_a_zero_phase_second_order_butterworth_at_half_a_hertz(f, gain):
    # Forward and backward: amplitude gain |H|² = 1 / (1 + (f_c/f)⁴), no phase shift.
    fs, t = 100.0, np.arange(0, 400, 0.01)
    x = 3.0 + np.sin(2 * np.pi * f * t)          # an offset, which goes
    y = highpass(x, fs)
    mid = slice(t.size // 4, 3 * t.size // 4)      # away from the ends' transients
    amp = np.sqrt(2 * np.mean(y[mid] ** 2))
    assert amp == pytest.approx(gain, rel=0.01)
    lag = np.argmax(np.correlate(y[mid], x[mid] - 3.0, "full")) - (y[mid].size - 1)
    assert lag == 0


def test_band_energy_of_a_sinusoid_sits_in_its_band():
    fs = 1000.0
    t = np.arange(0, 10, 1 / fs)
    x = np.sin(2 * np.pi * 3.0 * t) + 0.5 * np.sin(2 * np.pi * 8.0 * t)
    total = signal_energy(x, fs)
    assert total == pytest.approx(10 * (0.5 + 0.125), rel=1e-9)   # ∫ A²/2 dt
    # The 10 s record is a rectangular window: its spectral leakage moves 0.4 % of the 8 Hz
    # line's energy across the 5 Hz edge (measured); the tolerance is three times that.
    low, high = signal_energy(x, fs, (0.0, 5.0)), signal_energy(x, fs, (5.0, fs / 2))
    assert low == pytest.approx(10 * 0.5, rel=3e-3)
    assert high == pytest.approx(10 * 0.125, rel=1.2e-2)
    assert low + high == pytest.approx(total, rel=1e-9)   # the bands tile the spectrum


def test_energy_change_of_a_signal_never_excited_is_zero_not_nan():
    # The dashboard fuzz found it: road_FL with the bump beside the FL track is zero in
    # every case, and 0/0 made every bar NaN.
    from fullcar import energy_delta_pct
    assert energy_delta_pct(0.0, 0.0) == 0.0
    out = energy_delta_pct(np.array([0.0, 2.0, 3.0]), np.array([0.0, 0.0, 2.0]))
    assert out[0] == 0.0 and np.isnan(out[1]) and out[2] == pytest.approx(50.0)

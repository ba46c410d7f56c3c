"""fullcar.metrics against analytic values: the one place each quantity is computed."""

import numpy as np
import pytest

from fullcar.analysis.metrics import highpass, one_sided_weights, signal_energy, to_db
from fullcar.errors import InputError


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
    low, high = signal_energy(x, fs, band=(0.0, 5.0)), signal_energy(x, fs, band=(5.0, fs / 2))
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


def _band_energy_by_definition(x, fs, band):
    """The definition spelled out: the record zero-padded to a 0.02 Hz (or finer) grid, one
    rfft, |X_k|² summed over the band's bins (both signs of frequency; edge bins by the share
    of their width inside), divided by fs · n."""
    import scipy.fft
    n = scipy.fft.next_fast_len(max(x.shape[-1], int(np.ceil(fs / 0.02))), real=True)
    spec = np.fft.rfft(x, n)
    f = np.arange(spec.shape[-1]) * fs / n
    df = fs / n
    share = np.clip((np.minimum(f + df / 2, band[1]) - np.maximum(f - df / 2, band[0])) / df,
                    0, 1)
    share[0] = 1.0 if band[0] <= 0 <= band[1] else share[0]
    mirror = np.full(f.size, 2.0)
    mirror[0] = 1.0
    if n % 2 == 0:
        mirror[-1] = 1.0
    return np.sum(mirror * share * np.abs(spec) ** 2, axis=-1) / (fs * n)


@pytest.mark.parametrize("n_samples, fs, band", [
    (10001, 1000.0, (0.0, 5.0)), (3001, 1000.0, (0.0, 5.0)), (4000, 1000.0, (5.0, 500.0)),
    (101, 200.0, (2.37, 7.1)), (4, 4.0, (0.0, 1.0)), (60001, 1000.0, (0.0, 5.0)),
    (2001, 500.0, (0.0, 250.0)), (777, 100.0, (3.0, 3.0))])
def test_band_energy_from_the_short_transform_equals_the_fine_grid_definition(
        n_samples, fs, band):
    # signal_energy takes one ~2T-point transform and precomputed weights (the quadratic
    # form's identity); the reference sums the fine grid's bins directly. Random walks and a
    # large offset: most of the energy sits at low frequency, some far outside the band.
    rng = np.random.default_rng(n_samples)
    x = rng.normal(size=(3, n_samples)).cumsum(axis=1) + 40.0
    expected = _band_energy_by_definition(x, fs, band)
    np.testing.assert_allclose(signal_energy(x, fs, band=band), expected, rtol=1e-11,
                               atol=1e-13 * np.sum(x ** 2) / fs)


def test_the_sweeps_shared_transform_gives_the_band_energy_and_the_wk_weighting():
    import scipy.fft

    from fullcar.analysis.comfort import wk_fft_length, wk_weight, wk_weight_of_spectrum
    from fullcar.analysis.metrics import band_energy_of_spectrum, band_fft_length, band_weights
    fs, n = 1000.0, 10001
    x = np.random.default_rng(3).normal(size=(4, n)).cumsum(axis=1) + 9.81
    n_fft = max(wk_fft_length(n, fs), band_fft_length(n))
    spec = scipy.fft.rfft(x, n_fft, axis=1)
    e = band_energy_of_spectrum(spec, band_weights(n, fs, (0.0, 5.0), n_fft))
    np.testing.assert_allclose(e, _band_energy_by_definition(x, fs, (0.0, 5.0)), rtol=1e-11)
    aw = wk_weight_of_spectrum(spec, x.mean(axis=1), n, fs, n_fft)
    np.testing.assert_allclose(aw, wk_weight(x, fs), rtol=0, atol=1e-12 * np.abs(x).max())
    with pytest.raises(InputError, match="n_fft"):
        band_weights(n, fs, (0.0, 5.0), 2 * n - 2)

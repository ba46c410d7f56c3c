"""Spectrogram, energy and ISO 2631 against analytic values and the standard's table."""

import numpy as np
import pytest

import fullcar
from fullcar.analysis.comfort import wk_response


def test_parseval_spectrogram_sums_to_signal_energy():
    rng = np.random.default_rng(0)
    fs = 1000.0
    x = rng.normal(size=(3, 7321))
    spec = fullcar.spectrogram(x, fs, f_max=None)
    assert spec.energy.shape[0] == 3
    np.testing.assert_allclose(spec.energy.sum(axis=(1, 2)), np.sum(x ** 2, axis=1) / fs,
                               rtol=1e-10)


def test_parseval_on_a_simulated_bump_crossing():
    r = fullcar.simulate(fullcar.Scenario(), outputs=["body_acc_FL"])
    x = r["body_acc_FL"]
    spec = fullcar.spectrogram(x, r.fs, f_max=None)
    assert spec.energy.sum() == pytest.approx(fullcar.signal_energy(x, r.fs)[0], rel=1e-10)


@pytest.mark.parametrize("f0", [3.0, 8.0, 17.5])
def test_pure_tone_spectrogram_peaks_at_its_frequency(f0):
    fs = 500.0
    t = np.arange(0, 6, 1 / fs)
    spec = fullcar.spectrogram(np.sin(2 * np.pi * f0 * t), fs)
    f_peak = spec.f[np.argmax(spec.energy[0].sum(axis=1))]
    assert abs(f_peak - f0) <= (spec.f[1] - spec.f[0]) / 2 + 1e-9


def test_band_energies_of_two_tones_match_analytic_values():
    fs, duration = 1000.0, 4.0
    t = np.arange(int(fs * duration)) / fs
    a1, a2 = 2.0, 0.5
    x = a1 * np.sin(2 * np.pi * 2.0 * t) + a2 * np.cos(2 * np.pi * 12.0 * t)
    # A sinusoid of amplitude A over a whole number of periods has energy A²/2 · duration.
    assert fullcar.signal_energy(x, fs) == pytest.approx((a1 ** 2 + a2 ** 2) / 2 * duration,
                                                         rel=1e-12)
    # A finite record leaks a little of each tone past the band edge (the rectangular
    # window's sidelobes), well under 0.2 % here.
    assert fullcar.signal_energy(x, fs, band=(0, 5)) == pytest.approx(a1 ** 2 / 2 * duration,
                                                                      rel=2e-3)
    assert fullcar.signal_energy(x, fs, band=(5, 500)) == pytest.approx(a2 ** 2 / 2 * duration,
                                                                        rel=2e-2)


def test_band_energy_of_a_gaussian_pulse_matches_its_spectrum():
    from scipy.special import erf
    fs, sigma, f_c = 1000.0, 0.05, 5.0
    t = np.arange(-2, 2, 1 / fs)
    x = np.exp(-t ** 2 / (2 * sigma ** 2))
    # |X(f)|² = 2πσ² exp(−(2πfσ)²): ∫ over |f| ≤ f_c is σ√π erf(2πσ f_c).
    assert fullcar.signal_energy(x, fs) == pytest.approx(sigma * np.sqrt(np.pi), rel=1e-9)
    assert fullcar.signal_energy(x, fs, band=(0, f_c)) == pytest.approx(
        sigma * np.sqrt(np.pi) * erf(2 * np.pi * sigma * f_c), rel=1e-4)


def test_energy_table_deltas_rms_peak_crest():
    x = np.array([[1.0, -1.0, 1.0, -1.0], [2.0, -2.0, 2.0, -2.0]])
    rows = fullcar.energy_table(x, fs=4.0, labels=["A", "B"])
    assert rows[0]["delta_pct"] == 0
    assert rows[1]["delta_pct"] == pytest.approx(300.0)
    assert rows[1]["rms"] == pytest.approx(2.0) and rows[1]["peak"] == 2.0
    assert rows[1]["crest_factor"] == pytest.approx(1.0)


# ISO 2631-1:1997 Table 3, Wk × 1000 at the one-third-octave band centres.
ISO_WK = {0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631,
          3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 12.5: 902,
          16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246, 63.0: 186,
          80.0: 132}


def test_wk_matches_iso_2631_table():
    nominal = np.array(list(ISO_WK))
    exact = 10 ** (np.round(10 * np.log10(nominal)) / 10)  # bands are 10^(n/10) Hz exactly
    got = np.abs(wk_response(exact)) * 1000
    np.testing.assert_allclose(got, list(ISO_WK.values()), rtol=0.02)


def test_weighted_rms_of_a_tone_is_its_rms_times_the_weight():
    fs = 1000.0
    t = np.arange(0, 40, 1 / fs)
    x = 1.0 * np.sin(2 * np.pi * 4.0 * t) + 9.81  # gravity is removed by the weighting
    c = fullcar.ride_comfort(x, fs)
    expect = np.abs(wk_response(4.0)) / np.sqrt(2)
    # Tolerances about 3× the measured error (the weighting's start-up at the record's ends):
    # a_w 0.1 %, MTVV 0.34 %, VDV 0.08 %.
    assert c.a_w == pytest.approx(expect, rel=3e-3)
    assert c.mtvv == pytest.approx(expect, rel=1e-2)
    # VDV of a steady sinusoid: (∫ a⁴ dt)^¼ = a_peak (3T/8)^¼.
    assert c.vdv == pytest.approx(np.abs(wk_response(4.0)) * (3 * 40 / 8) ** 0.25, rel=2.5e-3)


def test_crest_factor_of_a_sine_and_of_the_weighted_signal():
    fs = 1000.0
    t = np.arange(0, 40, 1 / fs)
    tone = np.sin(2 * np.pi * 4.0 * t)
    # A sine's peak over its RMS is √2 (measured error 8e-5 from the sampled peak).
    assert fullcar.crest_factor(tone) == pytest.approx(np.sqrt(2), rel=3e-4)
    # ISO 2631-1's crest factor is the same quantity of the Wk-weighted signal.
    c = fullcar.ride_comfort(tone + 9.81, fs)
    aw = fullcar.wk_weight(tone + 9.81, fs)
    assert c.crest_factor == pytest.approx(np.abs(aw).max() / np.sqrt(np.mean(aw ** 2)),
                                           rel=1e-12)


def test_spectrogram_validation():
    with pytest.raises(ValueError, match="overlap"):
        fullcar.spectrogram(np.zeros(100), 100.0, overlap=1.0)
    with pytest.raises(ValueError, match="4 samples"):
        fullcar.spectrogram(np.zeros(100), 100.0, window_s=0.01)
    with pytest.raises(ValueError, match="fs"):
        fullcar.signal_energy(np.zeros(10), 0.0)


def _scipy_reference(x, fs, n_win, hop):
    """|S|², f and t of scipy.signal.ShortTimeFFT (periodic Hann, one-sided, mfft = window):
    the reference the spectrogram's own slicing must reproduce."""
    import scipy.signal

    win = scipy.signal.windows.hann(n_win, sym=False)
    stft = scipy.signal.ShortTimeFFT(win, hop=hop, fs=fs, fft_mode="onesided", mfft=n_win)
    s = stft.stft(x, axis=-1)
    return np.abs(s) ** 2, stft.f, stft.t(x.shape[-1])


@pytest.mark.parametrize("n_t", [37, 500, 1001, 4096, 7321])
@pytest.mark.parametrize("window_s, overlap", [(0.5, 0.75), (0.064, 0.5), (0.031, 0.9),
                                               (0.008, 0.0), (0.25, 0.6)])
def test_the_slices_are_scipy_short_time_ffts(n_t, window_s, overlap):
    # The spectrogram slices the signal itself (scipy.signal costs every start ~1 s): each
    # slice's range, position, window and transform against scipy's ShortTimeFFT, through
    # the energy's own scaling (one constant for all cells).
    from fullcar.analysis.spectral import hann_periodic

    rng = np.random.default_rng(n_t)
    fs = 1000.0
    x = rng.normal(size=(2, n_t))
    spec = fullcar.spectrogram(x, fs, window_s=window_s, overlap=overlap, f_max=None)
    n_win = int(round(spec.window_s * fs))
    hop = int(round(n_win * (1 - spec.overlap)))
    power, f, t = _scipy_reference(x, fs, n_win, hop)
    np.testing.assert_allclose(spec.f, f, rtol=0, atol=1e-12)
    np.testing.assert_allclose(spec.t, t, rtol=0, atol=1e-12)
    assert spec.energy.shape == power.shape
    ratio = spec.energy / np.where(power > 0, power, np.nan)
    inner = ratio[:, 1:-1] if ratio.shape[1] > 2 else ratio   # DC and Nyquist weigh 1, not 2
    scale = np.nanmedian(inner)
    np.testing.assert_allclose(inner, scale, rtol=1e-9)
    import scipy.signal
    np.testing.assert_allclose(hann_periodic(n_win),
                               scipy.signal.windows.hann(n_win, sym=False), atol=1e-15)

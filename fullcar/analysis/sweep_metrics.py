"""A sweep's metrics of its records (``_metrics``): energy (full, low band), peak, RMS and
ISO 2631-1 a_w of each row, equal to the analysis functions' for the same record to
rounding, made in two compiled passes around one transform each way per row, at the sweep's
transform length (:func:`metric_fft_length`). :mod:`fullcar.analysis.sweep` reduces every
sub-chunk's records with it as the solver makes them."""

from __future__ import annotations

import threading

import numpy as np
import scipy.fft
from numba import njit

from .comfort import _ones_spectrum, _wk_bins
from .metrics import band_weights


def metric_fft_length(n_samples: int, fs: float) -> int:
    """The transform length of a sweep's metrics for records of ``n_samples`` samples at ``fs``
    Hz: the smallest m · 2^j (m ∈ 1, 3, 5, 9, 15) at which both the Wk weighting's padding
    (≥ T + 20 s · fs + 1, :func:`fullcar.analysis.comfort.wk_fft_length`'s condition) and the
    band energy's (≥ 2T − 1, :func:`fullcar.analysis.metrics.band_fft_length`) hold.

    Why not wk_fft_length's power of two: for 10 s at 1 kHz that is 32,768 points where
    30,720 (15 · 2^11) suffice, and pocketfft does a length with a large power of two about as
    fast per point as a pure one (measured on this project's 2-core machine, 8 rows forward
    and back, 40 runs interleaved: median 0.72 against 0.90 ms per row, best 0.32 against
    0.37); scipy's next_fast_len (30,375 = 3^5 · 5^3) was slower than either. For the sweep's
    records (simulated responses) the metrics equal those at 32,768 to rounding (measured
    ≤ 4e-15 relative): past 20 s the high-pass's impulse response has decayed by e^−35, and
    the band energy is exact at any length ≥ 2T − 1. A broadband record differs more (white
    noise, 3,990 samples at 1 kHz: a_w by 2.6e-10 relative, measured 2026-12-22): the
    weighting is cut at the Nyquist frequency, where it is not zero, and that cut's ringing
    decays slowly, so a little of it wraps around at either length."""
    need = max(n_samples + int(20 * fs) + 1, 2 * n_samples - 1)
    lengths = []
    for m in (1, 3, 5, 9, 15):
        length = m
        while length < need:
            length *= 2
        lengths.append(length)
    return min(lengths)


METRIC_ROWS = 8
"""Rows whose metrics are computed at once in a sweep: their padded spectra (~2 MB) stay in
cache (measured 0.41–0.52 ms per row against 0.66–0.72 for blocks of 50)."""


@njit(cache=True, nogil=True)
def _row_sums(x: np.ndarray, out: np.ndarray, copy: np.ndarray) -> None:
    """For each row of x (n, T): Σ x², max |x|, Σ x into out (n, 3), in one pass (four
    running sums each: independent chains the core overlaps, and the rounding of a pairwise
    sum's order, ~1e-16 relative, not a long chain's); and, where ``copy`` has rows (n, ≥ T),
    the row written into copy[:, :T] in the same pass (``copy[:0]``: none)."""
    n_t = x.shape[1]
    keep = copy.shape[0] > 0
    for i in range(x.shape[0]):
        q0 = q1 = q2 = q3 = 0.0
        s0 = s1 = s2 = s3 = 0.0
        top = 0.0
        j = 0
        while j + 4 <= n_t:
            a, b, c, d = x[i, j], x[i, j + 1], x[i, j + 2], x[i, j + 3]
            if keep:
                copy[i, j], copy[i, j + 1], copy[i, j + 2], copy[i, j + 3] = a, b, c, d
            q0 += a * a
            q1 += b * b
            q2 += c * c
            q3 += d * d
            s0 += a
            s1 += b
            s2 += c
            s3 += d
            top = max(top, abs(a), abs(b), abs(c), abs(d))
            j += 4
        while j < n_t:
            a = x[i, j]
            if keep:
                copy[i, j] = a
            q0 += a * a
            s0 += a
            top = max(top, abs(a))
            j += 1
        out[i, 0] = (q0 + q1) + (q2 + q3)
        out[i, 1] = top
        out[i, 2] = (s0 + s1) + (s2 + s3)


@njit(cache=True, nogil=True)
def _weigh_spectra(spec: np.ndarray, mean: np.ndarray, ones: np.ndarray, wk: np.ndarray,
                   weights: np.ndarray, band: np.ndarray) -> None:
    """One pass over the rows' spectra spec (n, F) (rfft at n_fft): the band energies
    Σ_j W_j |Y_j|² into band (n,) (:func:`fullcar.analysis.metrics.band_energy_of_spectrum`),
    and spec overwritten by (Y − x̄ · rfft(1_T)) · Wk, the centred record's Wk-weighted
    spectrum (:func:`fullcar.analysis.comfort.wk_weight_of_spectrum`)."""
    for i in range(spec.shape[0]):
        e0 = e1 = 0.0
        m = mean[i]
        f = 0
        n_f = spec.shape[1]
        while f + 2 <= n_f:
            a, b = spec[i, f], spec[i, f + 1]
            e0 += weights[f] * (a.real * a.real + a.imag * a.imag)
            e1 += weights[f + 1] * (b.real * b.real + b.imag * b.imag)
            spec[i, f] = (a - m * ones[f]) * wk[f]
            spec[i, f + 1] = (b - m * ones[f + 1]) * wk[f + 1]
            f += 2
        if f < n_f:
            a = spec[i, f]
            e0 += weights[f] * (a.real * a.real + a.imag * a.imag)
            spec[i, f] = (a - m * ones[f]) * wk[f]
        band[i] = e0 + e1


_BUFFERS = threading.local()


def _padded_buffer(rows: int, n: int, n_fft: int) -> np.ndarray:
    """This thread's (rows, n_fft) buffer of records zero-padded past sample n, made once per
    shape: the passes write its first n columns only, so its tail stays zero between calls.
    Why: made per call it was 2 MB zeroed and faulted in per sub-chunk (4 µs a scenario),
    memory traffic the other core's chunk shares."""
    key = (rows, n, n_fft)
    if getattr(_BUFFERS, "key", None) != key:
        _BUFFERS.key, _BUFFERS.array = key, np.zeros((rows, n_fft))
    return _BUFFERS.array


def _metrics(y: np.ndarray, fs: float, low_band_hz: float) -> dict[str, np.ndarray]:
    """Energy (full, low band), peak, RMS and ISO 2631-1 a_w for each row of y (N, T): the
    quantities of :func:`fullcar.signal_energy`, :func:`fullcar.peak`, :func:`fullcar.rms` and
    a_w of :func:`fullcar.ride_comfort`, so a sweep's row equals the analysis of the same
    scenario to rounding. The band energy and the Wk weighting share one transform per row
    (:func:`fullcar.analysis.metrics.band_weights`,
    :func:`fullcar.analysis.comfort.wk_weight_of_spectrum`), on this thread (the sweep runs
    a chunk per core); the rest is two compiled passes, one over the records, one over their
    spectra. Rows go through it in blocks of :data:`METRIC_ROWS`, transformed at
    :func:`metric_fft_length`."""
    n_rows, n = y.shape
    n_fft = metric_fft_length(n, fs)
    weights = band_weights(n, fs, (0.0, float(low_band_hz)), n_fft)
    ones, wk = _ones_spectrum(n, n_fft), _wk_bins(n_fft, fs)
    sums, weighted = np.empty((n_rows, 3)), np.empty((n_rows, 3))
    band = np.empty(n_rows)
    # The block's records, zero-padded, in one contiguous buffer made once per thread (the
    # tail stays zero), written by the pass that sums them: scipy.fft given the strided rows
    # and n_fft pads a fresh copy per block, measured alone 0.39-0.43 against 0.11-0.12 ms
    # per row.
    padded = _padded_buffer(min(METRIC_ROWS, n_rows), n, n_fft)
    for lo in range(0, n_rows, METRIC_ROWS):
        rows = slice(lo, min(lo + METRIC_ROWS, n_rows))
        block = padded[:rows.stop - lo]
        _row_sums(y[rows], sums[rows], block)
        spec = scipy.fft.rfft(block, axis=1, workers=1)
        _weigh_spectra(spec, sums[rows, 2] / n, ones, wk, weights, band[rows])
        _row_sums(scipy.fft.irfft(spec, n_fft, axis=1, workers=1)[:, :n], weighted[rows],
                  padded[:0])
    return {"energy": sums[:, 0] / fs, "energy_low": band, "peak": sums[:, 1],
            "rms": np.sqrt(sums[:, 0] / n), "iso_aw": np.sqrt(weighted[:, 0] / n)}

"""Ride comfort beyond the seed: ISO 2631-1 weighting Wk, weighted RMS, VDV and MTVV.

The frequency weighting Wk for vertical whole-body vibration (ISO 2631-1:1997, Annex A;
ISO 8041-1:2017) is the product of

* band limiting: a 2nd-order Butterworth high-pass at f1 = 0.4 Hz and low-pass at f2 = 100 Hz,
  H_h = s² / (s² + ω1 s/Q1 + ω1²), H_l = ω2² / (s² + ω2 s/Q1 + ω2²), Q1 = 1/√2;
* the acceleration–velocity transition, H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²) with
  f3 = f4 = 12.5 Hz, Q4 = 0.63;
* the upward step, H_s = (s² + s ω5/Q5 + ω5²) / (s² + s ω6/Q6 + ω6²), (f5/f6)² ≈ 0.5 at low
  and 1 at high frequency: f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91;

with gain K = 1. It is applied in the frequency domain (exact at every bin, any sampling rate)
with enough zero padding that the causal impulse response does not wrap around.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np
import scipy.fft

from ..errors import InputError
from .metrics import crest_factor, rms

_FFT_WORKERS = min(os.cpu_count() or 1, 4)   # rows of a batch transformed on several cores

WK = {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "q4": 0.63, "f5": 2.37, "q5": 0.91,
      "f6": 3.35, "q6": 0.91, "k": 1.0}
"""ISO 2631-1 Table A.2, weighting Wk."""

MTVV_TAU_S = 1.0
"""Integration time of the running RMS for MTVV (ISO 2631-1 §6.3.1 recommends τ = 1 s)."""


def wk_response(f: np.ndarray) -> np.ndarray:
    """Complex Wk frequency response at frequencies ``f`` (Hz), any shape."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w = {k: 2 * np.pi * WK[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6")}
    q1 = 1 / np.sqrt(2)
    h_h = s ** 2 / (s ** 2 + w["f1"] * s / q1 + w["f1"] ** 2)
    h_l = w["f2"] ** 2 / (s ** 2 + w["f2"] * s / q1 + w["f2"] ** 2)
    h_t = (1 + s / w["f3"]) / (1 + s / (WK["q4"] * w["f4"]) + (s / w["f4"]) ** 2)
    h_s = (s ** 2 + s * w["f5"] / WK["q5"] + w["f5"] ** 2) / \
        (s ** 2 + s * w["f6"] / WK["q6"] + w["f6"] ** 2)
    return WK["k"] * h_h * h_l * h_t * h_s


def wk_fft_length(n_samples: int, fs: float) -> int:
    """Transform length of the Wk weighting: a power of two ≥ T + 20 s · fs + 1, so the
    0.4 Hz high-pass's causal impulse response (decayed by e^−35 after 20 s) does not wrap."""
    return 1 << int(np.ceil(np.log2(n_samples + int(20 * fs) + 1)))


def wk_weight(x: np.ndarray, fs: float) -> np.ndarray:
    """Wk-weighted acceleration a_w(t) of ``x`` (T,) or (N, T) m/s² sampled at ``fs`` Hz.

    Gravity and any DC are removed by the band-limiting high-pass. Zero padding of at least
    20 s (:func:`wk_fft_length`) keeps the filter causal.
    """
    arr = np.asarray(x, dtype=float)
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"fs must be > 0 Hz, got {fs!r}")
    n = arr.shape[-1]
    # Remove the mean first: a constant passes the high-pass as a slowly decaying transient
    # that would otherwise dominate a short record.
    centred = arr - arr.mean(axis=-1, keepdims=True)
    n_fft = wk_fft_length(n, fs)
    spec = scipy.fft.rfft(centred, n_fft, axis=-1, workers=_FFT_WORKERS)
    spec *= _wk_bins(n_fft, fs)
    return scipy.fft.irfft(spec, n_fft, axis=-1, workers=_FFT_WORKERS)[..., :n]


def wk_weight_of_spectrum(spec: np.ndarray, mean: np.ndarray, n_samples: int, fs: float,
                          n_fft: int, workers: int = 1) -> np.ndarray:
    """:func:`wk_weight` of records (N, T) given their rfft ``spec`` (N, n_fft//2 + 1) at a
    length n_fft ≥ :func:`wk_fft_length` and their means (N,) — for callers that transform
    the record once for several measures (a sweep's band energy and a_w). The mean comes off
    in the frequency domain: rfft(x − x̄) = rfft(x) − x̄ · rfft(1_T)."""
    if n_fft < wk_fft_length(n_samples, fs):
        raise InputError(f"the Wk weighting needs n_fft ≥ {wk_fft_length(n_samples, fs)}, "
                         f"got {n_fft}")
    centred = spec - np.asarray(mean)[:, None] * _ones_spectrum(n_samples, n_fft)
    centred *= _wk_bins(n_fft, fs)
    return scipy.fft.irfft(centred, n_fft, axis=-1, workers=workers)[..., :n_samples]


@functools.lru_cache(maxsize=8)
def _wk_bins(n_fft: int, fs: float) -> np.ndarray:
    """Wk at the bins of an n_fft-point rfft at ``fs`` Hz."""
    h = wk_response(np.fft.rfftfreq(n_fft, 1 / fs))
    h.flags.writeable = False
    return h


@functools.lru_cache(maxsize=8)
def _ones_spectrum(n_samples: int, n_fft: int) -> np.ndarray:
    """rfft of T ones zero-padded to n_fft."""
    ones = scipy.fft.rfft(np.ones(n_samples), n_fft)
    ones.flags.writeable = False
    return ones


def weighted_rms(x: np.ndarray, fs: float) -> np.ndarray:
    """ISO 2631-1 a_w alone, eq. (1): the RMS of :func:`wk_weight` (as :func:`ride_comfort`
    gives it, without the VDV and MTVV a sweep's table does not show)."""
    return rms(wk_weight(x, fs))


@dataclass(frozen=True)
class Comfort:
    """ISO 2631-1 ride-comfort measures of N signals (each (N,) or scalar).

    a_w: weighted RMS acceleration (m/s²), ISO 2631-1 eq. (1).
    vdv: vibration dose value (m/s^1.75), (∫ a_w⁴ dt)^¼, eq. (5).
    mtvv: maximum transient vibration value (m/s²), the largest running RMS with τ = 1 s,
        eqs. (3)–(4).
    crest_factor: peak |a_w| / a_w; above 9 the standard asks for VDV and MTVV as well.
    """

    a_w: np.ndarray
    vdv: np.ndarray
    mtvv: np.ndarray
    crest_factor: np.ndarray


def ride_comfort(x: np.ndarray, fs: float, *, tau_s: float = MTVV_TAU_S) -> Comfort:
    """Weighted RMS, VDV and MTVV of vertical acceleration ``x`` (T,) or (N, T) in m/s².

    Args:
        x: vertical acceleration, shape (T,) or (N, T), m/s² (gravity may be included: the
            weighting removes DC).
        fs: sampling rate (Hz), > 0.
        tau_s: integration time (s) of the MTVV's running RMS, a moving window of
            round(tau_s · fs) samples (at least one); default :data:`MTVV_TAU_S` (1 s). A
            record shorter than that gives its whole mean square over ``tau_s``.

    Returns:
        :class:`Comfort`, each measure a scalar for (T,) or shape (N,) for (N, T).
    """
    aw = wk_weight(x, fs)
    a_w = rms(aw)
    vdv = (np.sum(aw ** 4, axis=-1) / fs) ** 0.25
    n_tau = max(1, int(round(tau_s * fs)))
    sq = np.cumsum(aw ** 2, axis=-1)
    pad = np.zeros((*sq.shape[:-1], 1))
    sq = np.concatenate([pad, sq], axis=-1)
    if sq.shape[-1] - 1 >= n_tau:
        running = (sq[..., n_tau:] - sq[..., :-n_tau]) / n_tau
    else:  # shorter than τ: the whole record's mean square over τ
        running = sq[..., -1:] / n_tau
    mtvv = np.sqrt(np.max(running, axis=-1))
    return Comfort(a_w=a_w, vdv=vdv, mtvv=mtvv, crest_factor=crest_factor(aw))

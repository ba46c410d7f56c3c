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

import os
from dataclasses import dataclass

import numpy as np
import scipy.fft

from .errors import InputError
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


def wk_weight(x: np.ndarray, fs: float) -> np.ndarray:
    """Wk-weighted acceleration a_w(t) of ``x`` (T,) or (N, T) m/s² sampled at ``fs`` Hz.

    Gravity and any DC are removed by the band-limiting high-pass. Zero padding of at least
    20 s (the 0.4 Hz high-pass's impulse response has decayed by then) keeps the filter causal.
    """
    arr = np.asarray(x, dtype=float)
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"fs must be > 0 Hz, got {fs!r}")
    n = arr.shape[-1]
    # Remove the mean first: a constant passes the high-pass as a slowly decaying transient
    # that would otherwise dominate a short record.
    centred = arr - arr.mean(axis=-1, keepdims=True)
    n_fft = 1 << int(np.ceil(np.log2(n + int(20 * fs) + 1)))
    spec = scipy.fft.rfft(centred, n_fft, axis=-1, workers=_FFT_WORKERS)
    spec *= wk_response(np.fft.rfftfreq(n_fft, 1 / fs))
    return scipy.fft.irfft(spec, n_fft, axis=-1, workers=_FFT_WORKERS)[..., :n]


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


def ride_comfort(x: np.ndarray, fs: float, tau_s: float = MTVV_TAU_S) -> Comfort:
    """Weighted RMS, VDV and MTVV of vertical acceleration ``x`` (T,) or (N, T) in m/s²."""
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

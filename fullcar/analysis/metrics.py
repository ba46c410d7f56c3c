"""One place per quantity: the numbers every caller (sweeps, comparison, plots, recordings,
the reproduction report) computes the same way.

- Signal energy (docs/model.md, "Signal energy"): E = Σ x[n]² / fs, in (unit)²·s; its part in a
  band by Parseval over a zero-padded DFT (:func:`signal_energy`).
- One-sided spectrum weights: a real signal's power at ±f folded onto f ≥ 0 — 2 for every bin
  but DC and (even length) Nyquist, which are 1 (:func:`one_sided_weights`).
- Levels in dB: 10 log10(E / E_ref) for energies (:func:`to_db`).
- RMS, peak, crest factor (peak / RMS; ISO 2631-1 §6.2.1), energy change against a baseline.
- The recordings' high-pass: the mean removed, then a zero-phase 2nd-order Butterworth at
  0.5 Hz, the seed's sensor's lower band edge (:func:`highpass`).

ISO 2631-1's frequency weighting and a_w live in :mod:`fullcar.analysis.comfort`, which uses these.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.fft

from ..errors import InputError

BAND_RESOLUTION_HZ = 0.02
"""Bin spacing (Hz) of the zero-padded transform behind band energies."""
DEFAULT_LOW_BAND_HZ = 5.0
"""Edge of the "low frequency" band (Hz), which the seed leaves open: 5 Hz separates the body
modes (1–2.5 Hz) from wheel hop (7–10 Hz)."""
SEED_SENSOR_HIGHPASS_HZ = 0.5
"""The seed's accelerometer responds from 0.5 Hz: measured signals are high-passed there."""


def _as_batch(x: np.ndarray) -> tuple[np.ndarray, bool]:
    arr = np.asarray(x, dtype=float)
    if arr.ndim not in (1, 2):
        raise InputError(f"signal must have shape (T,) or (N, T), got {arr.shape}")
    if arr.shape[-1] < 2:
        raise InputError("signal must have at least two samples")
    return np.atleast_2d(arr), arr.ndim == 1


def _check_fs(fs: float) -> float:
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"fs must be a sampling rate > 0 Hz, got {fs!r}")
    return float(fs)


def one_sided_weights(n_bins: int, n_fft: int) -> np.ndarray:
    """Weights (n_bins,) that fold a real signal's two-sided power onto the ``n_bins`` bins
    f ≥ 0 of its ``n_fft``-point transform: 1 at DC, 1 at Nyquist when ``n_fft`` is even
    (those bins have no mirror), 2 elsewhere."""
    weight = np.full(n_bins, 2.0)
    weight[0] = 1.0
    if n_fft % 2 == 0 and n_bins == n_fft // 2 + 1:
        weight[-1] = 1.0
    return weight


def to_db(energy: np.ndarray | float, *, ref: float = 1.0) -> np.ndarray:
    """Energy level 10 log10(E / ref) in dB; zero energy maps to the smallest positive float's
    level (about −3077 dB) instead of −inf."""
    e = np.maximum(np.asarray(energy, dtype=float), np.finfo(float).tiny)
    return 10.0 * np.log10(e / ref)


def highpass(x: np.ndarray, fs: float, *, f_c: float = SEED_SENSOR_HIGHPASS_HZ) -> np.ndarray:
    """Mean removed, then a zero-phase (forward and backward) 2nd-order Butterworth high-pass
    at ``f_c`` Hz, like the seed's sensor (the record padded by its even mirror image over
    1/f_c, so the filter starts up outside it); ``f_c`` ≤ 0 or fewer than 16 samples: only the mean
    removed. Along the last axis.

    Args:
        x: signal(s), shape (..., T), any unit (e.g. m/s²).
        fs: sampling rate (Hz), above 2 ``f_c``.
        f_c: cut-off frequency (Hz); default :data:`SEED_SENSOR_HIGHPASS_HZ` (0.5 Hz).

    Returns:
        The filtered signal(s), shape (..., T), in the unit of ``x``.
    """
    import scipy.signal
    x = np.asarray(x, dtype=float)
    x = x - np.mean(x, axis=-1, keepdims=True)
    if f_c <= 0 or x.shape[-1] < 16:
        return x
    sos = scipy.signal.butter(2, f_c, "highpass", fs=fs, output="sos")
    # Padded by 1/f_c (2 s at 0.5 Hz) of the record mirrored evenly: the filter's start-up
    # transient dies out in the pad. scipy's default (a few samples, odd: the end sample's
    # noise doubled into the pad) left it in the record's last and first ~0.5 s, measured
    # as 0.093 against the noise's 0.060 m/s² RMS over the last 0.5 s of a white record —
    # where the noise floor of a recording is measured.
    padlen = int(min(x.shape[-1] - 1, np.ceil(fs / f_c)))
    return scipy.signal.sosfiltfilt(sos, x, axis=-1, padtype="even", padlen=padlen)


def signal_energy(x: np.ndarray, fs: float, *, band: tuple[float, float] | None = None
                  ) -> np.ndarray:
    """Signal energy E = Σ x² / fs, or its part inside ``band = (f_lo, f_hi)`` Hz.

    ``x`` (T,) or (N, T) → scalar or (N,), in (unit)²·s. The band part comes from the
    discrete Fourier transform by Parseval, E = (1/(fs·T)) Σ_k |X_k|² over the bins inside
    the band (both signs of frequency; edge bins by the share of their width inside), the
    record zero-padded to a bin spacing of at most :data:`BAND_RESOLUTION_HZ`; computed from
    one transform of length ~2T (:func:`band_weights`).
    """
    fs = _check_fs(fs)
    xb, single = _as_batch(x)
    if band is None:
        e = np.sum(xb ** 2, axis=1) / fs
    else:
        f_lo, f_hi = band
        n_fft = band_fft_length(xb.shape[1])
        spec = scipy.fft.rfft(xb, n_fft, axis=1)
        weights = band_weights(xb.shape[1], fs, (float(f_lo), float(f_hi)), n_fft)
        e = band_energy_of_spectrum(spec, weights)
    return e[0] if single else e


def band_fft_length(n_samples: int) -> int:
    """The shortest fast transform length ≥ 2T − 1 at which :func:`band_weights` apply: the
    padded record's circular autocorrelation is then its linear one, no lag wrapped."""
    return scipy.fft.next_fast_len(2 * n_samples - 1, real=True)


def band_energy_of_spectrum(spec: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Σ_j W_j |Y_j|² for each row of ``spec`` (N, n_fft//2 + 1), the rfft of records zero-padded
    to n_fft, with ``weights`` from :func:`band_weights`: the band energies (N,)."""
    return (spec.real ** 2 + spec.imag ** 2) @ weights


@functools.lru_cache(maxsize=16)
def band_weights(n_samples: int, fs: float, band: tuple[float, float], n_fft: int
                 ) -> np.ndarray:
    """Weights W (n_fft//2 + 1,) with E_band = Σ_j W_j |Y_j|², Y = rfft(x, n_fft), for every
    record x of ``n_samples`` samples at ``fs`` Hz, n_fft ≥ 2T − 1.

    The definition (:func:`signal_energy`) is a quadratic form of x: on the fine grid of
    n = next_fast_len(max(T, fs / BAND_RESOLUTION_HZ)) points, E = Σ_k c_k |X_k|² / (fs n) with
    c_k the one-sided weight times the share of bin k's width inside the band. Expanding
    |X_k|² gives E = Σ_m q(m) r(m) over the lags |m| < T, r the record's autocorrelation and
    q(m) = Σ_k c_k cos(2π k m / n) / (fs n) (one FFT of c); with n_fft ≥ 2T − 1,
    r = irfft(|Y|²) exactly, so W is q's own transform. One short transform of the record
    then gives the band energy — exactly the same quantity, not a smoothed one.
    """
    f_lo, f_hi = band
    if not (0 <= f_lo <= f_hi):
        raise InputError(f"band must be (f_lo, f_hi) with 0 ≤ f_lo ≤ f_hi Hz, got {band!r}")
    if n_fft < 2 * n_samples - 1:
        raise InputError(f"band weights need n_fft ≥ 2T − 1 = {2 * n_samples - 1}, got {n_fft}")
    # Zero padding to a fine, fixed resolution makes the band energy the continuous
    # spectrum's integral over the band, independent of how long the record runs on after
    # the response has decayed; Parseval holds for the padded transform too.
    n = scipy.fft.next_fast_len(max(n_samples, int(np.ceil(fs / BAND_RESOLUTION_HZ))),
                                real=True)
    n_bins = min(n // 2 + 1, int(np.ceil(f_hi * n / fs)) + 2)    # the bins that count
    f = np.arange(n_bins) * (fs / n)
    # Each bin stands for [f_k − Δf/2, f_k + Δf/2]: weigh it by the share of that interval
    # inside the band, so the band edges cut bins rather than round to them.
    df = fs / n
    share = np.clip((np.minimum(f + df / 2, f_hi) - np.maximum(f - df / 2, f_lo)) / df,
                    0.0, 1.0)
    share[0] = 1.0 if f_lo <= 0 <= f_hi else share[0]
    c = one_sided_weights(n // 2 + 1, n)[:n_bins] * share
    q = scipy.fft.fft(c, n).real[:n_samples] / (fs * n)     # (n ≥ T: every lag on the grid)
    # q is even in m: lay it out circularly on the n_fft grid and take its (real) transform.
    q_circ = np.zeros(n_fft)
    q_circ[:n_samples] = q
    q_circ[n_fft - n_samples + 1:] = q[:0:-1]
    weights = scipy.fft.rfft(q_circ).real / n_fft * one_sided_weights(n_fft // 2 + 1, n_fft)
    weights.flags.writeable = False
    return weights


def energy_delta_pct(energy: np.ndarray, baseline: float | np.ndarray) -> np.ndarray:
    """Energy change against a baseline: 100 · (E / E_baseline − 1) %. Where both are zero
    (a signal the setting never excites, e.g. the road under a wheel the bump misses) the
    change is 0 %; against a zero baseline alone it is undefined (NaN), never ±inf.

    Args:
        energy: energies E, any shape, in any unit (e.g. (m/s²)²·s).
        baseline: baseline energies E_baseline in the same unit, broadcasting to the shape of
            ``energy``.

    Returns:
        The change (%), shape of ``energy`` (a float for scalar inputs).
    """
    e = np.asarray(energy, dtype=float)
    b = np.broadcast_to(np.asarray(baseline, dtype=float), e.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 100.0 * (e / b - 1.0)
    out = np.where(b == 0, np.where(e == 0, 0.0, np.nan), out)
    return out[()]   # (a scalar for scalar inputs)


def rms(x: np.ndarray) -> np.ndarray:
    """Root mean square over the last axis.

    Args:
        x: signal(s), shape (..., T), any unit (e.g. m/s²).

    Returns:
        √(mean x²), shape (...), in the unit of ``x``.
    """
    return np.sqrt(np.mean(np.asarray(x, dtype=float) ** 2, axis=-1))


def peak(x: np.ndarray) -> np.ndarray:
    """Largest absolute value over the last axis.

    Args:
        x: signal(s), shape (..., T), any unit (e.g. m/s²).

    Returns:
        max |x|, shape (...), in the unit of ``x``.
    """
    return np.max(np.abs(np.asarray(x, dtype=float)), axis=-1)


def crest_factor(x: np.ndarray) -> np.ndarray:
    """Peak / RMS over the last axis (dimensionless); ISO 2631-1 §6.2.1 asks for the
    additional VDV/MTVV methods when it exceeds 9.

    Args:
        x: signal(s), shape (..., T), any unit (e.g. m/s²).

    Returns:
        :func:`peak` / :func:`rms`, shape (...); NaN where the RMS is 0.
    """
    r = rms(x)
    return np.divide(peak(x), r, out=np.full_like(r, np.nan), where=r > 0)


def energy_table(x: np.ndarray, fs: float, labels: Sequence[str], *, baseline: int = 0,
                 low_band_hz: float = DEFAULT_LOW_BAND_HZ) -> list[dict[str, Any]]:
    """The seed's Figure 7 as rows: total and low-band energy, their deltas against the
    baseline row, RMS, peak and crest factor.

    Args:
        x: signals, shape (N, T) (or (T,) for one), e.g. ``body_acc_FL`` (m/s²) of Table 3's
            cases.
        fs: sampling rate (Hz) of ``x``.
        labels: N names, one per signal.
        baseline: index of the reference case (A, all standard pressures); default 0.
        low_band_hz: upper edge (Hz) of the low band 0–``low_band_hz``; default
            :data:`DEFAULT_LOW_BAND_HZ` (5 Hz).

    Returns:
        N rows (dicts): ``case``, ``energy`` and ``energy_low`` ((unit)²·s), ``delta_pct`` and
        ``delta_low_pct`` (% against the baseline row), ``rms`` and ``peak`` (unit of ``x``)
        and ``crest_factor`` (dimensionless).
    """
    xb, _ = _as_batch(x)
    if len(labels) != xb.shape[0]:
        raise InputError(f"got {len(labels)} labels for {xb.shape[0]} signals")
    e = signal_energy(xb, fs)
    e_low = signal_energy(xb, fs, band=(0.0, low_band_hz))
    d = energy_delta_pct(e, e[baseline])
    d_low = energy_delta_pct(e_low, e_low[baseline])
    r, pk, cf = rms(xb), peak(xb), crest_factor(xb)
    return [{"case": str(labels[i]), "energy": float(e[i]), "energy_low": float(e_low[i]),
             "delta_pct": float(d[i]), "delta_low_pct": float(d_low[i]), "rms": float(r[i]),
             "peak": float(pk[i]), "crest_factor": float(cf[i])} for i in range(xb.shape[0])]

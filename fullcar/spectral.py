"""The seed's analysis: STFT spectrograms, signal energy (total and in a band), energy deltas.

Energy of a signal x sampled at fs (MODEL.md, "Signal energy"): E = Σ x[n]² / fs, in
(m/s²)²·s for an acceleration. The spectrogram is scaled so its cells are energies: summed
over frequency and time they give E (Parseval), for the default window and overlap exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.fft
import scipy.signal

DEFAULT_WINDOW_S = 0.5
"""STFT window length (s). A bump crossing's body response (1–2.5 Hz) and wheel hop (7–10 Hz)
last a second or two: a 0.5 s Hann window resolves 2 Hz and places each axle's crossing in
its own slice at 15 km/h (the axles cross 0.67 s apart)."""
DEFAULT_OVERLAP = 0.75
"""Fraction of the window shared by neighbouring slices; at 75 % the squared Hann windows sum
to a constant, which makes the energy scaling exact."""
DEFAULT_F_MAX = 50.0
"""Highest frequency shown (Hz): the ride model's content lies below 20 Hz."""
BAND_RESOLUTION_HZ = 0.02
"""Bin spacing (Hz) of the zero-padded transform behind band energies."""
DEFAULT_LOW_BAND_HZ = 5.0
"""Edge of the "low frequency" band (Hz), which the seed leaves open: 5 Hz separates the body
modes (1–2.5 Hz) from wheel hop (7–10 Hz)."""


@dataclass(frozen=True)
class Spectrogram:
    """An energy spectrogram of N signals.

    Attributes:
        f: (F,) frequencies (Hz). t: (K,) slice centres (s, from the signal's first sample).
        energy: (N, F, K) energy per cell ((unit)²·s): sums to the signal energy over all cells
            when ``f_max`` keeps every bin.
        window_s, overlap: the STFT settings used.
    """

    f: np.ndarray
    t: np.ndarray
    energy: np.ndarray
    window_s: float
    overlap: float

    def db(self, ref: float = 1.0, floor_db: float = -120.0) -> np.ndarray:
        """Energy in dB re ``ref`` ((unit)²·s), floored at ``floor_db`` below the peak."""
        e = np.maximum(self.energy, np.finfo(float).tiny)
        level = 10.0 * np.log10(e / ref)
        return np.maximum(level, level.max(axis=(-2, -1), keepdims=True) + floor_db)


def _as_batch(x: np.ndarray) -> tuple[np.ndarray, bool]:
    arr = np.asarray(x, dtype=float)
    if arr.ndim not in (1, 2):
        raise ValueError(f"signal must have shape (T,) or (N, T), got {arr.shape}")
    if arr.shape[-1] < 2:
        raise ValueError("signal must have at least two samples")
    return np.atleast_2d(arr), arr.ndim == 1


def _check_fs(fs: float) -> float:
    if not np.isfinite(fs) or fs <= 0:
        raise ValueError(f"fs must be a sampling rate > 0 Hz, got {fs!r}")
    return float(fs)


def spectrogram(x: np.ndarray, fs: float, window_s: float = DEFAULT_WINDOW_S,
                overlap: float = DEFAULT_OVERLAP, f_max: float | None = DEFAULT_F_MAX
                ) -> Spectrogram:
    """Short-time Fourier transform energy spectrogram (``scipy.signal.ShortTimeFFT``).

    Args:
        x: (T,) or (N, T) signal(s) sampled at ``fs`` Hz.
        window_s: periodic Hann window length (s), at least 4 samples.
        overlap: fraction of the window shared by successive slices, 0 ≤ overlap < 1.
        f_max: highest frequency kept (Hz), or None for all up to fs/2.

    Returns:
        :class:`Spectrogram` with ``energy`` (N, F, K). Scaling: with a one-sided spectrum
        S[f, k] of each windowed slice, the cell energy is c_f |S|² / (n_fft · C · fs), where
        c_f = 2 except at DC and Nyquist and C = mean over n of Σ_k w²[n − k·hop] (constant for
        Hann at 75 % overlap). Then Σ over cells = Σ x² / fs (Parseval).
    """
    fs = _check_fs(fs)
    xb, _ = _as_batch(x)
    if not 0 <= overlap < 1:
        raise ValueError(f"overlap must be in [0, 1), got {overlap!r}")
    n_win = int(round(window_s * fs))
    if n_win < 4:
        raise ValueError(f"window_s = {window_s!r} s is under 4 samples at {fs:g} Hz")
    n_win = min(n_win, xb.shape[1])
    hop = max(1, int(round(n_win * (1 - overlap))))
    win = scipy.signal.windows.hann(n_win, sym=False)
    stft = scipy.signal.ShortTimeFFT(win, hop=hop, fs=fs, fft_mode="onesided", mfft=n_win)
    s = stft.stft(xb, axis=-1)                        # (N, F, K)
    n_t = xb.shape[1]
    # Σ_k w²[n − k·hop] over the slices ShortTimeFFT takes; constant for n inside the signal
    # when the squared window is COLA at this hop, otherwise its mean (stated in the doc).
    p0, p1 = stft.p_min, stft.p_max(n_t)
    cover = np.zeros(n_t + 2 * n_win)
    w2 = win ** 2
    for p in range(p0, p1):
        start = p * hop - stft.m_num_mid + n_win
        cover[start:start + n_win] += w2
    c_norm = float(cover[n_win:n_win + n_t].mean())
    weight = np.full(stft.f.size, 2.0)
    weight[0] = 1.0
    if n_win % 2 == 0:
        weight[-1] = 1.0
    energy = weight[None, :, None] * np.abs(s) ** 2 / (n_win * c_norm * fs)
    f = stft.f
    t = stft.t(n_t)
    if f_max is not None:
        keep = f <= f_max
        f, energy = f[keep], energy[:, keep]
    return Spectrogram(f=f, t=t, energy=energy, window_s=n_win / fs, overlap=1 - hop / n_win)


def signal_energy(x: np.ndarray, fs: float, band: tuple[float, float] | None = None
                  ) -> np.ndarray:
    """Signal energy E = Σ x² / fs, or its part inside ``band = (f_lo, f_hi)`` Hz.

    ``x`` (T,) or (N, T) → scalar or (N,), in (unit)²·s. The band part comes from the
    discrete Fourier transform by Parseval, E = (1/(fs·T)) Σ_k |X_k|² over the bins inside
    the band (both signs of frequency; edge bins by the share of their width inside), the
    record zero-padded to a bin spacing of at most :data:`BAND_RESOLUTION_HZ`.
    """
    fs = _check_fs(fs)
    xb, single = _as_batch(x)
    if band is None:
        e = np.sum(xb ** 2, axis=1) / fs
    else:
        f_lo, f_hi = band
        if not (0 <= f_lo <= f_hi):
            raise ValueError(f"band must be (f_lo, f_hi) with 0 ≤ f_lo ≤ f_hi Hz, got {band!r}")
        # Zero padding to a fine, fixed resolution makes the band energy the continuous
        # spectrum's integral over the band, independent of how long the record runs on after
        # the response has decayed; Parseval holds for the padded transform too.
        n = scipy.fft.next_fast_len(max(xb.shape[1], int(np.ceil(fs / BAND_RESOLUTION_HZ))),
                                    real=True)
        spec = scipy.fft.rfft(xb, n, axis=1)
        f = np.fft.rfftfreq(n, 1 / fs)
        weight = np.full(f.size, 2.0)
        weight[0] = 1.0
        if n % 2 == 0:
            weight[-1] = 1.0
        # Each bin stands for [f_k − Δf/2, f_k + Δf/2]: weigh it by the share of that interval
        # inside the band, so the band edges cut bins rather than round to them.
        df = fs / n
        share = np.clip((np.minimum(f + df / 2, f_hi) - np.maximum(f - df / 2, f_lo)) / df,
                        0.0, 1.0)
        share[0] = 1.0 if f_lo <= 0 <= f_hi else share[0]
        e = np.sum((weight * share) * np.abs(spec) ** 2, axis=1) / (fs * n)
    return e[0] if single else e


def energy_delta_pct(energy: np.ndarray, baseline: float | np.ndarray) -> np.ndarray:
    """Energy change against a baseline: 100 · (E / E_baseline − 1) %."""
    return 100.0 * (np.asarray(energy, dtype=float) / baseline - 1.0)


def rms(x: np.ndarray) -> np.ndarray:
    """Root mean square over the last axis."""
    return np.sqrt(np.mean(np.asarray(x, dtype=float) ** 2, axis=-1))


def peak(x: np.ndarray) -> np.ndarray:
    """Largest absolute value over the last axis."""
    return np.max(np.abs(np.asarray(x, dtype=float)), axis=-1)


def crest_factor(x: np.ndarray) -> np.ndarray:
    """Peak / RMS over the last axis (dimensionless); ISO 2631-1 §6.2.1 asks for the
    additional VDV/MTVV methods when it exceeds 9."""
    r = rms(x)
    return np.divide(peak(x), r, out=np.full_like(r, np.nan), where=r > 0)


def energy_table(x: np.ndarray, fs: float, labels: Sequence[str], baseline: int = 0,
                 low_band_hz: float = DEFAULT_LOW_BAND_HZ) -> list[dict[str, Any]]:
    """The seed's Figure 7 as rows: total and low-band energy, their deltas against the
    baseline row, RMS, peak and crest factor.

    ``x`` (N, T) signals (e.g. ``body_acc_FL`` of Table 3's cases); ``labels`` N names;
    ``baseline`` the index of the reference case (A, all standard pressures).
    """
    xb, _ = _as_batch(x)
    if len(labels) != xb.shape[0]:
        raise ValueError(f"got {len(labels)} labels for {xb.shape[0]} signals")
    e = signal_energy(xb, fs)
    e_low = signal_energy(xb, fs, band=(0.0, low_band_hz))
    d = energy_delta_pct(e, e[baseline])
    d_low = energy_delta_pct(e_low, e_low[baseline])
    r, pk, cf = rms(xb), peak(xb), crest_factor(xb)
    return [{"case": str(labels[i]), "energy": float(e[i]), "energy_low": float(e_low[i]),
             "delta_pct": float(d[i]), "delta_low_pct": float(d_low[i]), "rms": float(r[i]),
             "peak": float(pk[i]), "crest_factor": float(cf[i])} for i in range(xb.shape[0])]

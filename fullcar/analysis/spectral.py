"""The seed's analysis: STFT spectrograms, signal energy (total and in a band), energy deltas.

Energy of a signal x sampled at fs (docs/model.md, "Signal energy"): E = Σ x[n]² / fs, in
(m/s²)²·s for an acceleration. The spectrogram is scaled so its cells are energies: summed
over frequency and time they give E (Parseval), for the default window and overlap exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from ..errors import InputError

# The metrics live in fullcar.metrics; re-exported here, where they were first defined.
from .metrics import (  # noqa: F401
    BAND_RESOLUTION_HZ,
    DEFAULT_LOW_BAND_HZ,
    _as_batch,
    _check_fs,
    crest_factor,
    energy_delta_pct,
    energy_table,
    one_sided_weights,
    peak,
    rms,
    signal_energy,
    to_db,
)

DEFAULT_WINDOW_S = 0.5
"""STFT window length (s). A bump crossing's body response (1–2.5 Hz) and wheel hop (7–10 Hz)
last a second or two: a 0.5 s Hann window resolves 2 Hz and places each axle's crossing in
its own slice at 15 km/h (the axles cross 0.67 s apart)."""
DEFAULT_OVERLAP = 0.75
"""Fraction of the window shared by neighbouring slices; at 75 % the squared Hann windows sum
to a constant, which makes the energy scaling exact."""
DEFAULT_F_MAX = 50.0
"""Highest frequency shown (Hz): the ride model's content lies below 20 Hz."""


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

    def db(self, *, ref: float = 1.0, floor_db: float = -120.0) -> np.ndarray:
        """Energy in dB re ``ref`` ((unit)²·s), floored at ``floor_db`` below the peak."""
        level = to_db(self.energy, ref=ref)
        return np.maximum(level, level.max(axis=(-2, -1), keepdims=True) + floor_db)


def hann_periodic(n_win: int) -> np.ndarray:
    """The periodic Hann window of ``n_win`` samples, w[m] = ½ − ½ cos(2π m / n_win) (as
    ``scipy.signal.windows.hann(n_win, sym=False)``; w[0] = 0)."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n_win) / n_win)


def slice_range(win: np.ndarray, hop: int, n: int) -> tuple[int, int]:
    """(p0, p1): the slices p0 ≤ p < p1 of an STFT of n samples, slice p the window placed at
    samples p·hop − ⌊m/2⌋ … p·hop − ⌊m/2⌋ + m − 1 (m = ``win.size``): every slice whose
    window still weights a sample of the signal. The same range as
    ``scipy.signal.ShortTimeFFT``'s ``p_min`` and ``p_max(n)`` (its pre- and post-padding
    rules, followed step by step), so the spectrogram has scipy's slices."""
    m, mid = win.size, win.size // 2
    w2 = win ** 2
    p0 = None
    for p_, n_ in enumerate(range(-mid, -mid - m - 1, -hop)):   # leftwards from slice 0
        n_next = n_ - hop
        if n_next + m <= 0 or not w2[n_next:].any():
            p0 = -p_
            break
    q1 = n // hop                   # rightwards from the last slice that starts in the signal
    p1 = None
    for q_, k_ in enumerate(range(q1 * hop - mid, n + m, hop), start=q1):
        n_next = k_ + hop
        if n_next >= n or not w2[:n - n_next].any():
            p1 = q_ + 1
            break
    if p0 is None or p1 is None:   # (cannot happen for n ≥ m − ⌊m/2⌋: the loops end)
        raise InputError(f"an STFT of {n} samples with a {m}-sample window: no slice range")
    return p0, p1


def _slices(xb: np.ndarray, win: np.ndarray, hop: int, p0: int, p1: int) -> np.ndarray:
    """The windowed slices p0 ≤ p < p1 of each row of xb (N, T), zeros outside the signal:
    (N, p1 − p0, m)."""
    m, mid = win.size, win.size // 2
    k0 = p0 * hop - mid                         # the first slice's first sample
    padded = np.zeros((xb.shape[0], (p1 - 1 - p0) * hop + m))
    lo, hi = max(k0, 0), min(k0 + padded.shape[1], xb.shape[1])
    padded[:, lo - k0:hi - k0] = xb[:, lo:hi]
    frames = np.lib.stride_tricks.sliding_window_view(padded, m, axis=1)[:, ::hop]
    return frames * win


def spectrogram(x: np.ndarray, fs: float, *, window_s: float = DEFAULT_WINDOW_S,
                overlap: float = DEFAULT_OVERLAP, f_max: float | None = DEFAULT_F_MAX
                ) -> Spectrogram:
    """Short-time Fourier transform energy spectrogram: the slices of
    ``scipy.signal.ShortTimeFFT`` (periodic Hann window, zero padding, one-sided FFT of the
    window's length), computed here with numpy and scipy.fft (importing scipy.signal costs
    every server start ~1 s; tests/analysis/test_spectral.py checks the two agree).

    Args:
        x: (T,) or (N, T) signal(s) sampled at ``fs`` Hz.
        window_s: periodic Hann window length (s), at least 4 samples.
        overlap: fraction of the window shared by successive slices, 0 ≤ overlap < 1.
        f_max: highest frequency kept (Hz), or None for all up to fs/2.

    Returns:
        :class:`Spectrogram` with ``energy`` (N, F, K). Scaling: with a one-sided spectrum
        S[f, k] of each windowed slice, the cell energy is c_f |S|² / (n_fft · C · fs), where
        c_f = 2 except at DC and Nyquist and C = mean over n of Σ_k w²[n − k·hop] (constant for
        Hann at 75 % overlap). Then Σ over cells = Σ x² / fs (Parseval). Slice k's time is
        its window's centre, (p0 + k) · hop / fs (:func:`slice_range`).
    """
    fs = _check_fs(fs)
    xb, _ = _as_batch(x)
    if not 0 <= overlap < 1:
        raise InputError(f"overlap must be in [0, 1), got {overlap!r}")
    n_win = int(round(window_s * fs))
    if n_win < 4:
        raise InputError(f"window_s = {window_s!r} s is under 4 samples at {fs:g} Hz")
    n_t = xb.shape[1]
    n_win = min(n_win, n_t)
    hop = max(1, int(round(n_win * (1 - overlap))))
    win = hann_periodic(n_win)
    p0, p1 = slice_range(win, hop, n_t)
    s = scipy.fft.rfft(_slices(xb, win, hop, p0, p1), axis=-1).transpose(0, 2, 1)  # (N, F, K)
    # Σ_k w²[n − k·hop] over the slices taken; constant for n inside the signal when the
    # squared window is COLA at this hop, otherwise its mean (stated in the doc).
    cover = np.zeros(n_t + 2 * n_win)
    w2 = win ** 2
    for p in range(p0, p1):
        start = p * hop - n_win // 2 + n_win
        cover[start:start + n_win] += w2
    c_norm = float(cover[n_win:n_win + n_t].mean())
    f = np.fft.rfftfreq(n_win, 1.0 / fs)
    weight = one_sided_weights(f.size, n_win)
    energy = weight[None, :, None] * (s.real ** 2 + s.imag ** 2) / (n_win * c_norm * fs)
    t = np.arange(p0, p1) * hop / fs
    if f_max is not None:
        keep = f <= f_max
        f, energy = f[keep], energy[:, keep]
    return Spectrogram(f=f, t=t, energy=energy, window_s=n_win / fs, overlap=1 - hop / n_win)

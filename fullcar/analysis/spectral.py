"""The seed's analysis: STFT spectrograms, signal energy (total and in a band), energy deltas.

Energy of a signal x sampled at fs (docs/model.md, "Signal energy"): E = Σ x[n]² / fs, in
(m/s²)²·s for an acceleration. The spectrogram is scaled so its cells are energies: summed
over frequency and time they give E (Parseval), for the default window and overlap exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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


def spectrogram(x: np.ndarray, fs: float, *, window_s: float = DEFAULT_WINDOW_S,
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
    import scipy.signal  # here, not at the top: it costs every start ~1 s (issue 34)

    fs = _check_fs(fs)
    xb, _ = _as_batch(x)
    if not 0 <= overlap < 1:
        raise InputError(f"overlap must be in [0, 1), got {overlap!r}")
    n_win = int(round(window_s * fs))
    if n_win < 4:
        raise InputError(f"window_s = {window_s!r} s is under 4 samples at {fs:g} Hz")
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
    weight = one_sided_weights(stft.f.size, n_win)
    energy = weight[None, :, None] * np.abs(s) ** 2 / (n_win * c_norm * fs)
    f = stft.f
    t = stft.t(n_t)
    if f_max is not None:
        keep = f <= f_max
        f, energy = f[keep], energy[:, keep]
    return Spectrogram(f=f, t=t, energy=energy, window_s=n_win / fs, overlap=1 - hop / n_win)

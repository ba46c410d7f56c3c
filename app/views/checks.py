"""A recording checked against the job at import: does its rate reach the analysis band?

The band is where the current setting's simulated signal has its energy (the bump's
response: the body near 1–2 Hz, the wheel hop near 10–15 Hz). A recording shows frequencies
up to 0.4 × its rate only (the crossings' search caps its band there, the comparison's
anti-alias filter sits at 0.45 × the common rate), so a 16.7 Hz phone cannot show a bump
whose energy reaches ~14 Hz, and must say so before a comparison or an estimate is read.
Pure functions, for the tests to call.
"""

from __future__ import annotations

import numpy as np

USABLE_SHARE = 0.4
"""The share of its rate (Hz per Hz) up to which a recording shows a signal."""
ENERGY_SHARE = 0.99
"""The analysis band's top: the frequency below which this share of the energy lies."""


def energy_band_hz(y: np.ndarray, fs: float, share: float = ENERGY_SHARE) -> float:
    """The frequency (Hz) below which ``share`` of ``y``'s energy lies (its mean removed)."""
    x = np.asarray(y, dtype=float) - float(np.mean(y))
    power = np.abs(np.fft.rfft(x)) ** 2
    total = float(power.sum())
    if total <= 0:
        return 0.0
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    return float(f[min(int(np.searchsorted(np.cumsum(power) / total, share)), f.size - 1)])


def energy_above(y: np.ndarray, fs: float, f_hz: float) -> float:
    """The share of ``y``'s energy above ``f_hz`` (mean removed)."""
    x = np.asarray(y, dtype=float) - float(np.mean(y))
    power = np.abs(np.fft.rfft(x)) ** 2
    total = float(power.sum())
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    return float(power[f > f_hz].sum()) / total if total > 0 else 0.0


def rate_words(fs: float, simulated: np.ndarray | None, fs_sim: float) -> str:
    """The recording's rate against the current setting's band, in one sentence."""
    shown = USABLE_SHARE * fs
    if simulated is None:
        return f"Rate {fs:g} Hz: it shows up to {shown:.1f} Hz."
    band = energy_band_hz(simulated, fs_sim)
    needed = band / USABLE_SHARE
    head = (f"**Rate check:** {fs:g} Hz shows up to {shown:.1f} Hz; the current setting's "
            f"response has {100 * ENERGY_SHARE:.0f} % of its energy below {band:.1f} Hz, "
            f"which needs at least {needed:.0f} Hz")
    if fs >= needed:
        return head + " — this recording has it."
    lost = energy_above(simulated, fs_sim, shown)
    return (head + f" — **too slow**: {100 * lost:.0f} % of the response's energy lies above "
            f"{shown:.1f} Hz and cannot be seen, so the comparison and the estimate judge the "
            "model on part of the bump's response only. Record at "
            f"{needed:.0f} Hz or more (most phones allow 100 Hz).")

"""The vertical of a tilted sensor: the projection of its axes on gravity.

A phone or a logger is rarely mounted square. With three axes a(t) = (a_x, a_y, a_z) that
include gravity, the gravity direction is what the low-passed signal points along,
ĝ(t) = LP[a](t) / |LP[a](t)| (a zero-phase 2nd-order Butterworth low-pass at
:data:`GRAVITY_LOWPASS_HZ`, which follows a slowly changing orientation and removes the
ride's own motion), and the vertical acceleration is a(t) · ĝ(t). One axis of a mount tilted
by θ reads the vertical times cos θ (25°: −9 %) plus a share of the horizontal motion.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

GRAVITY_LOWPASS_HZ = 0.2
"""Corner of the low-pass that finds gravity's direction (Hz): below the body modes
(1–2.5 Hz), above how fast a mount's orientation changes in a car."""


@dataclass(frozen=True)
class Projection:
    """The vertical (same unit as the axes, gravity included) and how the mount sat.

    Attributes:
        vertical: (T,) a(t) · ĝ(t).
        tilt_deg: angle between the mean gravity direction and the axis nearest to it.
        nearest_axis: index of that axis.
        drift_deg: the largest angle between ĝ(t) and its mean over the record (how much the
            orientation changed).
    """

    vertical: np.ndarray
    tilt_deg: float
    nearest_axis: int
    drift_deg: float


DIRECTION_RATE_HZ = 20.0
"""Gravity's direction is found on block means at 20–40 Hz (100× its 0.2 Hz low-pass) and
interpolated back: a 10 kHz, 6 M-sample record needs no full-rate filter temporaries."""


def _block_means(x: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray]:
    """(⌈T/q⌉,) means over blocks of ``q`` samples (the last block shorter) and their
    centres (sample index): a boxcar before a 0.2 Hz low-pass, so no alias reaches it."""
    n = x.size
    full = n // q
    means = [x[:full * q].reshape(full, q).mean(axis=1)]
    centres = [np.arange(full) * q + (q - 1) / 2]
    if n > full * q:
        means.append(np.array([x[full * q:].mean()]))
        centres.append(np.array([(full * q + n - 1) / 2]))
    return np.concatenate(means), np.concatenate(centres)


def project_on_gravity(axes: Sequence[np.ndarray], fs: float,
                       f_lowpass: float = GRAVITY_LOWPASS_HZ) -> Projection:
    """Project the axes (each (T,), one unit, gravity included) on gravity's direction.

    The direction is found on block means at :data:`DIRECTION_RATE_HZ` and interpolated
    back to every sample; the dot product is summed axis by axis (memory: two (T,) arrays).
    Raises ValueError when the axes carry no gravity (a linear-acceleration export): there is
    then no direction to project on."""
    import scipy.signal
    a = [np.asarray(x, dtype=float) for x in axes]
    n = a[0].size
    q = max(1, int(fs // DIRECTION_RATE_HZ))
    if q > 1:
        blocks = [_block_means(x, q) for x in a]
        coarse, centres = np.vstack([m for m, _ in blocks]), blocks[0][1]
    else:
        coarse, centres = np.vstack(a), np.arange(n, dtype=float)
    fs_coarse = fs / q
    if coarse.shape[1] >= 16 and 0 < f_lowpass < fs_coarse / 2:
        sos = scipy.signal.butter(2, f_lowpass, "lowpass", fs=fs_coarse, output="sos")
        g = scipy.signal.sosfiltfilt(sos, coarse, axis=1)
    else:   # too short to filter: the mean direction
        g = np.repeat(coarse.mean(axis=1, keepdims=True), coarse.shape[1], axis=1)
    norm = np.linalg.norm(g, axis=0)
    level = float(np.median(norm))
    if not level > 0 or float(np.min(norm)) < 0.2 * level:
        raise ValueError("the axes carry no steady gravity to find the vertical by")
    e = g / norm
    mean_dir = e.mean(axis=1)
    mean_dir /= np.linalg.norm(mean_dir)
    nearest = int(np.argmax(np.abs(mean_dir)))
    tilt = float(np.degrees(np.arccos(min(1.0, abs(float(mean_dir[nearest]))))))
    drift = float(np.degrees(np.arccos(np.clip(mean_dir @ e, -1.0, 1.0))).max())
    samples = np.arange(n, dtype=float) if q > 1 else None
    vertical = np.zeros(n)
    for j, x in enumerate(a):   # +|g| at rest: up is where gravity reads
        vertical += x * (np.interp(samples, centres, e[j]) if samples is not None else e[j])
    return Projection(vertical=vertical, tilt_deg=tilt, nearest_axis=nearest, drift_deg=drift)

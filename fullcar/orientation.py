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
import scipy.signal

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


def project_on_gravity(axes: Sequence[np.ndarray], fs: float,
                       f_lowpass: float = GRAVITY_LOWPASS_HZ) -> Projection:
    """Project the axes (each (T,), one unit, gravity included) on gravity's direction.

    Raises ValueError when the axes carry no gravity (a linear-acceleration export): there is
    then no direction to project on."""
    a = np.vstack([np.asarray(x, dtype=float) for x in axes])        # (3, T)
    if a.shape[1] >= 16 and 0 < f_lowpass < fs / 2:
        sos = scipy.signal.butter(2, f_lowpass, "lowpass", fs=fs, output="sos")
        g = scipy.signal.sosfiltfilt(sos, a, axis=1)
    else:   # too short to filter: the mean direction
        g = np.repeat(a.mean(axis=1, keepdims=True), a.shape[1], axis=1)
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
    vertical = np.einsum("jt,jt->t", a, e)   # +|g| at rest: up is where gravity reads
    return Projection(vertical=vertical, tilt_deg=tilt, nearest_axis=nearest, drift_deg=drift)

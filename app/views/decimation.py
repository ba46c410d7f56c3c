"""Traces drawn at the screen's resolution: min–max decimation over the visible time window.

Every number the dashboard computes (energies, metrics, fits) uses the full-rate data; only what
is drawn is decimated. A trace is drawn with :data:`DISPLAY_POINTS` samples over the time window
in view, its minimum and maximum of each bucket kept in time order so no peak is lost; zoomed
in far enough, every sample of the window is drawn (:func:`window_decimate`).
"""

from __future__ import annotations

import numpy as np

DISPLAY_POINTS = 1200
"""Samples drawn per trace over the window in view: the minimum and maximum of 600 buckets, a
bucket per 1.6 px of the traces' plot at 1366 px wide (~980 px) and per 2.6 px at 1920 px
(~1530 px), finer than a 2.5 px line shows.

Why not every sample: the browser draws every line of the plot again on each update of a
drag, in software where there is no GPU. Measured 2026-12-18 on this 2-core machine (the FL
pressure dragged by bench_live's Playwright mouse, five interleaved rounds, updates/s):
every sample of the 3 s, 1 kHz traces (3,001) 8.7 11.1 11.5 / 9.6 11.9 11.2 / 7.7 9.7 9.9
against 1,200 drawn 9.6 12.5 11.7 / 9.1 11.9 12.2 / 8.3 10.3 10.8 (and 7.1 8.8 10.4 /
9.0 11.4 11.7 against 7.9 12.0 11.2 / 9.3 13.1 12.9)."""


def minmax_decimate(t: np.ndarray, y: np.ndarray, max_points: int = DISPLAY_POINTS
                    ) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_points`` samples of ``(t, y)`` (shape (n,) each): each of
    ``max_points // 2`` equal buckets' minimum and maximum, in time order, so peaks survive;
    every sample where ``n <= max_points``."""
    n = y.size
    if n <= max_points:
        return t, y
    buckets = max_points // 2
    edges = np.linspace(0, n, buckets + 1).astype(int)
    size = int(np.max(np.diff(edges)))
    idx = np.minimum(edges[:-1, None] + np.arange(size), edges[1:, None] - 1)
    seg = y[idx]
    i_min = idx[np.arange(buckets), np.argmin(seg, axis=1)]
    i_max = idx[np.arange(buckets), np.argmax(seg, axis=1)]
    keep = np.unique(np.concatenate([i_min, i_max]))
    return t[keep], y[keep]


def window_decimate(t: np.ndarray, y: np.ndarray, window: tuple[float, float] | None,
                    max_points: int = DISPLAY_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """The samples of ``(t, y)`` (``t`` increasing, s) to draw with the time window
    ``window = (t0, t1)`` (s) in view, ``None`` for all of it.

    Inside the window, and one sample either side of it so the line runs to the plot's edges:
    :func:`minmax_decimate` to ``max_points``, so every sample once the window holds no more.
    Outside it: the whole trace's decimation to ``max_points``, so a pan shows the trace at
    once, coarser, until the finer window follows. In time order; at most ``2 * max_points``
    samples."""
    coarse_t, coarse_y = minmax_decimate(t, y, max_points)
    if window is None or t.size == 0:
        return coarse_t, coarse_y
    t0, t1 = min(window), max(window)
    i0 = max(int(np.searchsorted(t, t0, side="left")) - 1, 0)
    i1 = min(int(np.searchsorted(t, t1, side="right")) + 1, t.size)
    if i1 <= i0 or (i0 == 0 and i1 == t.size):
        return coarse_t, coarse_y
    fine_t, fine_y = minmax_decimate(t[i0:i1], y[i0:i1], max_points)
    left, right = coarse_t < t[i0], coarse_t > t[i1 - 1]
    return (np.concatenate([coarse_t[left], fine_t, coarse_t[right]]),
            np.concatenate([coarse_y[left], fine_y, coarse_y[right]]))

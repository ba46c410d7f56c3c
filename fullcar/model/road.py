"""Road inputs: discrete bumps, user profiles, ISO 8608 random roads, per-wheel inputs.

A road feature gives the elevation (m) at distance ``x`` (m, from the feature's start, along
the direction of travel) under a point at lateral position ``y`` (m, left positive, ISO 8855).
Each wheel meets the feature at its own time — the rear wheels ``(l1 + l2)/v`` after the front —
and only where its lateral position lies within the feature's width (docs/model.md, "Road input").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import InputError

BUMP_SHAPES = ("half-sine", "one-minus-cos", "trapezoid", "plank")
"""Bump shapes: z = H sin(πx/L); z = H(1 − cos(2πx/L))/2; a plateau with linear ramps; a
rectangular plank (z = H on 0 ≤ x ≤ L)."""


@runtime_checkable
class RoadFeature(Protocol):
    """What the simulator needs of a road."""

    def elevation(self, x: np.ndarray, y: float) -> np.ndarray:
        """Road height (m) at distances ``x`` (m, any shape) for lateral position ``y`` (m)."""

    @property
    def support(self) -> tuple[float, float]:
        """(x_lo, x_hi) in m outside which the elevation is constant."""


def _check_positive(owner: str, **values: float) -> None:
    for name, v in values.items():
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                or not np.isfinite(v) or v <= 0:
            raise InputError(f"{owner}.{name} must be a finite number > 0, got {v!r}")


def wheels_met(road: RoadFeature, wheel_y: np.ndarray, points: int = 2001) -> np.ndarray:
    """Which wheels the feature lies under: for each lateral position in ``wheel_y`` (m,
    shape (4,)), whether the elevation varies anywhere over ``road.support`` (sampled at
    ``points`` distances). A bump narrower than the track and centred between the wheels
    meets none of them, and every response to it is zero. Shape (len(wheel_y),), bool."""
    lo, hi = road.support
    x = np.linspace(lo, hi, points)
    out = []
    for y in np.asarray(wheel_y, dtype=float):
        z = road.elevation(x, float(y))
        out.append(bool(np.ptp(z) > 0))
    return np.array(out)


def _lateral_class_across(self: Bump | Profile, y: float) -> bool:
    """Lateral positions of one class see the same heights: here, under it or not.

    Args:
        y: lateral position (m, left positive, ISO 8855).

    Returns:
        True where ``y`` lies within ``width``/2 of ``offset`` (the feature is under it).
    """
    return abs(y - self.offset) <= self.width / 2


@dataclass(frozen=True)
class Bump:
    """A discrete bump across the road; defaults are the seed's: 0.050 m high, 0.45 m long,
    5.80 m wide, centred on the car's path (``offset`` 0 m, left positive).

    ``shape`` is one of :data:`BUMP_SHAPES`; ``ramp`` (m) is the trapezoid's ramp length
    (default a quarter of the length). A bump 1 m wide at ``offset=0.75`` lies under the left
    track only.
    """

    shape: str = "half-sine"
    """One of :data:`BUMP_SHAPES`; default ``"half-sine"``."""
    height: float = 0.05
    """Peak height H (m) above the level road, > 0 and ≤ 0.5 m; default 0.05 m."""
    length: float = 0.45
    """Length L (m) along the road, > 0 and ≤ 100 m; default 0.45 m."""
    width: float = 5.8
    """Lateral extent (m) across the road, > 0, centred on ``offset``; default 5.8 m."""
    offset: float = 0.0
    """Lateral position (m, left positive) of the bump's centre, within ±50 m; default 0 m."""
    ramp: float | None = None
    """Trapezoid ramp length (m), > 0 and ≤ length/2; None for a quarter of the length."""

    def __post_init__(self) -> None:
        if self.shape not in BUMP_SHAPES:
            raise InputError(f"Bump.shape must be one of {', '.join(BUMP_SHAPES)}, "
                             f"got {self.shape!r}")
        _check_positive("Bump", height=self.height, length=self.length, width=self.width)
        if self.height > 0.5:
            raise InputError(f"Bump.height must be ≤ 0.5 m for a ride model, got {self.height!r}")
        if self.length > 100:
            raise InputError(f"Bump.length must be ≤ 100 m, got {self.length!r}")
        if not np.isfinite(self.offset) or abs(self.offset) > 50:
            raise InputError(f"Bump.offset must be within ±50 m, got {self.offset!r}")
        if self.ramp is not None:
            _check_positive("Bump", ramp=self.ramp)
            if self.ramp > self.length / 2:
                raise InputError(f"Bump.ramp must be ≤ length/2 = {self.length / 2:g} m, "
                                 f"got {self.ramp!r}")

    @property
    def support(self) -> tuple[float, float]:
        return (0.0, float(self.length))

    lateral_class = _lateral_class_across

    @property
    def ramp_length(self) -> float:
        """The trapezoid's ramp (m): ``ramp`` or, by default, a quarter of the length."""
        return self.ramp if self.ramp is not None else self.length / 4

    def elevation(self, x: np.ndarray, y: float) -> np.ndarray:
        """Road height (m) over the bump.

        Args:
            x: distances (m) along the road from the bump's start, any shape.
            y: lateral position (m, left positive, ISO 8855).

        Returns:
            Heights (m), shape of ``x``: the :attr:`shape` profile on 0 ≤ x ≤ ``length``, 0
            before and after it and everywhere when ``y`` is not under the bump.
        """
        x = np.asarray(x, dtype=float)
        if not self.lateral_class(y):
            return np.zeros_like(x)
        h, length = self.height, self.length
        inside = (x >= 0) & (x <= length)
        if self.shape == "half-sine":
            z = h * np.sin(np.pi * np.clip(x, 0, length) / length)
        elif self.shape == "one-minus-cos":
            z = 0.5 * h * (1 - np.cos(2 * np.pi * np.clip(x, 0, length) / length))
        elif self.shape == "trapezoid":
            r = self.ramp_length
            z = h * np.clip(np.minimum(x, length - x) / r, 0.0, 1.0)
        else:  # plank
            z = np.full_like(x, h)
        return np.where(inside, z, 0.0)


@dataclass(frozen=True)
class Profile:
    """A user road profile from (distance m, height m) pairs, linearly interpolated.

    Before the first point the height is the first height, after the last it is the last, so
    ``Profile((0, 0.01), (0, 0.05))`` is a 5 cm step. ``width`` and ``offset`` (m) say which
    wheels cross it (default: all).
    """

    distance: tuple[float, ...]
    height: tuple[float, ...]
    width: float = float("inf")
    offset: float = 0.0

    def __post_init__(self) -> None:
        d = np.asarray(self.distance, dtype=float)
        z = np.asarray(self.height, dtype=float)
        if d.ndim != 1 or d.shape != z.shape or d.size < 2:
            raise InputError("Profile: need at least two (distance, height) pairs of equal "
                             f"length, got {d.size} distances and {z.size} heights")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(z))):
            raise InputError("Profile: distances and heights must be finite numbers")
        if np.any(np.diff(d) <= 0):
            i = int(np.argmax(np.diff(d) <= 0)) + 1
            raise InputError(f"Profile: distances must increase strictly; point {i} "
                             f"({d[i]:g} m) does not")
        if np.any(np.abs(z) > 1.0):
            raise InputError("Profile: heights must be within ±1 m for a ride model")
        if not self.width > 0:
            raise InputError(f"Profile.width must be > 0, got {self.width!r}")
        object.__setattr__(self, "distance", tuple(float(v) for v in d))
        object.__setattr__(self, "height", tuple(float(v) for v in z))

    @property
    def support(self) -> tuple[float, float]:
        return (self.distance[0], self.distance[-1])

    lateral_class = _lateral_class_across

    def elevation(self, x: np.ndarray, y: float) -> np.ndarray:
        """Road height (m) along the profile.

        Args:
            x: distances (m) along the road, on the same axis as ``distance``, any shape.
            y: lateral position (m, left positive, ISO 8855).

        Returns:
            Heights (m), shape of ``x``: linearly interpolated, held at the first and last
            height outside the profile; 0 everywhere when ``y`` is not under it.
        """
        x = np.asarray(x, dtype=float)
        if not self.lateral_class(y):
            return np.zeros_like(x)
        return np.interp(x, self.distance, self.height)


ISO8608_GD0 = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}
"""ISO 8608:2016 Table F.1: geometric-mean displacement PSD G_d(n0) (m³) at n0 = 0.1 cycles/m,
class A 16·10⁻⁶ m³ … class H 262144·10⁻⁶ m³, each class four times the one before."""


@dataclass(frozen=True)
class RandomRoad:
    """An ISO 8608 random road of class A–H over ``length`` m, reproducible from ``seed``.

    The displacement PSD is ``G_d(n) = G_d(n0) (n/n0)^−w`` with n0 = 0.1 cycles/m and
    waviness w = 2 (ISO 8608 Annex F), synthesised with random phases on
    ``n_min ≤ n ≤ n_max`` (ISO 8608's 0.011–2.83 cycles/m by default) at spacing ``dx`` m.
    ``tracks="independent"`` gives the left and right wheel tracks independent profiles;
    ``"same"`` gives both the same. The first and last metre are faded in and out with a
    cosine taper so the car starts and ends on level road.
    """

    iso_class: str = "C"
    """ISO 8608 road class, one letter ``"A"``–``"H"`` (:data:`ISO8608_GD0`); default ``"C"``."""
    length: float = 100.0
    seed: int = 0
    tracks: str = "independent"
    dx: float = 0.02
    n_min: float = 0.011
    n_max: float = 2.83
    _tracks: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.iso_class not in ISO8608_GD0:
            raise InputError(f"RandomRoad.iso_class must be one of A–H, got {self.iso_class!r}")
        _check_positive("RandomRoad", length=self.length, dx=self.dx, n_min=self.n_min,
                        n_max=self.n_max)
        if self.length > 20_000:
            raise InputError(f"RandomRoad.length must be ≤ 20000 m, got {self.length!r}")
        if self.tracks not in ("independent", "same"):
            raise InputError(f"RandomRoad.tracks must be 'independent' or 'same', "
                             f"got {self.tracks!r}")
        if self.n_max <= self.n_min or self.n_max > 0.5 / self.dx:
            raise InputError("RandomRoad: need n_min < n_max ≤ 1/(2·dx) cycles/m")
        rng = np.random.default_rng(self.seed)
        left = self._synthesise(rng)
        right = left if self.tracks == "same" else self._synthesise(rng)
        object.__setattr__(self, "_tracks", (left, right))

    def _synthesise(self, rng: np.random.Generator) -> np.ndarray:
        n_pts = int(np.ceil(self.length / self.dx)) + 1
        n_fft = 1 << int(np.ceil(np.log2(max(n_pts, 1 / (self.n_min * self.dx)))))
        dn = 1.0 / (n_fft * self.dx)
        n = np.arange(n_fft // 2 + 1) * dn
        band = (n >= self.n_min) & (n <= self.n_max)
        psd = np.zeros_like(n)
        psd[band] = ISO8608_GD0[self.iso_class] * (n[band] / 0.1) ** -2.0
        # One-sided PSD G_d(n) → amplitude of each harmonic sqrt(2 G_d Δn).
        amp = np.sqrt(2 * psd * dn)
        phase = rng.uniform(0, 2 * np.pi, n.size)
        spectrum = amp * np.exp(1j * phase) * n_fft / 2
        z = np.fft.irfft(spectrum, n_fft)[:n_pts]
        x = np.arange(n_pts) * self.dx
        taper = np.clip(np.minimum(x, self.length - x) / min(1.0, self.length / 4), 0, 1)
        return z * 0.5 * (1 - np.cos(np.pi * taper))

    @property
    def support(self) -> tuple[float, float]:
        return (0.0, float(self.length))

    def track(self, y: float) -> np.ndarray:
        """Heights (m) of the left (y ≥ 0) or right track at spacing ``dx``."""
        return self._tracks[0] if y >= 0 else self._tracks[1]

    def lateral_class(self, y: float) -> bool:
        """Lateral positions of one class see the same heights: here, the left track.

        Args:
            y: lateral position (m, left positive, ISO 8855).

        Returns:
            True for the left track (``y`` ≥ 0), False for the right.
        """
        return y >= 0

    def elevation(self, x: np.ndarray, y: float) -> np.ndarray:
        """Road height (m) along the track under ``y``.

        Args:
            x: distances (m) along the road from the road's start, any shape.
            y: lateral position (m, left positive, ISO 8855): the left track for y ≥ 0, the
                right one otherwise.

        Returns:
            Heights (m), shape of ``x``: the track linearly interpolated between its samples
            ``dx`` apart, 0 before 0 m and after ``length``.
        """
        z = self.track(y)
        xs = np.arange(z.size) * self.dx
        return np.interp(np.asarray(x, dtype=float), xs, z, left=0.0, right=0.0)


def smoothed_elevation(road: RoadFeature, x: np.ndarray, y: float,
                       contact_length: np.ndarray) -> np.ndarray:
    """Road height averaged over the contact patch: ``(Z(x + a) − Z(x − a)) / 2a``.

    ``Z`` is the antiderivative of the elevation, built by the trapezoid rule on a 1 mm grid
    (finer than any contact length by two orders); ``a`` is half the ``contact_length`` (m),
    which broadcasts against ``x``. The simplest effective road of Pacejka, Tire and Vehicle
    Dynamics, ch. 10.
    """
    x = np.asarray(x, dtype=float)
    half = 0.5 * np.broadcast_to(np.asarray(contact_length, dtype=float), x.shape)
    lo, hi = road.support
    a_max = float(np.max(half)) if half.size else 0.0
    dx = 1e-3
    grid = np.arange(lo - a_max - 2 * dx, hi + a_max + 2 * dx, dx)
    z = road.elevation(grid, y)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (z[1:] + z[:-1]) * dx)])
    z_lo, z_hi = float(road.elevation(np.array([lo - 1.0]), y)[0]), \
        float(road.elevation(np.array([hi + 1.0]), y)[0])

    def antiderivative(s: np.ndarray) -> np.ndarray:
        # Outside the grid the road is level: extend Z linearly with the level's height.
        inner = np.interp(s, grid, cum)
        inner = np.where(s < grid[0], (s - grid[0]) * z_lo, inner)
        return np.where(s > grid[-1], cum[-1] + (s - grid[-1]) * z_hi, inner)

    safe = np.maximum(half, 1e-9)
    return (antiderivative(x + safe) - antiderivative(x - safe)) / (2 * safe)


def wheel_inputs(roads: list[RoadFeature], lateral: np.ndarray, speed: np.ndarray,
                 t_start: np.ndarray, wheelbase: np.ndarray, t: np.ndarray,
                 contact_length: np.ndarray | None = None) -> np.ndarray:
    """Road height under each wheel over time for N scenarios: (N, 4, T) in m.

    Args:
        roads: N road features (equal ones are evaluated together).
        lateral: (N, 4) lateral wheel positions y (m, left positive).
        speed: (N,) m/s. t_start: (N,) s, when the front wheels reach the feature's start.
        wheelbase: (N,) m. t: (T,) s, uniform.
        contact_length: (N, 4) m for contact-patch smoothing, or None for point contact.

    Only the samples where a wheel is on the feature are evaluated (a window per wheel);
    before and after it the road is level at the feature's end heights.
    """
    n, n_t = len(roads), t.size
    out = np.empty((n, 4, n_t))
    fs = (n_t - 1) / (t[-1] - t[0]) if n_t > 1 else 1.0
    lag = np.stack([np.zeros(n), np.zeros(n), wheelbase, wheelbase], 1)
    groups: dict[RoadFeature, list[int]] = {}
    for s, road in enumerate(roads):
        groups.setdefault(road, []).append(s)
    k_all = np.arange(n_t)
    for road, members in groups.items():
        idx_s = np.asarray(members)
        v, t0, d = speed[idx_s], t_start[idx_s], lag[idx_s]
        half = 0.0 if contact_length is None else 0.5 * contact_length[idx_s]
        lo, hi = road.support
        lo_w = lo - np.broadcast_to(half, d.shape)
        hi_w = hi + np.broadcast_to(half, d.shape)
        # The window's first and last samples, clipped to the run while still floats: a
        # feature reached only after the run (a crawl over a long feature) lies past any
        # integer, and casting that to int is undefined.
        first = fs * (t0[:, None] + (d + lo_w) / v[:, None]) - t[0] * fs
        last = fs * (t0[:, None] + (d + hi_w) / v[:, None]) - t[0] * fs
        k_lo = np.floor(np.clip(first, 0.0, n_t)).astype(int) - 1
        k_hi = np.ceil(np.clip(last, -1.0, n_t)).astype(int) + 1
        k_lo = np.minimum(np.maximum(k_lo, 0), n_t - 1)
        k_hi = np.minimum(np.maximum(k_hi, 0), n_t - 1)
        width = int(np.max(k_hi - k_lo)) + 1
        idx = np.minimum(k_lo[:, :, None] + np.arange(width), n_t - 1)
        x = v[:, None, None] * (t[idx] - t0[:, None, None]) - d[:, :, None]
        vals = np.empty_like(x)
        before = np.empty(d.shape)
        after = np.empty(d.shape)
        # Wheels whose lateral positions see the same heights (a bump's width covers both
        # tracks, a random road has two) are evaluated together: a feature may say so by
        # lateral_class(y); otherwise each position is its own class.
        lat = lateral[idx_s]
        classify = getattr(road, "lateral_class", None)
        classes: dict[object, int] = {}
        positions = np.array(sorted(set(lat.ravel().tolist())))   # np.unique, minus its overhead
        of_position = [classes.setdefault(classify(float(p)) if classify else float(p),
                                          len(classes)) for p in positions]
        label = np.asarray(of_position)[np.searchsorted(positions, lat)]
        for c in range(len(classes)):
            sel = label == c
            ys = float(positions[of_position.index(c)])
            if contact_length is None:
                vals[sel] = road.elevation(x[sel], ys)
            else:
                cl = np.broadcast_to(contact_length[idx_s][:, :, None], x.shape)[sel]
                vals[sel] = smoothed_elevation(road, x[sel], ys, cl)
            before[sel], after[sel] = road.elevation(np.array([lo - 1.0, hi + 1.0]), ys)
        whole = len(members) == n
        block = out if whole else np.empty((len(members), 4, n_t))
        block[:] = after[:, :, None]
        if np.any(before != after):
            np.copyto(block, before[:, :, None], where=k_all[None, None, :] < k_lo[:, :, None])
        np.put_along_axis(block, idx, vals, axis=2)
        if not whole:
            out[idx_s] = block
    return out

"""Bump crossings in a long recording: where the front and the rear axle met an obstacle.

Method (:func:`find_events`):

1. The vertical acceleration, its mean removed, band-passed to ``band_hz`` (default
   2–20 Hz, capped at 0.4 fs): the band where a short obstacle's wheel-hop and body
   response stand out and the slow body motion of an ordinary road does not. A 2nd-order
   Butterworth run forward and backward (zero phase, :data:`BAND_ORDER`).
2. Its envelope: the moving RMS over ``window_s`` (0.1 s), centred.
3. The road's own level, robustly: the envelope's median m and its median absolute
   deviation s (× 1.4826, a Gaussian's σ). A *hit* is a local maximum of the envelope
   above T = m + ``threshold``·s (default 6) that stands out: its prominence (how far it
   rises above the envelope around it) at least T − m and half its height over m. The
   hit's time is its envelope peak, refined by a parabola through the three samples around
   it; its onset, where the envelope last rose through half that peak before it.
4. The front and the rear axle meet the same obstacle ``wheelbase / v`` apart: each hit
   takes as its rear partner the most prominent hit at a delay a plausible speed gives
   (``speed_kmh_range``, default 3–80 km/h). Not the largest: at a sensor near the front
   axle the rear's response is a fifteenth of the front's (the front corner sits near the
   rear axle's centre of percussion). The pair gives the speed,
   v = wheelbase / (t_rear − t_front), peak to peak (measured on the independent
   integrator's crossings at 10–20 km/h: within 3 %). Smaller hits inside an event's
   response (to POST_S after its last hit) are its own ringing. A front hit left without a
   partner is an event of its own, speed None.

Each :class:`Event` reports the front onset ``t`` (the axle's arrival, within about the
window's half width), ``t_rear``, ``speed_kmh``, the ``peak`` |a| (m/s², band-limited),
the ``energy`` of the high-passed signal over the event's window (m²/s³,
:func:`fullcar.analysis.metrics.signal_energy`) and a ``confidence`` in [0, 1]: 1 − T/P of the
weaker hit (T the threshold, P its envelope peak: 0 at the threshold, → 1 far above it), halved for
a hit without a partner. The noise floor the events stand on is returned too
(:class:`EventSearch`).

Scales as O(T): a one-hour drive at 100 Hz (360 000 samples) takes well under a second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.metrics import SEED_SENSOR_HIGHPASS_HZ, highpass, signal_energy
from ..errors import InputError
from ..model.vehicle import Vehicle
from .recording import Recording

KMH = 3.6
"""km/h per m/s."""
BAND_ORDER = 2
"""Order of the Butterworth band-pass (run forward and backward). Second order: its poles'
damping (ζ = 0.71) lets the backward pass's pre-echo die within a cycle; a 4th-order one's
(ζ = 0.38 for its slowest pair) reached 1.3 s ahead of a crossing above a DAQ's noise."""
SETTLE_MAX_S = 5.0
"""An event's response lasts until its envelope falls back below the threshold, at most 5 s
after a hit (ringing above a very low noise floor is still the same crossing)."""
PRE_S, POST_S = 0.3, 1.5
"""An event's window: from 0.3 s before the front onset to 1.5 s after the rear hit (or the
front one): the body's response to the obstacle has died down by then (ζ ≈ 0.3 at 1–2 Hz)."""


@dataclass(frozen=True)
class Event:
    """One crossing of an obstacle (times in s from the recording's start)."""

    t: float
    """Front axle's arrival: the onset of the front hit."""
    t_rear: float | None
    """Rear axle's hit (its envelope peak); None when no partner was found."""
    speed_kmh: float | None
    """wheelbase / (t_rear − t_front), peak to peak, in km/h; None without a rear hit."""
    peak: float
    """Largest |band-limited acceleration| (m/s²) in the event's window."""
    energy: float
    """Σ x² / fs of the high-passed acceleration over ``window`` (m²/s³)."""
    confidence: float
    """0–1: 1 − threshold / peak envelope of the weaker hit; halved without a partner."""
    window: tuple[float, float]
    """(start, end) in s: PRE_S before ``t`` to POST_S after the last hit."""


@dataclass(frozen=True)
class EventSearch:
    """The events and what they were found against.

    Attributes:
        events: in time order.
        noise_rms: the envelope's median, m/s²: the road's and the sensor's typical level.
        threshold: the envelope level a hit exceeds (m/s²).
        band_hz: the band actually used (Hz).
        quiet: (T,) bool, samples outside every event's window (where the noise is measured).
    """

    events: list[Event]
    noise_rms: float
    threshold: float
    band_hz: tuple[float, float]
    quiet: np.ndarray


@dataclass(frozen=True)
class _Hit:
    onset: float
    peak_t: float
    envelope_peak: float
    prominence: float
    settle: float
    """When the envelope next falls back below the threshold (s): the response's end."""


DEFAULT_WINDOW_S = 0.1
"""The envelope's moving-RMS window (s) where the rate allows 2 samples in it."""


def find_events(recording: Recording, *, vehicle: Vehicle | None = None,
                band_hz: tuple[float, float] = (2.0, 20.0), window_s: float | None = None,
                threshold: float = 6.0, speed_kmh_range: tuple[float, float] = (3.0, 80.0)
                ) -> list[Event]:
    """The bump crossings in ``recording`` (see the module's method), in time order.

    Args:
        recording: a :class:`fullcar.Recording` (gravity in it or not).
        vehicle: gives the wheelbase (default the seed's car, ``Vehicle()``).
        band_hz: (low, high) Hz of the band-pass; high is capped at 0.4 × the rate.
        window_s: the envelope's moving-RMS window (s); None: 0.1 s, or 2 samples where the
            rate is below 20 Hz (a default that follows the recording's rate).
        threshold: a hit exceeds the envelope's median by this many robust σ.
        speed_kmh_range: the speeds (km/h) at which a front and a rear hit may pair.

    Raises:
        fullcar.FullCarInputError: a setting out of range, naming it.
    """
    return search_events(recording, vehicle, band_hz=band_hz, window_s=window_s,
                         threshold=threshold, speed_kmh_range=speed_kmh_range).events


def search_events(recording: Recording, vehicle: Vehicle | None = None, *,
                  band_hz: tuple[float, float] = (2.0, 20.0), window_s: float | None = None,
                  threshold: float = 6.0, speed_kmh_range: tuple[float, float] = (3.0, 80.0)
                  ) -> EventSearch:
    """:func:`find_events` with the noise floor, threshold and quiet samples it used."""
    import scipy.signal
    fs = float(recording.fs)
    if window_s is None:   # 0.1 s is under 2 samples below 20 Hz (e.g. a 16.7 Hz phone log)
        window_s = max(DEFAULT_WINDOW_S, 2.0 / fs) if fs > 0 else DEFAULT_WINDOW_S
    band = _check_settings(fs, band_hz, window_s, threshold, speed_kmh_range)
    wheelbase = (vehicle or Vehicle()).wheelbase
    dynamic = highpass(recording.acc, fs, f_c=SEED_SENSOR_HIGHPASS_HZ)
    sos = scipy.signal.butter(BAND_ORDER, band, "bandpass", fs=fs, output="sos")
    # The band-pass alone on the mean-free signal (no 0.5 Hz high-pass before it: its
    # slow, symmetric pre-echo would reach seconds ahead of a crossing).
    centred = recording.acc - float(np.mean(recording.acc))
    x = scipy.signal.sosfiltfilt(sos, centred) if centred.size > 27 else centred
    env = _moving_rms(x, max(1, int(round(window_s * fs))))
    level = float(np.median(env))
    spread = 1.4826 * float(np.median(np.abs(env - level)))
    limit = level + threshold * max(spread, 1e-12 * max(level, 1e-300))
    hits = _hits(env, level, limit, fs, window_s, band[0])
    delays = (wheelbase / (speed_kmh_range[1] / KMH), wheelbase / (speed_kmh_range[0] / KMH))
    events = [_event(front, rear, x, dynamic, fs, limit, wheelbase)
              for front, rear in _pair(hits, delays)]
    quiet = np.ones(x.size, dtype=bool)
    for ev in events:
        quiet[max(0, int(ev.window[0] * fs)):int(np.ceil(ev.window[1] * fs)) + 1] = False
    return EventSearch(events, level, limit, band, quiet)


def _check_settings(fs: float, band_hz: tuple[float, float], window_s: float,
                    threshold: float, speed_kmh_range: tuple[float, float]
                    ) -> tuple[float, float]:
    """The band as used (high capped at 0.4 fs); InputError naming a bad setting."""
    try:
        lo, hi = (float(v) for v in band_hz)
        v_lo, v_hi = (float(v) for v in speed_kmh_range)
    except (TypeError, ValueError):
        raise InputError("band_hz and speed_kmh_range must be (low, high) pairs of numbers")\
            from None
    hi = min(hi, 0.4 * fs)
    if not (np.isfinite(lo) and 0 < lo < hi):
        raise InputError(f"band_hz must be 0 < low < high (high capped at 0.4 × the "
                         f"{fs:g} Hz rate), got {band_hz!r}")
    if not (np.isfinite(window_s) and 2 / fs <= window_s <= 5.0):
        raise InputError(f"window_s must be between 2 samples ({2 / fs:.3g} s at the "
                         f"recording's {fs:.4g} Hz rate) and 5 s, got {window_s!r}")
    if not (np.isfinite(threshold) and 1.0 <= threshold <= 100.0):
        raise InputError(f"threshold must be 1–100 robust σ, got {threshold!r}")
    if not (np.isfinite(v_lo) and 0.5 <= v_lo < v_hi <= 300.0):
        raise InputError(f"speed_kmh_range must be 0.5 ≤ low < high ≤ 300 km/h, got "
                         f"{speed_kmh_range!r}")
    return lo, hi


def _moving_rms(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving RMS over ``width`` samples (a cumulative sum: O(T))."""
    sq = np.concatenate([[0.0], np.cumsum(x * x)])
    half = width // 2
    idx = np.arange(x.size)
    lo = np.clip(idx - half, 0, x.size)
    hi = np.clip(idx - half + width, 0, x.size)
    return np.sqrt(np.maximum(sq[hi] - sq[lo], 0.0) / np.maximum(hi - lo, 1))


def _hits(env: np.ndarray, level: float, limit: float, fs: float, window_s: float,
          band_lo: float) -> list[_Hit]:
    """The envelope's local maxima that stand out: above ``limit``, and prominent — each
    rises from the envelope around it by at least the threshold's margin over the level
    and by half its own height over the level (a shoulder on a bigger hit's flank or a
    ripple of its ringing does not). Peak times refined by a parabola; onsets where the
    envelope last rose through half the peak."""
    import scipy.signal
    margin = limit - level
    peaks, props = scipy.signal.find_peaks(env, height=limit, prominence=margin,
                                           distance=max(1, int(window_s * fs)))
    hits, kept = [], []
    for k, prom in zip(peaks, props["prominences"]):
        if prom < 0.5 * (env[k] - level):
            continue
        kept.append(int(k))
        offset = 0.0
        if 0 < k < env.size - 1:   # a parabola through the peak and its neighbours
            y0, y1, y2 = env[k - 1], env[k], env[k + 1]
            den = y0 - 2 * y1 + y2
            offset = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        onset = k
        while onset > 0 and env[onset - 1] >= 0.5 * env[k]:
            onset -= 1
        below = np.flatnonzero(env[k:k + int(SETTLE_MAX_S * fs)] < limit)
        settle = (k + (below[0] if below.size else int(SETTLE_MAX_S * fs))) / fs
        hits.append(_Hit(onset / fs, float((k + offset) / fs), float(env[k]), float(prom),
                         float(settle)))
    # A hit before a much bigger one is that hit's leading edge: within PRE_S, the wheel
    # climbing the obstacle (a quarter of the size or less); else, where the envelope never
    # falls back below the threshold between them, the zero-phase filters' pre-echo (a tenth
    # or less), which grows towards the hit by a factor of about three per cycle. (At a
    # rear-mounted sensor a rear axle's hit more than ten times its front's would lose it.)
    def leading(i: int, j: int) -> bool:
        h, g = hits[i], hits[j]
        ahead = g.peak_t - h.peak_t
        if ahead <= 0:
            return False
        if ahead <= PRE_S and g.envelope_peak > 4 * h.envelope_peak:
            return True
        return g.envelope_peak > 10 * h.envelope_peak and \
            float(env[kept[i]:kept[j]].min()) >= limit
    return [h for i, h in enumerate(hits)
            if not any(leading(i, j) for j in range(i + 1, min(len(hits), i + 8)))]


def _pair(hits: list[_Hit], delays: tuple[float, float]) -> list[tuple[_Hit, _Hit | None]]:
    """Each front hit with its rear partner, in time order: of the hits a plausible delay
    later, the most prominent (the rear axle's response at a sensor near the front is often
    a twentieth of the front's, so amplitude does not tell it; prominence over the front's
    decaying response does). Hits inside a paired or lone event's response (up to POST_S
    after its last hit, or until its envelope settles below the threshold) belong to it and
    are no events of their own."""
    pairs: list[tuple[_Hit, _Hit | None]] = []
    i = 0
    while i < len(hits):
        front = hits[i]
        window = [h for h in hits[i + 1:]
                  if delays[0] <= h.peak_t - front.peak_t <= delays[1]]
        rear = max(window, key=lambda h: h.prominence) if window else None
        pairs.append((front, rear))
        last = rear or front
        end = max(last.peak_t + POST_S, last.settle)
        i += 1
        while i < len(hits) and hits[i].peak_t <= end and \
                hits[i].envelope_peak < front.envelope_peak:
            i += 1
    return pairs


def _event(front: _Hit, rear: _Hit | None, band: np.ndarray, dynamic: np.ndarray, fs: float,
           limit: float, wheelbase: float) -> Event:
    last = rear.peak_t if rear is not None else front.peak_t
    start = max(0.0, front.onset - PRE_S)
    end = min((dynamic.size - 1) / fs, last + POST_S)
    sel = slice(int(start * fs), int(np.ceil(end * fs)) + 1)
    weaker = min(front.envelope_peak, rear.envelope_peak if rear else np.inf)
    confidence = (1.0 - limit / weaker) * (1.0 if rear is not None else 0.5)
    speed = None
    if rear is not None and rear.peak_t > front.peak_t:
        speed = wheelbase / (rear.peak_t - front.peak_t) * KMH
    seg = dynamic[sel]
    return Event(t=float(front.onset), t_rear=rear.peak_t if rear is not None else None,
                 speed_kmh=speed, peak=float(np.max(np.abs(band[sel]))),
                 energy=float(signal_energy(seg, fs)) if seg.size >= 2 else 0.0,
                 confidence=float(np.clip(confidence, 0.0, 1.0)),
                 window=(float(start), float(end)))

"""Hold a measured recording against a simulated signal: align, common rate, metrics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.metrics import SEED_SENSOR_HIGHPASS_HZ, highpass, to_db
from ..analysis.spectral import DEFAULT_LOW_BAND_HZ, Spectrogram, signal_energy, spectrogram
from ..errors import InputError
from .events import Event, EventSearch, search_events
from .recording import Recording


@dataclass(frozen=True)
class Comparison:
    """A recording aligned with a simulated signal on a common time base.

    Attributes:
        fs: the common rate (Hz), the lower of the two. t: (T,) s on the simulation's clock.
        measured, simulated: (T,) high-passed signals (m/s²) over the overlap.
        lag_s: time in the recording at which the simulation's t = 0 falls (found by
            cross-correlation, inside the event's window when one is given, plus the manual
            offset).
        metrics: rms_error (m/s²), correlation (Pearson r), peak_ratio (measured/simulated),
            energy_ratio and energy_ratio_low (measured/simulated, full and low band),
            explained (1 − the residual's energy / the measured energy: the share of the
            measured energy the simulation accounts for; 1 perfect, ≤ 0 none),
            spectrogram_difference_db (mean |ΔdB| over cells within 40 dB of the louder peak,
            both floored 60 dB below it).
        spectrogram_measured, spectrogram_simulated: on the same grid.
        difference_db: (F, K) measured − simulated spectrogram in dB.
    """

    fs: float
    t: np.ndarray
    measured: np.ndarray
    simulated: np.ndarray
    lag_s: float
    metrics: dict[str, float]
    spectrogram_measured: Spectrogram
    spectrogram_simulated: Spectrogram
    difference_db: np.ndarray


def resample_to(x: np.ndarray, fs_from: float, fs_to: float) -> np.ndarray:
    """Resample ``x`` to ``fs_to``: a zero-phase low-pass at 0.45 fs_to when going down, then
    linear interpolation on the new grid (exact when the rates match)."""
    import scipy.signal
    if abs(fs_from - fs_to) < 1e-9 * fs_to:
        return np.asarray(x, dtype=float)
    if fs_to < fs_from and x.size > 32:
        sos = scipy.signal.butter(8, 0.45 * fs_to, "lowpass", fs=fs_from, output="sos")
        x = scipy.signal.sosfiltfilt(sos, x)
    t_old = np.arange(x.size) / fs_from
    t_new = np.arange(int(np.floor(t_old[-1] * fs_to)) + 1) / fs_to
    return np.interp(t_new, t_old, x)


def find_lag(measured: np.ndarray, simulated: np.ndarray, fs: float) -> float:
    """Lag (s) at which ``simulated`` best matches ``measured``: the peak of their
    cross-correlation, measured[k + lag·fs] ≈ simulated[k]. The bump events dominate both
    signals, so they set the peak."""
    import scipy.signal
    c = scipy.signal.correlate(measured, simulated, mode="full", method="fft")
    lags = scipy.signal.correlation_lags(measured.size, simulated.size, mode="full")
    return float(lags[int(np.argmax(c))]) / fs


EVENT_WINDOW_S = 0.1
"""The crossings' envelope window (s) :func:`search_for_rate` uses where the rate allows it
(the event search's default)."""


def event_window_s(fs: float) -> float:
    """The crossings' envelope window (s) for a rate ``fs`` (Hz): 0.1 s, or three samples
    where 0.1 s is fewer (a 16.7 Hz phone: 0.18 s); the search refuses fewer than two."""
    return max(EVENT_WINDOW_S, 3.0 / float(fs))


def search_for_rate(recording: Recording) -> EventSearch:
    """:func:`fullcar.recordings.events.search_events` with its window following the
    recording's rate (:func:`event_window_s`), so a slow phone is searched rather than
    refused; the band's top is capped at 0.4 × the rate by the search itself. The
    dashboard's crossings table, :func:`quiet_noise_rms` and the estimate use this one
    search, hence one set of quiet stretches and one noise floor."""
    return search_events(recording, window_s=event_window_s(recording.fs))


def quiet_noise_rms(recording: Recording, highpassed: np.ndarray,
                    quiet: np.ndarray | None = None) -> float:
    """A recording's noise floor — the one definition the comparison, the estimate and the
    dashboard use: the RMS (m/s²) of the high-passed recording where :func:`search_for_rate`
    finds no crossing (``quiet``: that search's mask, when the caller has it already); NaN
    when the rate is too low to search or nothing is quiet."""
    if quiet is None:
        try:
            quiet = search_for_rate(recording).quiet
        except InputError:
            return float("nan")
    return float(np.sqrt(np.mean(highpassed[quiet] ** 2))) if quiet.sum() > 16 else float("nan")


def _ratio(a: float | np.ndarray, b: float | np.ndarray) -> float:
    return float(a / b) if b > 0 else float("nan")


def _metrics(m: np.ndarray, s: np.ndarray, fs: float, low_band_hz: float,
             window_s: float | None, noise_rms: float
             ) -> tuple[Spectrogram, Spectrogram, np.ndarray, dict[str, float]]:
    """The spectrograms, their dB difference and the metrics of aligned ``m`` and ``s``."""
    err = float(np.sqrt(np.mean((m - s) ** 2)))
    corr = float(np.corrcoef(m, s)[0, 1]) if np.std(m) > 0 and np.std(s) > 0 else float("nan")
    band = (0.0, low_band_hz)
    duration = m.size / fs
    win = window_s or min(0.5, max(4 / fs, duration / 4))
    spec_m = spectrogram(m, fs, window_s=win, f_max=min(50.0, fs / 2))
    spec_s = spectrogram(s, fs, window_s=win, f_max=min(50.0, fs / 2))
    # Both on one floor 60 dB below the louder peak, so quiet cells (where the model is
    # silent and the sensor shows its noise) count as 60 dB at most, not as −200 dB.
    top = float(to_db(max(spec_m.energy.max(), spec_s.energy.max())))
    db_m = np.maximum(spec_m.db()[0], top - 60)
    db_s = np.maximum(spec_s.db()[0], top - 60)
    diff = db_m - db_s
    loud = np.maximum(db_m, db_s) > top - 40
    e_m, e_s = signal_energy(m, fs), signal_energy(s, fs)
    e_res = signal_energy(m - s, fs)
    metrics = {
        "rms_error": err, "correlation": corr,
        "peak_ratio": _ratio(np.max(np.abs(m)), np.max(np.abs(s))),
        "energy_ratio": _ratio(e_m, e_s),
        "energy_ratio_low": _ratio(signal_energy(m, fs, band=band),
                                   signal_energy(s, fs, band=band)),
        "spectrogram_difference_db": float(np.mean(np.abs(diff[loud]))) if loud.any()
        else float("nan"),
        "overlap_s": duration, "noise_rms": noise_rms,
        # NaN where the noise could not be measured
        "energy_ratio_above_noise": _ratio(e_m - noise_rms ** 2 * duration, e_s),
        # 1 − residual energy / measured energy: 1 a perfect model, 0 one that explains
        # nothing (the same as no simulation), negative one that adds energy of its own.
        "explained": 1.0 - _ratio(e_res, e_m) if e_m > 0 else float("nan"),
    }
    return spec_m, spec_s, diff, metrics


def compare(recording: Recording, simulated: np.ndarray, fs_sim: float, *,
            offset_s: float = 0.0, align: bool = True,
            f_highpass: float = SEED_SENSOR_HIGHPASS_HZ,
            low_band_hz: float = DEFAULT_LOW_BAND_HZ, window_s: float | None = None,
            event: Event | None = None, noise_rms: float | None = None) -> Comparison:
    """Align ``recording.acc`` with one simulated signal and compute the comparison metrics,
    like for like: the simulation goes through the recording's chain — its rate (an
    anti-alias low-pass first), the same high-pass — and, with ``event``, only that crossing
    of the recording is compared, not the whole file.

    Args:
        recording: a :class:`Recording` (gravity included or not: both are high-passed).
        simulated: (T,) simulated signal (m/s²), e.g. ``response["body_acc_FL"][0]``.
        fs_sim: its rate (Hz).
        offset_s: added to the found lag (s); with ``align=False`` it is the lag.
        f_highpass: the high-pass (Hz) applied to both, removing gravity and DC.
        low_band_hz: edge of the low band for the energy ratio.
        window_s: STFT window for the spectrograms (default: the spectral module's, capped
            at a quarter of the overlap).
        event: one crossing (:func:`fullcar.find_events`): the recording is high-passed whole,
            then cut to the event's window; the lag is searched inside it.
        noise_rms: the recording's noise floor (m/s², high-passed) on its quiet stretches;
            default: measured where :func:`fullcar.recordings.events.search_events` finds no event.
            It gives ``metrics["noise_rms"]`` and ``energy_ratio_above_noise``,
            (E_measured − noise_rms²·T) / E_simulated: the measured energy's expected excess
            over the model's once the sensor's own noise (independent of the ride, so its
            energy adds) is taken out.
    """
    simulated = np.asarray(simulated, dtype=float)
    if simulated.ndim != 1 or simulated.size < 4:
        raise InputError("simulated must be one signal of at least 4 samples")
    fs = min(recording.fs, fs_sim)
    whole = highpass(recording.acc, recording.fs, f_c=f_highpass)
    if noise_rms is None:
        noise_rms = quiet_noise_rms(recording, whole)
    if event is not None:
        lo = max(0, int(event.window[0] * recording.fs))
        hi = min(whole.size, int(np.ceil(event.window[1] * recording.fs)) + 1)
        if hi - lo < 4:
            raise InputError(f"the event at {event.t:.2f} s lies outside the recording "
                             f"({recording.duration:.2f} s)")
        whole = whole[lo:hi]
    meas = resample_to(whole, recording.fs, fs)
    sim = resample_to(highpass(simulated, fs_sim, f_c=f_highpass), fs_sim, fs)
    start = event.window[0] if event is not None else 0.0   # the window on the recording
    lag = (find_lag(meas, sim, fs) if align else -start) + offset_s   # in the window
    shift = int(round(lag * fs))
    # Overlap of sim[k] with meas[k + shift].
    k0 = max(0, -shift)
    k1 = min(sim.size, meas.size - shift)
    if k1 - k0 < 4:
        raise InputError(f"the recording ({meas.size / fs:.2f} s) and the simulation "
                         f"({sim.size / fs:.2f} s) do not overlap at a lag of "
                         f"{lag + start:.3f} s")
    m = meas[k0 + shift:k1 + shift]
    s = sim[k0:k1]
    t = np.arange(k0, k1) / fs
    spec_m, spec_s, diff, metrics = _metrics(m, s, fs, low_band_hz, window_s, noise_rms)
    metrics["lag_s"] = lag + start
    return Comparison(fs=fs, t=t, measured=m, simulated=s, lag_s=lag + start, metrics=metrics,
                      spectrogram_measured=spec_m, spectrogram_simulated=spec_s,
                      difference_db=diff)

"""Tyre-pressure estimation from a measured drive: the inverse of the seed's study.

Given a recording of the sensor signal over a road feature and a base scenario (car, speed,
bump), find the pressures of the chosen wheels — and the drive: its speed, optionally the
bump's height and length — for which the simulated signal best matches the measured one.
Bounded least squares (:mod:`fullcar.estimation.fit`) on the aligned, high-passed
acceleration; the time alignment is found by cross-correlation, not given, and refined as a
fitted parameter. With ``events``, several crossings of one drive are fitted together, each
with its own speed and arrival, the pressures (and the bump) shared.

Honest intervals: the 95 % intervals come from the Newey–West covariance
(:mod:`fullcar.estimation.uncertainty`), which holds for coloured noise; where the residual over the
crossings is well above the noise measured on the recording's quiet stretches (the model
does not explain the data: a wrong car, a wrong bump), the estimate says so in plain words
and widens the intervals by that multiple.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..analysis.metrics import SEED_SENSOR_HIGHPASS_HZ, highpass
from ..errors import InputError
from ..model.vehicle import CORNERS, Vehicle
from ..recordings.compare import resample_to, search_for_rate
from ..recordings.events import Event, EventSearch
from ..recordings.recording import Recording
from ..simulation import Scenario
from .fit import (
    BUMP_RANGE,
    DRIVE_PARAMETERS,
    PRESSURE_BOUNDS_BAR,
    SPEED_RANGE,
    FitProblem,
    Segment,
    best_start,
    bump_attr,
    sensor_signal,
)
from .misfit import MisfitTest, misfit_test
from .uncertainty import spectral_covariance

__all__ = ["PRESSURE_BOUNDS_BAR", "Estimation", "PressureEstimate", "SpeedEstimate",
           "estimate_pressures"]

MAX_FIT_RATE_HZ = 1000.0
"""Fits run at the recording's rate, or at most 1 kHz (ride content lies below 50 Hz)."""
MISFIT_LIMIT = 2.0
"""Residual RMS over the crossings above this multiple of the quiet stretches' noise RMS is a
misfit: warned about, and the intervals widened by the multiple."""
Z95 = 1.959964
"""Two-sided 95 % quantile of the normal distribution."""


@dataclass(frozen=True)
class PressureEstimate:
    """One wheel's fitted pressure: ``value`` (bar) and a 95 % ``interval`` (bar)."""

    wheel: str
    """The wheel: ``"FL"``, ``"FR"``, ``"RL"`` or ``"RR"``."""
    value: float
    """Fitted gauge pressure (bar)."""
    interval: tuple[float, float]
    """(low, high) in bar: ``value`` ± 1.96 ``std``, the low end cut at 0 bar."""
    std: float
    """Standard error of ``value`` (bar), widened by the misfit where the model explains the
    recording only to a multiple of its noise; inf when the signal does not depend on it."""


@dataclass(frozen=True)
class SpeedEstimate:
    """A fitted drive parameter: ``value`` and a 95 % ``interval`` (km/h for a speed, m for
    the bump's height and length)."""

    value: float
    interval: tuple[float, float]
    std: float


@dataclass
class Estimation:
    """Result of :func:`estimate_pressures`.

    estimates: wheel → :class:`PressureEstimate` (bar). speed: the (first) crossing's fitted
    speed (km/h), None when held; speeds: every crossing's. drive: the fitted bump
    parameters ("bump_height", "bump_length", in m). residual_rms: m/s² at the fit.
    noise_rms: the recording's noise floor (m/s², high-passed) on its quiet stretches, None
    when none is quiet — :func:`fullcar.recordings.compare.quiet_noise_rms`'s number (the
    same search, the same stretches), at the fit's rate (above 1 kHz: low-passed first).
    misfit: residual RMS over the crossings / noise_rms (None without a
    noise floor); misfit_test: whether that ratio is more than noise leaves, and car: the
    car assumed (both documented below). events_used: how many crossings were fitted.
    lag_s: where the (first) simulation's t = 0 falls in the recording. fs: the fit's rate.
    t, measured, fitted: the first crossing's aligned, high-passed signals. scenario: the
    base scenario with the fitted values (the first crossing's speed). warnings: plain
    sentences. recording_name: the recording's.
    """

    estimates: dict[str, PressureEstimate]
    residual_rms: float
    lag_s: float
    fs: float
    t: np.ndarray
    measured: np.ndarray
    fitted: np.ndarray
    scenario: Scenario
    warnings: list[str] = field(default_factory=list)
    speed: SpeedEstimate | None = None
    speeds: list[SpeedEstimate] = field(default_factory=list)
    drive: dict[str, SpeedEstimate] = field(default_factory=dict)
    noise_rms: float | None = None
    misfit: float | None = None
    events_used: int = 1
    recording_name: str = ""
    misfit_test: MisfitTest | None = None
    """The misfit test of known size (:func:`fullcar.estimation.misfit.misfit_test`) of the
    residual over the crossings against the quiet stretches' noise; None without them."""
    car: str = ""
    """Which car the estimate assumed, in words (``fullcar.estimation.estimate.car_words``)."""

    def __getitem__(self, wheel: str) -> PressureEstimate:
        return self.estimates[wheel]


def estimate_pressures(recording: Recording, base_scenario: Scenario,
                       *, wheels: Sequence[str] = ("FL",), fit: Sequence[str] = ("speed",),
                       events: Sequence[Event] | Literal["all"] | None = None,
                       signal: str = "body_acc_FL",
                       f_highpass: float = SEED_SENSOR_HIGHPASS_HZ,
                       bounds: tuple[float, float] = PRESSURE_BOUNDS_BAR,
                       car: str | None = None) -> Estimation:
    """Fit the pressures of ``wheels`` (and the drive) so the simulated ``signal`` matches
    the recording.

    Args:
        recording: the measured drive (its ``acc`` is the sensor signal, m/s²).
        base_scenario: car, speed, road and the other wheels' pressures; its pressures for
            ``wheels`` are the starting point.
        wheels: corners to fit, from FL, FR, RL, RR.
        fit: drive parameters fitted besides the pressures, some of "speed" (the default:
            in a lab the speed over the bump is never known to 1 km/h, and a wrong one
            biases the pressures; started from the axle delay of the recording's crossing
            where :func:`fullcar.find_events` finds one, else the base's speed, and searched
            within ±30 % of the start), "bump_height" and "bump_length" (over a
            :class:`fullcar.Bump`, within half and twice the base's). ``()`` holds them all.
        events: None (default): the one crossing that cross-correlation finds in the whole
            recording; "all": every crossing :func:`fullcar.find_events` finds, fitted
            together; or a list of :class:`fullcar.Event`. Each crossing has its own speed
            and arrival; the pressures and the bump are shared.
        signal: the simulated output that the recording measured.
        f_highpass: high-pass (Hz) applied to both (gravity and drift out).
        bounds: pressure bounds (bar).
        car: words naming the car assumed, for :attr:`Estimation.car` (default: "Table 1's
            car, not calibrated", the name :func:`fullcar.calibrate` gave it, or "a car set
            by hand").
    """
    problem, quiet = _build(recording, base_scenario, wheels, tuple(fit), events, signal,
                            f_highpass, bounds)
    result = problem.solve()
    est = _report(problem, result, quiet)
    est.recording_name = recording.name
    est.car = car or car_words(base_scenario.vehicle)
    return est


def car_words(vehicle: Vehicle) -> str:
    """Which car an estimate assumed, in words: Table 1's, a calibrated one (its name and the
    drives it was calibrated on, :func:`fullcar.calibrate`), or one set by hand."""
    from .calibration import calibrated_as
    if vehicle == Vehicle():
        return "Table 1's car, not calibrated"
    return calibrated_as(vehicle) or "a car set by hand (not Table 1, not calibrated here)"


def _check(wheels: Sequence[str], fit: tuple[str, ...], base: Scenario) -> list[str]:
    wheels = list(dict.fromkeys(wheels))
    bad = [w for w in wheels if w not in CORNERS]
    if not wheels or bad:
        raise InputError(f"wheels must be some of {', '.join(CORNERS)}, got {wheels!r}")
    unknown = [k for k in fit if k not in DRIVE_PARAMETERS]
    if unknown:
        raise InputError(f"fit: unknown drive parameter(s) {', '.join(unknown)}; expected "
                         f"some of {', '.join(DRIVE_PARAMETERS)}, or nothing")
    for name in ("bump_height", "bump_length"):
        if name in fit:
            bump_attr(base.road, name.split("_")[1])
    return wheels


def _build(recording: Recording, base: Scenario, wheels: Sequence[str], fit: tuple[str, ...],
           events: Sequence[Event] | Literal["all"] | None, signal: str, f_highpass: float,
           bounds: tuple[float, float]) -> tuple[FitProblem, np.ndarray | None]:
    """The fit problem: the recording high-passed and resampled, its crossings aligned; and
    the high-passed samples where the road is quiet (None where too few are)."""
    chosen = _check(wheels, fit, base)
    fs = min(recording.fs, MAX_FIT_RATE_HZ)
    meas = resample_to(highpass(recording.acc, recording.fs, f_c=f_highpass), recording.fs, fs)
    try:
        found = search_for_rate(recording)   # the dashboard's search: its quiet stretches
    except InputError:   # a rate too low to search: no events, no quiet stretches
        found = None
    quiet = _quiet_samples(meas, found, recording.fs, fs)
    if events == "all":
        crossings = list(found.events) if found is not None else []
        if not crossings:
            raise InputError(f"{recording.name}: events='all', but no crossing was found")
    elif events is None:
        crossings = []
    else:
        crossings = list(events)
    targets: list[Event | None] = list(crossings) or [_nearest(found)]
    # Candidate start speeds per crossing: the base's and the crossing's axle delay (that
    # one can be wrong where a wheel lands hard: the better-aligned start is kept).
    candidates = [sorted({float(base.speed_kmh), _start_speed(ev, base)}) if "speed" in fit
                  else [float(base.speed_kmh)] for ev in targets]
    v_min = min(min(c) for c in candidates) * (1 - SPEED_RANGE if "speed" in fit else 1)
    # Long enough for the slowest speed searched (its rear axle crosses last) and the
    # longest bump.
    duration = base.with_(speed_kmh=v_min).default_duration()
    if "bump_length" in fit:
        duration += bump_attr(base.road, "length") * (BUMP_RANGE[1] - 1) / (v_min / 3.6)
    flat = [v for c in candidates for v in c]
    sims = sensor_signal([base.with_(speed_kmh=v) for v in flat], fs, duration, signal,
                         f_highpass)
    windows = [(max(0, int(ev.window[0] * fs)), min(meas.size, int(np.ceil((ev.t + duration)
                                                                           * fs))))
               for ev in crossings] or [(0, meas.size)]
    segments, at = [], 0
    for c, (lo, hi) in zip(candidates, windows):
        segments.append(best_start(meas, sims[at:at + len(c)], c, fs, duration, lo, hi,
                                   recording.name))
        at += len(c)
    return FitProblem(base, chosen, fit, signal, fs, duration, segments, f_highpass,
                      bounds), quiet


def _nearest(found: EventSearch | None) -> Event | None:
    """The recording's most confident crossing (None when none was found)."""
    events = found.events if found is not None else []
    return max(events, key=lambda e: e.confidence) if events else None


def _start_speed(event: Event | None, base: Scenario) -> float:
    """The event's axle-delay speed where it has one within half and twice the base's
    speed, else the base's (km/h)."""
    v = event.speed_kmh if event is not None else None
    if v is not None and 0.5 * base.speed_kmh <= v <= 2.0 * base.speed_kmh:
        return float(v)
    return float(base.speed_kmh)


def _quiet_samples(meas: np.ndarray, found: EventSearch | None, fs_rec: float, fs: float
                   ) -> np.ndarray | None:
    """The high-passed recording (m/s², at the fit's rate ``fs``) where no crossing is, at
    least 0.5 s of it, else None: its RMS is the noise floor."""
    if found is None:
        return None
    quiet = found.quiet
    idx = np.minimum((np.arange(meas.size) * fs_rec / fs).astype(int), quiet.size - 1)
    sel = quiet[idx]
    return meas[sel] if sel.sum() >= 0.5 * fs else None


def _report(problem: FitProblem, fit, quiet: np.ndarray | None) -> Estimation:
    """The estimates, intervals and plain-words warnings of a solved problem."""
    x, res = fit.x, fit.fun
    noise = float(np.sqrt(np.mean(quiet ** 2))) if quiet is not None else None
    warnings: list[str] = []
    try:
        cov = spectral_covariance(fit.jac, res)
        std = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        cov, std = np.full((x.size, x.size), np.nan), np.full(x.size, np.inf)
        warnings.append("The signal does not depend on the fitted pressures here; no interval.")
    warnings += _correlated_wheels(problem.wheels, cov, std)
    rms = float(np.sqrt(np.mean(res ** 2)))
    crossing = _after_arrival(problem, x, res)
    misfit = float(np.sqrt(np.mean(crossing ** 2))) / noise if noise and crossing.size else None
    test = misfit_test(crossing, quiet, problem.fs, x.size) if quiet is not None and noise \
        and crossing.size >= x.size + 10 else None
    if test is not None and test.rejects:
        warnings.append(test.words("The model"))
    if misfit is not None and misfit > MISFIT_LIMIT:
        # The intervals assume the model is right; where it explains the recording only
        # to a multiple of its noise, they are widened by that multiple.
        std = std * misfit
        warnings.append(f"The model explains this recording only to {misfit:.1f}× its noise "
                        "(measured where the road is quiet): check the speed, the bump and "
                        "the car; the intervals are widened by that factor.")
    estimates = {}
    for j, w in enumerate(problem.wheels):
        v, half = float(x[j]), Z95 * float(std[j])
        # A gauge pressure is positive: the interval is cut at 0 bar.
        estimates[w] = PressureEstimate(w, v, (max(v - half, 0.0), v + half), float(std[j]))
        if min(abs(v - problem.bounds[0]), abs(v - problem.bounds[1])) < 1e-3:
            warnings.append(f"{w}: the fit ended on the bound {v:.2f} bar; the true pressure "
                            "may lie outside the searched range, or the model does not fit.")
    lo, hi, _ = problem.limits()
    speeds, drive = _drive(problem, x, std, lo, hi, warnings)
    target = np.concatenate([s.target for s in problem.segments])
    scale = float(np.sqrt(np.mean(target ** 2)))
    if scale > 0 and rms > 0.5 * scale:
        warnings.append(f"The fit leaves {100 * rms / scale:.0f} % of the measured signal "
                        "unexplained: the base scenario (speed, bump, car) may not match this "
                        "drive, so the estimate says little.")
    first: Segment = problem.segments[0]
    k = len(problem.wheels)
    fitted = problem.simulated([x])[0, 0, first.k0:first.k1]
    return Estimation(estimates=estimates, residual_rms=rms,
                      lag_s=first.shift / problem.fs + float(x[k]) / 1000, fs=problem.fs,
                      t=np.arange(first.k0, first.k1) / problem.fs, measured=first.target,
                      fitted=fitted, scenario=problem.scenarios(x)[0], warnings=warnings,
                      speed=speeds[0] if speeds else None, speeds=speeds, drive=drive,
                      noise_rms=noise, misfit=misfit, events_used=len(problem.segments),
                      misfit_test=test)


def _after_arrival(problem: FitProblem, x: np.ndarray, res: np.ndarray) -> np.ndarray:
    """The residuals from each crossing's front-axle arrival on: the misfit is judged where
    the model has something to explain, not on the quiet lead-in."""
    parts, at = [], 0
    for sc, seg in zip(problem.scenarios(x), problem.segments):
        n = seg.k1 - seg.k0
        first = max(0, int(round(sc.t_start * problem.fs)) - seg.k0)
        parts.append(res[at + first:at + n])
        at += n
    return np.concatenate(parts)


def _interval(v: float, sd: float) -> SpeedEstimate:
    return SpeedEstimate(v, (v - Z95 * sd, v + Z95 * sd), sd)


def _drive(problem: FitProblem, x: np.ndarray, std: np.ndarray, lo: np.ndarray,
           hi: np.ndarray, warnings: list[str]) -> tuple[list[SpeedEstimate],
                                                         dict[str, SpeedEstimate]]:
    """The fitted speeds (km/h) and bump parameters (m), edges of their ranges warned."""
    k, shared = len(problem.wheels), len(problem.wheels) + problem.per_segment * len(
        problem.segments)
    speeds = []
    if "speed" in problem.fit:
        for i in range(len(problem.segments)):
            j = k + i * problem.per_segment + 1
            speeds.append(_interval(float(x[j]), float(std[j])))
            if min(x[j] - lo[j], hi[j] - x[j]) < 1e-3 * x[j]:
                warnings.append(f"The fitted speed ended on the searched range's edge "
                                f"({x[j]:.1f} km/h); the assumed speed may be far off.")
    drive: dict[str, SpeedEstimate] = {}
    j = shared
    for name in ("bump_height", "bump_length"):
        if name in problem.fit:
            drive[name] = _interval(float(x[j]) / 1000, float(std[j]) / 1000)
            if min(x[j] - lo[j], hi[j] - x[j]) < 1e-3 * x[j]:
                warnings.append(f"The fitted {name.replace('_', ' ')} ended on its range's "
                                f"edge ({x[j]:.1f} mm): the road may not be the bump assumed.")
            j += 1
    return speeds, drive


def _correlated_wheels(wheels: list[str], cov: np.ndarray, std: np.ndarray) -> list[str]:
    out = []
    if len(wheels) > 1 and np.all(np.isfinite(cov)):
        corr = cov / np.outer(std, std)
        for a in range(len(wheels)):
            for b in range(a + 1, len(wheels)):
                if abs(corr[a, b]) > 0.9:
                    out.append(f"The data cannot tell {wheels[a]} and {wheels[b]} apart "
                               f"(their estimates are {corr[a, b]:+.2f} correlated); "
                               "fit one of them, or fix one from a gauge reading.")
    return out

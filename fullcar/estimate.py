"""Tyre-pressure estimation from a measured drive: the inverse of the seed's study.

Given a recording of the sensor signal over a road feature and a base scenario (car, speed,
bump), find the pressures of the chosen wheels for which the simulated signal best matches
the measured one. Least squares (``scipy.optimize.least_squares``, bounded) on the aligned,
high-passed acceleration; the time alignment is found by cross-correlation, not given, and
refined as a fitted parameter (the bump's arrival time, continuous). The 95 % intervals come
from the Jacobian, cov = s² (JᵀJ)⁻¹, with s² inflated for the residuals' lag-1
autocorrelation (their effective number is n (1 − ρ)/(1 + ρ)), so coloured noise does not
give falsely tight intervals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from .compare import find_lag, resample_to
from .errors import InputError
from .metrics import SEED_SENSOR_HIGHPASS_HZ, highpass
from .recording import Recording
from .simulation import Scenario, simulate
from .vehicle import CORNERS

PRESSURE_BOUNDS_BAR = (0.8, 3.5)
MAX_FIT_RATE_HZ = 1000.0
"""Fits run at the recording's rate, or at most 1 kHz (ride content lies below 50 Hz)."""


@dataclass(frozen=True)
class PressureEstimate:
    """One wheel's fitted pressure: ``value`` (bar) and a 95 % ``interval`` (bar)."""

    wheel: str
    value: float
    interval: tuple[float, float]
    std: float


@dataclass
class Estimation:
    """Result of :func:`estimate_pressures`.

    estimates: wheel → :class:`PressureEstimate`. residual_rms: m/s² at the fit.
    lag_s: where the simulation's t = 0 falls in the recording. fs: the fit's rate.
    t, measured, fitted: the aligned, high-passed signals over the fitted window.
    scenario: the base scenario with the fitted pressures (and speed). warnings: plain
    sentences. speed: the fitted speed (km/h, :class:`SpeedEstimate`), or None when held.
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

    def __getitem__(self, wheel: str) -> PressureEstimate:
        return self.estimates[wheel]


def estimate_pressures(recording: Recording, base_scenario: Scenario,
                       wheels: Sequence[str] = ("FL",), *, fit: Sequence[str] = ("speed",),
                       signal: str = "body_acc_FL",
                       f_highpass: float = SEED_SENSOR_HIGHPASS_HZ,
                       bounds: tuple[float, float] = PRESSURE_BOUNDS_BAR) -> Estimation:
    """Fit the pressures of ``wheels`` (and the drive's speed) so the simulated ``signal``
    matches the recording.

    Args:
        recording: the measured drive (its ``acc`` is the sensor signal, m/s²).
        base_scenario: car, speed, road and the other wheels' pressures; its pressures for
            ``wheels`` and its speed are the starting point.
        wheels: corners to fit, from FL, FR, RL, RR.
        fit: drive parameters fitted besides the pressures: ``("speed",)`` (the default: in a
            lab the speed over the bump is never known to 1 km/h, and a wrong one biases the
            pressures), or ``()`` to hold the base scenario's speed. The speed is searched
            within ±:data:`SPEED_RANGE` of the base's.
        signal: the simulated output that the recording measured.
        f_highpass: high-pass (Hz) applied to both (gravity and drift out).
        bounds: pressure bounds (bar).

    Returns:
        :class:`Estimation`; ``.estimates[w]`` (bar), ``.speed`` (km/h, or None when held).
    """
    problem = _FitProblem.build(recording, base_scenario, wheels, fit, signal, f_highpass,
                                bounds)
    result = problem.solve()
    return problem.report(result)


SPEED_RANGE = 0.3
"""The fitted speed stays within ±30 % of the base scenario's."""


@dataclass(frozen=True)
class SpeedEstimate:
    """The fitted speed over the road feature: ``value`` and a 95 % ``interval`` (km/h)."""

    value: float
    interval: tuple[float, float]
    std: float


@dataclass
class _FitProblem:
    """Least squares on the aligned, high-passed signal: x = [pressures…, arrival shift (ms),
    speed (km/h) if fitted]."""

    recording: Recording
    base: Scenario
    wheels: list[str]
    fit_speed: bool
    signal: str
    f_highpass: float
    bounds: tuple[float, float]
    fs: float
    duration: float
    meas: np.ndarray

    @classmethod
    def build(cls, recording, base, wheels, fit, signal, f_highpass, bounds) -> _FitProblem:
        wheels = list(dict.fromkeys(wheels))
        bad = [w for w in wheels if w not in CORNERS]
        if not wheels or bad:
            raise InputError(f"wheels must be some of {', '.join(CORNERS)}, got {wheels!r}")
        unknown = [k for k in fit if k != "speed"]
        if unknown:
            raise InputError(f"fit: unknown drive parameter(s) {', '.join(unknown)}; "
                             "expected 'speed' or nothing")
        fs = min(recording.fs, MAX_FIT_RATE_HZ)
        meas = resample_to(highpass(recording.acc, recording.fs, f_highpass), recording.fs, fs)
        fit_speed = "speed" in fit
        # Long enough for the slowest speed searched: its rear axle crosses last.
        slowest = base.with_(speed_kmh=base.speed_kmh * (1 - SPEED_RANGE)) if fit_speed \
            else base
        return cls(recording, base, wheels, fit_speed, signal, f_highpass, bounds, fs,
                   slowest.default_duration(), meas)

    @property
    def idx(self) -> list[int]:
        return [CORNERS.index(w) for w in self.wheels]

    def scenario(self, x: np.ndarray) -> Scenario:
        k = len(self.wheels)
        pressures = list(self.base.pressures)
        for i, value in zip(self.idx, x[:k]):
            pressures[i] = float(value)
        changes = {"speed_kmh": float(x[k + 1])} if self.fit_speed else {}
        return self.base.with_(pressures=tuple(pressures),
                               t_start=self.base.t_start + float(x[k]) / 1000, **changes)

    def simulated(self, x: np.ndarray) -> np.ndarray:
        r = simulate(self.scenario(x), fs=self.fs, duration=self.duration,
                     outputs=[self.signal])
        return highpass(r[self.signal][0], self.fs, self.f_highpass)

    def x0(self) -> np.ndarray:
        p0 = np.clip([self.base.pressures[i] for i in self.idx], *self.bounds)
        x = np.append(p0, 0.0)
        return np.append(x, self.base.speed_kmh) if self.fit_speed else x

    def solve(self) -> dict:
        """Align by cross-correlation (whole samples), then bounded least squares."""
        x0 = self.x0()
        lag = find_lag(self.meas, self.simulated(x0), self.fs)
        shift = int(round(lag * self.fs))
        n_sim = int(round(self.duration * self.fs)) + 1
        k0, k1 = max(0, -shift), min(n_sim, self.meas.size - shift)
        if k1 - k0 < 16:
            raise InputError(f"{self.recording.name}: the recording does not cover the "
                             f"simulated crossing ({self.duration:.2f} s) at a lag of "
                             f"{lag:.2f} s")
        target = self.meas[k0 + shift:k1 + shift]
        reach_ms = min(50.0, 1000 * self.base.t_start)
        k = len(self.wheels)
        lower = [self.bounds[0]] * k + [-reach_ms]
        upper = [self.bounds[1]] * k + [reach_ms]
        scale = [1.0] * k + [1.0]
        if self.fit_speed:
            v = self.base.speed_kmh
            lower.append(v * (1 - SPEED_RANGE))
            upper.append(v * (1 + SPEED_RANGE))
            scale.append(0.5)

        def residual(x: np.ndarray) -> np.ndarray:
            return self.simulated(x)[k0:k1] - target
        fit = scipy.optimize.least_squares(residual, x0, bounds=(lower, upper), diff_step=1e-4,
                                           x_scale=np.array(scale))
        return {"fit": fit, "shift": shift, "k0": k0, "k1": k1, "target": target}

    def _misfit(self, fit, target: np.ndarray, k0: int) -> float | None:
        """Residual RMS over the crossing / the noise floor before it (None if unknown)."""
        k = len(self.wheels)
        arrival = int(round((self.base.t_start + fit.x[k] / 1000) * self.fs)) - k0
        noise = _noise_floor(target, arrival, self.fs)
        event = fit.fun[max(arrival, 0):]
        if noise is None or noise <= 0 or event.size < 20:
            return None
        return float(np.sqrt(np.mean(event ** 2))) / noise

    def report(self, result: dict) -> Estimation:
        fit, target, k0, k1 = result["fit"], result["target"], result["k0"], result["k1"]
        k = len(self.wheels)
        lag = result["shift"] / self.fs + fit.x[k] / 1000
        cov, std, warnings = _covariance(fit)
        warnings += _correlated_wheels(self.wheels, cov, std)
        misfit = self._misfit(fit, target, k0)
        if misfit is not None and misfit > MISFIT_LIMIT:
            # The intervals assume the model is right; where it explains the recording only
            # to a multiple of its noise, they are widened by that multiple.
            std = std * misfit
            warnings.append(f"The model explains this recording only to {misfit:.1f}× its "
                            "noise (measured before the bump): check the speed, the bump and "
                            "the car; the intervals are widened by that factor.")
        estimates = {}
        for j, w in enumerate(self.wheels):
            v = float(fit.x[j])
            half = 1.96 * float(std[j])
            # A gauge pressure is positive: the interval is cut at 0 bar.
            estimates[w] = PressureEstimate(w, v, (max(v - half, 0.0), v + half), float(std[j]))
            if min(abs(v - self.bounds[0]), abs(v - self.bounds[1])) < 1e-3:
                warnings.append(f"{w}: the fit ended on the bound {v:.2f} bar; the true "
                                "pressure may lie outside the searched range, or the model "
                                "does not fit.")
        speed = None
        if self.fit_speed:
            v, sd = float(fit.x[k + 1]), float(std[k + 1])
            speed = SpeedEstimate(v, (v - 1.96 * sd, v + 1.96 * sd), sd)
            base_v = self.base.speed_kmh
            if min(abs(v - base_v * (1 - SPEED_RANGE)), abs(v - base_v * (1 + SPEED_RANGE))) \
                    < 1e-3 * base_v:
                warnings.append(f"The fitted speed ended on the searched range's edge "
                                f"({v:.1f} km/h); the base scenario's speed may be far off.")
        res = fit.fun
        rms = float(np.sqrt(np.mean(res ** 2)))
        scale = float(np.sqrt(np.mean(target ** 2)))
        if scale > 0 and rms > 0.5 * scale:
            warnings.append(f"The fit leaves {100 * rms / scale:.0f} % of the measured signal "
                            "unexplained: the base scenario (speed, bump, car) may not match "
                            "this drive, so the estimate says little.")
        return Estimation(estimates=estimates, residual_rms=rms, lag_s=lag, fs=self.fs,
                          t=np.arange(k0, k1) / self.fs, measured=target,
                          fitted=self.simulated(fit.x)[k0:k1],
                          scenario=self.scenario(fit.x), warnings=warnings, speed=speed)


MISFIT_LIMIT = 2.0
"""Residual RMS over the crossing above this multiple of the quiet pre-roll's noise RMS is a
misfit: warned about, and the intervals widened by the multiple."""


def _noise_floor(target: np.ndarray, arrival_index: int, fs: float) -> float | None:
    """RMS (m/s²) of the measured signal before the front wheels arrive (ending 50 ms
    before), or None when fewer than 20 samples are that quiet."""
    quiet = target[:max(arrival_index - int(0.05 * fs), 0)]
    return float(np.sqrt(np.mean(quiet ** 2))) if quiet.size >= 20 else None


def _covariance(fit) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """cov = s² (JᵀJ)⁻¹, s² inflated by (1 + ρ)/(1 − ρ) for the residuals' lag-1
    autocorrelation ρ (their effective number is n (1 − ρ)/(1 + ρ))."""
    res = fit.fun
    n, p = res.size, fit.x.size
    s2 = float(res @ res) / max(n - p, 1)
    rho = float(np.corrcoef(res[:-1], res[1:])[0, 1]) if n > 3 and np.std(res) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.999)
    inflation = (1 + rho) / (1 - rho)
    try:
        cov = np.linalg.inv(fit.jac.T @ fit.jac) * s2 * inflation
        return cov, np.sqrt(np.clip(np.diag(cov), 0, None)), []
    except np.linalg.LinAlgError:
        return (np.full((p, p), np.nan), np.full(p, np.inf),
                ["The signal does not depend on the fitted pressures here; no interval."])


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

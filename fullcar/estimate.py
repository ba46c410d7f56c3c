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

from .compare import find_lag, highpass, resample_to
from .recording import SEED_SENSOR_HIGHPASS_HZ, Recording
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
    scenario: the base scenario with the fitted pressures. warnings: plain sentences.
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

    def __getitem__(self, wheel: str) -> PressureEstimate:
        return self.estimates[wheel]


def estimate_pressures(recording: Recording, base_scenario: Scenario,
                       wheels: Sequence[str] = ("FL",), *, signal: str = "body_acc_FL",
                       f_highpass: float = SEED_SENSOR_HIGHPASS_HZ,
                       bounds: tuple[float, float] = PRESSURE_BOUNDS_BAR) -> Estimation:
    """Fit the pressures of ``wheels`` so the simulated ``signal`` matches the recording.

    Args:
        recording: the measured drive (its ``acc`` is the sensor signal, m/s²).
        base_scenario: car, speed, road and the other wheels' pressures; its pressures for
            ``wheels`` are the starting point.
        wheels: corners to fit, from FL, FR, RL, RR.
        signal: the simulated output that the recording measured.
        f_highpass: high-pass (Hz) applied to both (gravity and drift out).
        bounds: pressure bounds (bar).
    """
    wheels = list(dict.fromkeys(wheels))
    bad = [w for w in wheels if w not in CORNERS]
    if not wheels or bad:
        raise ValueError(f"wheels must be some of {', '.join(CORNERS)}, got {wheels!r}")
    fs = min(recording.fs, MAX_FIT_RATE_HZ)
    meas = resample_to(highpass(recording.acc, recording.fs, f_highpass), recording.fs, fs)
    duration = base_scenario.default_duration()
    idx = [CORNERS.index(w) for w in wheels]
    p0 = np.clip([base_scenario.pressures[i] for i in idx], *bounds)

    def scenario_at(p: np.ndarray, shift_ms: float = 0.0) -> Scenario:
        pressures = list(base_scenario.pressures)
        for i, value in zip(idx, p):
            pressures[i] = float(value)
        return base_scenario.with_(pressures=tuple(pressures),
                                   t_start=base_scenario.t_start + shift_ms / 1000)

    def simulated(p: np.ndarray, shift_ms: float = 0.0) -> np.ndarray:
        r = simulate(scenario_at(p, shift_ms), fs=fs, duration=duration, outputs=[signal])
        return highpass(r[signal][0], fs, f_highpass)

    # Whole-sample alignment by cross-correlation; the fraction of a sample (and any error of
    # the correlation peak) is a fitted parameter: the bump's arrival time, in ms, moved in
    # the simulation itself, where time is continuous.
    lag = find_lag(meas, simulated(p0), fs)
    shift = int(round(lag * fs))
    n_sim = int(round(duration * fs)) + 1
    k0, k1 = max(0, -shift), min(n_sim, meas.size - shift)
    if k1 - k0 < 16:
        raise ValueError(f"{recording.name}: the recording does not cover the simulated "
                         f"crossing ({duration:.2f} s) at a lag of {lag:.2f} s")
    target = meas[k0 + shift:k1 + shift]
    reach_ms = min(50.0, 1000 * base_scenario.t_start)

    def residual(x: np.ndarray) -> np.ndarray:
        return simulated(x[:-1], x[-1])[k0:k1] - target

    x0 = np.append(p0, 0.0)
    lower = [bounds[0]] * len(p0) + [-reach_ms]
    upper = [bounds[1]] * len(p0) + [reach_ms]
    fit = scipy.optimize.least_squares(residual, x0, bounds=(lower, upper), diff_step=1e-4,
                                       x_scale=np.append(np.ones(len(p0)), 1.0))
    lag = shift / fs + fit.x[-1] / 1000
    res = fit.fun
    n, p = res.size, len(wheels) + 1
    s2 = float(res @ res) / max(n - p, 1)
    rho = float(np.corrcoef(res[:-1], res[1:])[0, 1]) if n > 3 and np.std(res) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.999)
    inflation = (1 + rho) / (1 - rho)
    warnings: list[str] = []
    jtj = fit.jac.T @ fit.jac  # pressures and the arrival time, fitted together
    try:
        cov = np.linalg.inv(jtj) * s2 * inflation
        std = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        cov = np.full((p, p), np.nan)
        std = np.full(p, np.inf)
        warnings.append("The signal does not depend on the fitted pressures here; no interval.")
    if len(wheels) > 1 and np.all(np.isfinite(cov)):
        corr = cov / np.outer(std, std)
        for a in range(len(wheels)):
            for b in range(a + 1, len(wheels)):
                if abs(corr[a, b]) > 0.9:
                    warnings.append(f"The data cannot tell {wheels[a]} and {wheels[b]} apart "
                                    f"(their estimates are {corr[a, b]:+.2f} correlated); "
                                    "fit one of them, or fix one from a gauge reading.")
    estimates = {}
    for j, w in enumerate(wheels):
        v = float(fit.x[j])
        half = 1.96 * float(std[j])
        # A gauge pressure is positive: the interval is cut at 0 bar.
        estimates[w] = PressureEstimate(w, v, (max(v - half, 0.0), v + half), float(std[j]))
        if min(abs(v - bounds[0]), abs(v - bounds[1])) < 1e-3:
            warnings.append(f"{w}: the fit ended on the bound {v:.2f} bar; the true pressure may "
                            "lie outside the searched range, or the model does not fit.")
    fitted = simulated(fit.x[:-1], fit.x[-1])[k0:k1]
    rms = float(np.sqrt(np.mean(res ** 2)))
    scale = float(np.sqrt(np.mean(target ** 2)))
    if scale > 0 and rms > 0.5 * scale:
        warnings.append(f"The fit leaves {100 * rms / scale:.0f} % of the measured signal "
                        "unexplained: the base scenario (speed, bump, car) may not match "
                        "this drive, so the estimate says little.")
    return Estimation(estimates=estimates, residual_rms=rms, lag_s=lag, fs=fs,
                      t=np.arange(k0, k1) / fs, measured=target, fitted=fitted,
                      scenario=scenario_at(fit.x[:-1]), warnings=warnings)

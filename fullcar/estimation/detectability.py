"""How small a pressure drop a drive can reveal, before driving it.

For the estimator of :func:`fullcar.estimate_pressures` (the wheel's pressure fitted with the
drive's arrival and speed as nuisance parameters), white sensor noise of RMS σ at rate fs
gives the Fisher information I = JᵀJ / σ², J the sensitivity of the high-passed simulated
signal to the parameters at the base setting. The pressure's standard error is
σ_p = √((I⁻¹)_pp) — the nuisance parameters profiled out — and over N crossings, each with
its own arrival and speed, the informations add: σ_p,N = σ_p / √N. A one-sided test of
"the pressure dropped" at 5 % false alarms detects a drop Δ with 95 % power when
Δ ≥ (z₀.₉₅ + z₀.₉₅) σ_p = 3.29 σ_p: that is :attr:`Detectability.min_drop_bar`.

Beside it the regulatory thresholds at the base (placard) pressure: FMVSS 138 (US) warns at
25 % below it, UN Regulation 141 (EU) at 20 %.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis.metrics import SEED_SENSOR_HIGHPASS_HZ
from ..errors import InputError
from ..model.vehicle import CORNERS
from ..simulation import Scenario
from .fit import FitProblem, Segment, sensor_signal

Z95_ONE_SIDED = 1.644854
"""The normal distribution's 95 % quantile: 5 % false alarms, and 95 % power."""
THRESHOLDS = {"FMVSS 138": 0.25, "UN R141": 0.20}
"""Warning thresholds as fractions below the placard pressure."""


@dataclass(frozen=True)
class Detectability:
    """What a drive at ``base`` can reveal about ``wheel`` (each field documented below)."""

    wheel: str
    """The wheel examined: ``"FL"``, ``"FR"``, ``"RL"`` or ``"RR"``."""
    min_drop_bar: float
    """Smallest drop (bar) detected with 95 % confidence and 95 % power: 3.29 ``std_bar``."""
    std_bar: float
    """Standard error (bar) of the pressure estimate over ``events`` crossings."""
    base_bar: float
    """The wheel's base gauge pressure (bar)."""
    speed_kmh: float
    """Driving speed (km/h) of the crossings."""
    noise_rms: float
    """RMS of the white sensor noise (m/s²)."""
    fs: float
    """Sensor sampling rate (Hz)."""
    events: int
    """Number of crossings whose informations add."""
    thresholds_bar: dict[str, float]
    """Regulation → the drop (bar) below ``base_bar`` at which it warns."""

    def reveals(self, regulation: str) -> bool:
        """True when the drive reveals a drop as small as ``regulation``'s threshold."""
        return self.min_drop_bar <= self.thresholds_bar[regulation]


def detectability(base_scenario: Scenario, *, wheel: str = "FL", noise_rms: float,
                  fs: float, events: int = 1, signal: str = "body_acc_FL",
                  f_highpass: float = SEED_SENSOR_HIGHPASS_HZ) -> Detectability:
    """The smallest pressure drop of ``wheel`` that ``events`` crossings at the base
    scenario's speed and road reveal, for white sensor noise of ``noise_rms`` (m/s²) at
    ``fs`` (Hz). See the module for the formula.

    Args:
        base_scenario: the :class:`~fullcar.Scenario` at the base (placard) setting: its
            vehicle, pressures, speed (km/h) and road.
        wheel: the wheel whose drop is sought, ``"FL"``, ``"FR"``, ``"RL"`` or ``"RR"``.
        noise_rms: RMS of the white sensor noise (m/s²), > 0.
        fs: sensor sampling rate (Hz), 10–20 000 Hz.
        events: number of crossings, a whole number 1–1000; default 1.
        signal: the sensed output, a name from :data:`fullcar.model.equations.SIGNALS`;
            default ``"body_acc_FL"`` (m/s²).
        f_highpass: cut-off (Hz) of the sensor's high-pass applied to the simulated signal
            (:func:`fullcar.analysis.metrics.highpass`); default 0.5 Hz.

    Returns:
        :class:`Detectability` at the scenario's speed.
    """
    return detectability_curve(base_scenario, wheel, [base_scenario.speed_kmh],
                               noise_rms=noise_rms, fs=fs, events=events, signal=signal,
                               f_highpass=f_highpass)[0]


def detectability_curve(base_scenario: Scenario, wheel: str, speeds_kmh: Sequence[float], *,
                        noise_rms: float, fs: float, events: int = 1,
                        signal: str = "body_acc_FL",
                        f_highpass: float = SEED_SENSOR_HIGHPASS_HZ) -> list[Detectability]:
    """:func:`detectability` at each of ``speeds_kmh``: every speed's sensitivities from
    one batched simulation (the speeds are the scenario axis)."""
    if wheel not in CORNERS:
        raise InputError(f"wheel must be one of {', '.join(CORNERS)}, got {wheel!r}")
    if not (np.isfinite(noise_rms) and noise_rms > 0):
        raise InputError(f"noise_rms must be > 0 m/s², got {noise_rms!r}")
    if not (np.isfinite(fs) and 10.0 <= fs <= 20_000.0):
        raise InputError(f"fs must be 10–20 000 Hz, got {fs!r}")
    if isinstance(events, bool) or not isinstance(events, int) or not 1 <= events <= 1000:
        raise InputError(f"events must be a whole number 1–1000, got {events!r}")
    speeds = [float(v) for v in speeds_kmh]
    if not speeds or not all(np.isfinite(v) and 1.0 <= v <= 200.0 for v in speeds):
        raise InputError(f"speeds must be 1–200 km/h, got {speeds_kmh!r}")
    problem = _problem(base_scenario, wheel, speeds, fs, signal, f_highpass)
    jac = problem.jacobian(problem.x0())
    p = base_scenario.pressures[CORNERS.index(wheel)]
    out, at = [], 0
    for i, v in enumerate(speeds):
        seg = problem.segments[i]
        rows = slice(at, at + seg.k1 - seg.k0)
        at += seg.k1 - seg.k0
        cols = [0, 1 + 2 * i, 2 + 2 * i]   # the pressure, this crossing's shift and speed
        info = jac[rows][:, cols].T @ jac[rows][:, cols] / noise_rms ** 2
        std = float(np.sqrt(np.linalg.inv(info)[0, 0] / events))
        out.append(Detectability(wheel, 2 * Z95_ONE_SIDED * std, std, p, v, noise_rms, fs,
                                 events, {k: f * p for k, f in THRESHOLDS.items()}))
    return out


def _problem(base: Scenario, wheel: str, speeds: list[float], fs: float, signal: str,
             f_highpass: float) -> FitProblem:
    """A fit problem whose segments are the noiseless crossings at each speed (targets the
    simulation itself: only its Jacobian is used)."""
    duration = base.with_(speed_kmh=min(speeds)).default_duration()
    y = sensor_signal([base.with_(speed_kmh=v) for v in speeds], fs, duration, signal,
                      f_highpass)
    segments = [Segment(y[i], 0, 0, y.shape[1], v, (0.5 * v, 1.5 * v))
                for i, v in enumerate(speeds)]
    return FitProblem(base, [wheel], ("speed",), signal, fs, duration, segments, f_highpass,
                      (0.1, 10.0))

"""The least-squares problem behind :func:`fullcar.estimate_pressures`.

Parameters x = [pressure of each fitted wheel (bar)] + per crossing [arrival shift (ms),
speed (km/h) if fitted] + shared [bump height (mm), bump length (mm) if fitted]. Each
crossing is a *segment*: a window of the high-passed recording and one simulated scenario at
that crossing's speed and arrival; all segments (and, for the Jacobian, all their perturbed
copies) are simulated in one batched :func:`fullcar.simulate` call — the scenario axis does
the work a loop over finite differences would.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, cast

import numpy as np

from ..errors import InputError
from ..model.road import Bump
from ..model.vehicle import CORNERS
from ..recordings.compare import find_lag
from ..simulation import Scenario, sample_count, simulate

if TYPE_CHECKING:   # imported where a fit is solved: scipy.optimize costs every start ~0.3 s
    import scipy.optimize

PRESSURE_BOUNDS_BAR = (0.8, 3.5)
SPEED_RANGE = 0.3
"""The fitted speed stays within ±30 % of its start (the event's axle delay, else the base
scenario's speed)."""
BUMP_RANGE = (0.5, 2.0)
"""A fitted bump height or length stays within half and twice the base scenario's."""
SHIFT_REACH_MS = 50.0
"""The arrival is refined within ±50 ms of the cross-correlation's alignment."""
DRIVE_PARAMETERS = ("speed", "bump_height", "bump_length")
"""What ``fit=`` may name besides the pressures."""


@dataclass
class Segment:
    """One crossing: ``target`` (n,) the high-passed recording over ``[k0, k1)`` of the
    simulated clock, ``shift`` whole samples from the simulation's t = 0 to the recording's
    index, ``speed0`` the start speed and ``speed_range`` the speeds searched (km/h)."""

    target: np.ndarray
    shift: int
    k0: int
    k1: int
    speed0: float
    speed_range: tuple[float, float] = (0.0, np.inf)


@dataclass
class FitProblem:
    """Bounded least squares over the segments (see the module's docstring)."""

    base: Scenario
    wheels: list[str]
    fit: tuple[str, ...]
    signal: str
    fs: float
    duration: float
    segments: list[Segment]
    f_highpass: float
    bounds: tuple[float, float]

    # -- the parameter vector -------------------------------------------------------------
    @property
    def per_segment(self) -> int:
        return 2 if "speed" in self.fit else 1

    def _layout(self) -> tuple[int, int]:
        """(index of the first segment parameter, index of the first shared parameter)."""
        k = len(self.wheels)
        return k, k + self.per_segment * len(self.segments)

    def x0(self) -> np.ndarray:
        p0 = np.clip([self.base.pressures[CORNERS.index(w)] for w in self.wheels],
                     *self.bounds)
        seg = []
        for s in self.segments:
            seg += [0.0, s.speed0] if "speed" in self.fit else [0.0]
        shared = [1000 * bump_attr(self.base.road, name.split("_")[1])
                  for name in ("bump_height", "bump_length") if name in self.fit]
        return np.concatenate([p0, seg, shared]).astype(float)

    def limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, x_scale) of every parameter."""
        k = len(self.wheels)
        lo, hi, scale = [self.bounds[0]] * k, [self.bounds[1]] * k, [1.0] * k
        reach = min(SHIFT_REACH_MS, 1000 * self.base.t_start)
        for s in self.segments:
            lo.append(-reach)
            hi.append(reach)
            scale.append(1.0)
            if "speed" in self.fit:
                lo.append(s.speed_range[0])
                hi.append(s.speed_range[1])
                scale.append(0.5)
        for name in ("bump_height", "bump_length"):
            if name in self.fit:
                value = bump_attr(self.base.road, name.split("_")[1])
                lo.append(1000 * value * BUMP_RANGE[0])
                hi.append(1000 * value * BUMP_RANGE[1])
                scale.append(1.0)
        return np.array(lo), np.array(hi), np.array(scale)

    def scenarios(self, x: np.ndarray) -> list[Scenario]:
        """One scenario per segment at parameters ``x``."""
        k, shared_at = self._layout()
        pressures = list(self.base.pressures)
        for w, value in zip(self.wheels, x[:k]):
            pressures[CORNERS.index(w)] = float(value)
        road = self.base.road
        j = shared_at
        if "bump_height" in self.fit:
            road, j = replace(cast(Bump, road), height=float(x[j]) / 1000), j + 1
        if "bump_length" in self.fit:
            road = replace(cast(Bump, road), length=float(x[j]) / 1000)
        out = []
        for i in range(len(self.segments)):
            at = k + i * self.per_segment
            speed = float(x[at + 1]) if "speed" in self.fit else self.base.speed_kmh
            out.append(self.base.with_(pressures=tuple(pressures), road=road,
                                       speed_kmh=speed,
                                       t_start=self.base.t_start + float(x[at]) / 1000))
        return out

    # -- residuals and their Jacobian, batched ---------------------------------------------
    def simulated(self, xs: list[np.ndarray]) -> np.ndarray:
        """(len(xs), S, T) the high-passed simulated signal for each parameter vector."""
        scenarios = [sc for x in xs for sc in self.scenarios(x)]
        y = sensor_signal(scenarios, self.fs, self.duration, self.signal, self.f_highpass)
        return y.reshape(len(xs), len(self.segments), -1)

    def residual_of(self, y: np.ndarray) -> np.ndarray:
        """The residuals (Σ n_s,) of one (S, T) simulated set against the targets."""
        return np.concatenate([y[i, s.k0:s.k1] - s.target for i, s in enumerate(self.segments)])

    def residual(self, x: np.ndarray) -> np.ndarray:
        return self.residual_of(self.simulated([x])[0])

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Forward differences, every perturbed vector in one batched simulation."""
        _, hi, scale = self.limits()
        steps = 1e-3 * np.maximum(scale, np.abs(x) * 1e-2)
        xs = [x]
        for j in range(x.size):
            step = steps[j] if x[j] + steps[j] <= hi[j] else -steps[j]
            xj = x.copy()
            xj[j] += step
            xs.append(xj)
        ys = self.simulated(xs)
        base = self.residual_of(ys[0])
        cols = [(self.residual_of(ys[j + 1]) - base) / (xs[j + 1][j] - x[j])
                for j in range(x.size)]
        return np.column_stack(cols)

    def solve(self) -> scipy.optimize.OptimizeResult:
        import scipy.optimize
        lo, hi, scale = self.limits()
        x0 = np.clip(self.x0(), lo, hi)
        return scipy.optimize.least_squares(self.residual, x0, jac=self.jacobian,
                                            bounds=(lo, hi), x_scale=scale)


SIMULATION_MIN_RATE_HZ = 500.0
"""The model is simulated at no less than this rate and brought to the recording's through
an anti-alias low-pass, as the sensor sampled the continuous motion: simulated at a phone's
100 Hz directly, a bump crossed in 8 samples biased FL by +0.05 bar (2 %)."""


def sensor_signal(scenarios: list[Scenario], fs: float, duration: float, signal: str,
                  f_highpass: float) -> np.ndarray:
    """(N, T) the simulated ``signal`` as a sensor sampling at ``fs`` records it, high-passed:
    simulated at an integer multiple k of ``fs`` of at least :data:`SIMULATION_MIN_RATE_HZ`,
    low-passed at 0.45 fs (8th-order Butterworth, zero phase) and every k-th sample kept."""
    import scipy.signal

    from ..analysis.metrics import highpass

    k = max(1, int(np.ceil(SIMULATION_MIN_RATE_HZ / fs - 1e-9)))
    if k == 1:
        y = simulate(scenarios, fs=fs, duration=duration, outputs=[signal])[signal]
    else:   # (one step more, so every k-th sample covers the rate's own time base)
        n = sample_count(duration, fs)
        y = simulate(scenarios, fs=fs * k, duration=duration + 1 / fs, outputs=[signal])[signal]
        sos = scipy.signal.butter(8, 0.45 * fs, "lowpass", fs=fs * k, output="sos")
        y = scipy.signal.sosfiltfilt(sos, y, axis=-1)[:, ::k][:, :n]
    return highpass(y, fs, f_c=f_highpass)



def bump_attr(road: object, name: str) -> float:
    """A bump's height or length (m); InputError for a road that is not a :class:`Bump`."""
    if not isinstance(road, Bump):
        raise InputError(f"fit: the bump's height and length can be fitted only over a Bump, "
                         f"not a {type(road).__name__}")
    return float(getattr(road, name))


def align(meas: np.ndarray, sim: np.ndarray, fs: float, duration: float, start: int,
          stop: int, speed0: float, label: str) -> Segment:
    """The segment of ``meas[start:stop]`` (a crossing's window, or all of it) aligned with
    ``sim`` (T,) by cross-correlation (whole samples); its speed range ±30 % of ``speed0``."""
    window = meas[start:stop]
    shift = int(round(find_lag(window, sim, fs) * fs)) + start
    n_sim = int(round(duration * fs)) + 1
    k0, k1 = max(0, -shift, start - shift), min(n_sim, meas.size - shift, stop - shift)
    if k1 - k0 < 16:
        raise InputError(f"{label}: the recording does not cover the simulated crossing "
                         f"({duration:.2f} s) at a lag of {shift / fs:.2f} s")
    return Segment(meas[k0 + shift:k1 + shift], shift, k0, k1, speed0,
                   (speed0 * (1 - SPEED_RANGE), speed0 * (1 + SPEED_RANGE)))


def best_start(meas: np.ndarray, sims: np.ndarray, speeds: list[float], fs: float,
               duration: float, start: int, stop: int, label: str) -> Segment:
    """Of the candidate start speeds (each simulated in ``sims`` (K, T)), the segment whose
    alignment leaves the smallest residual; its speed range covers every candidate ±30 %."""
    options = [align(meas, sims[i], fs, duration, start, stop, v, label)
               for i, v in enumerate(speeds)]
    costs = [float(np.mean((sims[i, o.k0:o.k1] - o.target) ** 2))
             for i, o in enumerate(options)]
    best = options[int(np.argmin(costs))]
    best.speed_range = (min(speeds) * (1 - SPEED_RANGE), max(speeds) * (1 + SPEED_RANGE))
    return best

"""The least-squares problem behind :func:`fullcar.calibrate`.

Parameters x = [ln(θ_j/θ_j,0) of each fitted car parameter] + per crossing [arrival shift
(ms), speed (km/h)]. Residuals: each recording's crossings (segments, as the estimator's:
:mod:`fullcar.estimation.fit`) minus the simulated sensor signal, divided by that recording's
noise floor, so drives with different noise weigh by their information and the residual of a
right model has unit variance. The Jacobian is by forward differences; every perturbed
scenario of a recording is simulated in one batched call, and a crossing's own shift and speed
perturb only that crossing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..model.vehicle import Vehicle
from ..simulation import Scenario
from .fit import Segment, sensor_signal

if TYPE_CHECKING:   # imported where a fit is solved: scipy.optimize costs every start ~0.3 s
    import scipy.optimize

FACTOR_RANGE = (1 / 3, 3.0)
"""A fitted parameter stays within a third and three times the base car's value."""
SHIFT_REACH_MS = 50.0
"""A crossing's arrival is refined within ±50 ms of its cross-correlation alignment."""
SPEED_RANGE = 0.3
"""A crossing's speed stays within ±30 % of its start."""


@dataclass
class Group:
    """One recording's crossings: its scenario (the known pressures), the fit's rate (Hz) and
    run length (s), the segments, its noise floor (m/s²; the weight) and quiet samples."""

    name: str
    scenario: Scenario
    fs: float
    duration: float
    segments: list[Segment]
    noise: float
    quiet: np.ndarray | None


def base_value(vehicle: Vehicle, name: str) -> float:
    """The base car's value of a fitted parameter; a rebound slope left None starts at its
    compression slope (the seed's symmetric damper)."""
    value = getattr(vehicle, name)
    if value is None:
        value = getattr(vehicle, name.replace("_rebound", ""))
    return float(value)


@dataclass
class CarFitProblem:
    """Bounded least squares over every recording's crossings (see the module)."""

    base: Vehicle
    names: list[str]
    groups: list[Group]
    signal: str
    f_highpass: float

    @property
    def n_car(self) -> int:
        return len(self.names)

    @property
    def segments(self) -> list[tuple[int, Segment]]:
        """(group index, segment) for every crossing, in order."""
        return [(g, s) for g, group in enumerate(self.groups) for s in group.segments]

    def vehicle(self, x: np.ndarray) -> Vehicle:
        """The car at parameters ``x``."""
        changes = {n: base_value(self.base, n) * float(np.exp(x[j]))
                   for j, n in enumerate(self.names)}
        return self.base.replace(**changes)

    def x0(self) -> np.ndarray:
        seg = []
        for _, s in self.segments:
            seg += [0.0, s.speed0]
        return np.array([0.0] * self.n_car + seg, dtype=float)

    def limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, x_scale) of every parameter."""
        lo = [np.log(FACTOR_RANGE[0])] * self.n_car
        hi = [np.log(FACTOR_RANGE[1])] * self.n_car
        scale = [0.05] * self.n_car
        for g, s in self.segments:
            reach = min(SHIFT_REACH_MS, 1000 * self.groups[g].scenario.t_start)
            lo += [-reach, s.speed_range[0]]
            hi += [reach, s.speed_range[1]]
            scale += [1.0, 0.5]
        return np.array(lo), np.array(hi), np.array(scale)

    def _scenario(self, x: np.ndarray, k: int, car: Vehicle) -> Scenario:
        g, _ = self.segments[k]
        sc = self.groups[g].scenario
        at = self.n_car + 2 * k
        return sc.with_(vehicle=car, speed_kmh=float(x[at + 1]),
                        t_start=sc.t_start + float(x[at]) / 1000)

    def _residuals(self, requests: list[tuple[np.ndarray, int]]) -> list[np.ndarray]:
        """The weighted residual of crossing k at parameters x, for each (x, k): one batched
        simulation per recording."""
        cars: dict[bytes, Vehicle] = {}
        out: list[np.ndarray | None] = [None] * len(requests)
        for g, group in enumerate(self.groups):
            mine = [i for i, (_, k) in enumerate(requests) if self.segments[k][0] == g]
            if not mine:
                continue
            scen = []
            for i in mine:
                x, k = requests[i]
                key = x[:self.n_car].tobytes()
                car = cars.setdefault(key, self.vehicle(x))
                scen.append(self._scenario(x, k, car))
            y = sensor_signal(scen, group.fs, group.duration, self.signal, self.f_highpass)
            for row, i in enumerate(mine):
                seg = self.segments[requests[i][1]][1]
                out[i] = (y[row, seg.k0:seg.k1] - seg.target) / group.noise
        return [r for r in out if r is not None]

    def fitted(self, x: np.ndarray, k: int = 0) -> np.ndarray:
        """Crossing k's simulated sensor signal at parameters ``x`` (m/s², high-passed, on
        the segment's samples)."""
        seg = self.segments[k][1]
        return self._residuals([(x, k)])[0] * self.groups[self.segments[k][0]].noise \
            + seg.target

    def residual(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate(self._residuals([(x, k) for k in range(len(self.segments))]))

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Forward differences; a crossing's shift and speed perturb only that crossing."""
        _, hi, scale = self.limits()
        n_seg = len(self.segments)
        steps = np.where(np.arange(x.size) < self.n_car, 1e-3, 1e-3 * np.maximum(scale, 1e-2
                                                                                  * np.abs(x)))
        requests: list[tuple[np.ndarray, int]] = [(x, k) for k in range(n_seg)]
        moved = []
        for j in range(x.size):
            xj = x.copy()
            xj[j] += steps[j] if x[j] + steps[j] <= hi[j] else -steps[j]
            moved.append(xj)
            ks = range(n_seg) if j < self.n_car else [(j - self.n_car) // 2]
            requests += [(xj, k) for k in ks]
        res = self._residuals(requests)
        base = res[:n_seg]
        sizes = [b.size for b in base]
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        jac = np.zeros((int(offsets[-1]), x.size))
        at = n_seg
        for j in range(x.size):
            ks = range(n_seg) if j < self.n_car else [(j - self.n_car) // 2]
            dx = moved[j][j] - x[j]
            for k in ks:
                jac[offsets[k]:offsets[k + 1], j] = (res[at] - base[k]) / dx
                at += 1
        return jac

    def solve(self) -> scipy.optimize.OptimizeResult:
        import scipy.optimize
        lo, hi, scale = self.limits()
        x0 = np.clip(self.x0(), lo, hi)
        return scipy.optimize.least_squares(self.residual, x0, jac=self.jacobian,
                                            bounds=(lo, hi), x_scale=scale)

    def without(self, dropped: list[str]) -> CarFitProblem:
        """The same problem with some car parameters held at the base car's values."""
        return CarFitProblem(self.base, [n for n in self.names if n not in dropped],
                             self.groups, self.signal, self.f_highpass)

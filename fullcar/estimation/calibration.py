"""Bring your own car: the model's parameters fitted to drives made at known pressures.

A lab's car is not Table 1. With recordings of the sensor signal over a bump at gauged tyre
pressures, :func:`calibrate` fits the car's springs, dampers (both slopes where asked), tyre
stiffness at the nominal pressure, inertias and unsprung masses, shared by every crossing,
with each crossing's speed and arrival fitted as in :func:`fullcar.estimate_pressures`
(:mod:`fullcar.estimation.fit`: the same segments, the same batched simulation).

What one body accelerometer can tell (docs/model.md, "Calibrating a car"):

* not the absolute scale — every mass, inertia, spring, damper and tyre scaled by one factor
  leaves every acceleration unchanged, so the sprung mass, the axle positions and the tracks
  (a weighbridge, a tape measure) are never fitted;
* the rest in proportion to the excitation: the Fisher information JᵀJ of the weighted
  residuals at the start says which parameters these drives determine. ``fit="auto"`` keeps
  those whose 95 % interval would be within ±:data:`AUTO_MAX_HALF_WIDTH` and leaves the others
  at the base car's values, saying so in :attr:`Calibration.undetermined`.

Parameters are fitted as log factors of the base car's values (x = ln(θ/θ₀), within
[1/3, 3]): positive by construction, and the Jacobian's columns on one scale. Intervals are
the coloured-noise sandwich of :mod:`fullcar.estimation.uncertainty`; the fit is judged by the
misfit test of :mod:`fullcar.estimation.misfit`.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..analysis.metrics import SEED_SENSOR_HIGHPASS_HZ
from ..errors import InputError
from ..model.vehicle import _LABELS as LABELS
from ..model.vehicle import Vehicle
from ..recordings.events import Event
from ..recordings.recording import Recording
from ..simulation import Scenario
from .car_fit import CarFitProblem, Group, base_value
from .estimate import Z95, SpeedEstimate, _build
from .fit import PRESSURE_BOUNDS_BAR
from .misfit import MisfitTest, misfit_test
from .uncertainty import spectral_covariance

CAR_PARAMETERS = ("kf", "kr", "cf", "cr", "cf_rebound", "cr_rebound", "ktf", "ktr", "Ip", "Ir",
                  "mf", "mr")
"""What :func:`calibrate` may fit: springs, dampers (compression; rebound where asked), tyres
at the nominal pressure, pitch and roll inertias, unsprung masses."""
MEASURED = {"ms": "the overall scale is not observable: scaling every mass, inertia, spring, "
                  "damper and tyre by one factor leaves every acceleration unchanged, so the "
                  "sprung mass must be given (a weighbridge)",
            "l1": "the axle positions are measured with a tape, not fitted",
            "l2": "the axle positions are measured with a tape, not fitted",
            "wf": "the tracks are measured with a tape, not fitted",
            "wr": "the tracks are measured with a tape, not fitted"}
"""The Vehicle fields a calibration never changes, and why."""
AUTO_MAX_HALF_WIDTH = 0.3
"""``fit="auto"`` keeps a parameter whose 95 % interval at the start is within about ±30 %
(the standard error of its log factor ≤ 0.3/1.96)."""
START_SPEED_FACTORS = (0.6, 0.8, 1.0, 1.25, 1.6)
"""Each recording's crossings are aligned from the base speed times each of these."""
CORRELATED = 0.9
"""Fitted parameters correlated beyond ±0.9 are named: the drives fix their combination better
than each."""


@dataclass(frozen=True)
class CalibratedParameter:
    """One fitted car parameter: ``value`` in the Vehicle field's SI unit, its 95 %
    ``interval``, ``base`` the starting car's value, ``rel_std`` the standard error of
    ln(value) (≈ the relative standard error)."""

    name: str
    """The Vehicle field, e.g. ``"kf"``."""
    value: float
    """The fitted value, in the field's SI unit (N/m, N·s/m, kg, kg·m²)."""
    interval: tuple[float, float]
    """(low, high): the 95 % interval, ``value``·exp(∓1.96 ``rel_std``)."""
    base: float
    """The starting car's value."""
    rel_std: float
    """Standard error of ln(value), about the relative standard error."""


@dataclass
class Calibration:
    """The result of :func:`calibrate`.

    vehicle: the calibrated :class:`~fullcar.Vehicle`. parameters: name →
    :class:`CalibratedParameter` for each fitted one. correlation: (p, p) their correlation
    matrix, in the order of ``parameters``. undetermined: the parameters and combinations the
    drives cannot fix, in words (left at the base car's values). speeds: each crossing's
    fitted speed (km/h), in the order of the recordings and their crossings. misfit: the
    misfit test of the weighted residual against the recordings' quiet stretches (None
    without any). warnings: plain sentences. name: what estimates call this car. recordings:
    the recordings' names. crossings: how many crossings were fitted. t, measured, before,
    after: the first crossing's time (s, from the simulation's start), its high-passed
    recording, and the model's signal with the base car and with the calibrated one (m/s²).
    """

    vehicle: Vehicle
    parameters: dict[str, CalibratedParameter]
    correlation: np.ndarray
    undetermined: list[str]
    speeds: list[SpeedEstimate]
    misfit: MisfitTest | None
    warnings: list[str] = field(default_factory=list)
    name: str = ""
    recordings: list[str] = field(default_factory=list)
    crossings: int = 0
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    measured: np.ndarray = field(default_factory=lambda: np.zeros(0))
    before: np.ndarray = field(default_factory=lambda: np.zeros(0))
    after: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def table(self) -> list[dict[str, float | str]]:
        """One row per fitted parameter: name, base, value, low, high, change_pct."""
        return [{"name": p.name, "base": p.base, "value": p.value, "low": p.interval[0],
                 "high": p.interval[1], "change_pct": 100 * (p.value / p.base - 1)}
                for p in self.parameters.values()]


_CALIBRATED: weakref.WeakValueDictionary[int, Vehicle] = weakref.WeakValueDictionary()
_WORDS: dict[int, str] = {}


def name_car(vehicle: Vehicle, words: str, *, equal_too: bool = False) -> None:
    """Estimates made with ``vehicle`` (while it lives) name it with ``words``
    (:func:`calibrated_as`); ``equal_too``: so are the equal cars named before (a calibrated
    car kept in the library goes by the library's name: :meth:`fullcar.CarStore.get`)."""
    if equal_too:
        for key, car in list(_CALIBRATED.items()):
            if car == vehicle:
                _WORDS[key] = words
    _CALIBRATED[id(vehicle)] = vehicle
    _WORDS[id(vehicle)] = words


def calibrated_as(vehicle: Vehicle) -> str | None:
    """The words a calibration of this process left for ``vehicle`` (its name and drives), or
    None for a car no calibration made."""
    for key, car in list(_CALIBRATED.items()):
        if car == vehicle:
            return _WORDS.get(key)
    return None


def calibrate(recordings: Sequence[Recording], base_scenario: Scenario,
              fit: Sequence[str] | Literal["auto"] = "auto", *,
              scenarios: Sequence[Scenario] | None = None,
              events: Sequence[Sequence[Event] | Literal["all"] | None] | Literal["all"]
              | None = None, signal: str = "body_acc_FL",
              f_highpass: float = SEED_SENSOR_HIGHPASS_HZ, name: str | None = None
              ) -> Calibration:
    """Fit the car to drives made at known pressures.

    Args:
        recordings: the measured drives (each a :class:`~fullcar.Recording` of ``signal``,
            m/s²), each with one or more crossings of the base scenario's road feature.
        base_scenario: the starting car (its measured mass, axle positions and tracks are
            kept), the road, the speed to start from and the pressures (bar) the drives were
            made at.
        fit: "auto" (what the drives determine among :data:`CAR_PARAMETERS`; the rebound
            slopes only where the base car has two-slope dampers), or names from
            :data:`CAR_PARAMETERS`. A name from :data:`MEASURED` is refused with the reason.
        scenarios: one scenario per recording where the drives differ in pressure (or
            speed); its car is replaced by the one being fitted. Default: the base scenario.
        events: per recording, as ``estimate_pressures``' ``events`` (None: the one crossing
            cross-correlation finds; "all": every crossing found; a list of events); one
            value for all recordings.
        signal: the simulated output the recordings measured.
        f_highpass: high-pass (Hz) applied to both.
        name: what estimates made with the calibrated car call it (default from the
            recordings' names).

    Returns:
        :class:`Calibration`.

    Raises:
        FullCarInputError: an unknown or measured parameter named, no recording, or
            recordings the importer's crossings cannot align.
    """
    names = _chosen(fit, base_scenario.vehicle)
    recs = list(recordings)
    if not recs:
        raise InputError("calibrate: no recording given")
    per_rec = list(scenarios) if scenarios is not None else [base_scenario] * len(recs)
    if len(per_rec) != len(recs):
        raise InputError(f"calibrate: {len(recs)} recordings but {len(per_rec)} scenarios")
    per_events = events if isinstance(events, list | tuple) else [events] * len(recs)
    if len(per_events) != len(recs):
        raise InputError(f"calibrate: {len(recs)} recordings but {len(per_events)} event lists")
    groups = [_group(rec, sc.with_(vehicle=base_scenario.vehicle), ev, signal, f_highpass)
              for rec, sc, ev in zip(recs, per_rec, per_events)]
    problem = CarFitProblem(base_scenario.vehicle, names, groups, signal, f_highpass)
    warnings = [f"{g.name}: no quiet stretch to measure its noise on; its residuals are weighed "
                "by their own RMS and the misfit test leaves it out." for g in groups
                if g.quiet is None]
    undetermined: list[str] = []
    if fit == "auto":
        problem, undetermined = _determined(problem)
    result = problem.solve()
    return _report(problem, result, undetermined, warnings, name)


def _chosen(fit: Sequence[str] | Literal["auto"], vehicle: Vehicle) -> list[str]:
    if fit == "auto":
        two_slope = vehicle.cf_rebound is not None or vehicle.cr_rebound is not None
        return [n for n in CAR_PARAMETERS if two_slope or not n.endswith("_rebound")]
    names = list(dict.fromkeys(fit))
    measured = [n for n in names if n in MEASURED]
    if measured:
        raise InputError("calibrate: " + "; ".join(f"{n}: {MEASURED[n]}" for n in measured))
    unknown = [n for n in names if n not in CAR_PARAMETERS]
    if not names or unknown:
        raise InputError(f"calibrate: fit must be 'auto' or some of {', '.join(CAR_PARAMETERS)}"
                         f", got {', '.join(unknown) or 'nothing'}")
    return names


def _group(rec: Recording, scenario: Scenario, events, signal: str, f_highpass: float
           ) -> Group:
    """The recording's crossings aligned (the estimator's segments) and its noise floor (the
    crossings' own RMS where no stretch is quiet)."""
    # The drive's speed is rarely known: its crossings are aligned from several start speeds
    # (each searched ±30 %, with the axle delay's where the event search pairs the hits), the
    # best-explained kept. With one start, a 22 km/h drive assumed at 14 km/h was fitted at
    # the range's edge and took the car with it.
    best = None
    for factor in START_SPEED_FACTORS:
        start = scenario.with_(speed_kmh=scenario.speed_kmh * factor)
        candidate, quiet = _build(rec, start, ("FL",), ("speed",), events, signal, f_highpass,
                                  PRESSURE_BOUNDS_BAR)
        cost = float(np.mean(candidate.residual(candidate.x0()) ** 2))
        if best is None or cost < best[0]:
            best = (cost, candidate)
    assert best is not None
    problem = best[1]
    if quiet is not None:
        noise = float(np.sqrt(np.mean(quiet ** 2)))
    else:
        noise = float(np.sqrt(np.mean(np.concatenate([s.target for s in problem.segments])
                                      ** 2)))
    return Group(rec.name, scenario, problem.fs, problem.duration, problem.segments,
                 noise if noise > 0 else 1.0, quiet)


def _covariance(jac: np.ndarray, res: np.ndarray) -> np.ndarray:
    try:
        return spectral_covariance(jac, res)
    except np.linalg.LinAlgError:
        return np.full((jac.shape[1], jac.shape[1]), np.inf)


def _determined(problem: CarFitProblem) -> tuple[CarFitProblem, list[str]]:
    """``fit="auto"``: drop, one at a time, the car parameter worst determined at the start
    (the information JᵀJ of the weighted residuals, unit noise variance) until every kept one
    is within :data:`AUTO_MAX_HALF_WIDTH`; the dropped ones and the combination the full set
    left undetermined, in words."""
    x0 = np.clip(problem.x0(), *problem.limits()[:2])
    jac = problem.jacobian(x0)
    info = jac.T @ jac
    keep = list(range(problem.n_car))
    seg = list(range(problem.n_car, x0.size))
    words, dropped = _null_combination(problem.names, info[:problem.n_car, :problem.n_car]), []
    limit = AUTO_MAX_HALF_WIDTH / Z95
    while keep:
        idx = keep + seg
        try:
            cov = np.linalg.inv(info[np.ix_(idx, idx)])
            std = np.sqrt(np.clip(np.diag(cov)[:len(keep)], 0, None))
        except np.linalg.LinAlgError:
            std = np.full(len(keep), np.inf)
        worst = int(np.argmax(std))
        if std[worst] <= limit:
            break
        name = problem.names[keep[worst]]
        reach = (f"±{100 * Z95 * std[worst]:.0f} % at 95 % with the others fitted"
                 if Z95 * std[worst] < 10 else "the drives do not excite it")
        words.append(f"{name} ({LABELS.get(name, name)}): these drives do not determine it "
                     f"({reach}); left at the base car's {base_value(problem.base, name):g}.")
        dropped.append(name)
        keep.pop(worst)
    return problem.without(dropped), words


def _null_combination(names: list[str], info: np.ndarray) -> list[str]:
    """The combination of log factors (comparable, dimensionless) the information leaves least
    determined, in words, where its 95 % half-width exceeds :data:`AUTO_MAX_HALF_WIDTH`."""
    if len(names) < 2:
        return []
    w, v = np.linalg.eigh(info)
    if w[0] > 0 and Z95 / np.sqrt(w[0]) <= AUTO_MAX_HALF_WIDTH:
        return []
    vec = v[:, 0]
    big = [int(j) for j in np.argsort(-np.abs(vec)) if abs(vec[j]) >= 0.3][:4]
    if len(big) < 2:
        return []
    terms = " ".join(f"{vec[j]:+.2f}·ln {names[j]}" for j in big)
    return [f"The drives fix {', '.join(names[j] for j in big)} only in combination: "
            f"{terms} is the least determined direction."]


def _report(problem: CarFitProblem, result, undetermined: list[str], warnings: list[str],
            name: str | None) -> Calibration:
    """The calibrated car, its parameters' intervals and correlations, the crossings' speeds,
    the misfit test and the warnings of a solved problem."""
    x, res = result.x, result.fun
    cov = _covariance(result.jac, res)
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    lo, hi, _ = problem.limits()
    params: dict[str, CalibratedParameter] = {}
    for j, n in enumerate(problem.names):
        b = base_value(problem.base, n)
        half = Z95 * std[j]
        params[n] = CalibratedParameter(n, b * float(np.exp(x[j])),
                                        (b * float(np.exp(x[j] - half)),
                                         b * float(np.exp(x[j] + half))), b, float(std[j]))
        if min(x[j] - lo[j], hi[j] - x[j]) < 1e-3:
            warnings.append(f"{n}: the fit ended at {FACTOR_LIMIT_WORDS} the base car's value; "
                            "the car may be further off, or the model does not fit.")
    k = problem.n_car
    car_std = std[:k]
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov[:k, :k] / np.outer(car_std, car_std)
    for a in range(k):
        for b_ in range(a + 1, k):
            if np.isfinite(corr[a, b_]) and abs(corr[a, b_]) > CORRELATED:
                undetermined.append(f"{problem.names[a]} and {problem.names[b_]} are "
                                    f"{corr[a, b_]:+.2f} correlated: the drives fix their "
                                    "combination better than each.")
    speeds = []
    for i in range(len(problem.segments)):
        at = k + 2 * i + 1
        speeds.append(SpeedEstimate(float(x[at]), (float(x[at] - Z95 * std[at]),
                                                   float(x[at] + Z95 * std[at])),
                                    float(std[at])))
    test = _misfit(problem, res, x.size)
    if test is not None and test.rejects:
        warnings.append(test.words("The calibrated model"))
    vehicle = problem.vehicle(x)
    recordings = [g.name for g in problem.groups]
    label = name or (f"the car calibrated on {', '.join(recordings)} "
                     f"({len(problem.segments)} crossing{'s' * (len(problem.segments) > 1)})")
    name_car(vehicle, label)
    first, fs = problem.segments[0][1], problem.groups[problem.segments[0][0]].fs
    x_start = np.clip(problem.x0(), lo, hi)
    return Calibration(vehicle, params, corr, undetermined, speeds, test, warnings, label,
                       recordings, len(problem.segments),
                       t=np.arange(first.k0, first.k1) / fs, measured=first.target,
                       before=problem.fitted(x_start), after=problem.fitted(x))


FACTOR_LIMIT_WORDS = "a third or three times"


def _misfit(problem: CarFitProblem, res: np.ndarray, n_params: int) -> MisfitTest | None:
    """The misfit test of the weighted residuals of the recordings that have quiet stretches
    against their weighted quiet samples (unit variance for a right model)."""
    parts, quiet, at = [], [], 0
    for g, seg in problem.segments:
        n = seg.k1 - seg.k0
        group = problem.groups[g]
        if group.quiet is not None:
            parts.append(res[at:at + n])
        at += n
    for group in problem.groups:
        if group.quiet is not None:
            quiet.append(group.quiet / group.noise)
    if not parts:
        return None
    r = np.concatenate(parts)
    if r.size < n_params + 10:
        return None
    # (the rates may differ between recordings; the first's sets the lags' reach)
    return misfit_test(r, np.concatenate(quiet), problem.groups[0].fs, n_params)

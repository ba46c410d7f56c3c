"""Scenario → simulate() → Response: named signals with a leading scenario axis."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TypeVar

import numpy as np

from .compiling import first_use_notice
from .errors import InputError
from .model.equations import SIGNAL_UNITS, SIGNALS, state_space_full
from .model.road import Bump, RoadFeature
from .model.tyre import P_MAX_BAR, ContactPatch, MagicFormula, TyreLaw, check_pressures
from .model.vehicle import CORNERS, Vehicle
from .solver.batch import simulate_chunk
from .solver.contact import CONTACT_MODELS, ContactModel
from .solver.pieces import CACHED_RUNS
from .solver.systems import CarSystems, car_systems

DEFAULT_SPEED_KMH = 15.0
"""The seed gives no speed over its bump; 15 km/h is a usual speed-bump crossing speed and lies
inside the 10–20 km/h range docs/model.md discusses. A setting everywhere."""

DEFAULT_PRE_ROLL_S = 0.5
"""Time (s) before the front wheels reach the road feature: the car starts at rest at static
equilibrium, so half a second of level road shows the baseline."""

SETTLE_TOLERANCE = 1e-3
"""Default duration: simulate until the slowest mode has decayed to this fraction (−60 dB)
after the rear wheels leave the feature, at most :data:`MAX_SETTLE_S`."""
MAX_SETTLE_S = 10.0

MAX_SAMPLES_PER_SCENARIO = 20_000_000
"""Guard against absurd duration × rate (a typing error, not a simulation): 20 M samples."""

MAX_OUTPUT_BYTES = 4 * 2**30
"""Largest result simulate() builds (4 GiB); bigger studies go through fullcar.sweep."""

_DEFAULT_WORKERS = max(1, min(4, os.cpu_count() or 1))
_CHUNK_ELEMENTS = 2_500_000  # complex modal samples per chunk (~40 MB per working array)
_SYSTEM_BLOCK = 256
"""Scenarios whose systems a run of chunks one after another builds at once (~20 kB each):
a sweep's chunk of 250 in one batched call instead of one per sub-chunk of 31."""
R = TypeVar("R")


def _kmh(v: float) -> float:
    return v / 3.6


@dataclass(frozen=True)
class Scenario:
    """One drive over a road feature.

    Attributes:
        vehicle: the car (default Table 1).
        pressures: gauge tyre pressures (bar) for FL, FR, RL, RR.
        speed_kmh: constant forward speed (km/h), 0 < v ≤ 250.
        road: the road feature (default the seed's bump, :class:`Bump`).
        t_start: time (s) at which the front wheels reach the feature's start
            (default :data:`DEFAULT_PRE_ROLL_S`).
        tyre_law: pressure → stiffness law (default :class:`MagicFormula`).
        contact_patch: :class:`ContactPatch` to smooth the road over the contact length, or None
            (point contact, the default, as in the seed).
        contact: ``"unilateral"`` (default): a tyre only pushes, the wheel leaves the road
            where its load would go below zero and lands where the road catches up
            (docs/model.md, "Tyre contact"); ``"linear"``: the seed's tyre, which may pull.
        name: a label for tables and plots.
    """

    vehicle: Vehicle = field(default_factory=Vehicle)
    pressures: tuple[float, float, float, float] = (2.3, 2.3, 2.3, 2.3)
    speed_kmh: float = DEFAULT_SPEED_KMH
    road: RoadFeature = field(default_factory=Bump)
    t_start: float = DEFAULT_PRE_ROLL_S
    tyre_law: TyreLaw = field(default_factory=MagicFormula)
    contact_patch: ContactPatch | None = None
    contact: ContactModel = "unilateral"
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, Vehicle):
            raise InputError(f"Scenario.vehicle must be a Vehicle, got {type(self.vehicle)}")
        try:
            p = tuple(float(x) for x in self.pressures)
        except (TypeError, ValueError):
            p = ()
        if len(p) != 4:
            raise InputError("Scenario.pressures must be four pressures in bar (FL, FR, RL, RR), "
                             f"got {self.pressures!r}")
        for corner, value in zip(CORNERS, p):
            if not (math.isfinite(value) and 0 < value <= P_MAX_BAR):
                check_pressures(value, field=f"Scenario.pressures[{corner}]")  # raises
        object.__setattr__(self, "pressures", p)
        v = self.speed_kmh
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                or not math.isfinite(v) or not 0 < v <= 250:
            raise InputError(f"Scenario.speed_kmh must be > 0 and ≤ 250 km/h, got {v!r}")
        if self.contact not in CONTACT_MODELS:
            raise InputError(f"Scenario.contact must be one of {', '.join(CONTACT_MODELS)}, "
                             f"got {self.contact!r}")
        if not math.isfinite(self.t_start) or not 0 <= self.t_start <= 600:
            raise InputError(f"Scenario.t_start must be between 0 and 600 s, got {self.t_start!r}")
        # (duck-typed: isinstance on a runtime Protocol costs more than the rest together)
        if not (hasattr(self.road, "elevation") and hasattr(self.road, "support")):
            raise InputError(f"Scenario.road must be a road feature, got {type(self.road)}")
        # Computing the stiffness validates the law's range; cached for tyre_stiffness.
        car = self.vehicle
        self.__dict__["tyre_stiffness"] = self.tyre_law.stiffness(
            np.array(p), car.nominal_tyre_stiffness, car.p_nom_bar)

    @property
    def speed(self) -> float:
        """Forward speed in m/s."""
        return _kmh(self.speed_kmh)

    @cached_property
    def tyre_stiffness(self) -> np.ndarray:
        """[FL, FR, RL, RR] tyre vertical stiffness (N/m) at this scenario's pressures."""
        v = self.vehicle
        return self.tyre_law.stiffness(np.asarray(self.pressures), v.nominal_tyre_stiffness,
                                       v.p_nom_bar)

    def contact_length(self) -> np.ndarray | None:
        """Static contact length 2a (m) per wheel, or None without contact-patch smoothing."""
        if self.contact_patch is None:
            return None
        return self.contact_patch.contact_length(self.vehicle.static_wheel_loads(),
                                                 self.tyre_stiffness)

    def with_(self, **changes) -> Scenario:
        """A copy with some fields changed (validated again), by :func:`dataclasses.replace`.

        Args:
            changes: field name → new value, for any of the fields above (``vehicle``,
                ``pressures`` in bar, ``speed_kmh`` in km/h, ``road``, ``t_start`` in s, …);
                the others keep this scenario's values. An unknown name is refused with a
                TypeError; an invalid value with :class:`~fullcar.FullCarInputError`.

        Example:
            >>> Scenario().with_(speed_kmh=30.0).speed_kmh
            30.0
        """
        return replace(self, **changes)

    def default_duration(self) -> float:
        """Pre-roll + both axles over the feature + settling of the slowest mode (s)."""
        return float(default_durations([self])[0])


def sample_count(duration: float, fs: float) -> int:
    """Samples of a run of ``duration`` s at ``fs`` Hz, both ends included."""
    return round(duration * fs) + 1


def default_durations(scenarios: Sequence[Scenario], chunk: int = 2048) -> np.ndarray:
    """:meth:`Scenario.default_duration` for many scenarios at once, (N,) s.

    The settling time is ln(1/tol)/σ with σ = min −Re λ over the eigenvalues of A (the slowest
    decay rate; ζω for an underdamped mode), capped at :data:`MAX_SETTLE_S`. The eigenvalues
    come from one batched call per chunk, not a named-mode analysis per scenario.
    """
    out = np.empty(len(scenarios))
    for start in range(0, len(scenarios), chunk):
        part = scenarios[start:start + chunk]
        a, _, _ = state_space_full([s.vehicle for s in part],
                                   np.stack([s.tyre_stiffness for s in part]))
        sigma = np.min(-np.linalg.eigvals(a).real, axis=1)
        settle = np.where(sigma > 0, np.log(1 / SETTLE_TOLERANCE) / np.maximum(sigma, 1e-300),
                          MAX_SETTLE_S)
        cross = np.array([s.t_start + (s.vehicle.wheelbase + max(s.road.support[1], 0.0))
                          / s.speed for s in part])
        out[start:start + len(part)] = cross + np.minimum(settle, MAX_SETTLE_S)
    return out


@dataclass
class Response:
    """Simulated signals of N scenarios on a common time base.

    Attributes:
        t: (T,) time in s from 0. fs: sampling rate (Hz).
        scenarios: the N scenarios, in order.
        signals: name → (N, T) array (units in :data:`fullcar.model.equations.SIGNAL_UNITS`).
        min_tyre_load: (N, 4) lowest total tyre load (static + dynamic) in N over the run:
            0 where a wheel left the road (unilateral), negative where the seed's linear tyre
            pulled it down (linear).
        lift_off: (N, 4) True where the wheel left the road (unilateral contact), or where
            the linear tyre would have pulled on it (linear contact).
        airborne_s: (N, 4) time (s) each wheel spent off the road (unilateral), or with a
            tensile linear tyre load (linear; counted in whole samples).
        lift_offs: (N, 4) how many times each wheel left the road (or went tensile).
        stop_hits: (N, 4) how many times each corner's bump or rebound stop engaged.
    """

    t: np.ndarray
    fs: float
    scenarios: tuple[Scenario, ...]
    signals: dict[str, np.ndarray]
    min_tyre_load: np.ndarray
    lift_off: np.ndarray
    airborne_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    lift_offs: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), dtype=int))
    stop_hits: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), dtype=int))

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"{name!r} was not computed; available: "
                           f"{', '.join(self.signals)}") from None

    @property
    def names(self) -> list[str]:
        return list(self.signals)

    @property
    def lifted(self) -> np.ndarray:
        """(N,) True where any wheel lifted off."""
        return np.asarray(self.lift_off.any(axis=1))

    def warnings(self) -> list[str]:
        """Plain sentences of fact about the run: wheels off the road, stops reached."""
        out = []
        for s, sc in enumerate(self.scenarios):
            label = sc.name or f"scenario {s}"
            wheels = [c for c, lifted in zip(CORNERS, self.lift_off[s]) if lifted]
            if wheels and sc.contact == "unilateral":
                parts = [f"{c} airborne for {1000 * self.airborne_s[s, j]:.0f} ms"
                         + (f" ({self.lift_offs[s, j]} lift-offs)"
                            if self.lift_offs[s, j] > 1 else "")
                         for j, c in enumerate(CORNERS) if self.lift_off[s, j]]
                out.append(f"{label}: {', '.join(parts)}.")
            elif wheels:
                parts = [f"{c} for {1000 * self.airborne_s[s, j]:.0f} ms "
                         f"(down to {self.min_tyre_load[s, j] / 1000:.2f} kN)"
                         for j, c in enumerate(CORNERS) if self.lift_off[s, j]]
                out.append(f"{label}: the linear tyre pulls the wheel down (a real tyre would "
                           f"leave the road): {', '.join(parts)}.")
            hits = [f"{c} ×{self.stop_hits[s, j]}" for j, c in enumerate(CORNERS)
                    if self.stop_hits[s, j]]
            if hits:
                out.append(f"{label}: suspension stop reached at {', '.join(hits)}.")
        return out

    @staticmethod
    def unit(name: str) -> str:
        return SIGNAL_UNITS[name]


def _as_list(scenarios: Scenario | Iterable[Scenario]) -> list[Scenario]:
    if isinstance(scenarios, Scenario):
        return [scenarios]
    out = list(scenarios)
    if not out:
        raise InputError("simulate: no scenarios given")
    for i, s in enumerate(out):
        if not isinstance(s, Scenario):
            raise InputError(f"simulate: item {i} is a {type(s).__name__}, not a Scenario")
    return out


def _check_run(items: list[Scenario], fs: float, duration: float | None,
               outputs: Sequence[str] | None) -> tuple[int, list[str]]:
    """Validate a run before any work: (samples per scenario, output names), or ValueError
    naming the argument and its limit."""
    if isinstance(fs, bool) or not isinstance(fs, (int, float, np.floating, np.integer)) \
            or not math.isfinite(fs) or not 1.0 <= fs <= 1e6:
        raise InputError(f"simulate: fs must be between 1 Hz and 1 MHz, got {fs!r}")
    if duration is None:
        duration = float(np.max(default_durations(items)))
    elif not isinstance(duration, (int, float, np.floating, np.integer)) \
            or not math.isfinite(duration) or duration <= 0:
        raise InputError(f"simulate: duration must be > 0 s, got {duration!r}")
    n_t = sample_count(duration, fs)
    if n_t > MAX_SAMPLES_PER_SCENARIO:
        raise InputError(f"simulate: duration × fs = {n_t:,} samples per scenario exceeds the "
                         f"limit of {MAX_SAMPLES_PER_SCENARIO:,}; shorten the run or lower fs")
    names = list(SIGNALS if outputs is None else outputs)
    if not names:
        raise InputError("simulate: outputs is empty; name at least one signal")
    unknown = [s for s in names if s not in SIGNALS]
    if unknown:
        raise InputError(f"simulate: unknown output signal(s) {', '.join(unknown)}; "
                         f"expected names from {', '.join(SIGNALS)}")
    n = len(items)
    out_bytes = 8 * n * n_t * len(names)
    if out_bytes > MAX_OUTPUT_BYTES:
        raise InputError(f"simulate: {n:,} scenarios × {n_t:,} samples × {len(names)} signals "
                         f"would need {out_bytes / 2**30:.1f} GiB, over the limit of "
                         f"{MAX_OUTPUT_BYTES / 2**30:.0f} GiB; ask for fewer outputs "
                         "(outputs=[...]), a shorter run, or use fullcar.sweep, which keeps "
                         "only the metrics")
    return n_t, names


def simulate(scenarios: Scenario | Sequence[Scenario], *, fs: float = 1000.0,
             duration: float | None = None, outputs: Sequence[str] | None = None,
             chunk_size: int | None = None, workers: int | None = None) -> Response:
    """Simulate N scenarios at once on a common time grid.

    Args:
        scenarios: one :class:`Scenario` or a sequence; they may differ in vehicle, pressures,
            speed and road.
        fs: sampling rate (Hz) of the road input and of the outputs (first-order hold).
        duration: length (s); default the longest :meth:`Scenario.default_duration`.
        outputs: names from :data:`fullcar.model.equations.SIGNALS` to compute (default all).
        chunk_size: scenarios per chunk (default: sized to keep working memory bounded,
            ~40 MB per working array per chunk).
        workers: threads working on chunks at once (default: the machine's cores, at most 4).

    Returns:
        :class:`Response` with ``.t`` (T,) and ``response[name]`` (N, T).

    The solution is exact for the linear model with the road linear between samples
    (see :mod:`fullcar.solver.linear`). Lift-off is checked on all four tyre forces whatever
    ``outputs`` asks for.

    Example:
        >>> import fullcar
        >>> r = fullcar.simulate(fullcar.Scenario(pressures=(1.5, 2.3, 2.3, 2.3)),
        ...                      outputs=["body_acc_FL"])
        >>> r["body_acc_FL"].shape[0]
        1
    """
    items = _as_list(scenarios)
    n_t, names = _check_run(items, fs, duration, outputs)
    n = len(items)
    t = np.arange(n_t) / fs
    signals = {name: np.empty((n, n_t)) for name in names}

    def keep(y: np.ndarray, rows: slice) -> None:
        for j, name in enumerate(names):
            signals[name][rows] = y[:, j]

    stats = _run_chunks(items, t, fs, names, keep, chunk_size, workers)
    return Response(t=t, fs=float(fs), scenarios=tuple(items), signals=signals,
                    lift_off=stats["lift_offs"] > 0, **stats)


def simulate_reduced(scenarios: Sequence[Scenario], reduce: Callable[[np.ndarray], R], *,
                     fs: float, duration: float, outputs: Sequence[str],
                     chunk_size: int | None = None, road_memo: dict | None = None
                     ) -> tuple[list[R], dict[str, np.ndarray]]:
    """:func:`simulate`'s work on this thread, each chunk's outputs handed to ``reduce`` as
    they are made (while in cache) instead of kept: nothing of size N × T is built.

    Args:
        scenarios: the N scenarios.
        reduce: called once per chunk, in order, with the chunk's outputs (n, P, T) (P =
            ``len(outputs)``, units of :data:`fullcar.model.equations.SIGNAL_UNITS`); its
            results are returned in that order.
        fs: sampling rate (Hz). duration: s. outputs: signal names. chunk_size: as
            :func:`simulate`'s.
        road_memo: a dict the caller keeps over several calls (one sweep's chunks): the
            road inputs of one call's last chunk, reused by the next call's where they are
            the same (:func:`fullcar.solver.road_inputs.road_inputs_and_span`); None: one
            per call.

    Returns:
        (reduce's results, one per chunk; the contact statistics of :class:`Response`:
        ``min_tyre_load`` (N, 4) N, ``airborne_s`` (N, 4) s, ``lift_offs``, ``stop_hits``
        (N, 4)).
    """
    items = _as_list(scenarios)
    n_t, names = _check_run(items, fs, duration, outputs)
    parts: list[R] = []
    stats = _run_chunks(items, np.arange(n_t) / fs, fs, names,
                        lambda y, rows: parts.append(reduce(y)), chunk_size, workers=1,
                        road_memo=road_memo)
    return parts, stats


def default_chunk_size(n_t: int) -> int:
    """Scenarios per chunk of a run of n_t samples when the caller names none: as many as
    keep a working array of complex modal samples near ``_CHUNK_ELEMENTS`` (~40 MB;
    31 scenarios of 10 s at 1 kHz), at least one."""
    return max(1, _CHUNK_ELEMENTS // (8 * n_t))


def _run_chunks(items: list[Scenario], t: np.ndarray, fs: float, names: list[str],
                take: Callable[[np.ndarray, slice], None], chunk_size: int | None,
                workers: int | None, road_memo: dict | None = None) -> dict[str, np.ndarray]:
    """Simulate ``items`` chunk by chunk on ``workers`` threads, handing each chunk's outputs
    (n, P, T) and its rows to ``take``; returns the contact statistics, each (N, 4).
    ``road_memo``: as :func:`simulate_reduced`'s."""
    with first_use_notice():   # a fresh install's first run compiles: said on stderr
        return _run_chunks_compiled(items, t, fs, names, take, chunk_size, workers,
                                    road_memo)


def _run_chunks_compiled(items: list[Scenario], t: np.ndarray, fs: float, names: list[str],
                         take: Callable[[np.ndarray, slice], None], chunk_size: int | None,
                         workers: int | None, road_memo: dict | None = None
                         ) -> dict[str, np.ndarray]:
    n, n_t = len(items), t.size
    stats = {key: np.zeros((n, 4), dtype=int if key in ("lift_offs", "stop_hits") else float)
             for key in ("min_tyre_load", "airborne_s", "lift_offs", "stop_hits")}
    if chunk_size is None:
        chunk_size = default_chunk_size(n_t)
    # A small run's contact states are kept for the next (the dashboard re-runs its cases);
    # a large one's would only push those out of the cache.
    keep_pieces = n <= CACHED_RUNS
    # The road inputs of the chunk before, handed to the next where they are the same (a
    # pressure sweep's): read only, shared by the threads (road_inputs_and_span).
    last_road: dict = {} if road_memo is None else road_memo
    starts = range(0, n, chunk_size)
    if workers is None:
        workers = min(_DEFAULT_WORKERS, len(starts))
    threaded = workers > 1 and len(starts) > 1
    # Chunks run one after another (a sweep's, each on its own thread): their systems are
    # built for blocks of several chunks at once, in fewer, larger batched calls (the Python
    # around each call holds the GIL the other thread's chunk waits for).
    block = chunk_size * max(1, _SYSTEM_BLOCK // chunk_size) if not threaded and \
        not keep_pieces else 0
    built: dict[int, CarSystems] = {}

    def systems_of(start: int) -> CarSystems | None:
        if not block:
            return None
        first = start - start % block
        if first not in built:
            built.clear()
            part = items[first:first + block]
            built[first] = car_systems([s.vehicle for s in part],
                                       np.stack([s.tyre_stiffness for s in part]), names,
                                       [s.name for s in part])
        stop = min(start + chunk_size, n)
        return built[first].rows(slice(start - first, stop - first))

    def run(start: int) -> None:
        chunk = items[start:start + chunk_size]
        y, chunk_stats = simulate_chunk(chunk, t, fs, names, keep_pieces, last_road,
                                         systems_of(start))
        finite = np.isfinite(y).all(axis=(1, 2))
        if not finite.all():
            bad = start + int(np.flatnonzero(~finite)[0])
            raise InputError(f"simulate: scenario {bad} ({items[bad].name or 'unnamed'}) gave "
                             "non-finite values: its parameters are outside what the model "
                             "can integrate (check masses, stiffnesses and fs)")
        sl = slice(start, start + len(chunk))
        take(y, sl)
        for key, value in chunk_stats.items():
            stats[key][sl] = value

    if threaded:
        # numpy releases the GIL in its loops, so chunks on threads share the cores; each
        # chunk writes its own rows of the outputs.
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(run, starts))
    else:
        for start in starts:
            run(start)
    return stats


def warm_up() -> float:
    """Compile the solver's kernels, or load them from numba's cache, before a user waits on
    them: a 3 s run of the seed's bump at 200 Hz, whose wheels leave the road, so every kernel
    runs once. Returns the seconds it took (about 25 s the first time after an install, then
    ~0.3 s: numba keeps the machine code beside the sources, or in ``NUMBA_CACHE_DIR``).
    ``panel serve app/`` calls it at start (``app/server_lifecycle.py``)."""
    start = time.perf_counter()
    simulate(Scenario(), fs=200.0, duration=3.0, outputs=["body_acc_FL"])
    return time.perf_counter() - start

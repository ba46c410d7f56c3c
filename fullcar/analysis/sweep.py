"""Pressure sweeps at scale: grids (or random samples) of scenarios, reduced chunk by chunk.

``sweep`` builds one scenario per grid point from a base scenario, simulates them in chunks
(each a batch on the leading axis; only the requested signal is kept) and reduces every chunk
to a row of metrics, so memory stays bounded however large the grid. With a
``dask.distributed.Client`` the same chunks run on the cluster and the rows come back in order:
the results equal the local run.
"""

from __future__ import annotations

import ctypes
import itertools
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..model.road import Bump
from ..model.tyre import P_MAX_BAR
from ..model.vehicle import CORNERS, Vehicle
from ..simulation import (
    DEFAULT_SPEED_KMH,
    Scenario,
    default_chunk_size,
    sample_count,
    simulate_reduced,
    warm_up,
)
from .metrics import DEFAULT_LOW_BAND_HZ

# (METRIC_ROWS and metric_fft_length are also this module's names: the bench and tests')
from .sweep_metrics import METRIC_ROWS as METRIC_ROWS
from .sweep_metrics import _metrics
from .sweep_metrics import metric_fft_length as metric_fft_length

GRID_NAMES = ("pressure_FL", "pressure_FR", "pressure_RL", "pressure_RR", "speed_kmh",
              "bump_height", "bump_length")
"""What a grid may vary."""
DEFAULT_CHUNK = 250
_CORES = max(1, min(8, os.cpu_count() or 1))   # chunks at once, locally: one per core
MAX_SCENARIOS = 2_000_000


def _apply(base: Scenario, point: Mapping[str, float]) -> Scenario:
    pressures = list(base.pressures)
    changes: dict[str, Any] = {}
    road = base.road
    for name, value in point.items():
        if name.startswith("pressure_"):
            pressures[CORNERS.index(name.split("_", 1)[1])] = float(value)
        elif name == "speed_kmh":
            changes["speed_kmh"] = float(value)
        elif name in ("bump_height", "bump_length"):
            if not isinstance(road, Bump):
                raise InputError(f"sweep: {name} needs a Bump road, the base has "
                                 f"{type(road).__name__}")
            field: dict[str, Any] = {name.split("_", 1)[1]: float(value)}
            road = replace(road, **field)
    fl, fr, rl, rr = pressures
    return replace(base, pressures=(fl, fr, rl, rr), road=road, **changes)


def _scenarios(base: Scenario, points: list[dict[str, float]]) -> list[Scenario]:
    """The scenarios of ``points`` made from ``base``, equal to ``[_apply(base, p) for p in
    points]``, validated together: the chunk's pressures (N, 4) bar and speeds (N,) km/h are
    range-checked as arrays and the tyre law gives the (N, 4) stiffnesses (N/m) in one call
    (elementwise: the same values as one scenario's), so each scenario is then made without
    its own validation. Why: :meth:`Scenario.__post_init__` costs ~0.1 ms of Python holding
    the GIL, a second of 10,000 scenarios during which the other core's chunk waits.

    A point that changes the road (bump height or length), or any value the checks refuse,
    takes the one-by-one path, which raises the scenario's own error."""
    if not points or any(k.startswith("bump_") for k in points[0]):
        return [_apply(base, p) for p in points]
    n = len(points)
    pressures = np.tile(np.asarray(base.pressures, dtype=float), (n, 1))
    speeds = None
    for name in points[0]:
        column = np.fromiter((p[name] for p in points), dtype=float, count=n)
        if name == "speed_kmh":
            speeds = column
        else:
            pressures[:, CORNERS.index(name.split("_", 1)[1])] = column
    ok = bool(np.all(np.isfinite(pressures) & (pressures > 0) & (pressures <= P_MAX_BAR))
              and (speeds is None or np.all(np.isfinite(speeds) & (speeds > 0)
                                            & (speeds <= 250))))
    if ok:
        car = base.vehicle
        try:
            kt = base.tyre_law.stiffness(pressures, car.nominal_tyre_stiffness, car.p_nom_bar)
        except InputError:
            ok = False
    if not ok:
        return [_apply(base, p) for p in points]   # raises the scenario's own error
    template = dict(base.__dict__)
    out = []
    for i, p_row in enumerate(pressures.tolist()):
        s = object.__new__(Scenario)   # frozen: its fields go straight into its __dict__
        s.__dict__.update(template, pressures=tuple(p_row), tyre_stiffness=kt[i])
        if speeds is not None:
            s.__dict__["speed_kmh"] = float(speeds[i])
        out.append(s)
    return out


def grid_points(grid: Mapping[str, Sequence[float] | np.ndarray], *, samples: int | None = None,
                seed: int = 0) -> list[dict[str, float]]:
    """The full grid (a Cartesian product, last name fastest), or ``samples`` points drawn
    uniformly within each name's [min, max] (reproducible from ``seed``)."""
    unknown = [k for k in grid if k not in GRID_NAMES]
    if unknown:
        raise InputError(f"sweep: unknown grid name(s) {', '.join(unknown)}; expected some of "
                         f"{', '.join(GRID_NAMES)}")
    if not grid:
        raise InputError("sweep: the grid is empty; give at least one name and its values")
    values = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in grid.items()}
    for k, v in values.items():
        if v.size == 0 or not np.all(np.isfinite(v)):
            raise InputError(f"sweep: {k} needs finite values, got {grid[k]!r}")
    if samples is not None:
        if samples < 1 or samples > MAX_SCENARIOS:
            raise InputError(f"sweep: samples must be 1 … {MAX_SCENARIOS:,}, got {samples}")
        rng = np.random.default_rng(seed)
        draws = {k: rng.uniform(v.min(), v.max(), samples) for k, v in values.items()}
        return [{k: float(draws[k][i]) for k in values} for i in range(samples)]
    total = math.prod(v.size for v in values.values())
    if total > MAX_SCENARIOS:
        raise InputError(f"sweep: the grid has {total:,} points, more than "
                         f"{MAX_SCENARIOS:,}; sample it (samples=) or coarsen it")
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*values.values())]


def sub_chunk_size(n: int, n_t: int) -> int:
    """Scenarios per sub-chunk for a chunk of n scenarios of n_t samples: ⌈n / k⌉ with
    k = round(n / m) (at least 1), m simulate's default sub-chunk
    (:func:`fullcar.simulation.default_chunk_size`, 31 at 10 s and 1 kHz): at most k
    sub-chunks, never more than simulate's ⌈n / m⌉, each at most m / (2k) + 1 over m.

    Why: simulate's own split of a chunk of 250 is 8 of 31 and one of 2, and a sub-chunk
    costs fixed Python and small calls whatever its size, most of it holding the GIL the
    other core's chunk waits for: measured, the 2's took 3.2-3.7 ms to simulate and ~1 ms
    for metrics, ~2 ms over its scenarios' own work, and their systems (built for blocks of
    8 sub-chunks, fullcar.simulation) a second build, 0.54 ms: ~0.01 ms per scenario in
    all. 7 of 32 and one of 26 need neither."""
    m = default_chunk_size(n_t)
    k = max(1, round(n / m))
    return -(-n // k)


def _run_chunk(scenarios: list[Scenario], signal: str, fs: float, duration: float,
               low_band_hz: float, road_memo: dict | None = None) -> dict[str, np.ndarray]:
    """The metrics of a chunk's scenarios, on this thread: each sub-chunk's records reduced
    as the solver makes them (:func:`fullcar.simulation.simulate_reduced`), in cache, never
    gathered into an (N, T) array, in :func:`sub_chunk_size`'s sub-chunks. ``road_memo``:
    the sweep's memo of road inputs, kept over its chunks (simulate_reduced's)."""
    size = sub_chunk_size(len(scenarios), sample_count(duration, fs))
    parts, stats = simulate_reduced(scenarios, lambda y: _metrics(y[:, 0], fs, low_band_hz),
                                    fs=fs, duration=duration, outputs=[signal],
                                    chunk_size=size, road_memo=road_memo)
    out = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    out["lift_off"] = np.asarray((stats["lift_offs"] > 0).any(axis=1))
    for j, corner in enumerate(CORNERS):
        out[f"airborne_s_{corner}"] = stats["airborne_s"][:, j]
    return out


def _run_points(points: list[dict[str, float]], base: Scenario, signal: str, fs: float,
                duration: float, low_band_hz: float, prepare: bool = False,
                road_memo: dict | None = None) -> dict[str, np.ndarray]:
    """:func:`_run_chunk` of the scenarios of ``points`` made from ``base`` here (on the
    chunk's thread, or on the Dask worker: grid points travel, not scenarios); ``prepare``:
    ready this process first if it is not (:func:`_prepare_worker`: a worker that joined
    after the sweep started); ``road_memo``: as :func:`_run_chunk`'s."""
    if prepare:
        _prepare_worker(fs, sample_count(duration, fs), low_band_hz)
    return _run_chunk(_scenarios(base, points), signal, fs, duration, low_band_hz, road_memo)


_WARM: set[tuple[float, int, float]] = set()
WORKER_MMAP_THRESHOLD = 64 * 2**20
"""Allocations a Dask worker serves from its heap, not from fresh pages (bytes): above a
chunk's working arrays (~12 MB for 31 scenarios × 5 rows × 10 s at 1 kHz)."""
WORKER_TRIM_THRESHOLD = 256 * 2**20
"""Free heap a Dask worker keeps for the next chunk instead of returning it (bytes)."""


def _keep_heap() -> bool:
    """Let this process's glibc malloc reuse freed memory for the next chunk. Dask's nanny
    starts workers with MALLOC_TRIM_THRESHOLD_=65536, which also fixes glibc's mmap threshold
    at 128 kB: every array of a chunk is then fresh pages, faulted in and zeroed on each use
    and returned at each free. Measured on a one-thread worker, 250 scenarios: 0.99–1.06 s of
    CPU against 0.39–0.40 s with these thresholds (0.32–0.37 s in the client's process).
    Only where that variable is set (elsewhere glibc's thresholds adapt by themselves);
    False where nothing changed (not set, or malloc not glibc's)."""
    if "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        m_trim_threshold, m_mmap_threshold = -1, -3     # <malloc.h>
        return bool(libc.mallopt(m_mmap_threshold, WORKER_MMAP_THRESHOLD)
                    and libc.mallopt(m_trim_threshold, WORKER_TRIM_THRESHOLD))
    except (OSError, AttributeError):
        return False


def _prepare_worker(fs: float, n_t: int, low_band_hz: float) -> None:
    """Ready a Dask worker's process for a sweep's chunks of records of n_t samples at fs
    (Hz), once per process: its freed memory reused (:func:`_keep_heap`), the solver's and the
    metrics' compiled code loaded (from numba's cache: compiled there if the worker has
    none), and the metrics' weights made."""
    key = (fs, n_t, low_band_hz)
    if key not in _WARM:
        if not _WARM:
            _keep_heap()
        warm_up()
        # Both kinds of record the chunks pass: rows of a sub-chunk's outputs (strided), a
        # lone row (contiguous); numba compiles, caches and loads one version of each.
        _metrics(np.zeros((2, 2, n_t))[:, 0], fs, low_band_hz)
        _metrics(np.zeros((1, n_t)), fs, low_band_hz)
        _WARM.add(key)


def _collect(results: Iterable[dict[str, np.ndarray]],
             progress: Callable[[int, int], None] | None, chunk_size: int,
             n: int) -> list[dict[str, np.ndarray]]:
    """The chunks' results in their order, ``progress(done, n)`` called after each."""
    parts = []
    for i, part in enumerate(results):
        parts.append(part)
        if progress:
            progress(min((i + 1) * chunk_size, n), n)
    return parts


def sweep(base_scenario: Scenario, grid: Mapping[str, Sequence[float] | np.ndarray], *,
          signal: str = "body_acc_FL", fs: float = 1000.0, duration: float | None = None,
          client: Any = None, samples: int | None = None, seed: int = 0,
          low_band_hz: float = DEFAULT_LOW_BAND_HZ, chunk_size: int = DEFAULT_CHUNK,
          progress: Callable[[int, int], None] | None = None, workers: int | None = None):
    """Simulate every grid point and tabulate the seed's metrics, one row per scenario.

    Args:
        base_scenario: the scenario each point modifies (and the reference of ``delta_pct``).
        grid: name → values, names from :data:`GRID_NAMES` (pressures in bar, speed in km/h,
            bump height and length in m).
        signal: the output analysed (default the seed's sensor).
        fs: sampling rate (Hz). duration: s; default the base scenario's default duration.
        client: a ``dask.distributed.Client`` to run the chunks on a cluster, or None.
        samples: draw this many random points instead of the full grid.
        low_band_hz: edge of the low band (Hz).
        chunk_size: scenarios per batch.
        progress: called as progress(done, total) after each chunk.
        workers: chunks run at once on this machine, each on its own thread (default one
            per core, at most 8); ignored with ``client``.

    Returns:
        pandas DataFrame: the grid values, ``energy`` and ``energy_low`` ((m/s²)²·s),
        ``delta_pct`` and ``delta_low_pct`` against the base, ``peak`` and ``rms`` (m/s²),
        ``iso_aw`` (ISO 2631-1 weighted RMS, m/s²), ``lift_off`` (a wheel left the road, or,
        with ``contact="linear"``, its tyre pulled) and ``airborne_s_FL`` … ``_RR`` (s off the
        road per wheel). The base scenario's ``contact`` (unilateral by default) applies to
        every point.
    """
    import pandas as pd

    points = grid_points(grid, samples=samples, seed=seed)
    n = len(points)
    if duration is None:
        # One time base for all: long enough for the slowest crossing in the grid.
        slowest = min(points, key=lambda p: float(p.get("speed_kmh", base_scenario.speed_kmh)))
        duration = max(base_scenario.default_duration(),
                       _apply(base_scenario, slowest).default_duration())
    chunks = [points[i:i + chunk_size] for i in range(0, n, chunk_size)]
    base = _run_chunk([base_scenario], signal, fs, duration, low_band_hz)
    args: dict[str, Any] = dict(base=base_scenario, signal=signal, fs=fs, duration=duration,
                                low_band_hz=low_band_hz)
    if client is not None:
        # Each worker is readied once, before the chunks come (:func:`_prepare_worker`); a
        # chunk runs on the worker's thread (simulate starts none: one-thread workers).
        client.run(_prepare_worker, fs, sample_count(duration, fs), low_band_hz)
        futures = client.map(_run_points, chunks, pure=False, prepare=True, **args)
        parts = _collect((f.result() for f in futures), progress, chunk_size, n)
    else:
        # A chunk per core at a time, each simulated and reduced on its own thread (threads
        # within threads thrash: measured 1.65 against 1.22 ms per scenario on two cores),
        # making its own scenarios there (validated as they are made: 10,000 take ~0.4 s,
        # which then overlaps the other thread's compiled work instead of running before
        # any). Results are taken in order, so progress and rows stay in order.
        threads = _CORES if workers is None else max(1, int(workers))
        # One memo of road inputs for every chunk and thread (read only, replaced whole): a
        # pressure grid's one road input is written once for the sweep, not per chunk
        # (~10 MB each, memory traffic the two cores share).
        memo: dict = {}
        with ThreadPoolExecutor(max_workers=min(threads, len(chunks))) as pool:
            parts = _collect(pool.map(lambda c: _run_points(c, **args, road_memo=memo),
                                      chunks), progress, chunk_size, n)
    table = pd.DataFrame(points)
    for key in ("energy", "energy_low", "peak", "rms", "iso_aw", "lift_off",
                *(f"airborne_s_{c}" for c in CORNERS)):
        table[key] = np.concatenate([p[key] for p in parts])
    table.insert(len(points[0]) + 1, "delta_pct",
                 100 * (table["energy"] / base["energy"][0] - 1))
    table.insert(len(points[0]) + 3, "delta_low_pct",
                 100 * (table["energy_low"] / base["energy_low"][0] - 1))
    table.attrs.update({"signal": signal, "fs": fs, "duration_s": duration,
                        "low_band_hz": low_band_hz, "base_energy": float(base["energy"][0]),
                        "contact": base_scenario.contact})
    return table


def text_progress(stream=sys.stderr, width: int = 30) -> Callable[[int, int], None]:
    """A progress bar for the command line: [#####.....] done/total."""
    def show(done: int, total: int) -> None:
        filled = int(width * done / max(total, 1))
        stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done:,}/{total:,}")
        if done >= total:
            stream.write("\n")
        stream.flush()
    return show


def sweep_config(config: dict, source: str = "config"
                 ) -> tuple[Scenario, dict[str, Any], dict[str, Any]]:
    """Parse a sweep config: {"base": {...}, "grid": {...}, "samples", "signal", "fs",
    "duration", "low_band_hz", "seed"}. Grid values are lists or {"start", "stop", "num"}."""
    if not isinstance(config, dict):
        raise InputError(f"{source}: expected a JSON object with 'base' and 'grid'")
    known = {"base", "grid", "samples", "signal", "fs", "duration", "low_band_hz", "seed",
             "chunk_size"}
    unknown = sorted(set(config) - known)
    if unknown:
        raise InputError(f"{source}: unknown key(s) {', '.join(unknown)}; expected some of "
                         f"{', '.join(sorted(known))}")
    b = config.get("base", {})
    base_known = {"pressures", "speed_kmh", "bump", "vehicle", "t_start", "contact"}
    if not isinstance(b, dict) or set(b) - base_known:
        raise InputError(f"{source}: 'base' takes {', '.join(sorted(base_known))}")
    vehicle = b.get("vehicle")
    if isinstance(vehicle, str):
        vehicle = Vehicle.load(Path(source).parent / vehicle)
    elif isinstance(vehicle, dict):
        vehicle = Vehicle.from_dict(vehicle, source=f"{source}: base.vehicle")
    else:
        vehicle = Vehicle()
    bump = b.get("bump", {})
    if not isinstance(bump, dict):
        raise InputError(f"{source}: base.bump must be an object of Bump fields")
    base = Scenario(vehicle=vehicle, pressures=tuple(b.get("pressures", (2.3,) * 4)),
                    speed_kmh=float(b.get("speed_kmh", DEFAULT_SPEED_KMH)), road=Bump(**bump),
                    t_start=float(b.get("t_start", 0.5)),
                    contact=b.get("contact", "unilateral"))
    grid = {}
    for name, values in dict(config.get("grid", {})).items():
        if name not in GRID_NAMES:
            raise InputError(f"{source}: grid name {name!r} is not one of "
                             f"{', '.join(GRID_NAMES)}")
        if isinstance(values, dict):
            try:
                values = np.linspace(float(values["start"]), float(values["stop"]),
                                     int(values["num"]))
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{source}: grid.{name} needs start, stop and num") from None
        grid[name] = values
    options = {k: config[k] for k in ("samples", "signal", "fs", "duration", "low_band_hz",
                                      "seed", "chunk_size") if k in config}
    return base, grid, options

"""Benchmark: fullcar.sweep over 10,000 scenarios (FL × FR pressure grid), 10 s at 1 kHz.

Run:  python bench/bench_sweep.py [--side 100] [--repeats 3] [--gain-scenarios 2000]
      [--subset 10]

Prints the wall (and process CPU) time of the whole sweep (simulation and every metric:
energy, low-band energy, peak, RMS, ISO 2631 a_w, lift-off), each of ``--repeats`` runs and
the best, its peak memory (the process's high-water mark, and its growth over the first run),
the second core's gain (a smaller sweep on one thread and on every core, alternately: the
ratio of the bests and of the medians), the arithmetic floor for the same work, measured in
this run, and the best time's ratio to it, each run's ratio to a floor measured right after
it (the same phase of the machine) and the best of those, and what a loop over
scipy.signal.lsim plus the same metrics costs per scenario on a subset. The machine's load
(1-minute average, which counts this process) is printed beside each figure: on a shared
machine the figures are only comparable with the floor measured beside them. Goal: 10,000
in ≤ 3 s, the second core ≥ 1.8×.

The floor is what the sweep cannot do without, timed here, on one core, in compiled code
with nothing around it, then shared among the cores: per scenario, the metrics' two
transforms of the padded record (forward and back, the Wk weighting; the band energy shares
the forward one), the record's T samples of the M modal recurrences and their output row, and
a 14-state one-step map for each sample a wheel is off the road (the longest airborne time of
the scenario's four wheels: a lower bound on the samples walked). The transforms are at the
sweep's length (:func:`fullcar.analysis.sweep.metric_fft_length`).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import time

import numpy as np
import scipy.fft
import scipy.signal
from numba import njit

import fullcar
from fullcar.analysis.sweep import _metrics, sweep

try:
    from fullcar.analysis.sweep import metric_fft_length
except ImportError:   # a library before the sweep had its own length: the analysis' length
    from fullcar.analysis.comfort import wk_fft_length
    from fullcar.analysis.metrics import band_fft_length

    def metric_fft_length(n_samples: int, fs: float) -> int:
        return max(wk_fft_length(n_samples, fs), band_fft_length(n_samples))
from fullcar.model.equations import output_matrices
from fullcar.model.road import wheel_inputs


@njit(cache=True, nogil=True)
def _modal_rows(d, w, c, y):
    """y[s, k] = Re Σ_m c_m z_m[k], z_m[k+1] = d_m z_m[k] + w_m[k]: the recurrences and the
    output row of each scenario, d and c (N, M), w (N, M, T) complex."""
    for s in range(y.shape[0]):
        zr = np.zeros(d.shape[1])
        zi = np.zeros(d.shape[1])
        for k in range(y.shape[1]):
            acc = 0.0
            for m in range(d.shape[1]):
                dr, di = d[s, m].real, d[s, m].imag
                a = zr[m] * dr - zi[m] * di + w[s, m, k].real
                b = zr[m] * di + zi[m] * dr + w[s, m, k].imag
                zr[m], zi[m] = a, b
                acc += c[s, m].real * a - c[s, m].imag * b
            y[s, k] = acc


@njit(cache=True, nogil=True)
def _steps(phi, p, x, u, steps):
    """`steps` one-step maps x ← Φ x + P u (Φ (n, n), P (n, 8)): the walk's arithmetic."""
    xn = np.empty(x.size)
    for _ in range(steps):
        for r in range(x.size):
            acc = 0.0
            for c in range(x.size):
                acc += phi[r, c] * x[c]
            for w in range(u.size):
                acc += p[r, w] * u[w]
            xn[r] = acc
        x[:] = xn


def _best(f, repeats: int = 5) -> float:
    """The shortest of a few runs of f() (s): the floor is the machine's best."""
    f()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def floor_per_scenario(n_t: int, fs: float, walked: float) -> dict[str, float]:
    """The floor's parts (s per scenario, one core): records of n_t samples at fs (Hz),
    ``walked`` samples stepped per scenario on average."""
    rows, modes = 8, 7
    rng = np.random.default_rng(0)
    x = rng.standard_normal((rows, n_t))
    n_fft = metric_fft_length(n_t, fs)   # the sweep's own transform length
    fft = _best(lambda: scipy.fft.irfft(scipy.fft.rfft(x, n_fft, axis=1, workers=1), n_fft,
                                        axis=1, workers=1)) / rows
    d = np.exp(-rng.uniform(1e-3, 1e-1, (rows, modes)) + 1j * rng.uniform(0, 0.1, (rows, modes)))
    w = rng.standard_normal((rows, modes, n_t)) * (1 + 0j)
    c = rng.standard_normal((rows, modes)) + 0j
    y = np.empty((rows, n_t))
    modal = _best(lambda: _modal_rows(d, w, c, y)) / rows
    phi, p = rng.standard_normal((14, 14)) * 0.2, rng.standard_normal((14, 8))
    state, u = rng.standard_normal(14), rng.standard_normal(8)
    per_step = _best(lambda: _steps(phi, p, state, u, 10_000)) / 10_000
    return {"transforms": fft, "modal rows": modal, "walk steps": per_step * walked}


STAGES = (("walk", ("_kernels/walk.py", "_kernels/coast.py", "_kernels/instant.py",
                     "_kernels/pieces.py")),
          ("walk's bounds and tails", ("_kernels/bounds.py",)),
          ("linear solution", ("_kernels/linear.py", "_kernels/direct.py")),
          ("eigendecompositions", ("eig", "inv")),
          ("transforms", ("r2c", "c2r")),
          ("metric passes", ("_row_sums", "_weigh_spectra")))
"""The sweep's stages by the functions whose own time they are: a compiled kernel's module,
or a function's name (LAPACK's and pocketfft's calls, the metrics' compiled passes)."""


def stage_times(base, points: list, chunk: int = 250) -> tuple[dict[str, float], float]:
    """CPU seconds per scenario of each of :data:`STAGES`, and of the rest (Python and the
    numpy calls between the kernels), over ``points`` run on this thread in chunks as the
    sweep runs them, under cProfile (whose overhead lands on the Python rest: an upper
    bound); and the process CPU per scenario of the same run unprofiled."""
    import cProfile
    import pstats

    from fullcar.analysis.sweep import _run_points

    run = dict(base=base, signal="body_acc_FL", fs=1000.0, duration=10.0, low_band_hz=5.0)

    def all_chunks():
        for i in range(0, len(points), chunk):
            _run_points(points[i:i + chunk], **run)

    all_chunks()                                 # loaded and warm
    _, _, cpu = _timed(all_chunks)
    profile = cProfile.Profile()
    profile.runcall(all_chunks)
    times = dict.fromkeys([name for name, _ in STAGES] + ["Python and numpy between"], 0.0)
    for (path, _line, func), (_cc, _nc, own, _cum, _callers) in \
            pstats.Stats(profile).stats.items():  # type: ignore[attr-defined]
        # (a builtin's name is "<built-in method scipy.fft._pocketfft.pypocketfft.r2c>")
        stage = next((name for name, keys in STAGES
                      if any(path.endswith(k) or func in (k, f"{k}>") or
                             func.endswith(f".{k}>") for k in keys)),
                     "Python and numpy between")
        times[stage] += own
    return {k: v / len(points) for k, v in times.items()}, cpu / len(points)


def _timed(f):
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return out, time.perf_counter() - t0, time.process_time() - c0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--side", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3, help="runs of the whole sweep (best)")
    ap.add_argument("--subset", type=int, default=10)
    ap.add_argument("--gain-scenarios", type=int, default=2000,
                    help="scenarios of the sweeps on one thread and on every core")
    ap.add_argument("--gain-repeats", type=int, default=3)
    ap.add_argument("--stage-scenarios", type=int, default=1000,
                    help="scenarios of the profiled run that splits the CPU by stage (0: none)")
    ap.add_argument("--contact", choices=("unilateral", "linear"), default="unilateral",
                    help="tyre contact of the sweep (the default is the library's)")
    args = ap.parse_args(argv)
    cores = os.cpu_count() or 1
    print(f"machine: {platform.machine()}, {cores} cores; Python "
          f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")
    g = np.linspace(1.2, 3.0, args.side)
    base = fullcar.Scenario(contact=args.contact)
    sweep(base, {"pressure_FL": g[:2], "pressure_FR": g[:2]}, duration=10.0)   # loaded
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    walls, cpus, loads, floors = [], [], [], []
    for i in range(max(1, args.repeats)):
        table, wall, cpu = _timed(lambda: sweep(base, {"pressure_FL": g, "pressure_FR": g},
                                                duration=10.0))
        walls.append(wall)
        cpus.append(cpu)
        loads.append(os.getloadavg()[0])
        if i == 0:
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - rss0
            walked = float(np.mean(table[[f"airborne_s_{c}" for c in fullcar.CORNERS]]
                                   .max(axis=1)))
        # Each run beside a floor measured right after it: this machine's speed wanders by up
        # to 2x within minutes (the same floor measured 1.77 s and 3.24 s on 2026-12-22), so
        # a run is compared with the floor of its own phase.
        floors.append(sum(floor_per_scenario(10001, 1000.0, walked * 1000.0).values())
                      * len(table) / (os.cpu_count() or 1))
    best = int(np.argmin(walls))
    wall, cpu = walls[best], cpus[best]
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    n = len(table)

    # The second core: one thread against every core, alternately (the machine wanders).
    small = {"pressure_FL": [1.2, 3.0], "pressure_FR": [1.2, 3.0]}
    one, every = [], []
    for _ in range(args.gain_repeats):
        for threads, times in ((1, one), (cores, every)):
            t0 = time.perf_counter()
            sweep(base, small, duration=10.0, workers=threads, samples=args.gain_scenarios,
                  seed=1)
            times.append(time.perf_counter() - t0)
    gain = min(one) / min(every)
    gain_median = statistics.median(one) / statistics.median(every)
    gain_load = os.getloadavg()[0]

    parts = floor_per_scenario(10001, 1000.0, walked * 1000.0)
    floor = sum(parts.values()) * n / cores
    floor_load = os.getloadavg()[0]

    stages, stage_cpu = ({}, 0.0) if not args.stage_scenarios else stage_times(
        base, [{"pressure_FL": float(a), "pressure_FR": float(b)}
               for a, b in zip(table.pressure_FL[::max(1, n // args.stage_scenarios)],
                               table.pressure_FR[::max(1, n // args.stage_scenarios)])])

    t = np.arange(10001) / 1000.0
    pick = np.linspace(0, n - 1, args.subset).astype(int)
    t0 = time.perf_counter()
    for i in pick:
        sc = base.with_(pressures=(table.pressure_FL[i], table.pressure_FR[i], 2.3, 2.3))
        kt = sc.tyre_stiffness
        a, b = fullcar.state_space(sc.vehicle, kt)
        c, d, _ = output_matrices(sc.vehicle, kt[None], ["body_acc_FL"])
        u = wheel_inputs([sc.road], sc.vehicle.wheel_y[None], np.array([sc.speed]),
                         np.array([sc.t_start]), np.array([sc.vehicle.wheelbase]), t)[0]
        _, y, _ = scipy.signal.lsim((a, b, c[0], d[0]), u.T, t)
        m = _metrics(y[None], 1000.0, 5.0)
        # lsim does the linear tyre's work: checked against fullcar's linear run; the sweep's
        # own row against the same scenario simulated alone (chunking changes nothing).
        alone = fullcar.simulate(sc, fs=1000.0, duration=10.0, outputs=["body_acc_FL"])
        linear = fullcar.simulate(sc.with_(contact="linear"), fs=1000.0, duration=10.0,
                                  outputs=["body_acc_FL"])
        assert abs(m["energy"][0] / _metrics(linear["body_acc_FL"], 1000.0, 5.0)["energy"][0]
                   - 1) < 1e-6
        assert abs(_metrics(alone["body_acc_FL"], 1000.0, 5.0)["energy"][0]
                   / table.energy[i] - 1) < 1e-9
    per_lsim = (time.perf_counter() - t0) / len(pick)
    print()
    print("| sweep of FL × FR pressures, 10 s at 1 kHz | wall | per scenario | speed-up |")
    print("|---|---:|---:|---:|")
    print(f"| fullcar.sweep, {n:,} scenarios (best of {len(walls)}) | {wall:.2f} s | "
          f"{wall / n * 1e3:.3f} ms | — |")
    print(f"| scipy.signal.lsim loop + the same metrics ({len(pick)} scenarios) | "
          f"{per_lsim * n:.0f} s (extrapolated) | {per_lsim * 1e3:.2f} ms | "
          f"{per_lsim / (wall / n):.0f}× |")
    print(f"\n{args.contact} tyre contact; {int(table.lift_off.sum()):,} of {n:,} leave the "
          f"road; goal: 10,000 in ≤ 3 s")
    print(f"sweep of {n:,}: " + ", ".join(f"{w:.2f} s (load {x:.2f})"
                                         for w, x in zip(walls, loads))
          + f"; best {wall:.2f} s, process CPU {cpu:.2f} s ({cpu / n * 1e3:.3f} ms per "
          "scenario)")
    print(f"peak memory: {rss:.0f} MB resident at most, {peak:.0f} MB growth over the first "
          "sweep")
    print(f"second core: {args.gain_scenarios:,} scenarios on 1 thread "
          + ", ".join(f"{x:.2f}" for x in one) + f" s, on {cores} "
          + ", ".join(f"{x:.2f}" for x in every) + f" s: ×{gain:.2f} best to best, "
          f"×{gain_median:.2f} median to median (goal ≥ 1.8; load {gain_load:.2f})")
    print(f"arithmetic floor for the same work: {floor:.2f} s on {cores} cores ("
          + ", ".join(f"{k} {v * 1e3:.3f} ms" for k, v in parts.items())
          + f" per scenario; {walked * 1e3:.0f} ms walked on average; load {floor_load:.2f}); "
          f"the sweep's best is {wall / floor:.1f}× the floor")
    print("each run against the floor measured right after it: "
          + ", ".join(f"{w:.2f} / {f:.2f} s = {w / f:.2f}×" for w, f in zip(walls, floors))
          + f"; best ratio {min(w / f for w, f in zip(walls, floors)):.2f}×")
    if stages:
        print(f"CPU by stage, one thread, {args.stage_scenarios:,} scenarios under cProfile "
              f"(unprofiled {stage_cpu * 1e3:.3f} ms per scenario; the profile's overhead "
              "lands on the Python between): "
              + ", ".join(f"{k} {v * 1e3:.3f} ms" for k, v in stages.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: fullcar.simulate against a loop over scipy.signal.lsim and python-control.

Run:  python bench/bench_simulate.py            (pip install -e '.[bench]' for python-control)
      python bench/bench_simulate.py --quick    (a smaller sweep, for a smoke test)

Both cases simulate 10 s at 1 kHz with one output, the seed's sensor ``body_acc_FL``, over the
seed's bump at 15 km/h:
  (a) interactive: the four Table 3 scenarios;
  (b) sweep: 10,000 scenarios (a 100 × 100 grid of FL × FR pressures, 1.2–3.0 bar).
The baselines build the same state-space model for each scenario (fullcar.state_space and the
same output row), feed them the same road, and are timed on a subset in (b), compared per
scenario. Every baseline's output is checked against fullcar's, so the race is on equal work.
Wall times are medians of repeats; peak memory is the process's peak RSS growth during (b),
read from /proc (Linux).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import sys
import time

import numpy as np
import scipy
import scipy.signal

import fullcar
from fullcar.model import output_matrices
from fullcar.road import wheel_inputs

FS, DURATION, OUTPUT = 1000.0, 10.0, "body_acc_FL"
TABLE3 = [(2.3, 2.3, 2.3, 2.3), (1.5, 2.3, 2.3, 2.3), (2.3, 1.5, 2.3, 2.3), (1.5, 1.5, 2.3, 2.3)]


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _current_rss_mb() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _systems(scenarios):
    """Per-scenario (A, B, C, D) and road inputs, built once for the baselines."""
    t = np.arange(round(DURATION * FS) + 1) / FS
    out = []
    for s in scenarios:
        kt = s.tyre_stiffness
        a, b = fullcar.state_space(s.vehicle, kt)
        c, d, _ = output_matrices(s.vehicle, kt[None], [OUTPUT])
        u = wheel_inputs([s.road], s.vehicle.corner_y[None], np.array([s.speed]),
                         np.array([s.t_start]), np.array([s.vehicle.wheelbase]), t)[0]
        out.append((a, b, c[0], d[0], u.T.copy()))
    return t, out


def run_lsim(t, systems):
    return np.stack([scipy.signal.lsim((a, b, c, d), u, t, interp=True)[1]
                     for a, b, c, d, u in systems])


def run_control(t, systems):
    import control
    ys = []
    for a, b, c, d, u in systems:
        resp = control.forced_response(control.ss(a, b, c, d), T=t, U=u.T)
        ys.append(np.asarray(resp.outputs).reshape(-1))
    return np.stack(ys)


def run_fullcar(scenarios):
    return fullcar.simulate(scenarios, fs=FS, duration=DURATION, outputs=[OUTPUT])[OUTPUT]


def _median_time(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def _check(name, got, ref):
    err = np.abs(got - ref).max() / np.abs(ref).max()
    if err > 1e-6:
        raise SystemExit(f"{name} disagrees with fullcar: max relative error {err:.2e}")
    return err


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="1,024 scenarios in (b), fewer repeats")
    ap.add_argument("--subset", type=int, default=20, help="baseline scenarios timed in (b)")
    args = ap.parse_args(argv)
    try:
        import control
        control_version = control.__version__
    except ImportError:
        control_version = None

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.processor() or '?'};"
          f" Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__},"
          f" python-control {control_version or 'not installed'}, fullcar {fullcar.__version__}")
    rows = []

    # (a) interactive: Table 3
    scen_a = [fullcar.Scenario(pressures=p) for p in TABLE3]
    t, sys_a = _systems(scen_a)
    run_fullcar(scen_a)  # warm-up (imports, caches)
    t_full, y_full = _median_time(lambda: run_fullcar(scen_a), 5 if args.quick else 21)
    t_lsim, y_lsim = _median_time(lambda: run_lsim(t, sys_a), 3)
    _check("lsim (a)", y_lsim, y_full)
    rows.append(("(a) 4 Table 3 scenarios", "scipy.signal.lsim loop", t_lsim, t_full))
    if control_version:
        t_ctl, y_ctl = _median_time(lambda: run_control(t, sys_a), 3)
        _check("control (a)", y_ctl, y_full)
        rows.append(("(a) 4 Table 3 scenarios", "control.forced_response loop", t_ctl, t_full))

    # (b) sweep
    side = 32 if args.quick else 100
    grid = np.linspace(1.2, 3.0, side)
    scen_b = [fullcar.Scenario(pressures=(fl, fr, 2.3, 2.3)) for fl in grid for fr in grid]
    n_b = len(scen_b)
    rss0 = _current_rss_mb()
    t0 = time.perf_counter()
    y_b = run_fullcar(scen_b)
    t_sweep = time.perf_counter() - t0
    peak_mb = _peak_rss_mb() - rss0
    pick = np.linspace(0, n_b - 1, args.subset).astype(int)
    sub = [scen_b[i] for i in pick]
    t, sys_b = _systems(sub)
    t_lsim_b, y_lsim_b = _median_time(lambda: run_lsim(t, sys_b), 1)
    _check("lsim (b)", y_lsim_b, y_b[pick])
    per_full = t_sweep / n_b
    rows.append((f"(b) sweep, {n_b:,} scenarios", "scipy.signal.lsim loop (per scenario)",
                 t_lsim_b / len(sub), per_full))
    if control_version:
        t_ctl_b, y_ctl_b = _median_time(lambda: run_control(t, sys_b), 1)
        _check("control (b)", y_ctl_b, y_b[pick])
        rows.append((f"(b) sweep, {n_b:,} scenarios", "control.forced_response loop (per scenario)",
                     t_ctl_b / len(sub), per_full))

    print()
    print("| case | baseline | baseline | fullcar.simulate | speed-up |")
    print("|---|---|---:|---:|---:|")
    for case, base, tb, tf in rows:
        print(f"| {case} | {base} | {tb * 1e3:.2f} ms | {tf * 1e3:.3f} ms | {tb / tf:.0f}× |")
    print()
    print(f"(b) {n_b:,} scenarios × {DURATION:g} s at {FS:g} Hz: {t_sweep:.2f} s wall, "
          f"peak memory growth {peak_mb:.0f} MB (output alone {y_b.nbytes / 1e6:.0f} MB)")
    print("goals: (a) ≥ 30× lsim; (b) ≥ 50× lsim per scenario, 10,000 in ≤ 10 s, ≤ 2 GB")


if __name__ == "__main__":
    sys.exit(main())

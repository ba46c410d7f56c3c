"""Benchmark: fullcar.sweep over 10,000 scenarios (FL × FR pressure grid), 10 s at 1 kHz.

Run:  python bench/bench_sweep.py [--side 100]

Prints the wall time of the whole sweep (simulation and every metric: energy, low-band energy,
peak, RMS, ISO 2631 a_w, lift-off) beside what a loop over scipy.signal.lsim plus the same
metrics costs per scenario on a subset, and the peak memory growth. Goal: 10,000 in ≤ 10 s.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import time

import numpy as np
import scipy.signal

import fullcar
from fullcar.analysis.sweep import _metrics, sweep
from fullcar.model.equations import output_matrices
from fullcar.model.road import wheel_inputs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--side", type=int, default=100)
    ap.add_argument("--subset", type=int, default=10)
    ap.add_argument("--contact", choices=("unilateral", "linear"), default="unilateral",
                    help="tyre contact of the sweep (the default is the library's)")
    args = ap.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")
    g = np.linspace(1.2, 3.0, args.side)
    base = fullcar.Scenario(contact=args.contact)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t0 = time.perf_counter()
    table = sweep(base, {"pressure_FL": g, "pressure_FR": g}, duration=10.0)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - rss0
    n = len(table)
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
    print(f"| fullcar.sweep, {n:,} scenarios | {wall:.2f} s | {wall / n * 1e3:.3f} ms | — |")
    print(f"| scipy.signal.lsim loop + the same metrics ({len(pick)} scenarios) | "
          f"{per_lsim * n:.0f} s (extrapolated) | {per_lsim * 1e3:.2f} ms | "
          f"{per_lsim / (wall / n):.0f}× |")
    print(f"\n{args.contact} tyre contact; {int(table.lift_off.sum()):,} of {n:,} leave the "
          f"road; peak memory growth {peak:.0f} MB; goal: 10,000 in ≤ 10 s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

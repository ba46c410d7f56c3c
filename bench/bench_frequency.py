"""Benchmark: fullcar.frequency_response against a loop over scipy.signal.freqresp.

Run:  python bench/bench_frequency.py [--scenarios 1000] [--freqs 500]

Both compute body_acc_FL's response to the FL road input of random pressures (1.2–3.0 bar) at
log-spaced frequencies 0.1–50 Hz; freqresp is timed on a subset and compared per scenario,
and its output is checked against fullcar's. Goal: 1000 × 500 in ≤ 0.2 s.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
import scipy
import scipy.signal

import fullcar


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", type=int, default=1000)
    ap.add_argument("--freqs", type=int, default=500)
    ap.add_argument("--subset", type=int, default=20)
    args = ap.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")
    rng = np.random.default_rng(0)
    scen = [fullcar.Scenario(pressures=tuple(rng.uniform(1.2, 3.0, 4)))
            for _ in range(args.scenarios)]
    f = np.logspace(-1, np.log10(50.0), args.freqs)
    fullcar.frequency_response(scen[:10], f)  # warm-up
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        fr = fullcar.frequency_response(scen, f)
        times.append(time.perf_counter() - t0)
    t_full = statistics.median(times)
    pick = np.linspace(0, args.scenarios - 1, args.subset).astype(int)
    systems = []
    for i in pick:
        s = scen[i]
        a, b = fullcar.state_space(s.vehicle, s.tyre_stiffness)
        c, d, _ = fullcar.output_matrices(s.vehicle, s.tyre_stiffness[None], ["body_acc_FL"])
        systems.append((a, b[:, :1], c[0], d[0][:, :1]))
    t0 = time.perf_counter()
    ref = [scipy.signal.freqresp(sys, w=2 * np.pi * f)[1] for sys in systems]
    t_loop = (time.perf_counter() - t0) / len(pick)
    err = max(np.abs(fr["body_acc_FL"][i, 0] - h).max() / np.abs(h).max()
              for i, h in zip(pick, ref))
    if err > 1e-8:
        raise SystemExit(f"freqresp disagrees with fullcar: {err:.2e}")
    n = args.scenarios
    print()
    print(f"| {n:,} scenarios × {args.freqs} frequencies | wall | per scenario | speed-up |")
    print("|---|---:|---:|---:|")
    print(f"| fullcar.frequency_response (all four inputs) | {t_full:.3f} s | "
          f"{t_full / n * 1e3:.3f} ms | — |")
    print(f"| scipy.signal.freqresp loop (FL input only, {len(pick)} timed) | "
          f"{t_loop * n:.2f} s (extrapolated) | {t_loop * 1e3:.3f} ms | "
          f"{t_loop / (t_full / n):.0f}× |")
    print(f"\nmax relative difference {err:.1e}; goal: ≤ 0.2 s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

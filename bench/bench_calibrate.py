"""Benchmark: fullcar.calibrate — 8 car parameters on 3 crossings — and its batched Jacobian
against the loop a user would write (one fullcar.simulate call per perturbed parameter, as
scipy.optimize.least_squares' own finite differences make them).

Run:  python bench/bench_calibrate.py

The drives: a car 10–20 % off Table 1 (springs, dampers, tyres, pitch inertia), three
crossings of a 30 mm bump at 10, 15 and 22 km/h recorded at 500 Hz with 3 % white noise,
simulated by fullcar itself at 2 kHz (the benchmark times the fit, not the reference). Goal:
the calibration in ≤ 10 s on this machine.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

import fullcar
from fullcar.estimation.calibration import _group
from fullcar.estimation.car_fit import CarFitProblem

FS = 500.0
NAMES = ["kf", "kr", "cf", "cr", "ktf", "ktr", "Ip", "mf"]
TRUTH = fullcar.Vehicle(kf=0.85 * 36297, kr=1.15 * 19620, cf=1.1 * 3924, cr=0.9 * 2943,
                        ktf=0.9 * 182470, ktr=1.1 * 182470, Ip=1.15 * 2400)
BUMP = fullcar.Bump(height=0.03)
BASE = fullcar.Scenario(speed_kmh=14.0, road=BUMP)


def _drive(speed_kmh: float, seed: int) -> fullcar.Recording:
    sc = fullcar.Scenario(vehicle=TRUTH, speed_kmh=speed_kmh, t_start=1.0, road=BUMP)
    r = fullcar.simulate(sc, fs=4 * FS, duration=6.0, outputs=["body_acc_FL"])
    y = r["body_acc_FL"][0][::4]
    t = r.t[::4]
    rms = np.sqrt(np.mean(y[(t > 1) & (t < 3)] ** 2))
    acc = fullcar.GRAVITY + y + 0.03 * rms * np.random.default_rng(seed).normal(size=t.size)
    return fullcar.Recording(name=f"drive_{speed_kmh:g}.csv", fs=FS, t=t, acc=acc,
                             acc_column="acc", channels={}, units={})


def _loop_jacobian(problem: CarFitProblem, x: np.ndarray) -> np.ndarray:
    """The Jacobian as a loop: one residual evaluation (a simulate call per recording) per
    perturbed parameter, as least_squares' 2-point differences would do."""
    base = problem.residual(x)
    cols = []
    for j in range(x.size):
        xj = x.copy()
        xj[j] += 1e-3
        cols.append((problem.residual(xj) - base) / 1e-3)
    return np.column_stack(cols)


def main() -> int:
    recs = [_drive(v, seed) for seed, v in enumerate((10.0, 15.0, 22.0))]
    fullcar.calibrate(recs[:1], BASE, NAMES[:2])   # warm-up: kernels, caches
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        cal = fullcar.calibrate(recs, BASE, NAMES)
        times.append(time.perf_counter() - t0)
    worst = max(abs(p.value / getattr(TRUTH, n) - 1) for n, p in cal.parameters.items())
    groups = [_group(r, BASE, None, "body_acc_FL", 0.5) for r in recs]
    problem = CarFitProblem(BASE.vehicle, NAMES, groups, "body_acc_FL", 0.5)
    x = problem.x0()
    t0 = time.perf_counter()
    jb = problem.jacobian(x)
    t_batched = time.perf_counter() - t0
    t0 = time.perf_counter()
    jl = _loop_jacobian(problem, x)
    t_loop = time.perf_counter() - t0
    agree = np.abs(jb - jl).max() / np.abs(jl).max()
    print(f"fullcar.calibrate, {len(NAMES)} parameters + 3 × (speed, arrival) on 3 crossings "
          f"at {FS:g} Hz: median {statistics.median(times):.2f} s of 3 "
          f"({', '.join(f'{t:.2f}' for t in times)}); worst parameter error "
          f"{100 * worst:.2f} % (goal: ≤ 10 s)")
    print("| Jacobian (14 columns) | time | ratio |")
    print("|---|---:|---:|")
    print(f"| loop: one simulate per column and recording | {t_loop * 1e3:.0f} ms | 1.0× |")
    print(f"| fullcar: batched on the scenario axis | {t_batched * 1e3:.0f} ms | "
          f"{t_loop / t_batched:.1f}× faster |")
    print(f"(the two agree to {agree:.1e} of the largest entry: forward steps of 1e-3 in each)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark: pressure estimates (issue 14) — one crossing, several crossings, detectability.

Run:  python bench/bench_estimate.py [--repeat 5]

A 12 km/h drive over a 2 cm bump with FL at 1.7 bar (fullcar's own simulation as a sensor
at the recording's rate samples it, 5 % noise, gravity added) is fitted from a 13 km/h
assumption: FL and the speed (and the arrival). Beside fullcar's batched Jacobian (every
perturbed parameter vector in one simulate call), the same problem with
scipy.optimize.least_squares' own 2-point differences (one simulation per parameter: what a
user would otherwise write), in the same run. Then three crossings of one drive fitted
together (the time per crossing), and the detectability curve over nine speeds.
Goal: one estimate (speed and one wheel) ≤ 0.5 s.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
import scipy.optimize

import fullcar
from fullcar.estimation.detectability import detectability_curve
from fullcar.estimation.estimate import _build
from fullcar.estimation.fit import sensor_signal


def _recording(fs: float, arrivals=(1.0,), speeds=(12.0,), duration=5.0, seed=0):
    t = np.arange(int(duration * fs)) / fs
    acc = np.full(t.size, fullcar.GRAVITY)
    for v, t0 in zip(speeds, arrivals):
        sc = fullcar.Scenario(pressures=(1.7, 2.3, 2.3, 2.3), speed_kmh=v, t_start=0.5,
                              road=fullcar.Bump(height=0.02))
        # As a sensor at fs records it (simulated at ≥ 500 Hz, anti-aliased, decimated).
        y = sensor_signal([sc], fs, 4.0, "body_acc_FL", 0.5)[0]
        k = int((t0 - 0.5) * fs)
        acc[k:k + y.size] += y[:t.size - k]
    rng = np.random.default_rng(seed)
    acc += 0.05 * np.std(acc) * rng.normal(size=t.size)
    return fullcar.Recording(name="bench", fs=fs, t=t, acc=acc, acc_column="a", channels={},
                             units={})


def _timed(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}; median of {args.repeat} runs")
    base = fullcar.Scenario(speed_kmh=13.0, road=fullcar.Bump(height=0.02))
    print("\n| estimate | wall time | FL (bar) | speed (km/h) |\n|---|---:|---:|---:|")
    for fs in (100.0, 500.0):
        rec = _recording(fs)
        sec, est = _timed(lambda rec=rec: fullcar.estimate_pressures(rec, base), args.repeat)
        print(f"| fullcar, one crossing at {fs:g} Hz (batched Jacobian) | {sec:.3f} s | "
              f"{est['FL'].value:.3f} | {est.speed.value:.2f} |")

        def plain(rec=rec):
            problem, _ = _build(rec, base, ("FL",), ("speed",), None, "body_acc_FL", 0.5,
                                (0.8, 3.5))
            lo, hi, scale = problem.limits()
            return scipy.optimize.least_squares(problem.residual, problem.x0(),
                                                bounds=(lo, hi), x_scale=scale)
        sec_plain, fit = _timed(plain, args.repeat)
        print(f"| least_squares' own 2-point Jacobian, same problem, {fs:g} Hz | "
              f"{sec_plain:.3f} s ({sec_plain / sec:.1f}× fullcar's) | {fit.x[0]:.3f} | "
              f"{fit.x[2]:.2f} |")
    rec = _recording(100.0, arrivals=(5.0, 15.0, 25.0), speeds=(10.0, 15.0, 20.0),
                     duration=30.0)
    sec, est = _timed(lambda: fullcar.estimate_pressures(rec, base, events="all"), args.repeat)
    print(f"| fullcar, {est.events_used} crossings together at 100 Hz | {sec:.3f} s "
          f"({sec / est.events_used:.3f} s per crossing) | {est['FL'].value:.3f} | "
          f"{', '.join(f'{s.value:.2f}' for s in est.speeds)} |")
    speeds = [5, 7.5, 10, 12.5, 15, 20, 25, 30, 40]
    sec, _ = _timed(lambda: detectability_curve(base, "FL", speeds, noise_rms=0.05,
                                                    fs=100.0), args.repeat)
    print(f"\ndetectability curve over {len(speeds)} speeds (one batched simulation): "
          f"{sec:.3f} s; at 13 km/h, 0.05 m/s² at 100 Hz, one crossing: "
          f"{detectability_curve(base, 'FL', [13.0], noise_rms=0.05, fs=100.0)[0].min_drop_bar:.3f}"
          " bar")
    print("goal: one estimate (speed and one wheel) ≤ 0.5 s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

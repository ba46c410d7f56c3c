"""Benchmark: import a 10-minute, 3-channel, 10 kHz recording (6 million rows, ~200 MB CSV).

Run:  python bench/bench_import.py [--rows N] [--slow-rows N] [--keep]

Writes the file to a temporary folder (time + three accelerations in m/s², like a DAQ export),
then imports it with fullcar.read_recording in a fresh child process and reports wall time and
the child's peak memory growth (resident set, from getrusage) against the file's size. Beside
it, the same file through pandas.read_csv alone (what a user might otherwise pick) and
numpy.loadtxt on a 1/20 slice (scaled), on the same machine in the same run.
A second file takes the importer's line-by-line path (a clock-time text column beside the
numbers, as Physics Toolbox writes: pandas' C parser cannot take it as floats), and
fullcar.find_events runs on a one-hour, 100 Hz drive with a crossing every minute.
Goals: ≤ 10 s and peak memory ≤ 3× the file size (both paths); find_events ≤ 2 s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHILD = r"""
import json, resource, sys, time
mode, path = sys.argv[1], sys.argv[2]
import numpy as np, pandas as pd
import fullcar
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
if mode == "fullcar":
    rec = fullcar.read_recording(path)
    n = rec.t.size
elif mode == "events":
    fs = 100.0
    rng = np.random.default_rng(0)
    t = np.arange(int(3600 * fs)) / fs
    acc = 9.80665 + 0.05 * rng.standard_normal(t.size)
    hit = np.exp(-((np.arange(60) / fs) / 0.08)) * np.sin(2 * np.pi * 10 * np.arange(60) / fs)
    for t0 in np.arange(30.0, 3600.0, 60.0):   # a crossing a minute, rear 0.6 s later
        k = int(t0 * fs)
        acc[k:k + 60] += 4.0 * hit
        acc[k + 60:k + 120] += 0.4 * hit
    rec = fullcar.Recording(name="hour", fs=fs, t=t, acc=acc, acc_column="a", channels={},
                            units={})
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    n = len(fullcar.find_events(rec))
elif mode == "pandas":
    n = len(pd.read_csv(path))
else:
    n = len(np.loadtxt(path, delimiter=",", skiprows=1, max_rows=int(sys.argv[3])))
dt = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": dt, "peak_mb": (peak - base) / 1024, "rows": n}))
"""


def write_file(path: Path, rows: int, fs: float = 10_000.0) -> None:
    rng = np.random.default_rng(0)
    chunk = 500_000
    with open(path, "w") as fh:
        fh.write("time (s),acc_x (m/s^2),acc_y (m/s^2),acc_z (m/s^2)\n")
        for start in range(0, rows, chunk):
            n = min(chunk, rows - start)
            t = (start + np.arange(n)) / fs
            data = np.column_stack([t, 0.3 * rng.normal(size=n), 0.3 * rng.normal(size=n),
                                    9.81 + rng.normal(size=n)])
            np.savetxt(fh, data, fmt=["%.5f", "%.5f", "%.5f", "%.5f"], delimiter=",")


def write_slow_file(path: Path, rows: int, fs: float = 1000.0) -> None:
    """Time as clock text (hh:mm:ss.fff) beside three axes: the line-by-line path."""
    rng = np.random.default_rng(1)
    with open(path, "w") as fh:
        fh.write("time;ax (m/s^2);ay (m/s^2);az (m/s^2)\n")
        for start in range(0, rows, 200_000):
            n = min(200_000, rows - start)
            ms = ((start + np.arange(n)) * (1000 / fs)).astype(np.int64)
            clock = [f"{10 + m // 3_600_000:02d}:{m // 60_000 % 60:02d}:{m // 1000 % 60:02d}."
                     f"{m % 1000:03d}" for m in ms]
            xyz = np.column_stack([0.3 * rng.normal(size=n), 0.3 * rng.normal(size=n),
                                   9.81 + rng.normal(size=n)])
            fh.writelines(f"{c};{x:.4f};{y:.4f};{z:.4f}\n" for c, (x, y, z) in zip(clock, xyz))


def child(mode: str, path: Path, *extra: str) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, mode, str(path), *extra],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", type=int, default=6_000_000)
    ap.add_argument("--slow-rows", type=int, default=1_000_000,
                    help="rows of the line-by-line file (1 kHz clock-time text)")
    ap.add_argument("--keep", action="store_true", help="keep the generated file")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="fullcar-bench-"))
    path = tmp / "drive_10min_10kHz.csv"
    t0 = time.perf_counter()
    write_file(path, args.rows)
    size_mb = path.stat().st_size / 1e6
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python "
          f"{platform.python_version()}; file {args.rows:,} rows, {size_mb:.0f} MB "
          f"(written in {time.perf_counter() - t0:.1f} s)")
    full = child("fullcar", path)
    pdr = child("pandas", path)
    sub = max(args.rows // 20, 1)
    lt = child("loadtxt", path, str(sub))
    lt_scaled = lt["seconds"] * args.rows / sub
    slow_path = tmp / "drive_clock_text.csv"
    write_slow_file(slow_path, args.slow_rows)
    slow_mb = slow_path.stat().st_size / 1e6
    slow = child("fullcar", slow_path)
    events = child("events", slow_path)
    print()
    print("| reader | wall time | peak memory growth | × file size |")
    print("|---|---:|---:|---:|")
    print(f"| fullcar.read_recording (sniffing, units, uniform time base, checks) | "
          f"{full['seconds']:.2f} s | {full['peak_mb']:.0f} MB | "
          f"{full['peak_mb'] / size_mb:.2f} |")
    print(f"| pandas.read_csv alone (no checks) | {pdr['seconds']:.2f} s | "
          f"{pdr['peak_mb']:.0f} MB | {pdr['peak_mb'] / size_mb:.2f} |")
    print(f"| numpy.loadtxt (1/20 of the rows, time scaled ×20) | {lt_scaled:.1f} s | — | — |")
    print(f"| fullcar.read_recording, line by line ({args.slow_rows:,} rows with clock text, "
          f"{slow_mb:.0f} MB) | {slow['seconds']:.2f} s | {slow['peak_mb']:.0f} MB | "
          f"{slow['peak_mb'] / slow_mb:.2f} |")
    print()
    print(f"goals: ≤ 10 s (got {full['seconds']:.2f} s), ≤ 3× file size "
          f"(got {full['peak_mb'] / size_mb:.2f}×; line by line {slow['peak_mb'] / slow_mb:.2f}×);"
          f" {full['rows']:,} samples imported")
    print(f"find_events on a 1-hour 100 Hz drive (60 crossings): {events['seconds']:.2f} s, "
          f"{events['rows']} events found (goal ≤ 2 s)")
    if not args.keep:
        path.unlink()
        slow_path.unlink()
        tmp.rmdir()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

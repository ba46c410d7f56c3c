"""Benchmark: fullcar.sweep on a Dask LocalCluster beside the same sweep run locally.

Run:  python bench/bench_dask.py [--scenarios 2000] [--repeats 3] [--workers 2]

The sweep: random FL and FR pressures (1.2–3.0 bar), 10 s at 1 kHz, unilateral tyres, every
metric. The cluster: ``--workers`` one-thread process workers on this machine (a
``LocalCluster``, started before the clock runs). Runs alternate local, cluster, local, … so
both see the same phases of a machine whose speed wanders. Printed: each run's wall time, the
medians, per-core throughput (scenarios per second per core: the local sweep uses the
machine's cores, the cluster one core per worker) and their ratio (goal ≤ 1.2), and that the
tables are equal. The cluster's first sweep is timed apart: it includes the workers' warm-up
(numba's machine code loaded from its cache, the metrics' weights), which a long-lived
cluster pays once.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import fullcar
from fullcar.analysis.sweep import sweep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args(argv)
    import distributed

    base = fullcar.Scenario()
    grid = {"pressure_FL": [1.2, 3.0], "pressure_FR": [1.2, 3.0]}
    kwargs = dict(duration=10.0, samples=args.scenarios, seed=1)
    sweep(base, grid, **{**kwargs, "samples": 4})          # this process's kernels loaded
    cores = os.cpu_count() or 1
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                  processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        t0 = time.perf_counter()
        first = sweep(base, grid, client=client, **kwargs)
        t_first = time.perf_counter() - t0
        local_t, cluster_t = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            local = sweep(base, grid, **kwargs)
            local_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            remote = sweep(base, grid, client=client, **kwargs)
            cluster_t.append(time.perf_counter() - t0)
            assert remote.equals(local) and first.equals(local), "cluster and local differ"
    n = args.scenarios
    t_local, t_cluster = statistics.median(local_t), statistics.median(cluster_t)
    per_core_local = n / (t_local * cores)
    per_core_cluster = n / (t_cluster * args.workers)
    print(f"{n:,} scenarios, 10 s at 1 kHz, unilateral, all metrics; {cores} cores")
    print(f"local sweep ({cores} cores):      " + ", ".join(f"{t:.2f}" for t in local_t)
          + f" s; median {t_local:.2f} s, {per_core_local:.0f} scenarios/s per core")
    print(f"LocalCluster ({args.workers} × 1 thread): " + ", ".join(f"{t:.2f}" for t in cluster_t)
          + f" s; median {t_cluster:.2f} s, {per_core_cluster:.0f} scenarios/s per core")
    print(f"cluster's first sweep (workers warming up): {t_first:.2f} s")
    print(f"per-core throughput, local / cluster: {per_core_local / per_core_cluster:.2f} "
          "(goal ≤ 1.2); tables equal")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

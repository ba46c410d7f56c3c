"""
A pressure sweep on a Dask cluster
==================================

:func:`fullcar.sweep` runs a grid of scenarios in chunks and returns one row of metrics per
scenario. With ``client=`` it runs the chunks on a ``dask.distributed`` cluster; here a
``LocalCluster`` of two one-thread workers inside this process (``processes=False``: the
documentation's build runs this script inside Sphinx, where process workers took minutes to
start and stop). A lab gives its own scheduler instead — ``Client("tcp://HOST:8786")``, or
``fullcar sweep sweep.json -o results.csv --scheduler tcp://HOST:8786`` — whose workers are
processes on other machines; ``bench/bench_dask.py`` measures process workers beside the
local sweep. The same grid runs locally too, and the two tables are equal.

The grid: FL × FR pressures 1.2–3.0 bar, 9 × 9, 15 km/h over the seed's bump, 1 kHz,
unilateral tyres.
"""

import time

import matplotlib.pyplot as plt
import numpy as np
from dask.distributed import Client, LocalCluster

import fullcar

base = fullcar.Scenario(speed_kmh=15.0, road=fullcar.Bump())
p = np.linspace(1.2, 3.0, 9)
grid = {"pressure_FL": p, "pressure_FR": p}

# %%
# The sweep, on the cluster and locally
# -------------------------------------
# With process workers (``processes=True``, Dask's default) Dask starts new Python
# processes, which import this script: the ``__main__`` guard keeps the sweep to the parent.

if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        start = time.perf_counter()
        on_cluster = fullcar.sweep(base, grid, client=client)
        print(f"cluster: {len(on_cluster)} scenarios in {time.perf_counter() - start:.1f} s "
              "")
    start = time.perf_counter()
    local = fullcar.sweep(base, grid)
    print(f"local:   {len(local)} scenarios in {time.perf_counter() - start:.1f} s")
    cols = ["energy", "delta_pct", "iso_aw"]
    print("tables equal:", np.allclose(local[cols].to_numpy(), on_cluster[cols].to_numpy(),
                                       rtol=1e-12))
    print(on_cluster.head())

# %%
# The energy change over FL × FR
# ------------------------------

if __name__ == "__main__":
    table = on_cluster.pivot(index="pressure_FR", columns="pressure_FL", values="delta_pct")
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    mesh = ax.pcolormesh(table.columns, table.index, table.to_numpy(), shading="nearest",
                         cmap="RdBu_r")
    fig.colorbar(mesh, label="Δ energy against 2.3/2.3 bar (%)")
    ax.set_xlabel("FL pressure (bar)")
    ax.set_ylabel("FR pressure (bar)")
    ax.set_title("body_acc_FL energy, 15 km/h, the seed's bump", fontsize=9)
    fig.tight_layout()
    plt.show()

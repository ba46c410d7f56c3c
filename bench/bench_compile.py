"""The first start's compile, measured (issue 34 item 1): how long numba takes to compile the
solver's kernels on this machine, by stage (linear solver, contact solver) and by function
(its own time, callees' taken out), in a fresh numba cache so nothing is loaded.

    python bench/bench_compile.py            # ~100 s of one core on a 2-core machine

Prints the wall and CPU seconds of each stage, the ten functions that take longest to
compile, and then the time a later start takes to load the same kernels from the cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from fullcar.compiling import COMPILE_OPT  # noqa: E402  (no numba: the children compile)

CHILD = r"""
import collections, resource, sys, time
from numba.core import event
import fullcar.compiling as compiling

stack, own, count = [], collections.Counter(), collections.Counter()
class Own(event.Listener):
    def on_start(self, ev):
        stack.append([time.perf_counter(), 0.0])
    def on_end(self, ev):
        start, inner = stack.pop()
        took = time.perf_counter() - start
        d = ev.data["dispatcher"].py_func
        name = f"{d.__module__.replace('fullcar.solver._kernels.', '')}.{d.__name__}"
        own[name] += took - inner
        count[name] += 1
        if stack:
            stack[-1][1] += took
event.register("numba:compile", Own())
lines = []
cpu0 = resource.getrusage(resource.RUSAGE_SELF).ru_utime
def report(line):
    if line.startswith("stage"):
        cpu = resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu0
        print(f"  stage {line.split()[1]:8s} done at {float(line.split()[2]):6.1f} s wall, "
              f"{cpu:6.1f} s CPU", flush=True)
total = compiling.compile_stages(report)
print(f"  {sum(count.values())} specializations compiled in {total:.1f} s")
print("  longest to compile (own time, callees excluded):")
for name, s in own.most_common(10):
    many = f" ({count[name]} specializations)" if count[name] > 1 else ""
    print(f"    {s:6.1f} s  {name}{many}")
"""

LOAD = r"""
import time
t = time.perf_counter()
import fullcar
t_import = time.perf_counter() - t
print(f"  a later start: import {t_import:.1f} s, kernels loaded in {fullcar.warm_up():.2f} s")
"""


def main() -> int:
    os.chdir(ROOT)
    print(os.popen("uptime").read().strip())
    with tempfile.TemporaryDirectory(prefix="fullcar-bench-compile-") as cache:
        # (at the level the first start's compile uses: fullcar.compiling.COMPILE_OPT)
        env = {**os.environ, "NUMBA_CACHE_DIR": cache,
               "NUMBA_OPT": os.environ.get("NUMBA_OPT", COMPILE_OPT),
               "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT),
                                                            os.environ.get("PYTHONPATH")]))}
        print(f"a fresh numba cache ({cache}):")
        subprocess.run([sys.executable, "-c", CHILD], env=env, check=True)
        subprocess.run([sys.executable, "-c", LOAD], env=env, check=True)
    print(os.popen("uptime").read().strip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: fullcar.simulate against loops over scipy.signal.lsim, python-control and
solve_ivp.

Run:  python bench/bench_simulate.py            (pip install -e '.[bench]' for python-control)
      python bench/bench_simulate.py --quick    (smaller, for a smoke test)

Every case simulates 10 s at 1 kHz with one output, the seed's sensor ``body_acc_FL``, over the
seed's bump, with the default unilateral tyre (most scenarios leave the road):
  (a) interactive: the four Table 3 scenarios at 15 km/h, repeated (a re-run takes the
      systems, contact states and road inputs it built from caches) and never seen before;
  (b) sweep: 2,000 scenarios, random pressures 1.2–3.0 bar and speeds 8–30 km/h;
  (c) one scenario alone, repeated (as a re-run), and one never seen before (nothing cached);
  (d) two-slope dampers (rebound 2.5× compression, MODEL.md "Dampers: compression and
      rebound"): (a) and (b) again with that car, beside the symmetric times, against a
      solve_ivp loop with the two-slope damper written by hand (lsim cannot switch slopes).
Baselines: a loop over scipy.signal.lsim (and python-control) on the same systems and road —
the seed's linear model, which is what those tools can do, checked against fullcar with
contact="linear" — and a loop over scipy.integrate.solve_ivp with the max(0, ·) tyre, the tool
a user would otherwise need for lift-off, checked against fullcar's unilateral result. Wall
times are medians of repeats; baselines are timed on a subset in (b), compared per scenario.
Peak memory is the process's peak RSS growth during (b), read from /proc (Linux).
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
import scipy.integrate
import scipy.signal

import fullcar
from fullcar.model.equations import output_matrices
from fullcar.model.road import wheel_inputs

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
        u = wheel_inputs([s.road], s.vehicle.wheel_y[None], np.array([s.speed]),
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


def run_fullcar(scenarios, contact="unilateral"):
    scenarios = [s.with_(contact=contact) for s in scenarios]
    return fullcar.simulate(scenarios, fs=FS, duration=DURATION, outputs=[OUTPUT])[OUTPUT]


def _corner_rows(v) -> np.ndarray:
    """T (4, 7): T q = z_s + a_i θ + b_i φ − z_u,i, minus each corner's deflection."""
    rows = np.zeros((4, 7))
    rows[:, 0], rows[:, 1], rows[:, 2] = 1.0, v.corner_x, v.corner_y
    rows[np.arange(4), 3 + np.arange(4)] = -1.0
    return rows


def run_solve_ivp(t, systems, scenarios):
    """The unilateral tyre by hand: the linear model plus, on each wheel, the correction
    max(0, F0 + f_lin) − F0 − f_lin of the tyre force; with two-slope dampers, the rebound
    slope's extra force (c_rebound − c) v on each corner while it extends (v = −T q̇ < 0);
    the road linear between samples."""
    ys = []
    for (a, b, _c, _d, u), s in zip(systems, scenarios):
        f0 = s.vehicle.static_wheel_loads()
        kt = s.tyre_stiffness
        mu = s.vehicle.unsprung_masses
        corner = _corner_rows(s.vehicle)
        extra_c = s.vehicle.damper_rebound - s.vehicle.damper_compression
        minv = 1.0 / np.array([s.vehicle.ms, s.vehicle.Ip, s.vehicle.Ir, *mu])

        def rhs(tk, x, a=a, b=b, u=u, f0=f0, kt=kt, mu=mu, corner=corner, extra_c=extra_c,
                minv=minv):
            z_r = np.array([np.interp(tk, t, u[:, i]) for i in range(4)])
            f_lin = kt * (z_r - x[3:7])
            dx = a @ x + b @ z_r
            dx[10:14] += (np.maximum(0.0, f0 + f_lin) - f0 - f_lin) / mu
            if extra_c.any():
                extension = corner @ x[7:]        # −v: positive while the corner extends
                dx[7:] -= minv * (corner.T @ (extra_c * np.maximum(extension, 0.0)))
            return dx

        sol = scipy.integrate.solve_ivp(rhs, (t[0], t[-1]), np.zeros(14), method="DOP853",
                                        rtol=1e-8, atol=1e-10, max_step=5e-3, t_eval=t)
        acc = a[7:10] @ sol.y                      # body rows: no tyre or road terms
        if extra_c.any():                          # … but the rebound slope's extra force
            extension = np.maximum(corner @ sol.y[7:], 0.0)
            acc -= minv[:3, None] * (corner.T[:3] @ (extra_c[:, None] * extension))
        ys.append(acc[0] + s.vehicle.l1 * acc[1] + s.vehicle.wf / 2 * acc[2])
    return np.stack(ys)


def _median_time(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def _check(name, got, ref, tol=1e-6):
    err = np.abs(got - ref).max() / np.abs(ref).max()
    if err > tol:
        raise SystemExit(f"{name} disagrees with fullcar: max relative error {err:.2e}")
    return err


def _random_scenarios(n, seed=0):
    rng = np.random.default_rng(seed)
    return [fullcar.Scenario(pressures=tuple(rng.uniform(1.2, 3.0, 4)),
                             speed_kmh=float(rng.uniform(8.0, 30.0))) for _ in range(n)]


TWO_SLOPE = fullcar.Vehicle(cf_rebound=2.5 * 3924.0, cr_rebound=2.5 * 2943.0)


def _two_slope_rows(scen_a, scen_b, t_sym_a, per_sym_b, reps, lsim_a, lsim_b) -> list[tuple]:
    """(d): the Table 3 cases and the random scenarios with rebound 2.5× compression, against
    solve_ivp with the two slopes and against (a)'s and (b)'s lsim times (``lsim_a`` s for the
    four, ``lsim_b`` s per scenario: lsim cannot switch slopes, the goals are set on them)."""
    two_a = [s.with_(vehicle=TWO_SLOPE) for s in scen_a]
    run_fullcar(two_a)
    t_two_a, y_two_a = _median_time(lambda: run_fullcar(two_a), reps)
    t, sys_a = _systems(two_a[:1])
    t_ivp, y_ivp = _median_time(lambda: run_solve_ivp(t, sys_a, two_a[:1]), 1)
    err = _check("solve_ivp (d), two-slope dampers", y_ivp[0], y_two_a[0], tol=2e-3)
    two_b = [s.with_(vehicle=TWO_SLOPE) for s in scen_b]
    t0 = time.perf_counter()
    run_fullcar(two_b)
    per_two_b = (time.perf_counter() - t0) / len(two_b)
    print(f"(d) two-slope dampers: Table 3 {t_two_a * 1e3:.2f} ms (symmetric "
          f"{t_sym_a * 1e3:.2f} ms, {t_two_a / t_sym_a:.1f}×); {len(two_b):,} random scenarios "
          f"{per_two_b * 1e3:.3f} ms each (symmetric {per_sym_b * 1e3:.3f} ms, "
          f"{per_two_b / per_sym_b:.1f}×); vs solve_ivp: max error {err:.1e} of the peak")
    case_a, case_b = ("(d) 4 Table 3 scenarios, two-slope dampers",
                      f"(d) {len(two_b):,} random scenarios, two-slope dampers")
    return [(case_a, "scipy.signal.lsim loop, (a)'s (linear tyre, one slope)", lsim_a, t_two_a),
            (case_a, "solve_ivp loop, unilateral tyre, two-slope dampers (1 timed, ×4)",
             4 * t_ivp, t_two_a),
            (case_b, "scipy.signal.lsim loop, (b)'s (per scenario, linear tyre, one slope)",
             lsim_b, per_two_b),
            (case_b, "solve_ivp loop, unilateral tyre, two-slope dampers (1 timed)", t_ivp,
             per_two_b)]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="200 scenarios in (b), fewer repeats")
    ap.add_argument("--subset", type=int, default=20, help="lsim scenarios timed in (b)")
    ap.add_argument("--ivp-subset", type=int, default=2, help="solve_ivp scenarios timed")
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
    reps = 5 if args.quick else 21
    t_full, y_full = _median_time(lambda: run_fullcar(scen_a), reps)
    t_lin, y_lin = _median_time(lambda: run_fullcar(scen_a, "linear"), reps)
    t_lsim, y_lsim = _median_time(lambda: run_lsim(t, sys_a), 3)
    _check("lsim (a)", y_lsim, y_lin)
    case_a = "(a) 4 Table 3 scenarios"
    rows.append((case_a, "scipy.signal.lsim loop (linear tyre)", t_lsim, t_full))
    if control_version:
        t_ctl, y_ctl = _median_time(lambda: run_control(t, sys_a), 3)
        _check("control (a)", y_ctl, y_lin)
        rows.append((case_a, "control.forced_response loop (linear tyre)", t_ctl, t_full))
    t_ivp, y_ivp = _median_time(lambda: run_solve_ivp(t, sys_a[:1], scen_a[:1]), 1)
    err_a = _check("solve_ivp (a)", y_ivp[0], y_full[0], tol=2e-3)
    rows.append((case_a, "solve_ivp loop, unilateral tyre (1 timed, ×4)", 4 * t_ivp, t_full))
    # The same four as a first run: each repeat a car (pressures 1e-6 bar apart) and a speed
    # never used before, so neither the systems, the contact states nor the road inputs come
    # from the caches a re-run takes them from.
    fresh_a = iter([[fullcar.Scenario(pressures=tuple(x + 1e-6 * (i + 1) for x in p),
                                      speed_kmh=15.0 + 1e-6 * (i + 1)) for p in TABLE3]
                    for i in range(reps)])
    t_fresh_a, _ = _median_time(lambda: run_fullcar(next(fresh_a)), reps)
    rows.append((case_a + ", nothing cached", "scipy.signal.lsim loop (linear tyre)", t_lsim,
                 t_fresh_a))
    print(f"(a) fullcar with contact='linear': {t_lin * 1e3:.2f} ms (unilateral "
          f"{t_full * 1e3:.2f} ms); unilateral vs solve_ivp: max error {err_a:.1e} of the peak")

    # (b) sweep of random pressures and speeds
    n_b = 200 if args.quick else 2000
    scen_b = _random_scenarios(n_b)
    rss0 = _current_rss_mb()
    t0 = time.perf_counter()
    y_b = run_fullcar(scen_b)
    t_sweep = time.perf_counter() - t0
    peak_mb = _peak_rss_mb() - rss0
    lifted = fullcar.simulate(scen_b[:200], fs=FS, duration=DURATION,
                              outputs=[OUTPUT]).lifted.mean()
    pick = np.linspace(0, n_b - 1, args.subset).astype(int)
    sub = [scen_b[i] for i in pick]
    t, sys_b = _systems(sub)
    t_lsim_b, y_lsim_b = _median_time(lambda: run_lsim(t, sys_b), 1)
    _check("lsim (b)", y_lsim_b, run_fullcar(sub, "linear"))
    per_full = t_sweep / n_b
    case_b = f"(b) {n_b:,} random scenarios"
    rows.append((case_b, "scipy.signal.lsim loop (per scenario, linear tyre)",
                 t_lsim_b / len(sub), per_full))
    ivp_pick = pick[:args.ivp_subset]
    t_ivp_b, y_ivp_b = _median_time(
        lambda: run_solve_ivp(t, sys_b[:len(ivp_pick)], sub[:len(ivp_pick)]), 1)
    _check("solve_ivp (b)", y_ivp_b, y_b[ivp_pick], tol=2e-3)
    rows.append((case_b, "solve_ivp loop, unilateral tyre (per scenario)",
                 t_ivp_b / len(ivp_pick), per_full))

    # (c) one scenario alone
    one = [fullcar.Scenario()]
    t_one, _ = _median_time(lambda: run_fullcar(one), reps)
    t_one_lsim, _ = _median_time(lambda: run_lsim(*_systems(one)), 3)
    rows.append(("(c) 1 scenario", "scipy.signal.lsim (linear tyre)", t_one_lsim, t_one))
    # A scenario never seen before (the dashboard's current setting after a slider move):
    # its contact states' one-step maps are built on the way, nothing comes from a cache.
    fresh = iter(_random_scenarios(reps, seed=7))
    t_new, _ = _median_time(lambda: run_fullcar([next(fresh)]), reps)
    rows.append(("(c) 1 new scenario (no cache)", "scipy.signal.lsim (linear tyre)",
                 t_one_lsim, t_new))

    rows += _two_slope_rows(scen_a, scen_b, t_full, per_full, reps, t_lsim,
                            t_lsim_b / len(sub))

    print()
    print("| case | baseline | baseline | fullcar.simulate (unilateral) | speed-up |")
    print("|---|---|---:|---:|---:|")
    for case, base, tb, tf in rows:
        print(f"| {case} | {base} | {tb * 1e3:.2f} ms | {tf * 1e3:.3f} ms | {tb / tf:.0f}× |")
    print()
    print(f"(b) {n_b:,} scenarios × {DURATION:g} s at {FS:g} Hz ({100 * lifted:.0f} % leave the "
          f"road): {t_sweep:.2f} s wall, peak memory growth {peak_mb:.0f} MB (output alone "
          f"{y_b.nbytes / 1e6:.0f} MB)")
    print("goals: (a) ≥ 30× lsim; (b) ≥ 40× lsim per scenario; (c) ≤ 2 ms; (d) the same goals "
          "as (a) and (b) against lsim's times")


if __name__ == "__main__":
    sys.exit(main())

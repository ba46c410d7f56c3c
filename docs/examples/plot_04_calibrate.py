"""
Calibrate a car to drives at gauged pressures
=============================================

A lab's car is not the seed's Table 1. Here the "lab car" has springs, dampers and tyres
10–15 % off Table 1, and three drives over a 3 cm bump at 10, 15 and 22 km/h, at gauged
pressures of 2.3 bar, are **generated with** :func:`fullcar.simulate` (the model itself:
this shows the method, not a measurement), recorded at 500 Hz with noise.

:func:`fullcar.calibrate` fits what the drives determine (``fit="auto"``), each crossing's
speed and arrival with it; the sprung mass is given (a weighbridge's): scaling every mass,
spring and damper together changes no acceleration, so the overall scale is not observable.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import fullcar

truth = fullcar.Vehicle(kf=0.85 * 36297, cf=1.1 * 3924, ktf=0.9 * 182470, kr=1.1 * 19620)
bump = fullcar.Bump(height=0.03)
speeds = (10.0, 15.0, 22.0)
rng = np.random.default_rng(3)
folder = Path(tempfile.mkdtemp())
recordings = []
for v in speeds:
    sc = fullcar.Scenario(vehicle=truth, speed_kmh=v, t_start=1.0, road=bump)
    r = fullcar.simulate(sc, fs=1000.0, duration=5.0, outputs=["body_acc_FL"])
    acc = r["body_acc_FL"][0, ::2]
    acc = acc + 0.03 * np.abs(acc).max() * rng.standard_normal(acc.size) + fullcar.GRAVITY
    path = folder / f"drive_{v:g}kmh.csv"       # as a logger writes it: time, az
    path.write_text("time (s),az (m/s^2)\n"
                    + "\n".join(f"{a:.4f},{b:.6f}" for a, b in zip(r.t[::2], acc)))
    recordings.append(fullcar.read_recording(path))

base = fullcar.Scenario(vehicle=fullcar.Vehicle(ms=truth.ms), speed_kmh=14.0, road=bump)
cal = fullcar.calibrate(recordings, base, "auto")
print(cal.name)
for row in cal.table():
    true = getattr(truth, row["name"])
    print(f"  {row['name']:>4}: {row['value']:9.5g} (95 %: {row['low']:.5g}–{row['high']:.5g}; "
          f"Table 1 {row['base']:.5g}; true {true:.5g})")
# kr is left at Table 1's value although the lab car's is 10 % stiffer: these drives do not
# determine it, and the calibration says so rather than guessing.
print("  speeds:", ", ".join(f"{s.value:.2f} km/h" for s in cal.speeds))
if cal.misfit is not None:
    print(" ", cal.misfit.words("The calibrated model"))
for note in [*cal.undetermined, *cal.warnings]:
    print("  !", note)

# %%
# Each parameter against the truth
# --------------------------------

rows = cal.table()
names = [row["name"] for row in rows]
fig, ax = plt.subplots(figsize=(6.5, 3.2))
x = np.arange(len(rows))
rel = lambda v, row: 100 * (v / row["base"] - 1)  # noqa: E731
ax.errorbar(x, [rel(row["value"], row) for row in rows],
            yerr=[[rel(row["value"], row) - rel(row["low"], row) for row in rows],
                  [rel(row["high"], row) - rel(row["value"], row) for row in rows]],
            fmt="o", capsize=3, label="calibrated, 95 % interval")
ax.plot(x, [rel(getattr(truth, n), row) for n, row in zip(names, rows)], "x", ms=9,
        label="the lab car (truth)")
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(x, names)
ax.set_ylabel("change from Table 1 (%)")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# The first crossing, before and after
# ------------------------------------

fig, ax = plt.subplots(figsize=(6.5, 3))
ax.plot(cal.t, cal.measured, color="0.4", lw=0.8, label="recording (high-passed)")
ax.plot(cal.t, cal.before, "--", color="C1", label="Table 1's car")
ax.plot(cal.t, cal.after, color="C0", lw=1.5, label="calibrated car")
ax.set_xlabel("time (s)")
ax.set_ylabel("body_acc_FL (m/s²)")
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()

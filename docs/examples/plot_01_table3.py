"""
Reproduce the seed's Table 3
============================

The seed (Hamed, Tesfa, Gu and Ball) drove a right-hand-drive 2003 VW Polo over a bump with
one or both front tyres at 1.5 bar instead of 2.3 bar (cases A–D) and reported the change of
the front-left body acceleration's signal energy against case A: +30.5 % (B, passenger wheel
FL), +27.0 % (C, driver wheel FR), +28.2 % (D, both front).

This script simulates the four cases with the defaults of :doc:`/model` (15 km/h, a half-sine
bump 0.05 m × 0.45 m, 1 kHz, ``body_acc_FL``, Magic Formula tyre law), with the default
unilateral tyre (a tyre only pushes) and with the seed's linear tyre, and draws the energy
changes beside the seed's figures. ``fullcar reproduce`` prints the same table.
"""

import matplotlib.pyplot as plt
import numpy as np

import fullcar
from fullcar.seed.cases import table3_cases

cases = table3_cases()                      # A–D, pressures FL FR RL RR in bar
deltas = {}
traces = {}
for contact in ("unilateral", "linear"):
    scenarios = [fullcar.Scenario(pressures=c.pressures, speed_kmh=15.0, road=fullcar.Bump(),
                                  contact=contact, name=c.label) for c in cases]
    r = fullcar.simulate(scenarios, fs=1000.0, outputs=["body_acc_FL"])
    acc = r["body_acc_FL"]                  # (4, T) m/s²
    energy = fullcar.signal_energy(acc, r.fs)       # (4,) (m/s²)²·s
    deltas[contact] = [fullcar.energy_delta_pct(e, energy[0]) for e in energy[1:]]
    traces[contact] = (r.t, acc)
    print(f"{contact:>10}: case A energy {energy[0]:.2f} (m/s²)²·s; "
          + ", ".join(f"{c.label} {d:+.1f} %" for c, d in zip(cases[1:], deltas[contact])))
    for w in r.warnings()[:2]:
        print("            ", w)

# %%
# The energy changes beside the seed's
# ------------------------------------
# The model's deltas are negative at 15 km/h with either tyre; the seed's are about +30 %.
# :doc:`/model` explains why (a softer tyre lowers ``|H|`` above ≈ 2.7 Hz, where this bump
# puts most of its energy) and which of the seed's open settings could move them.

labels = [c.label for c in cases[1:]]
x = np.arange(len(labels))
fig, ax = plt.subplots(figsize=(6.5, 3.5))
ax.bar(x - 0.25, deltas["unilateral"], 0.25, label="model, unilateral tyre")
ax.bar(x, deltas["linear"], 0.25, label="model, linear tyre (the seed's)")
ax.bar(x + 0.25, [c.reported_delta_pct for c in cases[1:]], 0.25, label="seed reported")
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(x, [f"{c.label}: {c.description}" for c in cases[1:]], fontsize=8)
ax.set_ylabel("Δ energy against A (%)")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# The front-left body acceleration, cases A and D
# -----------------------------------------------
# With the unilateral tyre the wheels leave the road over this bump; the linear tyre pulls
# them down instead, which overstates the peak.

fig, ax = plt.subplots(figsize=(6.5, 3.2))
for contact, style in (("unilateral", "-"), ("linear", "--")):
    t, acc = traces[contact]
    ax.plot(t, acc[0], style, lw=1, label=f"A, {contact}")
    ax.plot(t, acc[3], style, lw=1, label=f"D, {contact}")
ax.set_xlim(0.3, 1.6)
ax.set_xlabel("time (s)")
ax.set_ylabel("body_acc_FL (m/s²)")
ax.legend(fontsize=8, ncol=2)
fig.tight_layout()
plt.show()

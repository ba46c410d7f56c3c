"""
Read a recording and find its bump crossings
============================================

Two recordings: the example shipped in ``static/example_drive.csv`` (a synthetic IEPE
accelerometer's DAQ export — a preamble, semicolons, decimal commas, millivolts at the seed's
4.986 mV per m/s²; made by ``fullcar/seed/example.py``, not a measurement), and a phone's
export written here: a minute of driving with three crossings of a 2 cm bump at 10, 15 and
20 km/h, 100 Hz, the phone pitched 25° in its mount, gravity in every axis. The crossings'
signals come from :func:`fullcar.simulate` (the model itself, not a measurement), with road
wander and white sensor noise added.

:func:`fullcar.read_recording` says what it guessed in ``warnings``;
:func:`fullcar.find_events` finds each crossing, its front axle's arrival and the speed from
the delay between the axles' hits (wheelbase / delay).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import fullcar

ROOT = Path(fullcar.__file__).resolve().parents[1]
rec = fullcar.read_recording(ROOT / "static" / "example_drive.csv")
print(f"{rec.name}: {rec.duration:.2f} s at {rec.fs:g} Hz from column '{rec.acc_column}'")
for w in rec.warnings:
    print("  -", w)
events = fullcar.find_events(rec)
for ev in events:
    speed = "—" if ev.speed_kmh is None else f"{ev.speed_kmh:.1f} km/h"
    print(f"  crossing at {ev.t:.2f} s (front axle), speed {speed}, peak {ev.peak:.2f} m/s²")

# %%
# A phone's minute of driving
# ---------------------------
# Each crossing is one simulation of the bump, laid into the drive where the front axle
# arrives; the vertical (gravity plus the body's acceleration) is split between the phone's
# x and z axes by its 25° pitch.

fs, duration = 100.0, 60.0
speeds, arrivals = (10.0, 15.0, 20.0), (12.0, 31.0, 47.0)
rng = np.random.default_rng(0)
n = int(duration * fs)
t = np.arange(n) / fs
wander = np.convolve(rng.standard_normal(n), np.hanning(int(fs / 2)), mode="same")
vertical = 0.08 * wander / wander.std() + 0.05 * rng.standard_normal(n)
crossings = fullcar.simulate(
    [fullcar.Scenario(speed_kmh=v, t_start=0.5, road=fullcar.Bump(height=0.02))
     for v in speeds], fs=fs, duration=4.0, outputs=["body_acc_FL"])
for k, t0 in enumerate(arrivals):
    start = int(round((t0 - 0.5) * fs))
    vertical[start:start + crossings.t.size] += crossings["body_acc_FL"][k]
tilt = np.radians(25.0)
total = fullcar.GRAVITY + vertical
ax_, az_ = total * np.sin(tilt), total * np.cos(tilt)
ay_ = 0.02 * rng.standard_normal(n)
jitter = t + 0.002 * rng.random(n)          # a phone's clock: irregular steps
rows = "\n".join(f"{a:.4f},{x:.5f},{y:.5f},{z:.5f}" for a, x, y, z in
                 zip(jitter, ax_, ay_, az_))
phone = Path(tempfile.mkdtemp()) / "phone_drive.csv"
phone.write_text("time (s),ax (m/s^2),ay (m/s^2),az (m/s^2)\n" + rows + "\n")

rec = fullcar.read_recording(phone)
print(f"{rec.name}: {rec.duration:.1f} s at {rec.fs:g} Hz, vertical from '{rec.acc_column}'")
for w in rec.warnings:
    print("  -", w)
events = fullcar.find_events(rec)
for ev, v, t0 in zip(events, speeds, arrivals):
    print(f"  crossing at {ev.t:.2f} s (made at {t0:g} s), {ev.speed_kmh:.1f} km/h "
          f"(made at {v:g}), confidence {ev.confidence:.2f}")

# %%
# The crossings found
# -------------------

fig, ax = plt.subplots(figsize=(7, 3))
ax.plot(rec.t, rec.acc - np.median(rec.acc), lw=0.6, color="0.3")
for ev in events:
    ax.axvline(ev.t, color="C1", lw=1)
    if ev.t_rear is not None:
        ax.axvline(ev.t_rear, color="C2", lw=1, ls="--")
    if ev.speed_kmh is not None:
        ax.annotate(f"{ev.speed_kmh:.1f} km/h", (ev.t, ax.get_ylim()[1] * 0.8), fontsize=8)
ax.set_xlabel("time (s)")
ax.set_ylabel("vertical acceleration − median (m/s²)")
ax.set_title("front axle (solid) and rear axle (dashed) hits", fontsize=9)
fig.tight_layout()
plt.show()

"""
Estimate a pressure, its interval, and what a drive can detect
==============================================================

A drive with the front-left tyre at 1.7 bar over a 2 cm bump at 12 km/h, recorded at 100 Hz
with 0.05 m/s² of white noise. The "recording" is made here with :func:`fullcar.simulate`
(the model itself; the tests use an independent integrator) and handed to
:func:`fullcar.estimate_pressures` as a phone export would be, with the speed assumed
13 km/h: the speed is fitted with the pressure.

Then :func:`fullcar.detectability`: the smallest pressure drop such a drive reveals with
95 % confidence and 95 % power, against FMVSS 138's and UN R141's warning thresholds (25 %
and 20 % below the placard pressure).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import fullcar
from fullcar.estimation.detectability import detectability_curve

fs, noise = 100.0, 0.05
truth = fullcar.Scenario(pressures=(1.7, 2.3, 2.3, 2.3), speed_kmh=12.0, t_start=1.0,
                         road=fullcar.Bump(height=0.02))
r = fullcar.simulate(truth, fs=1000.0, duration=6.0, outputs=["body_acc_FL"])
t = r.t[::10]
acc = r["body_acc_FL"][0, ::10] + fullcar.GRAVITY
acc = acc + noise * np.random.default_rng(1).standard_normal(acc.size)
path = Path(tempfile.mkdtemp()) / "drive_fl_1p7.csv"
path.write_text("time (s),az (m/s^2)\n" + "\n".join(f"{a:.3f},{b:.5f}" for a, b in zip(t, acc)))
rec = fullcar.read_recording(path)

base = fullcar.Scenario(speed_kmh=13.0, road=fullcar.Bump(height=0.02))  # 2.3 bar, 13 km/h
est = fullcar.estimate_pressures(rec, base, wheels=("FL",))
fl = est.estimates["FL"]
print(f"car assumed: {est.car}")
print(f"FL: {fl.value:.3f} bar, 95 % interval {fl.interval[0]:.3f}–{fl.interval[1]:.3f} "
      f"(true 1.7)")
print(f"speed: {est.speeds[0].value:.2f} km/h (true 12)")
print(f"noise floor {est.noise_rms:.3f} m/s²; residual {est.residual_rms:.3f} m/s²")
for w in est.warnings:
    print("  !", w)

# %%
# The smallest drop a drive reveals
# ---------------------------------
# At the setting of this drive (12 km/h, 2 cm bump, 0.05 m/s² at 100 Hz), one crossing and
# several, and its curve against speed for half, once and twice the noise.

at_placard = base.with_(speed_kmh=12.0)
for n_cross in (1, 4):
    d = fullcar.detectability(at_placard, wheel="FL", noise_rms=noise, fs=fs, events=n_cross)
    regs = ", ".join(f"{k} {v:.2f} bar: {'revealed' if d.reveals(k) else 'not revealed'}"
                     for k, v in d.thresholds_bar.items())
    print(f"{n_cross} crossing(s): smallest drop {d.min_drop_bar:.3f} bar ({regs})")

speeds = np.linspace(6.0, 30.0, 9)
fig, ax = plt.subplots(figsize=(6.5, 3.3))
for scale, style in ((0.5, ":"), (1.0, "-"), (2.0, "--")):
    curve = detectability_curve(at_placard, "FL", speeds, noise_rms=scale * noise, fs=fs)
    ax.plot(speeds, [c.min_drop_bar for c in curve], style, label=f"{scale:g} × 0.05 m/s²")
for k, v in d.thresholds_bar.items():
    ax.axhline(v, color="0.5", lw=0.8)
    ax.annotate(k, (speeds[0], v), fontsize=8, va="bottom")
ax.set_xlabel("speed (km/h)")
ax.set_ylabel("smallest detectable FL drop (bar)")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# The fit
# -------

fig, ax = plt.subplots(figsize=(6.5, 3))
ax.plot(rec.t, fullcar.highpass(rec.acc, rec.fs), lw=0.8, color="0.4",
        label="recording (0.5 Hz high-pass)")
ax.set_xlim(0.5, 3.5)
ax.set_xlabel("time (s)")
ax.set_ylabel("body_acc_FL (m/s²)")
ax.set_title(f"FL estimated {fl.value:.2f} bar [{fl.interval[0]:.2f}, {fl.interval[1]:.2f}]",
             fontsize=9)
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()

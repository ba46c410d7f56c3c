"""Synthetic drives for the event search: crossings of a bump made by the independent
integrator (tests/reference.py), laid into minutes of road and phone noise, the phone tilted,
written as a phone's CSV export."""

import numpy as np

import fullcar
from tests.reference import G_N, reference_body_acc_fl


def crossing(speed_kmh, fs, height=0.02, length=0.45, duration=4.0):
    """body_acc_FL (m/s²) of one crossing, the front wheels reaching the bump at 0.5 s."""
    sc = fullcar.Scenario(speed_kmh=speed_kmh, t_start=0.5,
                          road=fullcar.Bump(height=height, length=length))
    t = np.arange(int(duration * fs)) / fs
    return reference_body_acc_fl(sc, t)


def drive(speeds_kmh=(10.0, 15.0, 20.0), arrivals_s=(12.0, 31.0, 47.0), duration_s=60.0,
          fs=100.0, noise_rms=0.05, road_rms=0.08, seed=0):
    """(t, vertical dynamic acceleration) of a drive with one crossing per speed, the front
    axle arriving at ``arrivals_s``; white sensor noise plus a 0.5–4 Hz road wander."""
    rng = np.random.default_rng(seed)
    n = int(duration_s * fs)
    t = np.arange(n) / fs
    road = np.convolve(rng.standard_normal(n), np.hanning(int(fs / 2)), mode="same")
    acc = road_rms * road / np.std(road) + noise_rms * rng.standard_normal(n)
    for v, t0 in zip(speeds_kmh, arrivals_s):
        seg = crossing(v, fs)
        k = int(round((t0 - 0.5) * fs))
        acc[k:k + seg.size] += seg[:n - k]
    return t, acc


def phone_csv(t, vertical, tilt_deg=25.0, roll_deg=0.0, seed=1):
    """A phone's export ('time,ax,ay,az' in m/s², gravity in it) with the vertical (gravity
    plus ``vertical``) split between its axes by a mount pitched ``tilt_deg`` and rolled
    ``roll_deg``; a little noise on the other axes."""
    rng = np.random.default_rng(seed)
    a = G_N + vertical
    th, ph = np.radians(tilt_deg), np.radians(roll_deg)
    ax = a * np.sin(th) * np.cos(ph) + 0.02 * rng.standard_normal(t.size)
    ay = a * np.sin(ph) + 0.02 * rng.standard_normal(t.size)
    az = a * np.cos(th) * np.cos(ph)
    rows = "".join(f"{ti:.4f},{x:.5f},{y:.5f},{z:.5f}\n" for ti, x, y, z in zip(t, ax, ay, az))
    return ("time (s),ax (m/s^2),ay (m/s^2),az (m/s^2)\n" + rows).encode()

"""Make the example recording shipped in ``static/``: a synthetic drive, honestly labelled.

It is not a measurement: the model's own response to the seed's bump at 14 km/h (unilateral
tyre contact, the default: the wheels leave the road over it), plus the response to an ISO 8608
class A road under all four wheels (added: that road alone never lifts a wheel, so its share is
linear), sensor noise and gravity, written the way an
IEPE accelerometer's DAQ export looks (a preamble, semicolons, decimal commas, millivolts at
the seed's 4.986 mV per m/s²). It lets a new user try the whole measured-data path.

Run: ``python -m fullcar.seed.example static/example_drive.csv``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..model.road import RandomRoad
from ..model.vehicle import GRAVITY
from ..recordings.recording import SEED_SENSITIVITY_MV_PER_MS2
from ..simulation import Scenario, simulate


def example_signal(fs: float = 1000.0, duration: float = 8.0, seed: int = 2026
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(t, body_acc_FL + gravity + noise) in s and m/s²."""
    bump = Scenario(speed_kmh=14.0, t_start=2.0)
    rough = Scenario(speed_kmh=14.0, t_start=0.0,
                     road=RandomRoad("A", length=40.0, seed=seed, tracks="independent"))
    r = simulate([bump, rough], fs=fs, duration=duration, outputs=["body_acc_FL"])
    rng = np.random.default_rng(seed)
    acc = r["body_acc_FL"].sum(axis=0) + GRAVITY + 0.05 * rng.normal(size=r.t.size)
    return r.t, acc


def write_example(path: str | Path) -> Path:
    t, acc = example_signal()
    mv = acc * SEED_SENSITIVITY_MV_PER_MS2
    lines = ["FullCar example recording (synthetic, not a measurement: "
             "see fullcar/seed/example.py)",
             "Sensor: IEPE accelerometer, front-left shock absorber top mount",
             "Sensitivity: 4,986 mV/(m/s²)",
             "Sample rate: 1000 Hz",
             "",
             "Time [s];Accel Z [mV]"]
    lines += [f"{a:.3f};{b:.4f}".replace(".", ",") for a, b in zip(t, mv)]
    out = Path(path)
    out.write_text("\r\n".join(lines) + "\r\n", encoding="utf-8")
    return out


if __name__ == "__main__":
    print(write_example(sys.argv[1] if len(sys.argv) > 1 else "static/example_drive.csv"))

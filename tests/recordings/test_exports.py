"""Issue 28: exports as real apps and loggers write them, generated with their header shapes
and quirks (looked up in public files and the apps' documentation), each read right or
refused for the real reason — never a wrong channel or a wrong clock in silence."""


import numpy as np
import pytest

from fullcar import GRAVITY, RecordingError, read_recording

RNG = np.random.default_rng(28)


def _ride(t, level=GRAVITY):
    """Gravity (or 0) plus a 1.4 Hz body motion and a little sensor noise (m/s²)."""
    return level + 0.6 * np.sin(2 * np.pi * 1.4 * t) + RNG.normal(0, 0.05, t.size)


def test_an_altitude_is_never_the_vertical_and_a_gps_log_is_refused():
    # GPSLogger for Android's CSV: ISO times at 1 Hz, elevation in m, no acceleration at all.
    rows = "".join(f"2023-06-01T10:{k // 60:02d}:{k % 60:02d}.000Z,47.{k:04d},19.{k:04d},"
                   f"{120 + 3 * np.sin(k / 20):.1f},4.0,181.0,{12 + k % 3},9,gps\n"
                   for k in range(600))
    data = "time,lat,lon,elevation,accuracy,bearing,speed,satellites,provider\n" + rows
    with pytest.raises(RecordingError, match=r"no vertical acceleration in this file; .*"
                                             r"'elevation' \(an altitude, by its name\)"):
        read_recording(data.encode(), name="gpslogger.csv")


def test_a_headerless_projection_uses_only_the_acceleration_triplet():
    # No header: epoch ms, latitude, longitude, altitude, then x, y, z of a tilted phone.
    n = 3000
    t = 1_650_000_000_000 + np.arange(n) * 10
    up = _ride(np.arange(n) / 100.0)
    rows = "".join(f"{a},{47.5 + 1e-6 * k:.7f},{19.05 + 1e-6 * k:.7f},{130 + 0.001 * k:.3f},"
                   f"{0.5 * u:.4f},{0.1:.4f},{0.866 * u:.4f}\n"
                   for k, (a, u) in enumerate(zip(t, up)))
    rec = read_recording(rows.encode(), name="headerless.csv")
    assert rec.acc_column == "vertical (projection of column 5, column 6, column 7 on gravity)"
    assert np.mean(rec.acc) == pytest.approx(np.mean(np.hypot(0.5 * up, 0.866 * up)), rel=0.01)

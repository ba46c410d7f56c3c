"""find_events at a low rate (issue 32): a 16.7 Hz recording failed with "window_s must be
between 2 samples (0.12 s) and 5 s, got 0.1", a setting the user never gave."""

import numpy as np
import pytest

import fullcar
from fullcar.recordings.events import find_events


def _recording(fs: float) -> fullcar.Recording:
    t = np.arange(0.0, 30.0, 1.0 / fs)
    acc = 0.02 * np.random.default_rng(1).standard_normal(t.size)
    csv = "t,a\n" + "".join(f"{ti:.4f},{ai:.5f}\n" for ti, ai in zip(t, acc))
    return fullcar.read_recording(csv.encode(), name="phone.csv", unit="m/s²")


def test_the_default_window_follows_a_low_rate():
    rec = _recording(16.7)
    assert abs(rec.fs - 16.7) < 0.05
    assert isinstance(find_events(rec), list)   # no complaint about a setting never given


def test_a_window_too_short_for_the_rate_is_refused_naming_the_rate():
    with pytest.raises(fullcar.FullCarInputError, match=r"16\.7 Hz"):
        find_events(_recording(16.7), window_s=0.1)

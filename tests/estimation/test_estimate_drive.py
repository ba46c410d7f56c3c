"""Issue 14 on recordings made by the independent integrator (tests/reference.py): the
drive fitted with the tyres, intervals that keep their coverage under white and coloured
noise, several crossings in one estimate."""

import functools

import numpy as np
import pytest
import scipy.signal

import fullcar
from tests.reference import reference_body_acc_fl

FS = 500.0
TRUTH = (1.7, 2.3, 2.3, 2.3)


@functools.lru_cache(maxsize=4)
def _clean(speed_kmh=12.0, height=0.02):
    """(t, body_acc_FL) of FL at 1.7 bar over a ``height`` bump, the front axle at 1 s."""
    sc = fullcar.Scenario(pressures=TRUTH, speed_kmh=speed_kmh, t_start=1.0,
                          road=fullcar.Bump(height=height))
    t = np.arange(0, 5.0, 1 / FS)
    return t, reference_body_acc_fl(sc, t)


def _noise(kind, seed, n):
    w = np.random.default_rng(seed).normal(size=n)
    if kind == "ar1":
        w = scipy.signal.lfilter([1.0], [1.0, -0.9], w)
    elif kind == "band":
        w = scipy.signal.sosfilt(scipy.signal.butter(4, (2, 15), "bandpass", fs=FS,
                                                     output="sos"), w)
    return w / np.std(w)


def _recording(kind="white", seed=0, level=0.05, **clean):
    """Gravity, the crossing and noise at ``level`` × the crossing's RMS."""
    t, y = _clean(**clean)
    rms = np.sqrt(np.mean(y[(t > 1.0) & (t < 2.5)] ** 2))
    acc = fullcar.GRAVITY + y + level * rms * _noise(kind, seed, t.size)
    return fullcar.Recording(name="drive.csv", fs=FS, t=t, acc=acc, acc_column="a",
                             channels={}, units={})


def _base(speed_kmh=13.0, height=0.02):
    return fullcar.Scenario(speed_kmh=speed_kmh, road=fullcar.Bump(height=height))


def test_a_13_kmh_assumption_for_a_12_kmh_drive_read_from_csv(tmp_path):
    rec = _recording(seed=3)
    path = tmp_path / "drive.csv"
    path.write_text("t (s),acc_z (m/s^2)\n" + "".join(f"{a:.4f},{b:.6f}\n"
                                                      for a, b in zip(rec.t, rec.acc)))
    est = fullcar.estimate_pressures(fullcar.read_recording(path), _base(13.0))
    fl = est["FL"]
    assert fl.value == pytest.approx(1.7, abs=0.1)
    assert est.speed.value == pytest.approx(12.0, abs=0.3)
    assert fl.interval[0] <= 1.7 <= fl.interval[1]
    assert est.noise_rms is not None and est.misfit is not None and est.misfit < 2.0
    assert est.events_used == 1 and not est.warnings


@pytest.mark.parametrize("kind", ["white", "ar1", "band"])
def test_intervals_keep_their_coverage_without_being_too_wide(kind):
    # 95 % intervals over 100 noise seeds: covering in 90–99 %, their σ no more than twice
    # what the spread of the estimates needs (measured: 97, 93 and 93 of 100; σ 1.03, 0.97
    # and 0.94 × the spread for white, AR(1) ρ = 0.9 and 2–15 Hz band-limited noise).
    values, stds, covered = [], [], 0
    for seed in range(100):
        fl = fullcar.estimate_pressures(_recording(kind, seed), _base(13.0))["FL"]
        values.append(fl.value)
        stds.append(fl.std)
        covered += fl.interval[0] <= 1.7 <= fl.interval[1]
    assert 90 <= covered <= 99, f"{covered} of 100"
    ratio = float(np.mean(stds) / np.std(values))
    assert 0.8 <= ratio <= 2.0, ratio


def test_a_wrong_bump_height_is_warned_about_or_fitted():
    rec = _recording(seed=0)
    wrong = fullcar.estimate_pressures(rec, _base(12.0, height=0.025))
    lo, hi = wrong["FL"].interval
    warned = any("only to" in w and "× its noise" in w for w in wrong.warnings)
    assert warned or lo <= 1.7 <= hi
    fitted = fullcar.estimate_pressures(rec, _base(12.0, height=0.025),
                                        fit=("speed", "bump_height"))
    assert fitted["FL"].value == pytest.approx(1.7, abs=0.1)
    height = fitted.drive["bump_height"]
    assert height.value == pytest.approx(0.02, abs=0.002)
    assert height.interval[0] <= 0.02 <= height.interval[1] or fitted.warnings
    with pytest.raises(fullcar.FullCarInputError, match="only over a Bump"):
        fullcar.estimate_pressures(rec, fullcar.Scenario(road=fullcar.RandomRoad("A", 20.0)),
                                   fit=("bump_length",))


def test_several_crossings_one_estimate():
    # A minute's drive: the same bump crossed at 10, 15 and 20 km/h with FL at 1.7 bar.
    fs, n = 200.0, 12_000
    rng = np.random.default_rng(4)
    t = np.arange(n) / fs
    acc = fullcar.GRAVITY + 0.05 * rng.normal(size=n)
    arrivals = (10.0, 28.0, 46.0)
    for v, t0 in zip((10.0, 15.0, 20.0), arrivals):
        sc = fullcar.Scenario(pressures=TRUTH, speed_kmh=v, t_start=0.5,
                              road=fullcar.Bump(height=0.02))
        seg = reference_body_acc_fl(sc, np.arange(int(5 * fs)) / fs)
        k = int((t0 - 0.5) * fs)
        acc[k:k + seg.size] += seg
    rec = fullcar.Recording(name="minute.csv", fs=fs, t=t, acc=acc, acc_column="a",
                            channels={}, units={})
    base = fullcar.Scenario(speed_kmh=14.0, road=fullcar.Bump(height=0.02))
    both = fullcar.estimate_pressures(rec, base, events="all")
    assert both.events_used >= 3
    assert both["FL"].value == pytest.approx(1.7, abs=0.1)
    found = sorted(s.value for s in both.speeds)
    for v in (10.0, 15.0, 20.0):
        assert min(abs(f - v) for f in found) < 0.5
    one = fullcar.estimate_pressures(rec, base)
    assert both["FL"].std < one["FL"].std     # measured: 0.0058 against 0.0087 bar


def test_a_phones_100_hz_is_not_a_bias():
    # The model is simulated at ≥ 500 Hz and brought to the recording's rate as a sensor
    # samples: simulated at 100 Hz directly, the 2 cm bump at 12 km/h (14 samples) gave FL
    # +0.04 bar; now the low-noise error is 0.001 bar.
    fs = 100.0
    sc = fullcar.Scenario(pressures=TRUTH, speed_kmh=12.0, t_start=1.0,
                          road=fullcar.Bump(height=0.02))
    t = np.arange(0, 5.0, 1 / fs)
    acc = fullcar.GRAVITY + reference_body_acc_fl(sc, t) + 0.005 * _noise("white", 1, t.size)
    rec = fullcar.Recording(name="phone.csv", fs=fs, t=t, acc=acc, acc_column="a",
                            channels={}, units={})
    est = fullcar.estimate_pressures(rec, _base(13.0))
    assert est["FL"].value == pytest.approx(1.7, abs=0.005)
    assert est["FL"].interval[0] <= 1.7 <= est["FL"].interval[1]

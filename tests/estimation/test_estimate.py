"""Pressure estimation on synthetic recordings with known pressures, noise and start times."""

import numpy as np
import pytest

import fullcar
from fullcar.recordings.recording import Recording


def _synthetic(truth, *, start, noise=0.05, fs=500.0, seed=0, signal="body_acc_FL",
               speed=15.0):
    sc = fullcar.Scenario(pressures=truth, speed_kmh=speed, t_start=start)
    r = fullcar.simulate(sc, fs=fs, duration=start + 4.0, outputs=[signal])
    y = r[signal][0]
    crossing = (r.t > start) & (r.t < start + 1.5)
    rms = np.sqrt(np.mean(y[crossing] ** 2))
    y = y + 9.81 + noise * rms * np.random.default_rng(seed).normal(size=y.size)
    return Recording(name="synthetic.csv", fs=fs, t=r.t, acc=y, acc_column="acc",
                     channels={"acc": y}, units={"acc": "m/s²"})


@pytest.mark.parametrize("truth, start, seed", [(1.2, 1.13, 1), (1.8, 0.87, 2), (2.7, 2.41, 3)])
def test_recovers_fl_at_5_percent_noise(truth, start, seed):
    rec = _synthetic((truth, 2.3, 2.3, 2.3), start=start, seed=seed)
    est = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=15.0), wheels=("FL",))
    fl = est["FL"]
    # Measured: errors 0.009–0.022 bar, intervals 0.02–0.075 bar wide, lags within 0.1 ms.
    assert abs(fl.value - truth) <= 0.07
    lo, hi = fl.interval
    assert lo < fl.value < hi and hi - lo < 0.25
    # The start time was not given: the fit found it (base t_start is 0.5 s).
    assert est.lag_s == pytest.approx(start - 0.5, abs=3e-4)
    assert est.fitted.shape == est.measured.shape
    # The model is right here: the misfit test's p-value is uniform on (0, 1), so its 1 %
    # warning may fire by chance (seed 1's quiet stretch is a 2.4σ low draw of its noise:
    # p = 0.003); a gross misfit (p < 1e-4) may not, nor any other warning.
    assert est.misfit_test is not None and est.misfit_test.p_value > 1e-4
    assert not [w for w in est.warnings if "does not explain this recording" not in w]


def test_two_wheels_and_a_warning_when_the_data_cannot_separate_them():
    rec = _synthetic((1.7, 2.1, 2.3, 2.3), start=1.0, seed=5)
    est = fullcar.estimate_pressures(rec, fullcar.Scenario(), wheels=("FL", "FR"))
    assert abs(est["FL"].value - 1.7) <= 0.15 and abs(est["FR"].value - 2.1) <= 0.3
    # Heave is symmetric in FL and FR over a full-width bump: they trade off exactly.
    sym = _synthetic((1.7, 1.7, 2.3, 2.3), start=1.0, seed=6, signal="heave_acc")
    est = fullcar.estimate_pressures(sym, fullcar.Scenario(), wheels=("FL", "FR"),
                                     signal="heave_acc")
    assert any("cannot tell FL and FR apart" in w for w in est.warnings)


def test_a_mismatched_base_scenario_is_reported_not_hidden():
    rec = _synthetic((1.8, 2.3, 2.3, 2.3), start=1.0, noise=1.5, seed=7)
    est = fullcar.estimate_pressures(rec, fullcar.Scenario(), wheels=("FL",))
    assert any("unexplained" in w for w in est.warnings)


def test_wheel_names_validated():
    rec = _synthetic((2.3,) * 4, start=1.0)
    with pytest.raises(ValueError, match="wheels must be some of"):
        fullcar.estimate_pressures(rec, fullcar.Scenario(), wheels=("XX",))


def test_estimate_follows_the_base_scenarios_contact_model():
    # A recording made with the unilateral tyre (the wheels leave the road over the seed's
    # bump at 15 km/h) is fitted well with the unilateral model, and the fit keeps the
    # base scenario's contact setting.
    rec = _synthetic((1.8, 2.3, 2.3, 2.3), start=1.0, seed=7)
    est = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=15.0), wheels=("FL",))
    assert est.scenario.contact == "unilateral"
    assert abs(est["FL"].value - 1.8) <= 0.15
    lin = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=15.0, contact="linear"),
                                     wheels=("FL",))
    assert lin.scenario.contact == "linear"
    assert lin.residual_rms > est.residual_rms


def test_the_drive_speed_is_fitted_when_the_assumed_one_is_off():
    # Issue 14: a 12 km/h drive read with 13 km/h assumed gave FL 1.51 [1.40, 1.62] for 1.7.
    rec = _synthetic((1.7, 2.3, 2.3, 2.3), start=1.0, seed=3, speed=12.0)
    est = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=13.0), wheels=("FL",))
    assert abs(est["FL"].value - 1.7) <= 0.1
    assert est.speed is not None and abs(est.speed.value - 12.0) <= 0.3
    lo, hi = est["FL"].interval
    assert lo <= 1.7 <= hi and est.scenario.speed_kmh == pytest.approx(est.speed.value)
    held = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=13.0), wheels=("FL",),
                                      fit=())
    assert held.speed is None and abs(held["FL"].value - 1.7) > 0.1   # why the speed is fitted
    with pytest.raises(ValueError, match="unknown drive parameter"):
        fullcar.estimate_pressures(rec, fullcar.Scenario(), fit=("mass",))


def test_intervals_cover_the_truth_with_the_speed_assumed_1_kmh_high():
    covered = 0
    for seed in range(20):
        rec = _synthetic((1.7, 2.3, 2.3, 2.3), start=1.0, seed=100 + seed, speed=12.0)
        est = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=13.0),
                                         wheels=("FL",))
        lo, hi = est["FL"].interval
        covered += lo <= 1.7 <= hi
    assert covered >= 18, f"{covered} of 20 intervals cover the truth"


def test_a_wrong_bump_is_warned_about_against_the_noise_floor():
    sc = fullcar.Scenario(pressures=(1.7, 2.3, 2.3, 2.3), speed_kmh=12.0, t_start=1.0,
                          road=fullcar.Bump(height=0.02))
    r = fullcar.simulate(sc, fs=500.0, duration=5.0, outputs=["body_acc_FL"])
    y = r["body_acc_FL"][0]
    rms = np.sqrt(np.mean(y[(r.t > 1.0) & (r.t < 2.5)] ** 2))
    y = y + 9.81 + 0.05 * rms * np.random.default_rng(0).normal(size=y.size)
    rec = Recording(name="drive.csv", fs=500.0, t=r.t, acc=y, acc_column="acc",
                    channels={"acc": y}, units={"acc": "m/s²"})
    right = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=12.0,
                                                             road=fullcar.Bump(height=0.02)))
    assert not right.warnings and abs(right["FL"].value - 1.7) <= 0.05
    wrong = fullcar.estimate_pressures(rec, fullcar.Scenario(speed_kmh=12.0,
                                                             road=fullcar.Bump(height=0.025)))
    lo, hi = wrong["FL"].interval
    warned = any("only to" in w and "× its noise" in w for w in wrong.warnings)
    assert warned or lo <= 1.7 <= hi
    assert warned   # measured: 2.9× the noise floor

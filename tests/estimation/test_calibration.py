"""fullcar.calibrate on drives made by the independent integrator (tests/reference.py) with a
car 10–20 % off Table 1: the parameters recovered within their intervals, what the drives
cannot fix said, the later estimate with the calibrated car right where Table 1's is not."""

import functools

import numpy as np
import pytest

import fullcar
from tests.reference import reference_body_acc_fl

FS = 500.0
BUMP = fullcar.Bump(height=0.03)
LABS_CAR = fullcar.Vehicle(kf=0.85 * 36297, kr=1.15 * 19620, cf=1.1 * 3924, cr=0.9 * 2943,
                           ktf=0.9 * 182470, ktr=1.1 * 182470, Ip=1.15 * 2400, Ir=0.85 * 400)
SPEEDS = (10.0, 15.0, 22.0)


@functools.lru_cache(maxsize=16)
def _clean(car, speed_kmh, pressures=(2.3, 2.3, 2.3, 2.3)):
    sc = fullcar.Scenario(vehicle=car, pressures=pressures, speed_kmh=speed_kmh, t_start=1.0,
                          road=BUMP)
    t = np.arange(0, 6.0, 1 / FS)
    return t, reference_body_acc_fl(sc, t)


def _drive(car, speed_kmh, seed, pressures=(2.3, 2.3, 2.3, 2.3), level=0.03):
    """A phone's recording: gravity, the crossing, white noise at ``level`` × its RMS."""
    t, y = _clean(car, speed_kmh, pressures)
    rms = np.sqrt(np.mean(y[(t > 1.0) & (t < 3.0)] ** 2))
    acc = fullcar.GRAVITY + y + level * rms * np.random.default_rng(seed).normal(size=t.size)
    return fullcar.Recording(name=f"drive_{speed_kmh:g}kmh.csv", fs=FS, t=t, acc=acc,
                             acc_column="acc", channels={}, units={})


BASE = fullcar.Scenario(speed_kmh=14.0, road=BUMP)   # Table 1's car, the speed a guess


def test_a_labs_car_is_recovered_and_what_the_drives_cannot_fix_is_said():
    cal = fullcar.calibrate([_drive(LABS_CAR, v, seed) for seed, v in enumerate(SPEEDS)], BASE)
    # Measured: every fitted value within 1.6 % of the truth, each interval covering it.
    for name, p in cal.parameters.items():
        truth = getattr(LABS_CAR, name)
        assert p.interval[0] <= truth <= p.interval[1], (name, p, truth)
        assert p.value == pytest.approx(truth, rel=0.05), name
    assert {"kf", "kr", "cf", "cr", "ktf", "ktr", "Ip"} <= set(cal.parameters)
    # A bump across both tracks hardly rolls the body: the roll inertia is left, in words.
    assert "Ir" not in cal.parameters and any(w.startswith("Ir ") for w in cal.undetermined)
    assert cal.vehicle.Ir == fullcar.Vehicle().Ir
    for kept in ("ms", "l1", "l2", "wf", "wr"):
        assert getattr(cal.vehicle, kept) == getattr(fullcar.Vehicle(), kept)
    assert [s.value for s in cal.speeds] == pytest.approx(SPEEDS, abs=0.3)
    assert cal.misfit is not None and not cal.misfit.rejects and not cal.warnings
    assert cal.crossings == 3 and "drive_10kmh.csv" in cal.name


def test_a_later_drive_is_estimated_right_with_the_calibrated_car_and_wrong_without():
    # One calibration drive at a gauged low FL pressure rolls the body: then the roll inertia
    # is determined too (measured: every parameter within 2.3 %, Ir 336.7 [331.8, 341.6]
    # for 340), and a later drive's FL estimate lands within 0.006 bar, covered.
    pressures = [(2.3, 2.3, 2.3, 2.3), (1.7, 2.3, 2.3, 2.3), (2.3, 2.3, 2.3, 2.3)]
    drives = [_drive(LABS_CAR, v, seed, pressures=p)
              for seed, (v, p) in enumerate(zip(SPEEDS, pressures))]
    cal = fullcar.calibrate(drives, BASE, scenarios=[BASE.with_(pressures=p) for p in pressures])
    assert "Ir" in cal.parameters and not cal.undetermined
    later = _drive(LABS_CAR, 12.0, seed=11, pressures=(1.8, 2.3, 2.3, 2.3))
    est = fullcar.estimate_pressures(later, BASE.with_(vehicle=cal.vehicle))
    fl = est["FL"]
    assert abs(fl.value - 1.8) <= 0.08 and fl.interval[0] <= 1.8 <= fl.interval[1]
    assert est.car == cal.name and not est.misfit_test.rejects
    table1 = fullcar.estimate_pressures(later, BASE)
    assert table1.car == "Table 1's car, not calibrated"
    # Table 1 assumed: off by more than its interval admits, and the misfit test says so.
    assert not table1["FL"].interval[0] <= 1.8 <= table1["FL"].interval[1]
    assert table1.misfit_test.rejects
    assert any("does not explain this recording" in w for w in table1.warnings)


def test_intervals_cover_the_truth_at_their_nominal_rate():
    # 20 noise seeds, the springs, dampers and front tyre fitted: each parameter's 95 %
    # interval covers the truth in 16–20 of 20 (measured: 18–20 of 20).
    names = ["kf", "kr", "cf", "cr", "ktf"]
    covered = dict.fromkeys(names, 0)
    # The parameters not fitted are the lab car's: only the fitted ones start from Table 1.
    base = BASE.with_(vehicle=LABS_CAR.replace(**{n: getattr(fullcar.Vehicle(), n)
                                                  for n in names}))
    for seed in range(20):
        rec = [_drive(LABS_CAR, v, 100 * seed + i) for i, v in enumerate(SPEEDS)]
        cal = fullcar.calibrate(rec, base, names)
        for n in names:
            lo, hi = cal.parameters[n].interval
            covered[n] += lo <= getattr(LABS_CAR, n) <= hi
    assert all(16 <= c <= 20 for c in covered.values()), covered


def test_both_damper_slopes_where_asked():
    truth = fullcar.Vehicle(cf_rebound=2.5 * 3924.0, cr_rebound=2.5 * 2943.0)
    base = BASE.with_(vehicle=fullcar.Vehicle(cf_rebound=3924.0 * 2, cr_rebound=2943.0 * 2))
    cal = fullcar.calibrate([_drive(truth, v, seed) for seed, v in enumerate(SPEEDS)], base,
                            ["cf", "cr", "cf_rebound", "cr_rebound"])
    for name in ("cf", "cf_rebound", "cr_rebound"):
        assert cal.parameters[name].value == pytest.approx(getattr(truth, name), rel=0.05)


def test_what_a_lab_measures_is_refused_with_the_reason():
    rec = [_drive(LABS_CAR, 15.0, 0)]
    with pytest.raises(fullcar.FullCarInputError, match="overall scale is not observable"):
        fullcar.calibrate(rec, BASE, ["kf", "ms"])
    with pytest.raises(fullcar.FullCarInputError, match="tape"):
        fullcar.calibrate(rec, BASE, ["l1"])
    with pytest.raises(fullcar.FullCarInputError, match="bogus"):
        fullcar.calibrate(rec, BASE, ["kf", "bogus"])
    with pytest.raises(fullcar.FullCarInputError, match="no recording"):
        fullcar.calibrate([], BASE)


def test_the_command_line_calibrates_saves_and_estimates_with_the_car(tmp_path, capsys):
    from fullcar.cli import main

    pressures = [(2.3, 2.3, 2.3, 2.3), (1.7, 2.3, 2.3, 2.3), (2.3, 2.3, 2.3, 2.3)]
    paths = []
    for seed, (v, p) in enumerate(zip(SPEEDS, pressures)):
        rec = _drive(LABS_CAR, v, seed, pressures=p)
        path = tmp_path / f"drive {seed}.csv"
        path.write_text("time (s),acc_z (m/s^2)\n" + "".join(
            f"{a:.4f},{b:.6f}\n" for a, b in zip(rec.t, rec.acc)), encoding="utf-8")
        paths.append(str(path))
    car = tmp_path / "mycar.json"
    args = ["calibrate", *paths, "--mass", "1136", "--speed-kmh", "14", "--bump-height", "0.03",
            "-o", str(car)]
    for p in pressures:
        args += ["--pressures", *map(str, p)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "kf:" in out and "95 %" in out and "explains this recording" in out
    saved = fullcar.Vehicle.load(car)
    assert saved.kf == pytest.approx(LABS_CAR.kf, rel=0.03)
    later = tmp_path / "later.csv"
    rec = _drive(LABS_CAR, 12.0, seed=11, pressures=(1.8, 2.3, 2.3, 2.3))
    later.write_text("time (s),acc_z (m/s^2)\n" + "".join(
        f"{a:.4f},{b:.6f}\n" for a, b in zip(rec.t, rec.acc)), encoding="utf-8")
    assert main(["estimate", str(later), "--vehicle", str(car), "--speed-kmh", "13",
                 "--bump-height", "0.03"]) == 0
    out = capsys.readouterr().out
    assert "car: the car calibrated on drive 0.csv, drive 1.csv, drive 2.csv" in out
    fl = float(out.split("FL: ")[1].split(" bar")[0])
    assert abs(fl - 1.8) <= 0.08
    assert main(["calibrate", paths[0], "--fit", "ms"]) != 0   # refused, with the reason
    assert "overall scale is not observable" in capsys.readouterr().err

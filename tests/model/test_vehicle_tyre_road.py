"""Vehicle records, tyre laws and road features."""

import json
import re

import numpy as np
import pytest

import fullcar
from fullcar.model.tyre import P_MAX_BAR


def test_table1_defaults_and_static_loads(table1):
    assert (table1.ms, table1.mf, table1.mr, table1.Ir, table1.Ip) == (1136, 63, 60, 400, 2400)
    assert (table1.kf, table1.kr, table1.ktf, table1.cf, table1.cr) == (36297, 19620, 182470,
                                                                        3924, 2943)
    loads = table1.static_wheel_loads()
    # MODEL.md: front ≈ 3.90 kN, rear ≈ 2.88 kN; and they carry the whole car's weight.
    assert loads[0] == pytest.approx(3900, abs=10) and loads[2] == pytest.approx(2880, abs=10)
    total = (table1.ms + 2 * table1.mf + 2 * table1.mr) * fullcar.GRAVITY
    assert loads.sum() == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("field, value, words", [
    ("ms", 0.0, "ms must be ≥ 1 kg"), ("Ip", -5.0, "Ip must be ≥ 0.1"), ("l1", 0.0, "l1"),
    ("ktr", -1.0, "ktr"), ("cf", -1.0, "cf must be ≥ 0"), ("ctr", -0.1, "ctr"),
    ("wf", float("inf"), "wf must be finite"), ("kr", "stiff", "kr must be a number"),
])
def test_vehicle_validation_names_field_and_value(field, value, words):
    with pytest.raises(ValueError, match=re.escape(words)) as info:
        fullcar.Vehicle(**{field: value})
    assert repr(value) in str(info.value)


def test_vehicle_is_immutable(table1):
    with pytest.raises(AttributeError):
        table1.ms = 1.0


def test_vehicle_json_round_trip_and_unknown_key(tmp_path, table1):
    v = table1.replace(ms=1250.0, ctf=120.0)
    path = tmp_path / "car.json"
    v.save(path)
    assert fullcar.Vehicle.load(path) == v
    path.write_text(json.dumps({"ms": 1000, "spring": 3}))
    with pytest.raises(ValueError, match=r"unknown vehicle parameter.*spring"):
        fullcar.Vehicle.load(path)
    path.write_text('{"ms": 1000,\n "kf": }')
    with pytest.raises(ValueError,
                       match=r"car.json: not a vehicle file \(JSON expected\): line 2, column"):
        fullcar.Vehicle.load(path)


def test_magic_formula_and_proportional_factors():
    kt = fullcar.tyre_stiffness(1.5, 182470.0)
    assert kt / 182470.0 == pytest.approx(1 + 0.7097 * (1.5 - 2.3) / 2.3, rel=1e-12)
    assert kt / 182470.0 == pytest.approx(0.753, abs=5e-4)  # MODEL.md
    kp = fullcar.tyre_stiffness(1.5, 182470.0, law=fullcar.Proportional())
    assert kp / 182470.0 == pytest.approx(1.5 / 2.3, rel=1e-12)
    assert fullcar.tyre_stiffness(2.3, 182470.0) == pytest.approx(182470.0)


def test_measured_table_interpolates_and_refuses_outside():
    law = fullcar.MeasuredTable(pressures_bar=(1.0, 2.0, 3.0), stiffnesses=(1e5, 1.6e5, 2e5))
    # Anchored at p_nom: kt_nom · table(p) / table(p_nom); table(2.3) = 1.72e5.
    got = fullcar.tyre_stiffness(1.5, 172000.0, p_nom_bar=2.3, law=law)
    assert got == pytest.approx(1.3e5, rel=1e-12)
    with pytest.raises(ValueError, match=r"outside the measured range 1–3 bar"):
        fullcar.tyre_stiffness(3.5, 172000.0, p_nom_bar=2.3, law=law)
    with pytest.raises(ValueError, match="strictly increasing"):
        fullcar.MeasuredTable((2.0, 1.0), (1e5, 2e5))


@pytest.mark.parametrize("p", [0.0, -1.0, P_MAX_BAR + 0.1, float("nan")])
def test_pressure_out_of_range_is_an_error(p):
    with pytest.raises(ValueError, match=r"tyre pressure must be > 0"):
        fullcar.tyre_stiffness(p, 182470.0)


def test_contact_length_near_pacejka_range_and_grows_as_pressure_falls(table1):
    cp = fullcar.ContactPatch()
    load = table1.static_wheel_loads()[0]
    at_nominal = cp.contact_length(load, 182470.0)
    assert 0.13 <= at_nominal <= 0.15
    assert cp.contact_length(load, fullcar.tyre_stiffness(1.5, 182470.0)) > at_nominal


@pytest.mark.parametrize("shape, area", [
    ("half-sine", 2 / np.pi), ("one-minus-cos", 0.5), ("plank", 1.0),
    ("trapezoid", 0.75),  # ramp = L/4 each side
])
def test_bump_shapes_area_and_peak(shape, area):
    b = fullcar.Bump(shape=shape, height=0.05, length=0.45)
    x = np.linspace(-0.1, 0.55, 650_001)
    z = b.elevation(x, 0.0)
    assert z.max() == pytest.approx(0.05, rel=1e-6)
    assert np.trapezoid(z, x) == pytest.approx(area * 0.05 * 0.45, rel=1e-3)
    assert z[0] == 0 and z[-1] == 0


def test_bump_validation():
    with pytest.raises(ValueError, match=r"Bump\.shape must be one of"):
        fullcar.Bump(shape="speed hump")
    with pytest.raises(ValueError, match=r"Bump\.height"):
        fullcar.Bump(height=-0.05)
    with pytest.raises(ValueError, match=r"Bump\.ramp"):
        fullcar.Bump(shape="trapezoid", ramp=1.0)


def test_bump_lateral_cover():
    b = fullcar.Bump(width=1.0, offset=0.75)
    assert b.elevation(np.array([0.2]), 0.7525)[0] > 0
    assert b.elevation(np.array([0.2]), -0.7525)[0] == 0


def test_profile_validation_and_hold():
    p = fullcar.Profile(distance=(0, 1, 2), height=(0, 0.1, 0.0))
    assert p.elevation(np.array([0.5, 5.0, -1.0]), 0.0).tolist() == pytest.approx([0.05, 0, 0])
    with pytest.raises(ValueError, match="point 2"):
        fullcar.Profile(distance=(0, 1, 1), height=(0, 0, 0))


def test_iso8608_variance_matches_psd_integral():
    road = fullcar.RandomRoad("D", length=3000.0, seed=7)
    z = road.track(1.0)
    gd0, n0 = fullcar.model.road.ISO8608_GD0["D"], 0.1
    # ∫ G_d(n0) (n/n0)^-2 dn over [n_min, n_max] = G_d(n0) n0² (1/n_min − 1/n_max)
    variance = gd0 * n0 ** 2 * (1 / road.n_min - 1 / road.n_max)
    assert np.var(z) == pytest.approx(variance, rel=0.1)
    gd0_table = fullcar.model.road.ISO8608_GD0
    assert gd0_table["A"] == 16e-6 and gd0_table["H"] == 262144e-6
    with pytest.raises(ValueError, match="A–H"):
        fullcar.RandomRoad("Z")


def test_a_csv_dropped_on_the_vehicle_loader_is_named_for_what_it_is():
    with pytest.raises(ValueError, match=r"drive.csv: not a vehicle file \(JSON expected\)"):
        fullcar.Vehicle.from_json("t,acc\n0,9.81\n", source="drive.csv")
    with pytest.raises(ValueError, match=r"x.json: not a vehicle file \(a JSON object"):
        fullcar.Vehicle.from_json("[1, 2]", source="x.json")


def test_wheels_met_follows_the_bumps_lateral_extent():
    from fullcar.model.road import Bump, RandomRoad, wheels_met
    y = np.array([0.75, -0.75, 0.78, -0.78])
    assert wheels_met(Bump(), y).all()
    assert not wheels_met(Bump(width=0.1), y).any()
    assert wheels_met(Bump(width=1.0, offset=0.75), y).tolist() == [True, False, True, False]
    assert wheels_met(RandomRoad("C", length=20.0, seed=1), y).all()


def test_a_vanishing_mass_is_refused_not_divided_by():
    # Found by the parameter fuzz: 2.5e-310 kg passed "> 0", 1/m overflowed to inf and
    # numpy's LinAlgError escaped simulate().
    with pytest.raises(fullcar.FullCarInputError, match=r"Vehicle.ms must be ≥ 1 kg"):
        fullcar.Vehicle(ms=2.5e-310)
    with pytest.raises(fullcar.FullCarInputError, match=r"Vehicle\.l1"):
        fullcar.Vehicle(l1=1e-9)


def test_road_inputs_kept_for_a_rerun_are_those_of_the_same_call_only():
    # The cache of small calls' road inputs (the dashboard's re-runs) against wheel_inputs
    # computed afresh: each argument changed alone must give that argument's inputs.
    from fullcar.model.road import wheel_inputs
    from fullcar.solver.road_inputs import road_inputs
    v = fullcar.Vehicle()
    t = np.arange(3001) / 1000.0
    base = dict(roads=[fullcar.Bump()], lateral=v.wheel_y[None], speed=np.array([4.0]),
                t_start=np.array([0.5]), wheelbase=np.array([v.wheelbase]), t=t,
                contact_length=None)
    changes = [{}, {"roads": [fullcar.Bump(height=0.03)]},
               {"lateral": v.wheel_y[None] + 0.2}, {"speed": np.array([5.0])},
               {"t_start": np.array([0.6])}, {"wheelbase": np.array([2.0])},
               {"t": np.arange(3001) / 500.0}, {"t": np.arange(2001) / 1000.0},
               {"contact_length": np.full((1, 4), 0.15)}, {}]
    for change in changes:
        args = {**base, **change}
        got = road_inputs(*args.values())
        np.testing.assert_array_equal(got, wheel_inputs(*args.values()), err_msg=str(change))
    # A re-run hands out the kept array itself, which a simulation only reads.
    kept = road_inputs(*base.values())
    assert road_inputs(*base.values()) is kept
    sc = fullcar.Scenario(speed_kmh=4.0 * 3.6, contact="unilateral",
                          vehicle=v.replace(ctf=500.0, ctr=500.0))
    args = ([sc.road], sc.vehicle.wheel_y[None], np.array([sc.speed]), np.array([sc.t_start]),
            np.array([sc.vehicle.wheelbase]), t)
    shared = road_inputs(*args)
    before = shared.copy()
    fullcar.simulate(sc, duration=3.0, outputs=["body_acc_FL", "tyre_force_FL"])
    fullcar.simulate(sc, duration=3.0, outputs=["body_acc_FL", "tyre_force_FL"])
    assert road_inputs(*args) is shared
    np.testing.assert_array_equal(shared, before)


@pytest.mark.parametrize("speed", [1e-300, 1e-16])
def test_a_feature_reached_long_after_the_run_leaves_the_road_level(speed):
    # A crawl (any speed > 0 is a valid Scenario): the bump's window starts past any integer
    # sample index. Its float bounds must be clipped to the run before the cast (a cast of
    # a value beyond int64 is undefined: numpy warns "invalid value encountered in cast"
    # and gives INT64_MIN, which the clip then moved into the run).
    import warnings

    from fullcar.model.road import wheel_inputs
    v = fullcar.Vehicle()
    t = np.arange(2001) / 1000.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        z = wheel_inputs([fullcar.Bump(height=0.05)], v.wheel_y[None], np.array([speed]),
                         np.array([0.5]), np.array([v.wheelbase]), t)
    assert z.shape == (1, 4, t.size) and np.all(np.abs(z) < 1e-12)


def test_a_vehicle_file_nested_too_deep_is_refused_by_name():
    # Found: 10⁶ nested brackets raised RecursionError, which the dashboard did not catch.
    with pytest.raises(fullcar.FullCarInputError,
                       match=r"deep\.json: not a vehicle file .*too deep"):
        fullcar.Vehicle.from_json("[" * 1_000_000 + "]" * 1_000_000, source="deep.json")

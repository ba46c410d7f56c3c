"""The simulator against independent integrators and physical facts."""

import itertools

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

import fullcar
from fullcar.model.equations import output_matrices, state_space_full
from fullcar.solver.linear import _direct, simulate_lti
from tests.reference import accelerations, body_acc_fl

TABLE3 = [(2.3, 2.3, 2.3, 2.3), (1.5, 2.3, 2.3, 2.3), (2.3, 1.5, 2.3, 2.3), (1.5, 1.5, 2.3, 2.3)]


def test_body_acc_fl_against_solve_ivp_on_scalar_equations(table1):
    sc = fullcar.Scenario(pressures=(1.5, 2.3, 2.3, 2.0), speed_kmh=15.0, contact="linear")
    kt = sc.tyre_stiffness
    v, h, length = sc.speed, 0.05, 0.45
    lag = np.array([0, 0, table1.wheelbase, table1.wheelbase])

    def road(t):  # the continuous half-sine under each wheel
        x = v * (t - sc.t_start) - lag
        return np.where((x >= 0) & (x <= length), h * np.sin(np.pi * np.clip(x, 0, length)
                                                              / length), 0.0)

    def rhs(t, s):
        return np.concatenate([s[7:], accelerations(table1, kt, s[:7], s[7:], road(t))])

    r = fullcar.simulate(sc, fs=1000.0, duration=3.0, outputs=["body_acc_FL"])
    # Integrate piecewise between the road's kinks so the integrator never steps over one.
    kinks = sorted({sc.t_start + (d + e) / v for d in (0, table1.wheelbase) for e in (0, length)})
    edges = [0.0, *kinks, 3.0]
    state = np.zeros(14)
    ref = np.empty_like(r.t)
    for lo, hi in itertools.pairwise(edges):
        sel = (r.t >= lo) & (r.t <= hi)
        sol = scipy.integrate.solve_ivp(rhs, (lo, hi), state, method="DOP853", rtol=1e-11,
                                        atol=1e-13, t_eval=r.t[sel], dense_output=True)
        for k, tk in zip(np.flatnonzero(sel), sol.t):
            s = sol.sol(tk)
            ref[k] = body_acc_fl(table1, s[:7], accelerations(table1, kt, s[:7], s[7:],
                                                               road(tk)))
        state = sol.sol(hi)
    peak = np.abs(ref).max()
    err = np.abs(r["body_acc_FL"][0] - ref).max()
    assert peak > 1.0
    assert err <= 1e-4 * peak, f"max error {err:.3g} m/s² vs peak {peak:.3g} m/s²"


def test_against_scipy_lsim(table1):
    sc = fullcar.Scenario(pressures=(1.5, 1.5, 2.3, 2.3), speed_kmh=12.0,
                          road=fullcar.Bump(shape="trapezoid", height=0.04, length=1.0),
                          contact="linear")
    r = fullcar.simulate(sc, fs=500.0, duration=4.0)
    a, b = fullcar.state_space(table1, sc.tyre_stiffness)
    names = ["body_acc_FL", "pitch_acc", "susp_defl_RR", "tyre_force_FR"]
    c, d, _ = output_matrices(table1, sc.tyre_stiffness[None], names)
    u = np.stack([r[f"road_{k}"][0] for k in fullcar.CORNERS], 1)
    _, y, _ = scipy.signal.lsim((a, b, c[0], d[0]), u, r.t, interp=True)
    for j, name in enumerate(names):
        scale = np.abs(y[:, j]).max()
        np.testing.assert_allclose(r[name][0], y[:, j], atol=1e-9 * scale, err_msg=name)


def test_step_road_settles_every_body_point_at_step_height():
    step = fullcar.Profile(distance=(0.0, 0.05), height=(0.0, 0.05))
    r = fullcar.simulate(fullcar.Scenario(road=step, speed_kmh=10.0), duration=15.0)
    for c in fullcar.CORNERS:
        assert r[f"body_disp_{c}"][0, -1] == pytest.approx(0.05, abs=1e-6)
        assert r[f"wheel_disp_{c}"][0, -1] == pytest.approx(0.05, abs=1e-6)
    assert r["pitch"][0, -1] == pytest.approx(0.0, abs=1e-7)


def test_symmetric_car_full_width_bump_has_no_roll(table1):
    r = fullcar.simulate(fullcar.Scenario(road=fullcar.Bump(width=5.8)), outputs=["roll",
                                                                              "roll_acc", "heave"])
    assert np.abs(r["heave"]).max() > 1e-3
    assert np.abs(r["roll"]).max() < 1e-12
    assert np.abs(r["roll_acc"]).max() < 1e-9


def test_left_track_bump_rolls_and_spares_right_wheels():
    bump = fullcar.Bump(width=0.5, offset=0.75)
    r = fullcar.simulate(fullcar.Scenario(road=bump), outputs=["roll", "road_FL", "road_FR",
                                                               "road_RL", "road_RR"])
    assert r["road_FL"].max() == pytest.approx(0.05, rel=1e-3)
    assert r["road_RL"].max() == pytest.approx(0.05, rel=1e-3)
    assert r["road_FR"].max() == 0 and r["road_RR"].max() == 0
    assert np.abs(r["roll"]).max() > 1e-3


def test_rear_wheels_delayed_by_wheelbase_over_speed(table1):
    sc = fullcar.Scenario(speed_kmh=36.0)  # 10 m/s: delay 0.28 s = 280 samples at 1 kHz
    r = fullcar.simulate(sc, outputs=["road_FL", "road_RL"])
    k_front = np.argmax(r["road_FL"][0])
    k_rear = np.argmax(r["road_RL"][0])
    assert (k_rear - k_front) == round(table1.wheelbase / 10.0 * 1000)
    assert r.t[k_front] == pytest.approx(sc.t_start + 0.45 / 2 / 10.0, abs=1e-3)


def _energy(v, kt, x):
    mass, _, stiff, _, _ = fullcar.model.equations.matrices(v, kt[None])
    q, qd = x[:7], x[7:]
    return 0.5 * np.einsum("it,ij,jt->t", qd, mass[0], qd) + \
        0.5 * np.einsum("it,ij,jt->t", q, stiff[0], q)


def test_zero_damping_conserves_energy_after_the_bump():
    v = fullcar.Vehicle(cf=0.0, cr=0.0)
    sc = fullcar.Scenario(vehicle=v, pressures=(1.8, 2.3, 2.3, 2.3))
    kt = sc.tyre_stiffness
    fs, duration = 1000.0, 12.0
    r = fullcar.simulate(sc, fs=fs, duration=duration, outputs=["road_FL"])
    u = np.stack([fullcar.simulate(sc, fs=fs, duration=duration, outputs=[f"road_{c}"])
                  [f"road_{c}"][0] for c in fullcar.CORNERS])[None]
    a, b, br = state_space_full(v, kt[None])
    eye = np.eye(14)[None]
    x = simulate_lti(a, b, br, eye, np.zeros((1, 14, 4)), np.zeros((1, 14, 4)), u, fs)[0]
    e = _energy(v, kt, x)
    after = r.t > sc.t_start + (v.wheelbase + 0.45) / sc.speed + 0.01
    assert e[after].max() > 1.0  # joules: the bump put energy in
    assert np.ptp(e[after]) / e[after].mean() < 1e-9  # and none leaves


def test_batch_equals_scenarios_one_by_one():
    scenarios = [fullcar.Scenario(pressures=p, speed_kmh=s, name=f"{s}")
                 for p, s in zip(TABLE3, (8.0, 15.0, 22.0, 30.0))]
    scenarios.append(fullcar.Scenario(vehicle=fullcar.Vehicle(ms=1300.0, ctf=150.0),
                                      road=fullcar.Bump(shape="plank", height=0.02)))
    batch = fullcar.simulate(scenarios, duration=4.0)
    for n, sc in enumerate(scenarios):
        one = fullcar.simulate(sc, duration=4.0)
        for name in batch.names:
            np.testing.assert_allclose(batch[name][n], one[name][0], rtol=1e-10,
                                       atol=1e-12 * (1 + np.abs(one[name]).max()), err_msg=name)


def test_chunking_does_not_change_results():
    scenarios = [fullcar.Scenario(pressures=(p, 2.3, 2.3, 2.3)) for p in np.linspace(1.2, 3, 7)]
    a = fullcar.simulate(scenarios, outputs=["body_acc_FL"], chunk_size=2)
    b = fullcar.simulate(scenarios, outputs=["body_acc_FL"])
    np.testing.assert_allclose(a["body_acc_FL"], b["body_acc_FL"], rtol=0, atol=1e-12)


def test_direct_fallback_agrees_with_modal_path(table1):
    sc = fullcar.Scenario(vehicle=fullcar.Vehicle(ctf=200.0, ctr=200.0), contact="linear")
    r = fullcar.simulate(sc, duration=2.0)
    kt = sc.tyre_stiffness[None]
    a, b, br = state_space_full(sc.vehicle, kt)
    c, d, dr = output_matrices(sc.vehicle, kt, ["body_acc_FL", "tyre_force_FL"])
    u = np.stack([r[f"road_{k}"][0] for k in fullcar.CORNERS])[None]
    x0 = np.zeros((1, 14))
    y = _direct(a, b, br, c, u, x0, r.fs)[0] + (d @ u)[0] + (dr @ np.gradient(u, 1 / r.fs,
                                                                             axis=2))[0]
    np.testing.assert_allclose(y[0], r["body_acc_FL"][0], atol=1e-9)
    np.testing.assert_allclose(y[1], r["tyre_force_FL"][0], atol=1e-6)


def test_lift_off_flagged_for_a_harsh_bump_not_a_gentle_one():
    harsh = fullcar.Scenario(road=fullcar.Bump(height=0.1, length=0.3), speed_kmh=40.0)
    gentle = fullcar.Scenario(road=fullcar.Bump(height=0.01, length=2.0), speed_kmh=10.0)
    r = fullcar.simulate([harsh, gentle, harsh.with_(contact="linear")], outputs=["body_acc_FL"])
    assert r.lift_off[0].any() and not r.lift_off[1].any() and r.lift_off[2].any()
    assert r.min_tyre_load[1].min() > 0
    assert r.min_tyre_load[0].min() == 0.0 and r.min_tyre_load[2].min() < 0
    assert (r.airborne_s[1] == 0).all() and (r.airborne_s[0] > 0.01).all()
    w = r.warnings()
    assert any(x.startswith("scenario 0: FL airborne for") for x in w)
    assert any(x.startswith("scenario 2: the linear tyre pulls") for x in w)
    assert not any(x.startswith("scenario 1") for x in w)


def test_default_duration_covers_decay(table1):
    sc = fullcar.Scenario(speed_kmh=10.0)
    r = fullcar.simulate(sc, outputs=["body_acc_FL"])
    y = np.abs(r["body_acc_FL"][0])
    assert r.t[-1] > sc.t_start + table1.wheelbase / sc.speed
    assert y[-50:].max() < 1e-2 * y.max()


def test_contact_patch_smoothing_softens_a_short_bump():
    bump = fullcar.Bump(length=0.1, height=0.02)
    point = fullcar.Scenario(road=bump)
    smooth = point.with_(contact_patch=fullcar.ContactPatch())
    r = fullcar.simulate([point, smooth], outputs=["road_FL", "body_acc_FL"])
    assert r["road_FL"][1].max() < r["road_FL"][0].max()
    # A moving average keeps the bump's area (height × length): ∫ z dx conserved.
    area = r["road_FL"].sum(1) / r.fs * point.speed
    assert area[1] == pytest.approx(area[0], rel=1e-2)


def test_random_road_scenario_runs_and_is_reproducible():
    road = fullcar.RandomRoad("C", length=50.0, seed=3)
    sc = fullcar.Scenario(road=road, speed_kmh=50.0)
    r1 = fullcar.simulate(sc, outputs=["body_acc_FL", "road_FL", "road_FR"])
    r2 = fullcar.simulate(fullcar.Scenario(road=fullcar.RandomRoad("C", length=50.0, seed=3),
                                           speed_kmh=50.0), outputs=["body_acc_FL"])
    np.testing.assert_array_equal(r1["body_acc_FL"], r2["body_acc_FL"])
    assert not np.allclose(r1["road_FL"], r1["road_FR"])  # independent tracks


@pytest.mark.parametrize("kwargs, field", [
    ({"pressures": (0.0, 2.3, 2.3, 2.3)}, "FL"),
    ({"pressures": (2.3, 2.3, 2.3, 9.0)}, "RR"),
    ({"pressures": (2.3, 2.3)}, "four pressures"),
    ({"speed_kmh": 0.0}, "speed_kmh"),
    ({"speed_kmh": float("nan")}, "speed_kmh"),
    ({"t_start": -1.0}, "t_start"),
])
def test_scenario_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        fullcar.Scenario(**kwargs)


@pytest.mark.parametrize("kwargs, field", [
    ({"fs": 0.0}, "fs"), ({"duration": -1.0}, "duration"),
    ({"outputs": ["nope"]}, "nope"), ({"outputs": []}, "outputs"),
    ({"fs": 1e6, "duration": 1e3}, "limit"),
])
def test_simulate_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        fullcar.simulate(fullcar.Scenario(), **kwargs)


def test_stiff_fast_modes_against_lsim():
    # A wheel mode decaying by far more than e^-100 per sample (found by the fuzz test):
    # the blocked scan must size its blocks by the fastest mode, not the slowest.
    v = fullcar.Vehicle(mf=0.05, mr=0.05, ktf=5e7, ktr=5e7, kf=1e6)
    sc = fullcar.Scenario(vehicle=v, contact="linear")
    r = fullcar.simulate(sc, fs=200.0, duration=3.0, outputs=["body_acc_FL", "road_FL",
                                                             "road_FR", "road_RL", "road_RR"])
    a, b = fullcar.state_space(v, sc.tyre_stiffness)
    c, d, _ = output_matrices(v, sc.tyre_stiffness[None], ["body_acc_FL"])
    u = np.stack([r[f"road_{k}"][0] for k in fullcar.CORNERS], 1)
    _, y, _ = scipy.signal.lsim((a, b, c[0], d[0]), u, r.t, interp=True)
    np.testing.assert_allclose(r["body_acc_FL"][0], y, atol=1e-8 * np.abs(y).max())
